"""The ISO 9283 test's Rerun recording: the cell, the five points, their clouds, AP and RP.

Entities (world frame, metres, z up):

* ``world/robot/<body>``: the robot's link shapes, at P1 .. P5 on the ``point`` timeline
  (sequence 1 .. 5); ``world/base``, ``world/tracker`` (frames), ``world/tracker/head`` (the
  laser tracker), ``world/beam`` (the tracker's beam to the SMR at each point, ``point``
  timeline).
* ``world/iso/cube`` (the test cube's edges) and ``world/iso/plane`` (its diagonal test plane).
* Per point ``P<k>`` under ``world/iso/P<k>/``: ``commanded`` (the commanded position, labelled
  ``P<k>``), ``ap`` (the arrow from the commanded position to the barycentre of the attained
  ones, drawn :data:`AP_MAGNIFY` times its length, labelled with AP in mm), ``barycentre`` (at
  the arrow's head), ``measured`` (each cycle's attained position: its deviation from the
  barycentre drawn :data:`SPREAD_MAGNIFY` times larger, around the drawn barycentre) and
  ``rp_sphere`` (radius RP, drawn :data:`SPREAD_MAGNIFY` times larger, labelled with RP in mm).
* ``plots/ap`` and ``plots/rp``: bar charts of AP and RP per point with a labelled value axis
  in mm (:mod:`scenarios.iso9283.plots`); the RP chart carries the data sheet's 0.04 mm.
* ``report``: how to read the recording, then the report (markdown).
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np
import rerun as rr
import rerun.blueprint as rrb
from numpy.typing import NDArray

from calib import iso9283
from calib import transforms as tf
from calib.units import MM_PER_M, UM_PER_M
from scenarios import recording as srec
from scenarios.iso9283 import SCENARIO
from scenarios.iso9283.config import AP_MAGNIFY, DATASHEET_RP_MM, SPREAD_MAGNIFY, IsoConfig
from scenarios.iso9283.plots import BAR_HALF_WIDTH, BarChart, bar_chart
from scenarios.report import Report
from sim.cell import Cell

__all__ = ["blueprint", "write_recording"]

Array = NDArray[np.float64]

#: Colours of the test's entities.
COLORS: dict[str, tuple[int, int, int]] = {
    "commanded": srec.PALETTE["nominal"],  # blue: where the controller is told to go
    "measured": srec.PALETTE["measured"],  # orange: what the tracker measured
    "barycentre": (40, 200, 90),  # green: the mean of the attained positions
    "ap": (255, 220, 0),  # yellow: commanded -> barycentre
    "rp": (200, 120, 255),  # violet: the RP sphere
    "cube": (110, 110, 120),
    "datasheet": (230, 60, 60),
}


#: The entities of a point that only the close-up view shows (their labels would crowd the cell).
DETAIL = ("ap", "barycentre", "measured", "rp_sphere", "figures")
#: How far from its commanded position a point's figures are written (away from its data), m.
LABEL_OFFSET_M = 0.11


def write_recording(
    path: Path,
    config: IsoConfig,
    cell: Cell,
    q_cmd: Array,
    commanded_base: Array,
    attained_base: Array,
    chars: iso9283.PoseCharacteristics,
    report: Report,
) -> Path:
    """Write the ``.rrd`` recording (module docstring) with its default blueprint.

    Args:
        path: the ``.rrd`` file (in the run's staging folder).
        config: the run's configuration.
        cell: the virtual cell the test ran in.
        q_cmd: ``(5, 6)`` the joint commands of P1 .. P5, rad.
        commanded_base: ``(5, 3)`` the commanded positions, base frame, m.
        attained_base: ``(cycles, 5, 3)`` the tracker's measurements, base frame, m.
        chars: AP and RP per point (SI).
        report: the printed report.
    """
    t_wb = cell.T_world_base
    cmd_w = tf.apply(t_wb, commanded_base)
    rec = srec.open_recording(
        SCENARIO,
        config.seed,
        path,
        blueprint=blueprint(cell, cmd_w, chars),
        viewer=config.viewer,
    )
    try:
        body_paths = _log_static_scene(rec, cell)
        _log_cube(rec, t_wb, config)
        _log_points(rec, t_wb, cmd_w, attained_base, chars)
        _log_chart(rec, "plots/ap", _ap_chart(chars), COLORS["ap"])
        _log_chart(rec, "plots/rp", _rp_chart(chars), COLORS["rp"])
        srec.log_markdown(rec, "report", _recording_markdown(config, report))
        _log_visits(rec, cell, q_cmd, chars.names, body_paths)
    finally:
        srec.close_recording(rec)
    return path


def _ap_chart(chars: iso9283.PoseCharacteristics) -> BarChart:
    return bar_chart(
        chars.names,
        chars.ap_m * MM_PER_M,
        title="AP / mm (pose accuracy: |barycentre - commanded|)",
        unit="mm",
    )


def _rp_chart(chars: iso9283.PoseCharacteristics) -> BarChart:
    return bar_chart(
        chars.names,
        chars.rp_m * MM_PER_M,
        title="RP / mm (pose repeatability: mean + 3 s of |x - barycentre|)",
        unit="mm",
        value_format=".4f",
        reference=DATASHEET_RP_MM,
        reference_label=f"data sheet {DATASHEET_RP_MM} mm",
    )


def blueprint(cell: Cell, cmd_w: Array, chars: iso9283.PoseCharacteristics) -> rrb.Blueprint:
    """Default layout: the cell and a close-up of the points (left), the charts and report (right).

    The cell view looks at the robot, the test cube and the tracker from the robot's right; the
    close-up looks at the test plane from in front of and above it.
    """
    centre = cmd_w.mean(axis=0)
    head = cell.tracker.head_position
    base = cell.T_world_base[:3, 3]
    look = (base + centre + head) / 3.0
    span = float(np.linalg.norm(head - base))
    eye = look + np.array([0.1, -1.0, 0.45]) * span * 0.62
    normal = cell.T_world_base[:3, :3] @ np.array([0.5, -1.0, 1.0])
    shift = AP_MAGNIFY * np.mean(tf.apply(cell.T_world_base, chars.barycentre_m) - cmd_w, axis=0)
    close_look = centre + 0.5 * shift  # the middle of the arrows
    close_eye = close_look + normal / np.linalg.norm(normal) * 0.68
    ap, rp = _ap_chart(chars), _rp_chart(chars)
    return rrb.Blueprint(
        rrb.Horizontal(
            rrb.Vertical(
                srec.cell_view(
                    "Cell, world frame (m): robot at P1..P5 (timeline 'point'), tracker beam",
                    eye=tuple(eye),
                    look_at=tuple(look),
                    # the close-up below shows the points' data; here only where they are
                    contents=[
                        "+ /world/**",
                        *(f"- /world/iso/{n}/{part}" for n in chars.names for part in DETAIL),
                    ],
                ),
                srec.cell_view(
                    f"ISO 9283 points: AP arrows x{AP_MAGNIFY:g}, clouds and RP spheres "
                    f"x{SPREAD_MAGNIFY:g} (world frame, m)",
                    eye=tuple(close_eye),
                    look_at=tuple(close_look),
                    contents=["+ /world/iso/**"],
                ),
            ),
            rrb.Vertical(
                rrb.Spatial2DView(
                    origin="plots/ap",
                    name="AP per point (mm)",
                    visual_bounds=_bounds(ap),
                ),
                rrb.Spatial2DView(
                    origin="plots/rp",
                    name=f"RP per point (mm), data sheet {DATASHEET_RP_MM} mm",
                    visual_bounds=_bounds(rp),
                ),
                rrb.TextDocumentView(origin="report", name="report"),
                row_shares=[1, 1, 1],
            ),
            column_shares=[3, 2],
        ),
        collapse_panels=True,
    )


def _bounds(chart: BarChart) -> rrb.VisualBounds2D:
    return rrb.VisualBounds2D(x_range=chart.bounds[0], y_range=chart.bounds[1])


def _log_static_scene(rec: Any, cell: Cell) -> dict[int, str]:
    """The world's axes, the robot's link shapes, the base frame and the tracker."""
    robot = cell.robot
    rec.log("world", rr.ViewCoordinates.RIGHT_HAND_Z_UP, static=True)
    body_paths = srec.log_robot_shapes(rec, robot.model, robot.robot_body_ids)
    srec.log_frame(rec, "world/base", robot.T_world_base, axis_length=0.3)
    srec.log_frame(rec, "world/tracker", cell.tracker.T_world_tracker, axis_length=0.25)
    rec.log(
        "world/tracker/head",
        rr.Ellipsoids3D(
            half_sizes=[[0.09, 0.09, 0.09]],
            colors=[srec.PALETTE["tracker"]],
            fill_mode="solid",
            labels=["laser tracker"],
            show_labels=True,
        ),
        rr.Boxes3D(
            half_sizes=[[0.12, 0.12, 0.07]],
            centers=[[0, 0, -0.17]],
            colors=[(80, 80, 90)],
            fill_mode="solid",
        ),
        static=True,
    )
    return body_paths


def _log_cube(rec: Any, t_wb: Array, config: IsoConfig) -> None:
    """The test cube's twelve edges and the diagonal plane C1 C2 C3 C4 (P2..P5 lie on it)."""
    half = 0.5 * config.edge_mm / MM_PER_M
    centre = np.asarray(config.centre_mm) / MM_PER_M
    unit = np.array([[x, y, z] for x in (-1, 1) for y in (-1, 1) for z in (-1, 1)], float)
    corners = tf.apply(t_wb, centre + half * unit)
    edges = [
        [corners[i], corners[j]]
        for i in range(8)
        for j in range(i + 1, 8)
        if np.sum(unit[i] != unit[j]) == 1
    ]
    rec.log(
        "world/iso/cube",
        rr.LineStrips3D(
            edges,
            colors=[COLORS["cube"]],
            radii=[0.0008],
            labels=[f"ISO 9283 test cube, edge {config.edge_mm:g} mm"],
            show_labels=False,
        ),
        static=True,
    )
    loop = np.array([[-1, -1, -1], [1, -1, -1], [1, 1, 1], [-1, 1, 1], [-1, -1, -1]], float)
    plane = centre + half * loop
    rec.log(
        "world/iso/plane",
        rr.LineStrips3D(
            [tf.apply(t_wb, plane)],
            colors=[(150, 150, 160)],
            radii=[0.0012],
            labels=["test plane C1..C4 (P2..P5 at 10 % of the diagonal from its corners)"],
            show_labels=False,
        ),
        static=True,
    )


def _log_points(
    rec: Any,
    t_wb: Array,
    cmd_w: Array,
    attained_base: Array,
    chars: iso9283.PoseCharacteristics,
) -> None:
    """Per point: commanded, AP arrow, barycentre, the magnified cloud and the RP sphere."""
    attained_w = tf.apply(t_wb, attained_base.reshape(-1, 3)).reshape(attained_base.shape)
    bary_w = tf.apply(t_wb, chars.barycentre_m)
    cycles = attained_base.shape[0]
    for k, name in enumerate(chars.names):
        ap_mm = float(chars.ap_m[k] * MM_PER_M)
        rp_mm = float(chars.rp_m[k] * MM_PER_M)
        shown = cmd_w[k] + AP_MAGNIFY * (bary_w[k] - cmd_w[k])
        root = f"world/iso/{name}"
        rec.log(
            f"{root}/commanded",
            rr.Points3D(
                [cmd_w[k]],
                colors=[COLORS["commanded"]],
                radii=[0.005],
                labels=[name],
                show_labels=True,
            ),
            static=True,
        )
        rec.log(
            f"{root}/ap",
            rr.Arrows3D(
                origins=[cmd_w[k]],
                vectors=[shown - cmd_w[k]],
                colors=[COLORS["ap"]],
                radii=[0.0015],
                labels=[f"{name} AP {ap_mm:.3f} mm (arrow x{AP_MAGNIFY:g})"],
                show_labels=False,
            ),
            static=True,
        )
        rec.log(
            f"{root}/barycentre",
            rr.Points3D(
                [shown],
                colors=[COLORS["barycentre"]],
                radii=[0.003],
                labels=[f"{name} barycentre of {cycles} cycles (offset x{AP_MAGNIFY:g})"],
                show_labels=False,
            ),
            static=True,
        )
        # the corner points' figures outward from P1, P1's away from its arrow
        away = cmd_w[k] - cmd_w[0] if k else cmd_w[0] - shown
        _log_figures(rec, f"{root}/figures", name, cmd_w[k], away, ap_mm, rp_mm)
        spread = (attained_w[:, k] - bary_w[k]) * SPREAD_MAGNIFY
        rec.log(
            f"{root}/measured",
            rr.Points3D(
                shown + spread,
                colors=[COLORS["measured"]],
                radii=[0.0015],
                labels=[
                    f"{name} cycle {c + 1}: "
                    f"{np.linalg.norm(spread[c]) / SPREAD_MAGNIFY * UM_PER_M:.1f}"
                    f" um from the barycentre (x{SPREAD_MAGNIFY:g})"
                    for c in range(cycles)
                ],
                show_labels=False,
            ),
            static=True,
        )
        rec.log(
            f"{root}/rp_sphere",
            rr.Ellipsoids3D(
                centers=[shown],
                half_sizes=[[chars.rp_m[k] * SPREAD_MAGNIFY] * 3],
                colors=[(*COLORS["rp"], 90)],
                fill_mode=rr.components.FillMode.TransparentFillMajorWireframe,
                line_radii=[0.0004],
                labels=[f"{name} RP {rp_mm:.4f} mm (radius x{SPREAD_MAGNIFY:g})"],
                show_labels=False,
            ),
            static=True,
        )


def _log_figures(
    rec: Any, path: str, name: str, at: Array, away: Array, ap_mm: float, rp_mm: float
) -> None:
    """A point's name, AP and RP as one label, set off from its data.

    Args:
        rec: the recording.
        path: the label's entity.
        name: the point's name.
        at: the commanded position, world, m.
        away: a direction away from the point's arrow and cloud.
        ap_mm: the point's AP, mm.
        rp_mm: the point's RP, mm.
    """
    rec.log(
        path,
        rr.Points3D(
            [at + LABEL_OFFSET_M * away / np.linalg.norm(away)],
            colors=[(225, 225, 230)],
            radii=[0.0001],
            labels=[
                f"{name}: AP {ap_mm:.3f} mm (yellow arrow x{AP_MAGNIFY:g})\n"
                f"RP {rp_mm:.4f} mm (violet sphere x{SPREAD_MAGNIFY:g})"
            ],
            show_labels=True,
        ),
        static=True,
    )


def _log_chart(rec: Any, path: str, chart: BarChart, color: tuple[int, int, int]) -> None:
    """One bar chart (:mod:`scenarios.iso9283.plots`): bars, names, values, axis, ticks."""
    grey, light = (150, 150, 150), (210, 210, 210)
    rec.log(
        f"{path}/bars",
        rr.LineStrips2D(
            chart.bars,
            colors=[color],
            radii=[BAR_HALF_WIDTH],
            labels=[f"{n} {v} mm" for n, v in zip(chart.names, chart.values, strict=True)],
            show_labels=False,
        ),
        static=True,
    )
    for sub, pos, labels in (
        ("names", chart.name_pos, chart.names),
        ("values", chart.value_pos, chart.values),
        ("ticks", chart.tick_pos, chart.ticks),
    ):
        rec.log(
            f"{path}/{sub}",
            rr.Points2D(pos, labels=labels, radii=0.01, colors=[light], show_labels=True),
            static=True,
        )
    rec.log(
        f"{path}/axis",
        rr.LineStrips2D(chart.axis + chart.tick_marks, colors=[grey], radii=[0.4]),
        rr.Points2D(
            [chart.title_pos], labels=[chart.title], radii=0.01, colors=[light], show_labels=True
        ),
        static=True,
    )
    if chart.reference:
        rec.log(
            f"{path}/reference",
            rr.LineStrips2D(
                chart.reference, colors=[COLORS["datasheet"]], radii=[0.5], draw_order=30.0
            ),
            rr.Points2D(
                [chart.reference_pos],
                labels=[chart.reference_label],
                radii=0.01,
                colors=[COLORS["datasheet"]],
                show_labels=True,
            ),
            static=True,
        )


def _log_visits(
    rec: Any, cell: Cell, q_cmd: Array, names: tuple[str, ...], body_paths: dict[int, str]
) -> None:
    """The robot at each point and the tracker's beam to its SMR, on the ``point`` timeline."""
    robot = cell.robot
    smr = robot.target_positions(q_cmd, frame="world")["smr"]
    for k, name in enumerate(names):
        rec.set_time("point", sequence=k + 1)
        robot.set_configuration(q_cmd[k])
        srec.log_body_poses(rec, robot.data, body_paths)
        rec.log(
            "world/beam",
            rr.LineStrips3D(
                [[cell.tracker.head_position, smr[k]]],
                colors=[srec.PALETTE["beam"]],
                radii=[0.002],
                labels=[f"tracker beam to the SMR at {name}"],
                show_labels=False,
            ),
        )


def _recording_markdown(config: IsoConfig, report: Report) -> str:
    """The recording's report: how to read the recording, then the report's markdown."""
    guide = (
        "**How to read this recording.** Top left, the cell (world frame, metres): the robot "
        "at the test points P1..P5 (scrub the `point` timeline, 1..5), the laser tracker "
        "(red) and its beam to the SMR, the grey test cube "
        f"(edge {config.edge_mm:g} mm) and its diagonal test plane. Bottom left, the five "
        "points close up: blue = commanded position; yellow arrow = commanded to the "
        f"barycentre of the {config.cycles} attained positions, drawn x{AP_MAGNIFY:g} "
        "(its length is AP; 1 mm is drawn as 0.1 m); green = the barycentre at the arrow's "
        f"head; orange = each cycle's position, its deviation from the barycentre drawn "
        f"x{SPREAD_MAGNIFY:g} (10 um drawn as 10 mm); violet sphere = radius RP, drawn "
        f"x{SPREAD_MAGNIFY:g}. Right: AP and RP per point in mm (the red line is the data "
        f"sheet's {DATASHEET_RP_MM} mm). Hover an entity for its label.\n\n"
    )
    return guide + report.markdown()
