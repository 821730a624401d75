"""Write a KR 5 arc calibration dataset measured in a laser tracker's frame, using calib only.

The "true" robot is the shipped nominal KR 5 arc with small D-H deltas (lengths 0.2 mm,
angles 0.02 deg, 1-sigma, the sizes of ``sim.robot.PerturbationConfig``; the SMR 0.2 mm off its
nominal place on the flange), seen by a tracker
about 2 m away at a random pose ``T_tracker_base``. Joint configurations are uniform within the
joint limits; each measured point gets 10 um (1 sigma per coordinate) of noise and that
covariance. Files written into ``OUT`` (default ``out/real_data_example``):

* ``data.csv`` (60 poses) and ``holdout.csv`` (30 other poses): calib.dataset CSV,
  ``# frame: tracker``;
* ``nominal_base.csv`` / ``measured_tracker.csv``: the calibration poses' nominal target points
  in the base frame and the measured ones in the tracker frame (calib.points_io), for
  ``python -m calib register``;
* ``truth.json``: the true ``T_tracker_base`` (mm) for comparison.

With ``--compare`` it also measures the ways of handling the base frame on these data
(held-out RMS in the tracker frame): register the nominal points onto the measurements (of all
60 calibration poses, or of 10 poses within +-10 deg of one configuration, a region of a few
hundred mm like the paper's cube) and identify in the base frame with that base held, or
estimate the base with the kinematics.

Usage::

    python docs/examples/make_tracker_dataset.py [OUT] [--seed 7] [--compare]
"""

from __future__ import annotations

import argparse
import json
from importlib import resources
from pathlib import Path

import numpy as np

from calib import transforms as tf
from calib.identification import identify
from calib.io.dataset import Dataset
from calib.io.points import save_points
from calib.io.robot_table import load_table
from calib.kinematics import KinematicModel
from calib.registration import register

NOISE_M = 10e-6  # tracker, 1 sigma per coordinate (the order of a laser tracker's ADM at 2 m)


def nominal() -> tuple[KinematicModel, np.ndarray]:
    """The shipped KR 5 arc table: (model, nominal SMR offset m)."""
    with resources.as_file(resources.files("calib").joinpath("robots", "kr5_arc.json")) as f:
        table = load_table(f)
    return table.model, np.asarray(table.target_offset)


def true_robot(
    model: KinematicModel, offset: np.ndarray, rng: np.random.Generator
) -> tuple[KinematicModel, np.ndarray]:
    """The nominal model with small D-H deltas, and a displaced SMR offset."""
    n = model.n_joints
    delta = np.zeros((n, 5))
    delta[:, [0, 3]] = rng.normal(0.0, np.radians(0.02), (n, 2))  # theta, alpha
    delta[:, [1, 2]] = rng.normal(0.0, 0.2e-3, (n, 2))  # d, a
    hay = np.array(model.hayati)
    delta[hay, 1] = 0.0  # a Hayati row's parameter is beta, not d
    delta[hay, 4] = rng.normal(0.0, np.radians(0.02), hay.sum())
    full = np.concatenate([delta.ravel(), np.zeros(6)])
    return model.perturbed(full), offset + rng.normal(0.0, 0.2e-3, 3)


def tracker_pose(rng: np.random.Generator, distance: float = 2.0) -> np.ndarray:
    """A random rigid ``T_tracker_base``: any orientation, the base ``distance`` m away."""
    axis = rng.normal(size=3)
    rot = tf.rotvec_to_matrix(axis / np.linalg.norm(axis) * rng.uniform(0.0, np.pi))
    where = rng.normal(size=3)
    return tf.homogeneous(rot, where / np.linalg.norm(where) * distance)


def measure(
    robot: KinematicModel,
    offset: np.ndarray,
    t_tracker_base: np.ndarray,
    q: np.ndarray,
    rng: np.random.Generator,
    nominal_offset: np.ndarray,
) -> Dataset:
    """The poses ``q`` measured in the tracker frame with noise and its covariance.

    The header's ``target_offset_mm`` is the nominal SMR offset (what a user knows).
    """
    pts = tf.apply(t_tracker_base, robot.point(q, offset))
    pts = pts + rng.normal(0.0, NOISE_M, pts.shape)
    cov = np.broadcast_to(np.eye(3) * NOISE_M**2, (q.shape[0], 3, 3))
    return Dataset(
        q=q,
        points=pts,
        cov=cov,
        target_offset=nominal_offset,
        frame="tracker",
        metadata={"sensor": "laser tracker (simulated, 10 um)"},
    )


def random_q(model: KinematicModel, n: int, rng: np.random.Generator) -> np.ndarray:
    """``n`` joint configurations uniform within the joint limits, rad."""
    return rng.uniform(model.joint_limits[:, 0], model.joint_limits[:, 1], (n, model.n_joints))


