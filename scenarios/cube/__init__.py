"""The cube scenario (``python -m scenarios.cube_registration``): paper section 4.1, Table 4.

Liu, Zhang, Qu & Shi, Sensors 2016, 16, 239, register the robot base frame to a laser tracker and
to a four-camera photogrammetry rig from 80 points forming a 200 mm cube, then compare five
registration methods by moving the tracker to a second station. This scenario does the same in
the virtual cell, where the simulator also knows the *true* transforms the paper could not.

The run
-------
1. **Cell** (:mod:`sim.cell`): the perturbed KR 5 arc with gravity deflection, the laser
   tracker and the camera rig at their default stations, all seeded.
2. **Cube**: a 4 x 4 x 5 grid of 80 points spanning a 200 mm cube in the base frame, corner
   ``(895, 30, 875)`` mm, x fastest, then y, then z. Why this grid: the paper's Table 2 prints
   its first four points, ``x = 895, 961, 1028, 1095`` mm at ``y = 30, z = 875``: a 200 mm edge
   in three steps of 66.7 mm, so the cube has 4 levels along x; 80 = 4 x 4 x 5 leaves 4 levels
   (66.7 mm) along y and 5 levels (50 mm) along z. Our first four points are exactly the paper's,
   and the grid holds the cube's 8 corners, whose diagonals the characteristic-line method uses.
   The tool keeps one orientation, chosen with the rig's layout
   (:func:`scenarios.pipeline.cube_plan.tool_orientation`): in the default layout the flange
   z axis (the SMR) points from the cube centre at the tracker head and the tool is rolled
   about it until a camera target faces the rig; in the first layout (``paper_2016_v1``, used
   by ``CellConfig.legacy()``) it points towards the middle of the two sensors.
   The joint commands come from :func:`calib.ik.solve` on the **nominal** model, as a real
   controller would compute them; the robot then goes where its true geometry and gravity take
   it. A cube that the nominal model cannot reach stops the run before any measurement.
3. **Measurement**: each sensor measures each point ``--repeats`` times (default 20, the paper's)
   and returns the mean with its covariance; points it cannot see are dropped and reported with
   the sensor's reason.
4. **Registration** of base to tracker and base to camera rig (``T_sensor_base``, as the paper's
   "robot to sensor" matrices) with every method of :data:`calib.registration.METHODS`, from the
   robot's nominal positions (source) against the measurements (target). Per sensor and method:
   residual RMS, mean and max of ``|delta|`` with ``delta = measured - transformed`` (the paper's
   Table 2 convention), the mean ``delta`` per axis (the paper's text), the true error against
   the simulator (rotation angle of ``R_est R_true^T`` in arc-seconds, translation
   ``|t_est - t_true|`` in mm, and the true target registration error (TRE) RMS over the cube),
   the part of that error the sensor alone causes (against the same method run on noise-free
   measurements of the same robot), the time per call (median), the characteristic-line
   coincidence parameters (Table 1) and the Table 2 excerpt for the first four points.
5. **Station transfer** (section 4.3, Table 4): the robot holds the SMR still at five common
   points; the tracker measures them from station 1, is moved to station 2 (rotated about the
   robot's vertical axis) and measures them again; every method maps station 1 onto station 2,
   per-point errors and RMS in Table 4's shape, the true error from the simulator, and a seeded
   Monte Carlo over fresh tracker noise that says which method is best and by how much. The same
   methods run on the paper's own five points (``scenarios/data/liu2016_tables.json``).

Outputs (in ``--out``, default ``out/cube_registration/``)
----------------------------------------------------------
* ``results.json``: :func:`results schema <scenarios.cube.results.build_results>`; canonical
  JSON (sorted keys, floats rounded to 10 significant digits) so the same seed gives the same
  bytes; wall-clock figures only under the top-level ``"timing"`` key.
* ``dataset_tracker.csv``, ``dataset_camera_rig.csv``: the measured cube in the
  :mod:`calib.dataset` CSV format (joint commands, measured points in the sensor's frame with
  covariance), for re-analysis.
* ``report.md``: the printed report as markdown.
* ``cube_registration.rrd``: the Rerun recording with its default blueprint.

Every file is written to a temporary name and renamed into place, so an interrupted run leaves
no half-written file.

The package
-----------
``config`` (:class:`CubeConfig`), ``run`` (the orchestration over :mod:`scenarios.pipeline`),
``transfer`` (the station transfer), ``science`` (the run's results as typed, frozen objects in
SI units: :class:`scenarios.cube.science.CubeResults`, ``run(...).science``), ``results`` (the
one conversion of those objects into the ``results.json`` schema, in mm), ``report`` (console
and ``report.md``), ``verdict``, ``recording`` (Rerun; its layout in ``views``), ``cli`` (the
flags) and ``__main__``. The report, the verdict and the recording read the typed objects and
convert units with :mod:`calib.units` where they format a number. Importing the package is
cheap; its modules import mujoco and rerun only when used.
"""

SCENARIO = "cube_registration"
