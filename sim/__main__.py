"""``python -m sim``: build the default virtual robot and show how far it is from the nominal one.

Prints the nominal D-H table (mm, deg), the perturbation drawn for the seed (mm, deg), and at a
few named poses the distance of the real flange and of the real SMR from where the controller's
nominal model puts them (mm), split into the geometric part and the gravity sag.
"""

from __future__ import annotations

import argparse

import numpy as np

from calib.units import MM_PER_M, to_deg, to_mm
from models.kr5_arc import SMR_OFFSET, axes_to_q
from sim.robot import Perturbation, PerturbationConfig, SimRobot

__all__ = ["NAMED_POSES_DEG", "main", "report"]

#: Named poses as KUKA axis angles A1..A6, degrees.
NAMED_POSES_DEG: dict[str, tuple[float, ...]] = {
    "home": (0.0, -90.0, 90.0, 0.0, 0.0, 0.0),
    "stretched": (0.0, 0.0, 0.0, 0.0, 0.0, 0.0),
    "forearm down": (0.0, 0.0, 90.0, 0.0, 0.0, 0.0),
    "low front": (0.0, -45.0, 135.0, 0.0, 45.0, 0.0),
    "right side": (60.0, -60.0, 100.0, 45.0, -45.0, 90.0),
    "overhead back": (-120.0, -100.0, 60.0, -90.0, 30.0, 0.0),
}


def report(seed: int = 0, *, gravity: bool = True, dh_only: bool = False) -> str:
    """The text ``python -m sim`` prints.

    Args:
        seed: seed of the generator the perturbation is drawn from.
        gravity: include the gravity sag.
        dh_only: draw D-H expressible errors only.
    """
    config = PerturbationConfig(dh_expressible_only=dh_only)
    perturbation = Perturbation.draw(config, np.random.default_rng(seed))
    robot = SimRobot(perturbation, gravity=gravity)
    rigid = SimRobot(perturbation, gravity=False) if gravity else robot
    nominal = robot.nominal
    kind = "D-H row deltas" if dh_only else "full 6-DOF link errors, A_i = A_i_nom(q + off) E_i"
    out = [
        "Virtual KUKA KR 5 arc (physical robot in MuJoCo)",
        "",
        "Nominal standard D-H table (the controller's model):",
        nominal.format_dh_table(),
        "",
        f"Perturbation drawn with seed {seed} ({kind}):",
        f"  std {to_mm(config.link_translation_std_m):g} mm and "
        f"{to_deg(config.link_rotation_std_rad):g} deg per link, "
        f"{to_deg(config.joint_offset_std_rad):g} deg joint offsets, "
        f"{to_mm(config.fixture_std_m):g} mm fixture",
        perturbation.summary_mm_deg(),
        "",
        f"Real vs nominal, base frame, mm (gravity {'on' if gravity else 'off'}; "
        "'geometric' excludes the sag):",
        f"{'pose':<14} {'A1..A6 [deg]':<34} {'flange':>8} {'SMR':>8} "
        f"{'SMR geometric':>14} {'SMR sag':>8}",
    ]
    names = list(NAMED_POSES_DEG)
    q = np.stack([axes_to_q(NAMED_POSES_DEG[n]) for n in names])
    flange = robot.flange_pose(q, frame="base")[:, :3, 3]
    smr = robot.target_positions(q, frame="base")["smr"]
    smr_rigid = rigid.target_positions(q, frame="base")["smr"]
    flange_nom = nominal.forward(q)[:, :3, 3]
    smr_nom = nominal.point(q, SMR_OFFSET)
    for k, name in enumerate(names):
        axes = " ".join(f"{a:>5.0f}" for a in NAMED_POSES_DEG[name])
        out.append(
            f"{name:<14} {axes:<34} "
            f"{np.linalg.norm(flange[k] - flange_nom[k]) * MM_PER_M:>8.3f} "
            f"{np.linalg.norm(smr[k] - smr_nom[k]) * MM_PER_M:>8.3f} "
            f"{np.linalg.norm(smr_rigid[k] - smr_nom[k]) * MM_PER_M:>14.3f} "
            f"{np.linalg.norm(smr[k] - smr_rigid[k]) * MM_PER_M:>8.3f}"
        )
    return "\n".join(out)


def main(argv: list[str] | None = None) -> int:
    """Command-line entry point."""
    parser = argparse.ArgumentParser(prog="python -m sim", description=__doc__.splitlines()[0])
    parser.add_argument("--seed", type=int, default=0, help="perturbation seed (default 0)")
    parser.add_argument("--no-gravity", action="store_true", help="switch the gravity sag off")
    parser.add_argument(
        "--dh-only", action="store_true", help="draw D-H expressible link errors only"
    )
    args = parser.parse_args(argv)
    print(report(args.seed, gravity=not args.no_gravity, dh_only=args.dh_only))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
