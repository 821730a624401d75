"""The KUKA KR 5 arc described once, as data, and its nominal kinematic model.

See ``models/kr5_arc/README.md`` for where every number comes from.
"""

from models.kr5_arc.description import (
    AXIS_RANGES_DEG,
    DH_A,
    DH_ALPHA,
    DH_D,
    DH_THETA_OFFSET,
    FIXTURE_TARGETS,
    HOME_Q,
    JOINT_LIMITS,
    LINK_MASSES,
    SMR_OFFSET,
    FixtureTarget,
    axes_to_q,
    dh_table,
    nominal_model,
    q_to_axes,
)

__all__ = [
    "AXIS_RANGES_DEG",
    "DH_A",
    "DH_ALPHA",
    "DH_D",
    "DH_THETA_OFFSET",
    "FIXTURE_TARGETS",
    "HOME_Q",
    "JOINT_LIMITS",
    "LINK_MASSES",
    "SMR_OFFSET",
    "FixtureTarget",
    "axes_to_q",
    "dh_table",
    "nominal_model",
    "q_to_axes",
]
