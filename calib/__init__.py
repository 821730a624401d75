"""Calibration math for real data: transforms, registration, kinematics, IK, identification.

This package imports nothing of the rest of the project, nor mujoco or rerun: numpy and scipy only.

The names a user imports most, each from its one public path (the sub-package's ``__init__``;
the map of every module is ARCHITECTURE.md):

==========================================  =============================================
``from calib.registration import register``  register, register_batch, Registration, METHODS
``from calib.kinematics import ...``         KinematicModel (the D-H chain, Jacobians)
``from calib.ik import solve``               inverse kinematics (IKResult, its errors)
``from calib.identification import ...``     identify, Identification, IdentifyOptions
``from calib.identifiability import ...``    analyse (which parameters the poses determine)
``from calib.axis import ...``               method [19]: registration by axis rotation
``from calib.io.dataset import ...``         Dataset, load_csv (measured poses and points)
``from calib.io.points import ...``          load_points, save_points
``from calib.io.robot_table import ...``     load_table (a robot's D-H table, JSON or CSV)
``from calib.errors import CalibError``      the one base of every exception raised here
``from calib import transforms, units``      4 x 4 transforms; the unit factors
==========================================  =============================================

Nothing is re-exported here: ``import calib`` stays light, so ``python -m calib --help`` answers
without numpy's and scipy's start-up, and every name has one import path.
"""

__all__: list[str] = []
