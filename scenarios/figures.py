"""The README's pictures, made by a command: ``python -m scenarios.figures --out docs/``.

Two PNG files:

``cell_camera_view.png``
    The virtual cell as one camera of the photogrammetry rig sees it, rendered by MuJoCo
    offscreen (``MUJOCO_GL=egl`` on a machine without a display; set before MuJoCo is imported,
    which this module does when it is run as a command and the variable is unset). The robot
    holds its fixture at the centre of the paper's 80-point cube with the cube scenario's tool
    orientation; the 80 cube positions of the camera target, projected through the camera's true
    pinhole model (no distortion, as MuJoCo renders), are drawn over the image with the cube's
    twelve edges, so its size reads at a glance.
``regional_accuracy_mc.png``
    The region O..O5 position error per registration method after calibration, from the
    ``calibration`` Monte Carlo study (box plots over the seeded cells: box 25-75 %, line the
    median, whiskers 5-95 %), as the tracker sees it (the paper's Table 3 quantity, whose
    figures for the characteristic line are drawn as black diamonds) and as the simulator's
    truth has it. The study's ``results.csv`` is read from ``--mc`` (default
    ``out/monte_carlo/calibration``); when it is missing (or holds fewer than ``--trials``
    trials) the study is run (or resumed) there first.

Matplotlib draws the figures: it is the optional extra ``plots``
(``pip install -e ".[plots]"``); nothing else in the project imports it.
"""

from __future__ import annotations

import argparse
import csv
import os
import sys
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np

__all__ = [
    "load_calibration_csv",
    "main",
    "plot_regional_accuracy",
    "render_cell",
    "save_cell_view",
]

REGIONS: tuple[str, ...] = ("O", "O1", "O2", "O3", "O4", "O5")
PAPER_TABLE3_MM: dict[str, float] = {"O": 0.200, "O1": 0.330, "O2": 0.360, "O3": 0.271,
                                     "O4": 0.335, "O5": 0.319}
#: Methods drawn, in order (registration methods, the paper's [19], the simultaneous estimate).
PLOT_METHODS: tuple[str, ...] = (
    "uncalibrated", "axis_rotation", "characteristic_line", "three_point", "svd", "ml",
    "simultaneous",
)


def _pyplot() -> Any:
    try:
        import matplotlib

        matplotlib.use("Agg")
        import matplotlib.pyplot as plt
    except ImportError as exc:  # pragma: no cover - depends on the installation
        raise SystemExit(
            'error: the figures need matplotlib, the optional extra "plots": '
            'pip install -e ".[plots]"'
        ) from exc
    return plt


# ----------------------------------------------------------------------------- cell view
def render_cell(camera: int = 0, *, seed: int = 0, scale: float = 0.5) -> dict[str, Any]:
    """Render the default cell from rig camera ``camera`` with MuJoCo.

    Args:
        camera: index of the rig camera (0..3).
        seed: the cell's seed (robot perturbation; invisible at this scale).
        scale: image size relative to the camera's sensor (2448 x 2048 px); the render is
            made at the sensor's resolution (:meth:`sim.camera_rig.CameraRig.render`) and
            reduced by the whole factor ``round(1 / scale)`` with a box filter.

    Returns:
        ``{"image": (H, W, 3) uint8, "cube_px": (80, 2) projected cube positions of the camera
        target in the rendered image's pixels, "camera": name, "width", "height"}``.

    Raises:
        ValueError: ``camera`` out of range or ``scale`` not in (0, 1].
        RuntimeError: no OpenGL context (set ``MUJOCO_GL=egl`` before importing mujoco).
    """
    from scenarios import cube_registration as cube
    from scenarios.cell import CellConfig, build_cell

    if not 0 < scale <= 1:
        raise ValueError(f"scale must be in (0, 1], got {scale}")
    cell = build_cell(CellConfig(), seed)
    rig = cell.camera_rig
    if not 0 <= camera < len(rig.camera_names):
        raise ValueError(f"camera must be in 0..{len(rig.camera_names) - 1}, got {camera}")
    cfg = cube.CubeConfig()
    pts = cube.cube_points(np.asarray(cfg.corner_mm) * 1e-3, cfg.edge_mm * 1e-3, cfg.grid)
    orientation = cube.tool_orientation(cell, pts)
    plan = cube.plan_cube(cell, pts, orientation)
    centre = int(np.argmin(np.linalg.norm(pts - pts.mean(axis=0), axis=1)))
    robot = cell.robot
    step = round(1.0 / scale)
    try:
        full = rig.render(robot, plan.q[centre], camera)  # the rig's own MuJoCo render
    except Exception as exc:
        raise RuntimeError(
            f"MuJoCo cannot render offscreen here ({exc}); set MUJOCO_GL=egl (or osmesa) "
            "before importing mujoco"
        ) from exc
    h, w = full.shape[0] // step, full.shape[1] // step
    # box filter: each output pixel is the mean of step x step sensor pixels (anti-aliased)
    image = (full[: h * step, : w * step].reshape(h, step, w, step, 3).mean(axis=(1, 3))
             .round().astype(np.uint8))
    photo = ("photo_0", "photo_1", "photo_2", "photo_3")
    target = cube.choose_camera_target(cell.measure_camera(plan.q, repeats=1, targets=photo))
    world = robot.target_positions(plan.q, frame="world")[target]
    px = (rig.project_world(world, camera, distort=False) + 0.5) / step - 0.5
    gx, gy, gz = cfg.grid
    corner = {(i, j, k): i * (gx - 1) + j * (gy - 1) * gx + k * (gz - 1) * gx * gy
              for i in (0, 1) for j in (0, 1) for k in (0, 1)}
    edges = [(corner[a], corner[b]) for a in corner for b in corner
             if a < b and sum(x != y for x, y in zip(a, b, strict=True)) == 1]
    return {"image": image, "cube_px": px, "camera": rig.camera_names[camera], "width": w,
            "height": h, "target": target, "cube_edges": edges}