def local_q(model: KinematicModel, n: int, rng: np.random.Generator) -> np.ndarray:
    """``n`` configurations within +-10 deg of one (a region of a few hundred mm), rad."""
    lo, hi = model.joint_limits[:, 0], model.joint_limits[:, 1]
    q0 = rng.uniform(0.75 * lo + 0.25 * hi, 0.25 * lo + 0.75 * hi)
    return np.clip(q0 + rng.uniform(-1.0, 1.0, (n, model.n_joints)) * np.radians(10.0), lo, hi)


def held_out_rms(predicted: np.ndarray, measured: np.ndarray) -> float:
    """RMS of the 3-D error, mm."""
    return float(np.sqrt(np.mean(np.sum((measured - predicted) ** 2, axis=1))) * 1e3)


def register_then_identify(
    model: KinematicModel, offset: np.ndarray, data: Dataset, reg_set: Dataset, holdout: Dataset
) -> tuple[float, float]:
    """Held-out RMS (mm) of the nominal model and of the model identified with the base held.

    The base is the registration of ``reg_set``'s nominal points onto its measurements; ``data``
    is carried into the base frame with it and identified there.
    """
    reg = register(model.point(reg_set.q, offset), reg_set.points, "svd")  # T_tracker_base
    t_bt = tf.inverse(reg.transform)
    in_base = Dataset(q=data.q, points=tf.apply(t_bt, data.points), cov=data.cov, frame="base")
    held = identify(in_base, model, "default", target_offset=offset)
    nominal_rms = held_out_rms(
        tf.apply(reg.transform, model.point(holdout.q, offset)), holdout.points
    )
    return nominal_rms, held_out_rms(
        tf.apply(reg.transform, held.predict(holdout.q)), holdout.points
    )


def compare(
    model: KinematicModel, offset: np.ndarray, data: Dataset, local: Dataset, holdout: Dataset
) -> dict[str, float]:
    """Held-out RMS (mm): register-then-identify versus estimating the base."""
    nom_all, rti_all = register_then_identify(model, offset, data, data, holdout)
    nom_local, rti_local = register_then_identify(model, offset, data, local, holdout)
    reg = register(model.point(data.q, offset), data.points, "svd")
    start = model.with_(base=reg.transform @ model.base)
    est = identify(data, start, "default", target_offset=offset, estimate_base=True)
    return {
        "nominal model, registered on all 60 poses": nom_all,
        "register (60 poses) then identify": rti_all,
        "nominal model, registered on 10 local poses": nom_local,
        "register (10 local poses) then identify": rti_local,
        "estimate the base with the kinematics": held_out_rms(
            est.predict(holdout.q), holdout.points
        ),
    }


def main() -> None:
    """Write the files (module docstring); print the comparison with ``--compare``."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("out", nargs="?", default="out/real_data_example", type=Path)
    parser.add_argument("--seed", type=int, default=7)
    parser.add_argument("--compare", action="store_true")
    args = parser.parse_args()
    rng = np.random.default_rng(args.seed)
    model, offset = nominal()
    robot, true_offset = true_robot(model, offset, rng)
    t_tracker_base = tracker_pose(rng)
    data = measure(robot, true_offset, t_tracker_base, random_q(model, 60, rng), rng, offset)
    holdout = measure(robot, true_offset, t_tracker_base, random_q(model, 30, rng), rng, offset)
    args.out.mkdir(parents=True, exist_ok=True)
    data.to_csv(args.out / "data.csv")
    holdout.to_csv(args.out / "holdout.csv")
    names = [f"pose{k + 1}" for k in range(data.n_poses)]
    save_points(
        args.out / "nominal_base.csv",
        model.point(data.q, offset),
        names=names,
        metadata={"frame": "base"},
    )
    save_points(
        args.out / "measured_tracker.csv",
        data.points,
        cov=data.cov,
        names=names,
        metadata={"frame": "tracker"},
    )
    t_mm = np.array(t_tracker_base)
    t_mm[:3, 3] *= 1e3
    truth = {"T_tracker_base_mm": t_mm.tolist(), "seed": args.seed, "noise_um": NOISE_M * 1e6}
    (args.out / "truth.json").write_text(json.dumps(truth, indent=1) + "\n")
    print(f"wrote data.csv, holdout.csv, nominal_base.csv, measured_tracker.csv to {args.out}")
    if args.compare:
        local = measure(robot, true_offset, t_tracker_base, local_q(model, 10, rng), rng, offset)
        for key, value in compare(model, offset, data, local, holdout).items():
            print(f"held-out RMS, {key}: {value:.4f} mm")


if __name__ == "__main__":
    main()
