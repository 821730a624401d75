import subprocess
import sys
from pathlib import Path

import mujoco
import numpy as np
import pytest
import yourdfpy

from models.kr5_arc import (
    FIXTURE_TARGETS,
    HOME_Q,
    JOINT_LIMITS,
    LINK_MASSES,
    nominal_model,
)
from models.kr5_arc import generate as gen

MODEL_DIR = Path(gen.__file__).resolve().parent
XML_FILES = ["kr5_arc.xml", "scene.xml", "kr5_arc.urdf"]
NOMINAL = nominal_model()
LINKS = [f"link{i}" for i in range(1, 7)]


def random_q(n, seed=0):
    rng = np.random.default_rng(seed)
    return rng.uniform(JOINT_LIMITS[:, 0], JOINT_LIMITS[:, 1], (n, 6))


def load(name):
    if name.endswith(".urdf"):
        spec = mujoco.MjSpec.from_file(str(MODEL_DIR / name))
        spec.compiler.fusestatic = False  # keep the flange, fixture and target frames
        return spec.compile()
    return mujoco.MjModel.from_xml_path(str(MODEL_DIR / name))


# ---------------------------------------------------------------- freshness
def test_checked_in_files_are_up_to_date():
    assert gen.main(["--check"]) == 0, "run `python -m models.kr5_arc.generate` and commit"
    for name, text in gen.generate_files().items():
        assert (MODEL_DIR / name).read_text(encoding="utf-8") == text, name


def test_check_detects_stale_and_missing_files(tmp_path, capsys):
    assert gen.main(["--out", str(tmp_path)]) == 0
    assert gen.main(["--check", "--out", str(tmp_path)]) == 0
    urdf = tmp_path / "kr5_arc.urdf"
    urdf.write_text(urdf.read_text().replace("0.6", "0.61", 1))
    (tmp_path / "README.md").unlink()
    capsys.readouterr()
    assert gen.main(["--check", "--out", str(tmp_path)]) == 1
    err = capsys.readouterr().err
    assert "kr5_arc.urdf" in err and "README.md" in err and "kr5_arc.xml" not in err


def test_regeneration_command_runs_as_module(tmp_path):
    cmd = [sys.executable, "-m", "models.kr5_arc.generate", "--check"]
    assert subprocess.run(cmd, capture_output=True, check=False).returncode == 0
    bad = subprocess.run(cmd + ["--out", str(tmp_path)], capture_output=True, check=False)
    assert bad.returncode == 1


# ---------------------------------------------------------------- compile cleanly
@pytest.mark.parametrize("name", XML_FILES)
def test_every_model_file_compiles_and_steps_without_warnings(name, capfd):
    model = load(name)
    data = mujoco.MjData(model)
    if model.nkey:
        mujoco.mj_resetDataKeyframe(model, data, model.key("home").id)
    for _ in range(200):
        mujoco.mj_step(model, data)
    counts = {mujoco.mjtWarning(i).name: int(w.number) for i, w in enumerate(data.warning)}
    assert not any(counts.values()), counts
    out = capfd.readouterr()
    assert "WARNING" not in out.err.upper() and "WARNING" not in out.out.upper(), out


# ---------------------------------------------------------------- content
def test_mjcf_menagerie_habits():
    m = load("kr5_arc.xml")
    assert m.nq == 6 and m.nu == 6
    key = m.key("home")
    np.testing.assert_array_equal(key.qpos, HOME_Q)
    site = m.site("attachment_site")
    assert m.body(site.bodyid[0]).name == "flange"
    for i in range(6):
        np.testing.assert_array_equal(m.jnt_range[m.joint(f"joint{i + 1}").id], JOINT_LIMITS[i])
    # A3 -15..158 deg carried through q3 = A3 - 90 deg
    np.testing.assert_allclose(np.degrees(JOINT_LIMITS[2]), [-105.0, 68.0])
    allowed = {mujoco.mjtGeom.mjGEOM_CAPSULE, mujoco.mjtGeom.mjGEOM_BOX}
    allowed |= {mujoco.mjtGeom.mjGEOM_CYLINDER, mujoco.mjtGeom.mjGEOM_SPHERE}
    assert {mujoco.mjtGeom(int(t)) for t in m.geom_type} <= allowed


def test_masses_are_realistic():
    m = load("kr5_arc.xml")
    masses = [m.body(n).mass[0] for n in ["base", *LINKS]]
    np.testing.assert_allclose(masses, LINK_MASSES, rtol=1e-12)
    assert sum(masses) == pytest.approx(127.0)
    assert 0.1 < m.body("fixture").mass[0] < 2.0
    assert np.all(m.body_inertia[1:8] > 0)


