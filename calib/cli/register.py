"""``python -m calib register``: the rigid transform between two point files, with diagnostics.

``T_target_source`` maps source points onto the target points (``p_target = R p_source + t``).
Both files hold the same physical points in the same order (checked by name when both files
have a ``name`` column). Covariance columns are used by ``--method ml`` only (the other methods
weight all points equally, and the report says the covariances were not used). With ``--out``
the figures go to ``results.json`` and ``report.md`` as well.
"""

from __future__ import annotations

import argparse
import warnings
from pathlib import Path
from typing import Any

import numpy as np

from calib import transforms as tf
from calib.cli.common import check_out_dir, json_text, transform_mm
from calib.cli.errors import InputError, RunError
from calib.cli.identify_report import wrap_lines
from calib.io.files import atomic_write_files
from calib.io.points import PointSet, PointsFileError, load_points
from calib.registration import register
from calib.units import ARCSEC_PER_DEG, DEG_PER_RAD, MM_PER_M, to_deg

__all__ = ["chi2_limit", "registration_results", "run_register"]


def _read(path: str) -> PointSet:
    if not Path(path).is_file():
        raise InputError(f"{path}: no such file")
    try:
        return load_points(path)
    except PointsFileError as exc:
        raise InputError(str(exc)) from None


def _check_pair(src: PointSet, dst: PointSet, args: argparse.Namespace) -> None:
    if src.n_points != dst.n_points:
        raise InputError(
            f"{args.source} has {src.n_points} points, {args.target} has {dst.n_points}: give "
            "the same points in both files, in the same order"
        )
    if src.names is not None and dst.names is not None:
        for k, (a, b) in enumerate(zip(src.names, dst.names, strict=True)):
            if a != b:
                raise InputError(
                    f"point {k + 1} is named {a!r} in {args.source} but {b!r} in "
                    f"{args.target}: the files must list the same points in the same order"
                )


def chi2_limit(dof: int) -> float:
    """The chi-square value that right covariances exceed with probability 1e-6.

    1e-6 is the false-alarm rate of :mod:`calib.registration._diagnostics`.
    """
    import scipy.stats  # here, not at the top: about 1 s a run without covariances skips

    return float(scipy.stats.chi2.isf(1e-6, dof))


def registration_results(reg: Any, src: PointSet, dst: PointSet, notes: list[str]) -> dict:
    """The ``results.json`` dictionary of a registration (mm, degrees, arc-seconds)."""
    err = reg.residuals * MM_PER_M
    norms = np.linalg.norm(err, axis=1)
    names = src.names or dst.names or tuple(str(k + 1) for k in range(src.n_points))
    rotvec = to_deg(tf.matrix_to_rotvec(reg.rotation))
    doc: dict[str, Any] = {
        "command": "register",
        "method": reg.method,
        "n_points": src.n_points,
        "source_frame": src.metadata.get("frame"),
        "target_frame": dst.metadata.get("frame"),
        "T_target_source_mm": transform_mm(reg.transform),
        "translation_mm": (reg.translation * MM_PER_M).tolist(),
        "rotation_vector_deg": rotvec.tolist(),
        "rotation_angle_deg": float(np.linalg.norm(rotvec)),
        "residual_rms_mm": float(reg.rms * MM_PER_M),
        "residual_max_mm": float(norms.max()),
        "residuals": [
            {"name": n, "dx_mm": e[0], "dy_mm": e[1], "dz_mm": e[2], "norm_mm": d}
            for n, e, d in zip(names, err.tolist(), norms.tolist(), strict=True)
        ],
        "chi2": reg.chi2,
        "dof": int(reg.dof),
        "warnings": list(reg.warnings),
        "notes": notes,
        "covariance": None,
    }
    if reg.chi2 is not None and reg.dof > 0 and reg.chi2 > chi2_limit(reg.dof):
        notes.append(
            f"chi2/dof = {reg.chi2 / reg.dof:.4g}: the residuals are "
            f"{np.sqrt(reg.chi2 / reg.dof):.3g}"
            " times what the covariances explain, so the transform's 1-sigma is too small"
            " (it assumes the covariances are right; a robot's nominal points carry its own"
            " error: give it as the source covariance)"
        )
    if reg.covariance is not None:
        c = np.array(reg.covariance)
        scale = np.array([DEG_PER_RAD] * 3 + [MM_PER_M] * 3)
        sd = np.sqrt(np.diag(c))
        doc["covariance"] = {
            "order": ["rx", "ry", "rz", "tx", "ty", "tz"],
            "units": "rotation vector in deg, translation in mm (entries deg^2, deg mm, mm^2)",
            "matrix": (c * np.outer(scale, scale)).tolist(),
            "std_rotation_arcsec": (to_deg(sd[:3]) * ARCSEC_PER_DEG).tolist(),
            "std_translation_mm": (sd[3:] * MM_PER_M).tolist(),
        }
    return doc