def save_cell_view(path: Path, camera: int = 0, *, seed: int = 0) -> Path:
    """Render (:func:`render_cell`), annotate and save the cell view as a PNG."""
    plt = _pyplot()
    view = render_cell(camera, seed=seed)
    fig = plt.figure(figsize=(view["width"] / 150, view["height"] / 150), dpi=150)
    ax = fig.add_axes((0, 0, 1, 1))
    ax.imshow(view["image"])
    px = view["cube_px"]
    for a, b in view["cube_edges"]:
        ax.plot(px[[a, b], 0], px[[a, b], 1], color="#ffb000", lw=0.6, alpha=0.9)
    ax.scatter(px[:, 0], px[:, 1], s=6, c="#ffb000", edgecolors="black", linewidths=0.3,
               label=f"the 80 positions of target {view['target']} on the 200 mm cube "
               f"(projected; lines: the cube's edges)")
    ax.set_xlim(0, view["width"])
    ax.set_ylim(view["height"], 0)
    ax.axis("off")
    ax.legend(loc="lower left", fontsize=7, framealpha=0.8)
    ax.text(0.01, 0.99, f"MuJoCo render from {view['camera']} (4-camera rig, f = 6 mm, "
            f"2448 x 2048 px sensor); KR 5 arc at the cube centre",
            transform=ax.transAxes, va="top", fontsize=7, color="white",
            bbox={"facecolor": "black", "alpha": 0.5, "pad": 2})
    fig.savefig(path, dpi=150)
    plt.close(fig)
    return Path(path)


# ----------------------------------------------------------------------------- regional plot
def load_calibration_csv(path: Path) -> dict[tuple[str, str], dict[str, np.ndarray]]:
    """``results.csv`` of the calibration study: ``{(method, identifier): {metric: values}}``."""
    with open(path, encoding="utf-8") as fh:
        rows = list(csv.DictReader(line for line in fh if not line.startswith("#")))
    if not rows or "method" not in rows[0]:
        raise ValueError(f"{path}: not a calibration-study results.csv (no 'method' column)")
    out: dict[tuple[str, str], dict[str, list[float]]] = {}
    for r in rows:
        per = out.setdefault((r["method"], r["identifier"]), {})
        for k, v in r.items():
            if k.endswith("_mm") or k.startswith("delta"):
                per.setdefault(k, []).append(float(v) if v not in ("", None) else np.nan)
    return {k: {m: np.asarray(v) for m, v in d.items()} for k, d in out.items()}


