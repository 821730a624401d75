"""The cube scenario's Rerun recording: the cell, the clouds, residuals, the station transfer.

The layout, the camera views and the renderer are in :mod:`scenarios.cube.views`.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np
import rerun as rr
from numpy.typing import NDArray

from calib import transforms as tf
from calib.registration import METHODS
from calib.units import MM_PER_M
from scenarios import recording as srec
from scenarios.cube import SCENARIO
from scenarios.cube.config import ARROW_MAGNIFY, SENSOR_LABEL, CubeConfig
from scenarios.cube.science import CubeResults
from scenarios.cube.transfer import TransferRun
from scenarios.cube.views import (
    DEFAULT_VISIBLE_METHODS,
    camera_views,
    default_blueprint,
    image_bounds,
    method_color,
    renderer,
)
from scenarios.pipeline.measure import SENSORS
from scenarios.pipeline.registration import SensorRun
from scenarios.report import Report
from sim.cell import Cell

__all__ = ["write_recording"]

Array = NDArray[np.float64]


def write_recording(
    path: Path,
    config: CubeConfig,
    cell: Cell,
    cube: Array,
    q_cmd: Array,
    sensors: dict[str, SensorRun],
    transfer: TransferRun,
    report: Report,
    science: CubeResults,
) -> Path:
    """Write the ``.rrd`` recording (module docstring of :mod:`scenarios.recording`).

    Entities (world frame, metres): ``world/robot/<body>`` (link shapes, poses on the ``pose``
    timeline), ``world/base``, ``world/tracker``, ``world/tracker_station_2``,
    ``world/camera_rig`` (axes), ``world/camera_rig/cam_k`` (pinhole frusta; their 2D children
    ``targets`` and ``image`` are the image planes), ``world/beam`` (tracker beam to the SMR per
    pose), ``world/cube/nominal/<target>``, ``world/cube/<sensor>/measured``,
    ``world/cube/<sensor>/registered/<method>``, ``world/cube/<sensor>/residuals/<method>``
    (arrows magnified by :data:`ARROW_MAGNIFY`, green to red up to 3x the method's RMS),
    ``world/station_transfer/points``, ``plots/residual/<sensor>/<method>`` (|delta| in mm per
    point on the ``pose`` timeline), ``plots/rms`` (the RMS per method, a table), ``legend``
    (the colour key: what the arrows' colours and lengths mean, in mm), ``report`` (markdown).
    Short labels name what the scene shows, each on a point beside it: ``world/tracker/label``,
    ``world/tracker_station_2/label``, ``world/camera_rig/labels`` (one per camera),
    ``world/robot/label``, ``world/cube/label``.
    """
    rig = cell.camera_rig
    cams = camera_views(rig)
    truth_world = cell.robot.target_positions(q_cmd, frame="world")
    cam_world = truth_world[sensors["camera_rig"].target]
    rec = srec.open_recording(
        SCENARIO,
        config.seed,
        path,
        blueprint=default_blueprint(
            len(cams),
            image_bounds(rig, cams, cam_world),
            {s: float(np.nanmax(_point_errors_mm(run))) for s, run in sensors.items()},
        ),
        viewer=config.viewer,
    )
    try:
        body_paths = _log_static_scene(rec, cell, transfer)
        _log_cameras(rec, cell, cams, sensors["camera_rig"], cam_world, len(q_cmd))
        _log_clouds(rec, cell, sensors)
        _log_transfer(rec, cell, transfer)
        _log_labels(rec, cell, transfer, cams, sensors)
        _log_plot_styles(rec, science)
        srec.log_markdown(rec, "legend", _color_key_markdown(sensors))
        srec.log_markdown(rec, "report", _recording_markdown(report))
        _log_poses(rec, config, cell, cams, q_cmd, truth_world, sensors, body_paths)
    finally:
        srec.close_recording(rec)
    return path


def _log_static_scene(rec: Any, cell: Cell, transfer: TransferRun) -> dict[int, str]:
    """The world's axes, the robot's link shapes, the base, both tracker stations, the rig.

    Returns:
        The robot's entity paths by body id (:func:`scenarios.recording.log_robot_shapes`).
    """
    robot = cell.robot
    rec.log("world", rr.ViewCoordinates.RIGHT_HAND_Z_UP, static=True)
    body_paths = srec.log_robot_shapes(rec, robot.model, robot.robot_body_ids)
    srec.log_frame(rec, "world/base", robot.T_world_base, axis_length=0.3)
    for ent, trk in (
        ("world/tracker", cell.tracker),
        ("world/tracker_station_2", transfer.tracker2),
    ):
        srec.log_frame(rec, ent, trk.T_world_tracker, axis_length=0.25)
        rec.log(
            f"{ent}/head",
            rr.Ellipsoids3D(
                half_sizes=[[0.09, 0.09, 0.09]],
                colors=[srec.PALETTE["tracker"]],
                fill_mode="solid",
            ),
            rr.Boxes3D(
                half_sizes=[[0.12, 0.12, 0.07]],
                centers=[[0, 0, -0.17]],
                colors=[(80, 80, 90)],
                fill_mode="solid",
            ),
            static=True,
        )
    srec.log_frame(rec, "world/camera_rig", cell.camera_rig.T_world_rig, axis_length=0.25)
    return body_paths


def _log_cameras(
    rec: Any,
    cell: Cell,
    cams: list[dict[str, Any]],
    cam_run: SensorRun,
    cam_world: Array,
    n_poses: int,
) -> None:
    """The rig's pinhole frusta, each image's border and every pose's target (static).

    Targets the camera saw are green, the others grey.
    """
    rig = cell.camera_rig
    t_rig_world = rig.T_rig_world
    for k, cam in enumerate(cams):
        srec.log_pinhole(
            rec,
            f"world/camera_rig/cam_{k}",
            cam["K"],
            cam["resolution"],
            t_rig_world @ cam["T_world_camera"],
            image_plane_distance=0.15,
        )
    cam_meas = cam_run.measurement
    for c, cam in enumerate(cams):
        w, h = cam["resolution"]
        rec.log(
            f"world/camera_rig/cam_{c}/border",
            rr.Boxes2D(mins=[[0.0, 0.0]], sizes=[[w, h]], colors=[(160, 90, 220)]),
            static=True,
        )
        seen = (
            cam_meas.source_mask[:, c]
            if cam_meas.source_mask is not None
            else np.ones(n_poses, bool)
        )
        uv_all = rig.project_world(cam_world, c) + 0.5
        rec.log(
            f"world/camera_rig/cam_{c}/all_targets",
            rr.Points2D(
                uv_all,
                radii=[4.0],
                colors=[(90, 200, 120) if v else (120, 120, 120) for v in seen],
            ),
            static=True,
        )


def _above(t_world_frame: Array, point_world: Array, up: float) -> Array:
    """``point_world`` raised ``up`` metres (world z), in the frame ``t_world_frame``."""
    return tf.apply(np.linalg.inv(t_world_frame), np.asarray(point_world) + [0.0, 0.0, up])


def _log_labels(
    rec: Any,
    cell: Cell,
    transfer: TransferRun,
    cams: list[dict[str, Any]],
    sensors: dict[str, SensorRun],
) -> None:
    """Short labels, each on a point above (or beside) what it names, clear of the data."""
    trk = cell.tracker
    t_wt = trk.T_world_tracker
    srec.log_label(
        rec, "world/tracker/label", [_above(t_wt, trk.head_position, 0.4)], ["tracker (stn 1)"]
    )
    trk2 = transfer.tracker2
    srec.log_label(
        rec,
        "world/tracker_station_2/label",
        [_above(trk2.T_world_tracker, trk2.head_position, 0.4)],
        ["tracker (stn 2)"],
    )
    t_wr = cell.camera_rig.T_world_rig
    centres = [np.asarray(c["T_world_camera"])[:3, 3] for c in cams]
    srec.log_label(
        rec,
        "world/camera_rig/labels",
        [_above(t_wr, c, 0.3) for c in centres],
        [f"cam {c['index']}" for c in cams],
        color=srec.PALETTE["camera_rig"],
    )
    base = cell.robot.T_world_base[:3, 3]
    srec.log_label(rec, "world/robot/label", [base + [0.0, -0.35, 0.05]], ["robot KR 5 arc"])
    nominal = tf.apply(cell.T_world_base, sensors["tracker"].nominal)
    top = np.nanmax(nominal[:, 2]) + 0.3
    centre = np.nanmean(nominal, axis=0)
    srec.log_label(
        rec,
        "world/cube/label",
        [[centre[0], centre[1], top]],
        [f"cube ({len(nominal)} poses)"],
        color=srec.PALETTE["nominal"],
    )


def _color_key_markdown(sensors: dict[str, SensorRun]) -> str:
    """The colour key of the residual arrows: green 0 to red at 3x each method's RMS, in mm."""
    names = list(sensors)
    mags = ", ".join(f"{SENSOR_LABEL[s]} x{ARROW_MAGNIFY[s]:g}" for s in names)
    shown = " and ".join(DEFAULT_VISIBLE_METHODS)
    lines = [
        f"**Arrow length**: residual x scale ({mags}). **Arrow colour**: |residual|, green 0 .. "
        f"yellow 1.5 .. red >= 3 x the method's RMS; {shown}:",
        "",
    ]
    for s in names:
        vmax = _arrow_vmax(sensors[s], DEFAULT_VISIBLE_METHODS[0])
        lines.append(
            f"- {SENSOR_LABEL[s]}: " + srec.color_key("|residual|", vmax, "mm", scale=MM_PER_M)
        )
    lines += [
        "",
        "| red at / mm | " + " | ".join(SENSOR_LABEL[s] for s in names) + " |",
        "|:---|" + "---:|" * len(names),
    ]
    for m in METHODS:
        cells = " | ".join(f"{_arrow_vmax(sensors[s], m) * MM_PER_M:.3g}" for s in names)
        lines.append(f"| {m} | {cells} |")
    lines += [
        "",
        "Points: blue nominal, orange measured, method colour registered; yellow: the "
        "station-transfer common points; red line: the tracker beam. Camera images (px): "
        "green targets seen by that camera, grey not seen, orange this pose's target.",
    ]
    return "\n".join(lines)


def _arrow_vmax(run: SensorRun, method: str) -> float:
    """The |residual| (m) drawn full red for ``method``'s arrows: 3x its RMS."""
    return 3.0 * max(run.registrations[method].rms, 1e-12)


def _log_plot_styles(rec: Any, science: CubeResults) -> None:
    """Each residual series' style, and the RMS per method as a named table.

    Rerun's bar chart carries no category labels, so the RMS per method is a markdown table
    (one row per method, a column per sensor) instead of bars indexed 0..5.
    """
    sensors = science.sensors
    for s in sensors:
        for m in METHODS:
            srec.log_series_style(rec, f"plots/residual/{s}/{m}", m, method_color(m))
    names = list(sensors)
    lines = [
        "| method | " + " | ".join(f"{SENSOR_LABEL[s]} RMS / mm" for s in names) + " |",
        "|:---|" + "---:|" * len(names),
    ]
    for m in METHODS:
        cells = " | ".join(f"{sensors[s].methods[m].rms_m * MM_PER_M:.4f}" for s in names)
        lines.append(f"| {m} | {cells} |")
    lines.append("")
    lines.append("residual RMS of the registration, nominal robot points against the sensor")
    rec.log(
        "plots/rms",
        rr.TextDocument("\n".join(lines), media_type=rr.MediaType.MARKDOWN),
        static=True,
    )


def _log_poses(
    rec: Any,
    config: CubeConfig,
    cell: Cell,
    cams: list[dict[str, Any]],
    q_cmd: Array,
    truth_world: dict[str, Array],
    sensors: dict[str, SensorRun],
    body_paths: dict[int, str],
) -> None:
    """Per pose on the ``pose`` timeline: robot, beam, projected targets, residual per point.

    With a renderer, every camera's image at every pose too (scrubbing the timeline shows
    each pose's view).
    """
    robot = cell.robot
    render = renderer(robot, cell.camera_rig, config.render)
    row_of = {s: {int(i): j for j, i in enumerate(srun.index)} for s, srun in sensors.items()}
    cam_target = sensors["camera_rig"].target
    for k in range(len(q_cmd)):
        rec.set_time("pose", sequence=k)
        robot.set_configuration(q_cmd[k])
        srec.log_body_poses(rec, robot.data, body_paths)
        _log_beam(rec, cell, sensors["tracker"], truth_world["smr"][k], k)
        target_world = truth_world[cam_target][k]
        for c in range(len(cams)):
            _log_camera_target(rec, cell, c, target_world, cam_target, k)
            if render is not None:
                _log_camera_image(rec, render, c, k)
        _log_residuals_at(rec, sensors, row_of, k)
    if render is not None:
        render["close"]()


def _log_beam(rec: Any, cell: Cell, trk_run: SensorRun, smr_world: Array, k: int) -> None:
    """The tracker's beam to the SMR at pose ``k``: grey and labelled when the point is missing."""
    trk_meas = trk_run.measurement
    ok = bool(trk_meas.valid[k])
    rec.log(
        "world/beam",
        rr.LineStrips3D(
            [[cell.tracker.head_position, smr_world]],
            colors=[srec.PALETTE["beam"] if ok else (150, 150, 150)],
            radii=[0.002 if ok else 0.001],
            labels=[f"#{k}" if ok else f"#{k}: {trk_meas.reasons[k]}"],
            show_labels=not ok,
        ),
    )


def _log_camera_target(
    rec: Any, cell: Cell, c: int, target_world: Array, cam_target: str, k: int
) -> None:
    """The camera target of pose ``k`` projected into camera ``c``'s image."""
    uv = cell.camera_rig.project_world(target_world[None], c)[0] + 0.5
    rec.log(
        f"world/camera_rig/cam_{c}/targets",
        rr.Points2D(
            [uv],
            radii=[18.0],
            colors=[srec.PALETTE["measured"]],
            labels=[f"{cam_target} #{k}"],
            show_labels=False,
        ),
    )


def _log_camera_image(rec: Any, render: dict[str, Any], c: int, k: int) -> None:
    """MuJoCo's image of camera ``c`` at pose ``k`` (JPEG), on the ``pose`` timeline.

    At pose 0 the image's scale onto the sensor's pixels is logged once (static).
    """
    img = render["fn"](c)
    if img is None:
        return
    path = f"world/camera_rig/cam_{c}/image"
    if k == 0:
        rec.log(path, rr.Transform3D(scale=float(render["scale"])), static=True)
    srec.log_camera_image(rec, path, img)


def _log_residuals_at(
    rec: Any, sensors: dict[str, SensorRun], row_of: dict[str, dict[int, int]], k: int
) -> None:
    """|delta| (mm) of every method at pose ``k``, for each sensor that measured that point."""
    for s, srun in sensors.items():
        j = row_of[s].get(k)
        if j is None:
            continue
        for m in METHODS:
            e = float(srun.registrations[m].point_errors[j] * MM_PER_M)
            rec.log(f"plots/residual/{s}/{m}", rr.Scalars([e]))


def _recording_markdown(report: Report) -> str:
    """The recording's report: how to read the recording, then the report's markdown."""
    mags = ", ".join(f"{SENSOR_LABEL[s]} x{ARROW_MAGNIFY[s]:g}" for s in SENSORS)
    guide = (
        "**How to read this recording.** 3D view (world frame, metres): the orange robot "
        "links move through the cube poses on the `pose` timeline (drag the time cursor); "
        "the red line is the tracker beam to the SMR (grey, labelled, when the point is "
        "missing); RGB axes mark the base, tracker (station 1 and 2) and camera-rig frames; "
        "purple frusta are the four cameras. Point clouds under `world/cube`: blue = nominal "
        "(where the controller believes the target is), orange = measured (each sensor's "
        "points drawn with the sensor's true pose), green = registered (measured points "
        "carried into the base frame by that method). Arrows = residuals delta, magnified "
        f"{mags}, coloured green (0) to red (3x that method's RMS). Only the "
        "characteristic-line results are shown at start: switch the other methods on in the "
        "blueprint tree (left) under `world/cube/<sensor>/residuals` and `.../registered`. "
        "Yellow: the station-transfer common points (their beams from both stations under "
        "`world/station_transfer/beams`, off at start). Plots: |delta| per point and method on "
        f"the `pose` timeline; the colour key (mm) and the RMS per method are the tabs under them. "
        "White and coloured labels name the tracker's two stations, the cameras, the robot and "
        "the cube.\n\n"
    )
    return guide + report.markdown()


def _log_clouds(rec: Any, cell: Cell, sensors: dict[str, SensorRun]) -> None:
    """Per sensor: nominal, measured and registered clouds, and each method's residual arrows."""
    t_wb = cell.T_world_base
    for s, srun in sensors.items():
        sensor = cell.tracker if s == "tracker" else cell.camera_rig
        t_world_sensor = t_wb @ cell.T_base(sensor)
        nominal_w = tf.apply(t_wb, srun.nominal)
        srec.log_points(
            rec,
            f"world/cube/nominal/{srun.target}",
            nominal_w,
            color=srec.PALETTE["nominal"],
            radius=0.003,
        )
        meas = srun.measurement.points[srun.index]
        srec.log_points(
            rec,
            f"world/cube/{s}/measured",
            tf.apply(t_world_sensor, meas),
            color=srec.PALETTE["measured"],
            radius=0.003,
        )
        for m in METHODS:
            reg = srun.registrations[m]
            inv = reg.inverse()
            reg_base = inv.apply(meas)
            srec.log_points(
                rec,
                f"world/cube/{s}/registered/{m}",
                tf.apply(t_wb, reg_base),
                color=method_color(m),
                radius=0.0025,
            )
            resid_base = reg.residuals @ reg.rotation  # R^T delta, row-wise
            vec_w = resid_base @ t_wb[:3, :3].T
            vmax = _arrow_vmax(srun, m)
            srec.log_arrows(
                rec,
                f"world/cube/{s}/residuals/{m}",
                nominal_w[srun.index],
                vec_w,
                magnify=ARROW_MAGNIFY[s],
                vmax=vmax,
            )


def _log_transfer(rec: Any, cell: Cell, transfer: TransferRun) -> None:
    """The station transfer's common points and the beams from both stations."""
    pts_w = cell.robot.target_positions(transfer.q, frame="world")["smr"]
    srec.log_points(
        rec,
        "world/station_transfer/points",
        pts_w,
        color=(255, 220, 0),
        radius=0.008,
        labels=[f"common point {i + 1}" for i in range(len(pts_w))],
    )
    strips = []
    for trk in (cell.tracker, transfer.tracker2):
        strips += [[trk.head_position, p] for p in pts_w]
    rec.log(
        "world/station_transfer/beams",
        rr.LineStrips3D(strips, colors=[(255, 220, 0)], radii=[0.001]),
        static=True,
    )


def _point_errors_mm(run: SensorRun) -> Array:
    """Every method's |delta| per point of one sensor, mm (what the residual plots show)."""
    return np.concatenate([run.registrations[m].point_errors for m in METHODS]) * MM_PER_M
