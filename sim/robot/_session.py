"""A session of the physical robot: the commanded poses in the order visited, and their state.

Per-visit errors (``_error_model.py``: jitter, lost motion, thermal growth) need to know
which visit of a pose a measurement sees, the move that led into it and the session time. A
:class:`RobotSession` records them: :meth:`RobotSession.visit` takes a program of commanded
poses in the order the arm moves through them, and stores for each a :class:`Visit` (approach
direction per joint from the previous command, jitter drawn for this visit, lost-motion offset,
link growth at the visit's time).

Afterwards the robot maps a command to the state of its **latest** visit by the command's exact
bytes (:meth:`RobotSession.lookup`): a sensor measuring that pose 20 times sees one visit, and
moving through the pose again (a new :meth:`RobotSession.visit`) replaces it. A command the
session never visited has no per-visit joint error and the link growth at the session's current
time (the arm is warm wherever it is).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray

from sim.errors import SimInputError
from sim.robot._error_model import N_JOINTS, RobotErrorModel

__all__ = ["RobotSession", "Visit"]

Array = NDArray[np.float64]


@dataclass(frozen=True, eq=False)
class Visit:
    """The attained state of one visit of a commanded pose.

    Attributes:
        index: position of the visit in the session (0, 1, ...).
        q_cmd: ``(6,)`` commanded joint angles, rad.
        direction: ``(6,)`` approach direction per joint, ``+1`` or ``-1``.
        t_s: session time of the visit, s.
        jitter_rad: ``(6,)`` repeatability jitter of this visit, rad.
        lost_motion_rad: ``(6,)`` lost-motion offset ``-s_j b_j / 2``, rad (``s_j`` gravity's
            side on a preloaded joint, else the approach direction).
        link_scale: ``(6,)`` factor ``1 + alpha_i dT(t)`` on each link's translation.
    """

    index: int
    q_cmd: Array
    direction: NDArray[np.int8]
    t_s: float
    jitter_rad: Array
    lost_motion_rad: Array
    link_scale: Array

    @property
    def offset_rad(self) -> Array:
        """``(6,)`` joint offset of this visit (jitter + lost motion), rad."""
        return self.jitter_rad + self.lost_motion_rad


class RobotSession:
    """The visits of one session (module docstring).

    Args:
        errors: the robot's non-geometric errors.
        q_start: ``(6,)`` commanded joint angles the session starts from, rad.
        t0_s: session time at the start, s (0: the arm is cold).

    Memory: one :class:`Visit` (about 0.5 kB) per visit is kept in :attr:`visits`, and one
    map entry per distinct command; end the session (:meth:`sim.robot.SimRobot.end_session`)
    to free them.

    Attributes:
        visits: every :class:`Visit` in order.
        t_s: the session time of the latest visit (``t0_s`` before the first).
    """

    def __init__(self, errors: RobotErrorModel, q_start: ArrayLike, *, t0_s: float = 0.0) -> None:
        if not isinstance(errors, RobotErrorModel):
            raise SimInputError(f"errors must be a RobotErrorModel, got {type(errors).__name__}")
        q0 = np.array(q_start, dtype=np.float64)
        if q0.shape != (N_JOINTS,) or not np.all(np.isfinite(q0)):
            raise SimInputError(f"q_start must be 6 finite joint angles in rad, got {q0.shape}")
        if not (np.isfinite(t0_s) and t0_s >= 0):
            raise SimInputError(f"t0_s must be a session time >= 0 in s, got {t0_s!r}")
        self.errors = errors
        self.visits: list[Visit] = []
        self.t_s = float(t0_s)
        self._last_cmd = q0
        self._direction = np.ones(N_JOINTS, dtype=np.int8)
        self._latest: dict[bytes, Visit] = {}

    def __repr__(self) -> str:
        return f"RobotSession(visits={len(self.visits)}, t_s={self.t_s:g})"

    def visit(
        self,
        q_program: ArrayLike,
        rng: np.random.Generator | None = None,
        *,
        t_s: ArrayLike | None = None,
        gravity_torque: ArrayLike | None = None,
    ) -> tuple[Visit, ...]:
        """Move through ``q_program`` in order and record each visit.

        Args:
            q_program: ``(N, 6)`` or ``(6,)`` commanded joint angles in the order visited, rad
                (checked against the joint limits by the robot).
            rng: the generator of the per-visit jitter (needed when repeatability is on).
            t_s: session time of each visit, s: ``(N,)``, one value for all, or ``None`` for
                the session's current time. Must not run backwards.
            gravity_torque: ``(N, 6)`` gravity torque the servos hold at each pose, N m; it
                preloads the lost motion (:meth:`sim.robot.RobotErrorModel.
                lost_motion_sign`). ``None``: the approach direction decides.

        Returns:
            The new visits, in order.
        """
        q = np.array(q_program, dtype=np.float64, ndmin=2)
        if q.ndim != 2 or q.shape[1] != N_JOINTS or not np.all(np.isfinite(q)):
            raise SimInputError(
                f"q_program must be (N, 6) finite joint angles in rad, got {q.shape}"
            )
        if rng is not None and not isinstance(rng, np.random.Generator):
            raise SimInputError(f"rng must be a numpy.random.Generator, got {type(rng).__name__}")
        times = np.broadcast_to(
            np.asarray(self.t_s if t_s is None else t_s, dtype=np.float64), (q.shape[0],)
        )
        if not np.all(np.isfinite(times)) or np.any(np.diff(np.r_[self.t_s, times]) < 0):
            raise SimInputError(
                f"t_s must be finite session times that do not run backwards from {self.t_s} s, "
                f"got {np.asarray(t_s)!r}"
            )
        torques: list[Array | None] = [None] * q.shape[0]
        if gravity_torque is not None:
            g = np.array(gravity_torque, dtype=np.float64, ndmin=2)
            if g.shape != q.shape or not np.all(np.isfinite(g)):
                raise SimInputError(
                    f"gravity_torque must be finite, one (6,) row in N m per pose {q.shape}, "
                    f"got {g.shape}"
                )
            torques = list(g)
        for row, t, torque in zip(q, times, torques, strict=True):
            step = np.sign(row - self._last_cmd).astype(np.int8)
            self._direction = np.where(step != 0, step, self._direction).astype(np.int8)
            jitter, lost = self.errors.visit_offset(self._direction, rng, torque)
            v = Visit(
                index=len(self.visits),
                q_cmd=row.copy(),
                direction=self._direction.copy(),
                t_s=float(t),
                jitter_rad=jitter,
                lost_motion_rad=lost,
                link_scale=self.errors.link_scale(float(t)),
            )
            for a in (v.q_cmd, v.direction, v.jitter_rad, v.lost_motion_rad, v.link_scale):
                a.setflags(write=False)
            self.visits.append(v)
            self._latest[row.tobytes()] = v
            self._last_cmd = row.copy()
            self.t_s = float(t)
        return tuple(self.visits[-q.shape[0] :])

    def lookup(self, q_cmd: Array) -> tuple[Array, Array]:
        """Per-visit joint offsets and link scales of commands ``(N, 6)`` (latest visits).

        Returns:
            ``((N, 6) offset rad, (N, 6) link scale)``; unvisited rows get a zero offset and the
            link scale at the session's current time.
        """
        offset = np.zeros_like(q_cmd)
        scale = np.empty_like(q_cmd)
        idle = self.errors.link_scale(self.t_s)
        for n, row in enumerate(q_cmd):
            v = self._latest.get(row.tobytes())
            if v is None:
                scale[n] = idle
            else:
                offset[n] = v.offset_rad
                scale[n] = v.link_scale
        return offset, scale
