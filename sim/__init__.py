"""The virtual cell: the physical robot in MuJoCo, its perturbations, the sensors.

Import the modules explicitly (``sim.robot``, ``sim.tracker``, ``sim.camera_rig``): this file
re-exports nothing, so that importing one part does not build the others.
"""

__all__: list[str] = []
