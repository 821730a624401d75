"""The recording helpers write what their docstrings promise, read back from the ``.rrd`` file."""

from __future__ import annotations

import mujoco
import numpy as np
import pytest
import rerun.blueprint as rrb

from scenarios import recording as srec
from scenarios.recording import _cell as cell
from scenarios.recording import _data as data
from tests.scenarios.rrd import column_rows

# a capsule off its body origin, tilted, in the default grey; a red box; a sphere
_XML = """<mujoco><worldbody><body name="link" pos="0 0 0.1"><joint type="hinge"/>
<geom type="capsule" size="0.05 0.2" pos="0.1 0 0" quat="0.9 0.1 0.2 0.3"/>
<geom type="box" size="0.1 0.2 0.3" rgba="1 0 0 1"/>
<geom type="sphere" size="0.04" pos="0 0 0.5"/>
</body></worldbody></mujoco>"""


def _rgba(packed: int) -> tuple[int, int, int, int]:
    """Rerun's packed ``0xRRGGBBAA`` colour as a tuple."""
    return tuple(int(packed) >> s & 0xFF for s in (24, 16, 8, 0))


def _static(path, entity, column):
    rows = column_rows(path, entity, column)
    assert rows and rows[0][0] is None, f"{entity} {column} not logged static"
    return rows[0][1]


@pytest.fixture
def rrd(tmp_path):
    """A recording path and its open stream; the test closes it before reading."""
    path = tmp_path / "helpers.rrd"
    return path, srec.open_recording("helpers_test", 0, path)


def test_every_helper_is_re_exported_from_scenarios_recording() -> None:
    for module in (cell, data):
        for name in module.__all__:
            assert name in srec.__all__
            assert getattr(srec, name) is getattr(module, name)


def test_quaternion_order_and_magnitude_colours() -> None:
    np.testing.assert_array_equal(
        srec.wxyz_to_xyzw([[1, 2, 3, 4], [5, 6, 7, 8]]), [[2, 3, 4, 1], [6, 7, 8, 5]]
    )
    c = srec.magnitude_colors([0.0, 1e-3, 2e-3, 5e-3], vmax=2e-3)
    assert c.dtype == np.uint8 and c.shape == (4, 4)
    assert c[0, 0] == 0 and c[0, 1] > 200  # green at 0
    assert c[1, 0] == 255 and c[1, 1] > 200  # yellow at vmax / 2
    assert c[2, 1] == 0 and c[3].tolist() == c[2].tolist() == [255, 0, 26, 255]  # red, clipped
    for bad in (0.0, -1.0, float("nan")):
        with pytest.raises(ValueError, match="vmax must be positive"):
            srec.magnitude_colors([1.0], bad)


def test_frame_shapes_and_poses(rrd) -> None:
    path, rec = rrd
    model = mujoco.MjModel.from_xml_string(_XML)
    d = mujoco.MjData(model)
    d.qpos[0] = 0.3
    mujoco.mj_forward(model, d)
    T = np.eye(4)
    T[:3, :3] = [[0, -1, 0], [1, 0, 0], [0, 0, 1]]  # 90 deg about z
    T[:3, 3] = [1.0, 2.0, 3.0]
    try:
        srec.log_frame(rec, "world/f", T, axis_length=0.3)
        paths = srec.log_robot_shapes(rec, model, [1])
        rec.set_time("pose", sequence=4)
        srec.log_body_poses(rec, d, paths, T_parent_world=T)
    finally:
        srec.close_recording(rec)
    assert paths == {1: "world/robot/link"}
    s = np.sqrt(0.5)
    np.testing.assert_allclose(
        _static(path, "world/f", "Transform3D:quaternion")[0], [0, 0, s, s], atol=1e-7
    )
    np.testing.assert_allclose(_static(path, "world/f", "Transform3D:translation")[0], [1, 2, 3])
    assert _static(path, "world/f", "TransformAxes3D:axis_length")[0] == pytest.approx(0.3)

    caps = "world/robot/link/capsules"
    rot = np.zeros(9)
    mujoco.mju_quat2Mat(rot, model.geom_quat[0])
    start = model.geom_pos[0] - 0.2 * rot.reshape(3, 3)[:, 2]  # Rerun's capsule starts at one end
    np.testing.assert_allclose(_static(path, caps, "Capsules3D:translations")[0], start, atol=1e-7)
    assert _static(path, caps, "Capsules3D:lengths")[0] == pytest.approx(0.4)
    assert _rgba(_static(path, caps, "Capsules3D:colors")[0])[:3] == srec.PALETTE["robot"]
    assert _rgba(_static(path, "world/robot/link/boxes", "Boxes3D:colors")[0])[:3] == (255, 0, 0)

    (pose,) = column_rows(path, "world/robot/link", "Transform3D:translation")
    assert pose[0] == 4
    np.testing.assert_allclose(pose[1][0], T[:3, :3] @ d.xpos[1] + T[:3, 3], atol=1e-6)