def plot_regional_accuracy(data: dict[tuple[str, str], dict[str, np.ndarray]], path: Path,
                           *, identifier: str = "paper", trials: int | None = None) -> Path:
    """Grouped box plots of region errors per method (module docstring); saves a PNG."""
    plt = _pyplot()
    def key_of(m: str) -> tuple[str, str]:
        if m == "uncalibrated":
            return (m, "-")
        if (m, identifier) not in data and (m, "default") in data:
            return (m, "default")  # the simultaneous estimate exists with the default only
        return (m, identifier)

    methods = [m for m in PLOT_METHODS if key_of(m) in data]
    colors = plt.get_cmap("tab10")
    fig, axes = plt.subplots(2, 1, figsize=(11, 8.0), sharex=True)
    width = 0.8 / max(len(methods), 1)
    for ax, suffix, title in (
        (axes[0], "rms_mm", "as the tracker sees it (the paper's Table 3 quantity)"),
        (axes[1], "true_rms_mm", "simulator truth (true position in the true base frame)"),
    ):
        for i, m in enumerate(methods):
            key = key_of(m)
            vals = [data[key].get(f"{r}_{suffix}", np.array([np.nan])) for r in REGIONS]
            vals = [v[np.isfinite(v)] for v in vals]
            pos = np.arange(len(REGIONS)) + (i - (len(methods) - 1) / 2) * width
            bp = ax.boxplot(vals, positions=pos, widths=width * 0.85, whis=(5, 95),
                            showfliers=False, patch_artist=True, manage_ticks=False)
            for patch in bp["boxes"]:
                patch.set_facecolor(colors(i))
                patch.set_alpha(0.75)
            for med in bp["medians"]:
                med.set_color("black")
            label = m.replace("_", " ")
            if key[1] not in (identifier, "-"):
                label += f" ({key[1]} identifier)"
            ax.plot([], [], color=colors(i), lw=8, alpha=0.75, label=label)
        if suffix == "rms_mm":
            ax.scatter(np.arange(len(REGIONS)), [PAPER_TABLE3_MM[r] for r in REGIONS],
                       marker="D", color="black", zorder=5, s=25,
                       label="paper, Table 3 (characteristic line)")
        ax.set_ylabel("position error RMS [mm]")
        ax.set_title(title, fontsize=10)
        ax.set_yscale("log")
        ax.yaxis.set_major_formatter(plt.FuncFormatter(lambda v, _: f"{v:g}"))
        ax.yaxis.set_minor_formatter(plt.FuncFormatter(lambda v, _: f"{v:g}"))
        ax.grid(True, which="both", axis="y", alpha=0.3)
    axes[1].set_xticks(np.arange(len(REGIONS)), REGIONS)
    axes[1].set_xlabel("region (200 mm balls; calibration in O)")
    handles, labels = axes[0].get_legend_handles_labels()
    fig.legend(handles, labels, ncol=4, fontsize=8, loc="lower center", frameon=False)
    n = f"{trials} seeded cells" if trials else "seeded cells"
    fig.suptitle(f"Accuracy after calibration per registration method ({identifier} identifier),"
                 f" Monte Carlo over {n}; box 25-75 %, whiskers 5-95 %", fontsize=11)
    fig.tight_layout(rect=(0, 0.07, 1, 1))
    fig.savefig(path, dpi=130)
    plt.close(fig)
    return Path(path)


# ----------------------------------------------------------------------------- command
def main(argv: Sequence[str] | None = None) -> int:
    """``python -m scenarios.figures --out docs/`` (see the module docstring)."""
    p = argparse.ArgumentParser(
        prog="python -m scenarios.figures",
        description="Make the README's pictures: the cell seen by a rig camera (MuJoCo render) "
        "and the regional accuracy per registration method from the calibration Monte Carlo.",
    )
    p.add_argument("--out", type=Path, default=Path("docs"), help="output folder (default docs)")
    p.add_argument("--camera", type=int, default=0, help="rig camera to render from (0..3)")
    p.add_argument("--mc", type=Path, default=Path("out/monte_carlo/calibration"),
                   help="calibration study folder (its results.csv; run there if missing)")
    p.add_argument("--trials", type=int, default=200,
                   help="trials the calibration study should hold (default 200)")
    p.add_argument("--jobs", type=int, default=os.cpu_count() or 1, help="processes for the study")
    p.add_argument("--identifier", choices=("paper", "default"), default="paper",
                   help="identifier whose results are plotted (default paper)")
    p.add_argument("--only", choices=("cell", "regional"), default=None,
                   help="make one picture only")
    args = p.parse_args(argv)
    from scenarios import io as sio

    out = sio.ensure_writable_dir(args.out)
    made = []
    if args.only in (None, "cell"):
        made.append(save_cell_view(out / "cell_camera_view.png", args.camera))
    if args.only in (None, "regional"):
        csv_path = args.mc / "results.csv"
        res_path = args.mc / "results.json"
        trials = None
        if res_path.exists():
            import json

            trials = json.loads(res_path.read_text())["trials"]
        if not csv_path.exists() or (trials or 0) < args.trials:
            from scenarios.monte_carlo import run_study

            run = run_study("calibration", args.trials, jobs=args.jobs, out_dir=args.mc)
            trials = run.results["trials"]
        made.append(plot_regional_accuracy(load_calibration_csv(csv_path),
                                           out / "regional_accuracy_mc.png",
                                           identifier=args.identifier, trials=trials))
    for path in made:
        print(f"wrote {path}")
    return 0


if __name__ == "__main__":
    os.environ.setdefault("MUJOCO_GL", "egl")
    sys.exit(main())
