"""The ISO 9283 acceptance test of the virtual arm, ``python -m scenarios.iso9283``.

How a user checks that the virtual robot behaves like the real one before trusting it: the
standard's cube (ISO 9283:1998, section 6.2) with its five measuring points ``P1`` (centre) and
``P2 .. P5`` (on a diagonal plane, 10 % of the diagonal from the corners), visited 30 times in the
order P1 -> P5, each visit measured by the laser tracker. Reported per point: pose accuracy
``AP`` (distance from the barycentre of the attained positions to the commanded one) and pose
repeatability ``RP`` (mean plus three standard deviations of the distances to the barycentre),
beside the KR 5 arc data sheet's pose repeatability of +-0.04 mm.

The tool faces the tracker (one orientation for all five points, as the cube scenario's); the
commands come from nominal-model IK, as the controller would compute them. The tracker's frame
is carried into the base frame with the simulator's true ``T_base_tracker``, so ``AP`` holds the
robot's own error (geometry, gravity, thermal drift) and the tracker's, but no registration
error; ``RP`` does not depend on the frame.

Outputs (in ``--out``, default ``out/iso9283/``): ``results.json`` (canonical JSON, wall-clock
figures only under ``"timing"``), ``report.md`` and the Rerun recording ``iso9283.rrd``
(:mod:`scenarios.iso9283.recording`), all moved into place when the run completes
(:mod:`scenarios.harness`).

The package: ``config`` (:class:`IsoConfig <scenarios.iso9283.config.IsoConfig>` and the
test's constants), ``run`` (the test), ``results`` (``results.json`` in mm), ``report`` (the
printed report and ``report.md``), ``recording`` (Rerun) over ``plots`` (the labelled bar
charts' geometry), ``cli`` (the flags) and ``__main__``. Importing the package is cheap; its
modules import mujoco and rerun only when used.
"""

SCENARIO = "iso9283"