def test_fixture_targets_are_sites_and_geoms_off_axis_6():
    m = load("kr5_arc.xml")
    fixture = m.body("fixture").id
    for t in FIXTURE_TARGETS:
        site, geom = m.site(t.name), m.geom(t.name)
        assert site.bodyid[0] == fixture and geom.bodyid[0] == fixture
        np.testing.assert_allclose(site.pos, t.offset, atol=1e-15)
        rot = np.zeros(9)
        mujoco.mju_quat2Mat(rot, site.quat)
        np.testing.assert_allclose(rot.reshape(3, 3)[:, 2], t.normal, atol=1e-12)
        # off the axis of joint 6 (the flange z axis), else joint 6's offset is unobservable
        assert np.hypot(t.offset[0], t.offset[1]) > 0.02


def test_scene_has_floor_light_and_room_for_sensors():
    m = load("scene.xml")
    floor = m.geom("floor")
    assert floor.type[0] == mujoco.mjtGeom.mjGEOM_PLANE
    assert min(floor.size[:2]) >= 3.5  # tracker 2-3 m away, cameras about 2.5 m
    assert m.nlight >= 1
    assert m.nbody == load("kr5_arc.xml").nbody


# ---------------------------------------------------------------- kinematics of the files
def _mujoco_fk(model, q):
    data = mujoco.MjData(model)
    flange = model.body("flange").id
    poses = np.zeros((q.shape[0], 4, 4))
    sites = {}
    for n, row in enumerate(q):
        data.qpos[:] = row
        mujoco.mj_kinematics(model, data)
        poses[n, :3, :3] = data.xmat[flange].reshape(3, 3)
        poses[n, :3, 3] = data.xpos[flange]
        poses[n, 3, 3] = 1.0
        for t in FIXTURE_TARGETS:
            if model.nsite and t.name in [model.site(i).name for i in range(model.nsite)]:
                pos = data.site_xpos[model.site(t.name).id]
            else:
                pos = data.xpos[model.body(t.name).id]
            sites.setdefault(t.name, []).append(pos.copy())
    return poses, {k: np.array(v) for k, v in sites.items()}


@pytest.mark.parametrize("name", ["kr5_arc.xml", "kr5_arc.urdf"])
def test_files_in_mujoco_match_calib_kinematics(name):
    q = random_q(1000, seed=1)
    poses, sites = _mujoco_fk(load(name), q)
    np.testing.assert_allclose(poses, NOMINAL.forward(q), rtol=0, atol=1e-9)
    for t in FIXTURE_TARGETS:
        np.testing.assert_allclose(sites[t.name], NOMINAL.point(q, t.offset), rtol=0, atol=1e-9)


def test_urdf_in_yourdfpy_matches_calib_kinematics():
    urdf = yourdfpy.URDF.load(str(MODEL_DIR / "kr5_arc.urdf"), load_meshes=False)
    assert urdf.actuated_joint_names == [f"joint{i}" for i in range(1, 7)]
    for i, j in enumerate(urdf.actuated_joints):
        assert (j.limit.lower, j.limit.upper) == tuple(JOINT_LIMITS[i])
    q = random_q(200, seed=2)
    expected = NOMINAL.forward(q)
    for n, row in enumerate(q):
        urdf.update_cfg(row)
        np.testing.assert_allclose(
            urdf.get_transform("flange", "base"), expected[n], rtol=0, atol=1e-9
        )
        for t in FIXTURE_TARGETS:
            pos = urdf.get_transform(t.name, "base")[:3, 3]
            np.testing.assert_allclose(pos, NOMINAL.point(row, t.offset), rtol=0, atol=1e-9)


def test_urdf_inertias_equal_mjcf():
    m_xml, m_urdf = load("kr5_arc.xml"), load("kr5_arc.urdf")
    for name in ["base", *LINKS, "fixture"]:
        assert m_urdf.body(name).mass[0] == pytest.approx(m_xml.body(name).mass[0], rel=1e-12)
        np.testing.assert_allclose(
            np.sort(m_urdf.body(name).inertia), np.sort(m_xml.body(name).inertia), rtol=1e-9
        )


@pytest.mark.parametrize("name", ["kr5_arc_dh.json", "kr5_arc_dh.csv"])
def test_checked_in_robot_tables_are_the_nominal_model(name):
    from calib.io.robot_table import load_table
    from models.kr5_arc import SMR_OFFSET

    table = load_table(MODEL_DIR / name)
    model = nominal_model(hayati=True)
    assert table.model.hayati == model.hayati
    np.testing.assert_allclose(table.model.dh, model.dh, rtol=0, atol=1e-15)
    np.testing.assert_allclose(table.model.joint_limits, model.joint_limits, rtol=0, atol=1e-15)
    np.testing.assert_array_equal(table.target_offset, SMR_OFFSET)
    q = random_q(50, seed=7)
    np.testing.assert_allclose(table.model.forward(q), model.forward(q), rtol=0, atol=1e-15)
