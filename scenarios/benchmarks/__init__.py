"""Benchmarks: numbers to report, never timed assertions.

Each topic module offers ``run(quick: bool = False) -> dict`` and a ``python -m`` entry that
prints a table (e.g. ``python -m scenarios.benchmarks.registration``).
"""

__all__: list[str] = []
