"""Monte Carlo studies: ``python -m scenarios.monte_carlo --study registration|calibration``.

Distributions instead of single lucky runs: each study runs ``N`` seeded virtual cells and
summarises what every registration method (and, for the calibration study, every identifier)
achieved in each of them.

* ``registration`` (:mod:`scenarios.monte_carlo.registration._study`): per trial a new cell (robot
  perturbation, sensor noise, the rig's calibration error, the sensor stations moved within a
  range), the 80-point cube driven and measured by both sensors, every method of
  :data:`calib.registration.METHODS`; the true registration error (rotation, translation), the
  target registration error over the working volume, and the ``ml`` covariance checked against
  the empirical spread.
* ``calibration`` (:mod:`scenarios.monte_carlo.calibration_study`): per trial a new cell through
  registration, identification and compensation; the region O..O5 errors per registration
  method and identifier, and delta_2 / delta_1 against the paper's single figure.

The machinery (:mod:`scenarios.monte_carlo.runner`) is shared: trial ``k`` is seeded from
``SeedSequence(seed, spawn_key=(k,))``; trials run in ``--jobs`` processes; each finished trial
is its own JSON file in ``<out>/trials/``, written atomically, so a rerun skips what is done and
an interrupt loses no finished trial. Outputs in ``--out``: ``results.json`` (summary; the same
seed and trials give the same bytes, wall-clock figures only under ``"timing"``),
``results.csv`` (one line per trial and group), ``summary.txt`` (the printed tables) and
``monte_carlo_<study>.rrd`` (histograms and box plots per method).

Run a study from Python with :func:`scenarios.monte_carlo.study.run_study`. This package's
``__init__`` imports nothing, so the command's ``--help`` answers before the studies import the
cell.
"""