def test_spheres_are_drawn(rrd) -> None:
    """A sphere geom (the SMR) is logged as an ellipsoid (``model.geom_type`` is numpy.int32)."""
    path, rec = rrd
    try:
        srec.log_robot_shapes(rec, mujoco.MjModel.from_xml_string(_XML), [1])
    finally:
        srec.close_recording(rec)
    centers = _static(path, "world/robot/link/ellipsoids", "Ellipsoids3D:centers")
    np.testing.assert_allclose(centers[0], [0, 0, 0.5])


def test_points_and_arrows_drop_nan_rows(rrd) -> None:
    path, rec = rrd
    p = np.arange(15.0).reshape(5, 3)
    p[2, 1] = np.nan
    v = np.full((5, 3), 1e-3)
    try:
        srec.log_points(rec, "world/p", p, color=srec.PALETTE["measured"], labels=list("abcde"))
        srec.log_arrows(rec, "world/a", p, v, magnify=100.0, vmax=2e-3)
        srec.log_markdown(rec, "report", "# Title")
        srec.log_series_style(rec, "series/x", "x error", (1, 2, 3))
    finally:
        srec.close_recording(rec)
    kept = p[[0, 1, 3, 4]]
    np.testing.assert_allclose(_static(path, "world/p", "Points3D:positions"), kept)
    assert _static(path, "world/p", "Points3D:labels") == ["a", "b", "d", "e"]
    np.testing.assert_allclose(_static(path, "world/a", "Arrows3D:origins"), kept)
    np.testing.assert_allclose(_static(path, "world/a", "Arrows3D:vectors"), v[:4] * 100, rtol=1e-6)
    colours = [_rgba(c) for c in _static(path, "world/a", "Arrows3D:colors")]
    assert colours == [tuple(c) for c in srec.magnitude_colors(np.full(4, np.sqrt(3) * 1e-3), 2e-3)]
    assert _static(path, "report", "TextDocument:text") == ["# Title"]
    assert _static(path, "series/x", "SeriesLines:names") == ["x error"]


def test_cell_view_hides_what_it_is_told() -> None:
    hidden = srec.hidden_entities(["world/a", "world/b"])
    assert set(hidden) == {"world/a", "world/b"}
    assert [b.visible.as_arrow_array().to_pylist() for b in hidden.values()] == [[False], [False]]
    view = srec.cell_view("Cell", eye=(1, 2, 3), look_at=(0, 0, 0), origin="world/cube")
    assert isinstance(view, rrb.Spatial3DView)
    assert (view.name, view.origin, view.contents) == ("Cell", "world/cube", "$origin/**")


def test_color_key_names_the_scale_and_its_unit() -> None:
    key = srec.color_key("arrow colour: |residual|", 0.68e-3, "mm", scale=1000.0)
    assert key == "arrow colour: |residual| green 0 .. yellow 0.34 .. red >= 0.68 mm"
    with pytest.raises(ValueError, match="vmax must be positive"):
        srec.color_key("x", 0.0, "mm")


def test_labels_are_shown_on_their_points(rrd) -> None:
    path, rec = rrd
    try:
        srec.log_label(rec, "world/tracker/label", [[0, 0, 0.3]], ["tracker"])
        with pytest.raises(ValueError, match="2 labels for 1 label positions"):
            srec.log_label(rec, "world/x", [[0, 0, 0]], ["a", "b"])
    finally:
        srec.close_recording(rec)
    assert _static(path, "world/tracker/label", "Points3D:labels") == ["tracker"]
    assert _static(path, "world/tracker/label", "Points3D:show_labels") == [True]
    np.testing.assert_allclose(
        _static(path, "world/tracker/label", "Points3D:positions"), [[0, 0, 0.3]]
    )
    colour = _rgba(_static(path, "world/tracker/label", "Points3D:colors")[0])
    assert colour[:3] == srec.LABEL_COLOR
