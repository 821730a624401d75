"""Calibration math for real data: transforms, registration, kinematics, IK, identification.

This package imports nothing of the rest of the project, nor mujoco or rerun: numpy and scipy only.
"""

__all__: list[str] = []
