"""The README's pictures, made by a command: ``python -m scenarios.figures --out docs/``.

Two PNG files and a text (and the crossover study's figure, by a command of its own):

``cell_camera_view.png``
    The virtual cell rendered by MuJoCo offscreen (``MUJOCO_GL=egl`` on a machine without a
    display; set before MuJoCo is imported, which this package does when it is run as a command
    and the variable is unset) from a free camera whose look-at point and distance frame the
    bounding box of the robot, the tracker and the camera rig; the robot holds its fixture at
    the centre of the paper's 80-point cube with the cube scenario's tool orientation. The 80
    cube positions of the camera target and the cube's twelve edges, the tracker's beam and a
    label per object are drawn over the image. ``--camera k`` draws the cell as rig camera
    ``k`` sees it instead.
``regional_accuracy_mc.png``
    The region O..O5 position error per registration method after calibration, from the
    ``calibration`` Monte Carlo study (box plots over the seeded cells: box 25-75 %, line the
    median, whiskers 5-95 %), as the tracker sees it (the paper's Table 3 quantity, whose
    figures for the characteristic line are drawn as black diamonds) and as the simulator's
    truth has it. The study's ``results.csv`` is read from ``--mc`` (default
    ``out/monte_carlo/calibration``); when it is missing (or holds fewer than ``--trials``
    trials) the study is run (or resumed) there first.

``README_section.md``
    The README's "What it shows" section: the two pictures, what the Monte Carlo studies found
    (numbers read from their ``results.json``) and the benchmark table measured on this machine
    (from ``benchmark.json``, stating the machine and the file's date). A benchmark made
    with ``python -m scenarios.benchmarks --quick`` is refused unless
    ``--allow-quick-benchmark`` is given, and then the section says loudly that its speeds are
    not for quoting.

``crossover_delta_ratio.png``
    The crossover study's figure: ``python -m scenarios.figures.crossover``
    (:mod:`~scenarios.figures.crossover`).

Matplotlib draws the figures: it is the optional extra ``plots``
(``pip install -e ".[plots]"``); nothing else in the project imports it.

Modules, each the one home of its names: :mod:`~scenarios.figures.cell_view` (the render),
:mod:`~scenarios.figures.regional` (the box plots), :mod:`~scenarios.figures.readme` (the README
text), :mod:`~scenarios.figures.cli` (the command), :mod:`~scenarios.figures.crossover` (the
crossover figure), :mod:`~scenarios.figures.pyplot` (matplotlib or a clear error). This
``__init__`` imports none of them, so that ``python -m scenarios.figures`` can set ``MUJOCO_GL``
before anything imports MuJoCo (``scenarios.figures.regional`` imports
``scenarios.regional.config``, hence ``sim``).
"""
