"""The virtual cell: the physical robot in MuJoCo, its perturbations, the sensors.

Import the sub-packages explicitly (``sim.robot``, ``sim.tracker``, ``sim.camera``,
``sim.cell``, ``sim.error_budget``): this file re-exports nothing, so that importing one part
does not build the others. Each sub-package's ``__init__`` is the one public path of its names.
"""

__all__: list[str] = []
