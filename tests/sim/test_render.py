"""Rendered target centroids versus the rig's projection (MUJOCO_GL=egl, in a subprocess).

MuJoCo picks its GL back end when it is first imported, and other test modules import it
without ``MUJOCO_GL``; the rendering therefore runs in a child process with ``MUJOCO_GL=egl``
(``python -m tests.sim.test_render``), which prints its measurements as JSON. The test skips
when no GL context can be created.

The centroid of a target's pixels in MuJoCo's segmentation image is compared with
``CameraRig.project_world``. The SMR (a 6.35 mm sphere, about 4.4 px in radius at 2.5 m, some
55 pixels) is turned to face each camera so that its whole outline is seen: its binary centroid
must match to 0.1 px. The flat photogrammetry disc (3 mm radius, only 5 to 14 pixels) is
checked too, at the 0.35 px that binary centroiding of so few pixels allows.
"""

import json
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

ROOT = Path(__file__).resolve().parents[2]


def _smr_facing(robot, aim, pts):
    from calib.ik import solve
    from models.kr5_arc import SMR_OFFSET

    rots = []
    for p in pts:
        z = aim - p
        z /= np.linalg.norm(z)
        x = np.cross([0, 0, 1.0], z)
        x /= np.linalg.norm(x)
        rots.append(np.stack([x, np.cross(z, x), z], 1))
    return solve(robot.nominal, pts, SMR_OFFSET, orientations=np.stack(rots)).q


def _render_main() -> None:
    import mujoco

    from sim.camera import CameraRig
    from sim.robot import SimRobot
    from tests.sim.test_camera_rig import PERFECT, _facing_rig

    rig = CameraRig(PERFECT)
    robot = SimRobot(scene_decorators=[rig.add_to_spec])
    w, h = rig.resolution
    try:
        renderer = mujoco.Renderer(robot.model, height=h, width=w)
    except Exception as exc:  # no GL on this machine
        print(json.dumps({"skip": f"{type(exc).__name__}: {exc}"}))
        return
    geom_type = int(mujoco.mjtObj.mjOBJ_GEOM)
    jobs = []  # (q, camera, target)
    for c, centre in enumerate(rig.camera_centers_world()):
        jobs.append((_smr_facing(robot, centre, np.array([[1.0, 0.1, 0.8]]))[0], [c], "smr"))
    for q in _facing_rig(robot, rig, np.array([[1.0, 0.1, 0.75], [0.8, 0.0, 0.95]])):
        jobs.append((q, list(range(len(rig.cameras))), "photo_1"))
    rows = []
    for q, cams, target in jobs:
        visible = rig.visibility(robot, q[None], target)[0][0]
        tw = robot.target_positions(q)[target]
        gid = robot.target_geom_id(target)
        for c in cams:
            if target == "photo_1" and not visible[c]:
                continue
            seg = rig.render(robot, q, c, segmentation=True, renderer=renderer)
            sel = (seg[:, :, 0] == gid) & (seg[:, :, 1] == geom_type)
            if sel.sum() < 3:
                continue
            v, u = np.nonzero(sel)  # rows from the top: OpenCV pixel centres
            pred = rig.project_world(tw[None], c)[0]
            rows.append(
                {
                    "camera": c,
                    "target": target,
                    "n_px": int(sel.sum()),
                    "rendered": [float(u.mean()), float(v.mean())],
                    "projected": [float(pred[0]), float(pred[1])],
                }
            )
    rgb = rig.render(robot, jobs[0][0], 0, renderer=renderer)
    renderer.close()
    print(json.dumps({"rows": rows, "rgb_shape": list(rgb.shape), "rgb_mean": float(rgb.mean())}))


@pytest.mark.render
def test_projection_matches_rendered_targets():
    env = dict(os.environ, MUJOCO_GL="egl", PYOPENGL_PLATFORM="egl")
    proc = subprocess.run(
        [sys.executable, "-m", "tests.sim.test_render"],
        cwd=ROOT,
        env=env,
        capture_output=True,
        text=True,
        timeout=600,
    )
    if proc.returncode != 0:
        err = proc.stderr.strip().splitlines() or ["(no output)"]
        if any(k in proc.stderr for k in ("OpenGL", "EGL", "GLError", "libGL")):
            pytest.skip(f"no OpenGL context: {err[-1]}")
        raise AssertionError(proc.stderr)
    out = json.loads(proc.stdout.strip().splitlines()[-1])
    if "skip" in out:
        pytest.skip(out["skip"])
    rows = out["rows"]
    assert out["rgb_shape"] == [2048, 2448, 3] and 5 < out["rgb_mean"] < 250
    smr = [r for r in rows if r["target"] == "smr"]
    photo = [r for r in rows if r["target"] == "photo_1"]
    assert len(smr) == 4 and len(photo) >= 5, rows
    for r in smr:
        assert r["n_px"] > 30
        d = np.linalg.norm(np.subtract(r["rendered"], r["projected"]))
        assert d < 0.1, r
    for r in photo:
        d = np.linalg.norm(np.subtract(r["rendered"], r["projected"]))
        assert d < 0.35, r


if __name__ == "__main__":
    _render_main()