def _lines(doc: dict[str, Any], args: argparse.Namespace) -> list[str]:
    t = np.array(doc["T_target_source_mm"])
    rv = doc["rotation_vector_deg"]
    lines = [
        f"calib register ({doc['method']}): {doc['n_points']} points, {args.source} -> "
        f"{args.target}",
        "  T_target_source (translation in mm):",
        *(f"    {r[0]:>12.8f} {r[1]:>12.8f} {r[2]:>12.8f} {r[3]:>14.4f}" for r in t),
        f"  rotation vector ({rv[0]:.6f}, {rv[1]:.6f}, {rv[2]:.6f}) deg, angle "
        f"{doc['rotation_angle_deg']:.6f} deg",
        f"  residual RMS {doc['residual_rms_mm']:.4f} mm, max {doc['residual_max_mm']:.4f} mm",
    ]
    cov = doc["covariance"]
    if cov is not None:
        r, s = cov["std_rotation_arcsec"], cov["std_translation_mm"]
        lines.append(
            f"  1-sigma rotation ({r[0]:.3g}, {r[1]:.3g}, {r[2]:.3g}) arcsec, translation "
            f"({s[0]:.3g}, {s[1]:.3g}, {s[2]:.3g}) mm"
        )
    lines += [f"  note: {n}" for n in doc["notes"]]
    lines += [f"  WARNING: {w}" for w in doc["warnings"]]
    return lines


def _report(doc: dict[str, Any], lines: list[str]) -> str:
    rows = ["| point | dx [mm] | dy [mm] | dz [mm] | norm [mm] |", "|---|---|---|---|---|"]
    for r in doc["residuals"]:
        rows.append(
            f"| {r['name']} | {r['dx_mm']:.4f} | {r['dy_mm']:.4f} | {r['dz_mm']:.4f} | "
            f"{r['norm_mm']:.4f} |"
        )
    return "\n".join(
        ["# Rigid registration", "", "```", *lines, "```", "", "## Residuals", "", *rows, ""]
    )


def run_register(args: argparse.Namespace) -> int:
    """Run ``register`` (module docstring); return the exit status."""
    out = None if args.out is None else check_out_dir(args.out)
    src, dst = _read(args.source), _read(args.target)
    _check_pair(src, dst, args)
    kwargs: dict[str, Any] = {}
    notes = []
    if args.method == "ml":
        kwargs = {"source_cov": src.cov, "target_cov": dst.cov}
        if src.cov is None and dst.cov is None:
            notes.append("no covariance columns: ml weights all points equally")
    elif src.cov is not None or dst.cov is not None:
        notes.append(f"covariance columns not used by method {args.method} (only by ml)")
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")  # the same messages are in reg.warnings
            reg = register(src.points, dst.points, args.method, **kwargs)
    except ValueError as exc:
        raise RunError(f"registration failed: {exc}") from None
    doc = registration_results(reg, src, dst, notes)
    doc["source"], doc["target"] = str(args.source), str(args.target)
    lines = _lines(doc, args)
    if out is not None:
        # one set, results.json last: a failure keeps the previous run's pair (calib.io.files)
        atomic_write_files(out, {"report.md": _report(doc, lines), "results.json": json_text(doc)})
        lines.append(f"  wrote report.md and results.json to {out}")
    print(wrap_lines(lines))
    return 0
