"""Runs that wire the virtual cell and the calibration math together: reports, results, recordings.

The only package that imports rerun.
"""

__all__: list[str] = []
