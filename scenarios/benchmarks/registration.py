"""Time per call of every registration method (issue 3 benchmark).

Data sets: the paper's 80-point cube (a 200 mm cube sampled on a grid, as in section 4.1), the
five Table 4 points (tracker at two stations), and random clouds of 5, 80 and 1000 points. Each
method is timed as the user calls it (``calib.registration.register``, validation and
diagnostics included), beside ``scipy.spatial.transform.Rotation.align_vectors`` on the centred
points measured in the same run, and beside the paper's execution times (Table 4: 21 to 203 ms).

Timing: per data set, every method and ``align_vectors`` are timed in alternating blocks:
``warmup`` untimed calls of each, then rounds in which each function in turn makes one untimed
call and ``block`` timed ones (:func:`scenarios.benchmarks.timing.time_calls`, single calls
timed with ``time.perf_counter_ns``), until ``repeats`` calls of each are timed. Within a block
the calls run back to back (warm caches, as a loop of registrations runs); spreading the blocks
over the whole run makes the ratios to ``align_vectors`` compare calls made in the same
stretches of time, so bursts of load from other processes on a shared machine do not favour
whichever function happened to be timed in a quiet moment. The median, min and max are
reported in microseconds. The target (:data:`TARGET_US_80`): every closed-form method
< 100 us per call at 80 points. It was set on the machine of the first benchmark, where
``align_vectors`` took 54.8 us at 80 points; machines differ by 3x or more, so the table also
gives the same target as a ratio measured in the same run (:data:`TARGET_RATIO_80`, 1.82x
``align_vectors``), and says which methods meet each.

Run ``python -m scenarios.benchmarks.registration [--quick]``.
"""

from __future__ import annotations

import argparse
from collections.abc import Callable
from typing import Any

import numpy as np
from scipy.spatial.transform import Rotation

from calib.registration import METHODS, register
from calib.units import MM, NS_PER_US
from scenarios.benchmarks.timing import time_calls

__all__ = [
    "PAPER_TIMES_MS",
    "TABLE4_STATION1_MM",
    "TABLE4_STATION2_MM",
    "TARGET_RATIO_80",
    "TARGET_SET_ALIGN_US_80",
    "TARGET_US_80",
    "datasets",
    "run",
    "target_verdict",
]

# Liu et al. 2016, Table 4: the five common points at station 1 and station 2 (mm).
TABLE4_STATION1_MM = np.array(
    [
        [3049.626, -188.668, -1403.555],
        [4247.93, 991.939, -1401.334],
        [1678.935, 1946.842, -1380.022],
        [3688.375, 2777.637, -1403.824],
        [3802.578, 1207.190, -1397.241],
    ]
)
TABLE4_STATION2_MM = np.array(
    [
        [1484.68, 1639.268, -1401.164],
        [1050.101, 3264.365, -1396.089],
        [-1049.19, 1502.397, -1379.453],
        [-778.88, 3659.965, -1398.95],
        [642.931, 2983.472, -1392.788],
    ]
)
TARGET_US_80 = 100.0
"""Target time per call (us) of every closed-form method at 80 points, as the user calls it."""
TARGET_SET_ALIGN_US_80 = 54.8
"""``align_vectors``' median at 80 points (us) on the machine the target was set on: the first
benchmark (2026-12-12; Intel Xeon, 2 logical cores, Python 3.11.7, numpy 2.4.6)."""
TARGET_RATIO_80 = TARGET_US_80 / TARGET_SET_ALIGN_US_80
"""The 100 us target as a ratio to ``align_vectors`` in the same run (1.82x): the same target on
any machine."""


def target_verdict(median_us: float, align_us: float) -> str:
    """Whether a closed-form method's median at 80 points meets the target, both ways.

    Args:
        median_us: the method's median time per call (us).
        align_us: ``align_vectors``' median on the same points in the same run (us).

    Returns:
        e.g. ``"< 100 us: MISSED here; <= 1.82x align_vectors (100 us where it was set): met"``.
    """
    here = "met" if median_us < TARGET_US_80 else "MISSED"
    ratio = "met" if median_us <= TARGET_RATIO_80 * align_us else "MISSED"
    return (
        f"< {TARGET_US_80:g} us: {here} here; <= {TARGET_RATIO_80:.2f}x align_vectors "
        f"({TARGET_US_80:g} us where it was set): {ratio}"
    )


# Table 4's execution times (ms); the paper has no ML method.
PAPER_TIMES_MS = {
    "three_point": 21.0,
    "rodrigues": 203.0,
    "svd": 31.0,
    "quaternion": 23.0,
    "characteristic_line": 29.0,
}


def _cube80() -> np.ndarray:
    """80 points of a 200 mm cube: the 5x5x5 grid's first 80 nodes (m)."""
    axis = np.linspace(0.0, 0.2, 5)
    g = np.stack(np.meshgrid(axis, axis, axis, indexing="ij"), -1).reshape(-1, 3)
    return g[:80] + np.array([0.9, -0.1, 0.4])


def datasets(rng: np.random.Generator) -> dict[str, tuple[np.ndarray, np.ndarray]]:
    """The benchmark's (source, target) pairs in metres, noisy at the 10 um level."""
    r = Rotation.random(random_state=int(rng.integers(2**31))).as_matrix()
    t = np.array([1.2, -0.4, 0.8])
    out = {}
    cube = _cube80()
    out["cube80"] = (cube, cube @ r.T + t + rng.normal(0, 1e-5, cube.shape))
    out["table4"] = (TABLE4_STATION1_MM * MM, TABLE4_STATION2_MM * MM)
    for n in (5, 80, 1000):
        p = rng.uniform(-1.0, 1.0, (n, 3))
        out[f"random{n}"] = (p, p @ r.T + t + rng.normal(0, 1e-5, p.shape))
    return out


def _summary(us: np.ndarray) -> dict[str, float]:
    """``median_us``, ``min_us``, ``max_us`` of per-call times in microseconds."""
    return {"median_us": float(np.median(us)), "min_us": float(us.min()), "max_us": float(us.max())}


def _time_interleaved(
    fns: dict[str, Callable[[], object]], repeats: int, warmup: int, block: int = 20
) -> dict[str, dict[str, float]]:
    """Time ``repeats`` calls of every ``fn``, in alternating blocks of ``block`` calls.

    Each block is one untimed call then ``block`` timed ones of the same function; the blocks
    of the functions take turns until each has ``repeats`` timed calls.
    """
    names = list(fns)
    for name in names:
        time_calls(fns[name], warmup=warmup, repeats=1)
    chunks: dict[str, list[np.ndarray]] = {name: [] for name in names}
    done = 0
    while done < repeats:
        k = min(block, repeats - done)
        for name in names:
            chunks[name].append(time_calls(fns[name], warmup=1, repeats=k)[0])
        done += k
    return {name: _summary(np.concatenate(chunks[name]) / NS_PER_US) for name in names}


def run(quick: bool = False, *, seed: int = 0) -> dict[str, Any]:
    """Time each method on each data set.

    Args:
        quick: fewer repeats (for CI smoke runs).
        seed: seed of the synthetic data.

    Returns:
        ``{"timings": {dataset: {method: {"median_us", "min_us", "max_us"}}}, "paper_ms": ...,
        "repeats": int, "warmup": int}``; ``method`` includes ``"align_vectors"`` (scipy,
        rotation only, on pre-centred points).
    """
    repeats, warmup = (30, 5) if quick else (400, 40)
    rng = np.random.default_rng(seed)
    timings: dict[str, dict[str, dict[str, float]]] = {}
    for name, (src, tgt) in datasets(rng).items():
        n = src.shape[0]
        cov_s = np.broadcast_to((10e-6) ** 2 * np.eye(3), (n, 3, 3))
        cov_t = np.broadcast_to((5e-6) ** 2 * np.eye(3), (n, 3, 3))
        fns: dict[str, Callable[[], object]] = {}
        for method in METHODS:
            kw = {"source_cov": cov_s, "target_cov": cov_t} if method == "ml" else {}
            fns[method] = lambda s=src, g=tgt, m=method, k=kw: register(s, g, m, **k)
        a_c = src - src.mean(axis=0)
        b_c = tgt - tgt.mean(axis=0)
        fns["align_vectors"] = lambda a=a_c, b=b_c: Rotation.align_vectors(b, a)
        timings[name] = _time_interleaved(fns, repeats, warmup)
    return {
        "timings": timings,
        "paper_ms": dict(PAPER_TIMES_MS),
        "repeats": repeats,
        "warmup": warmup,
    }


def format_table(result: dict[str, Any]) -> str:
    """The timing table: median (min-max) in microseconds, paper's times in ms."""
    timings = result["timings"]
    names = list(timings)
    methods = [*METHODS, "align_vectors"]
    head = f"{'method':>20} | " + " | ".join(f"{n:>22}" for n in names) + " | paper (ms)"
    lines = [
        f"Registration time per call, us: median (min-max) of {result['repeats']} calls after "
        f"{result['warmup']} warm-up calls, methods timed in alternating blocks of 20 calls",
        head,
        "-" * len(head),
    ]
    for m in methods:
        cells = []
        for n in names:
            t = timings[n][m]
            cells.append(f"{t['median_us']:8.1f} ({t['min_us']:.0f}-{t['max_us']:.0f})".rjust(22))
        paper = result["paper_ms"].get(m)
        paper_txt = "" if paper is None else f"{paper:g}"
        lines.append(f"{m:>20} | " + " | ".join(cells) + f" | {paper_txt:>9}")
    lines.append("")
    lines.append(
        "Ratio of each median to align_vectors' median in the same run (target: closed-form "
        f"methods < {TARGET_US_80:g} us per call at 80 points, {TARGET_RATIO_80:.2f}x "
        "align_vectors on any machine; ml < 5 ms)"
    )
    lines.append(f"{'method':>20} | " + " | ".join(f"{n:>22}" for n in names))
    for m in METHODS:
        ref = {n: timings[n]["align_vectors"]["median_us"] for n in names}
        cells = [f"{timings[n][m]['median_us'] / ref[n]:.2f}x".rjust(22) for n in names]
        lines.append(f"{m:>20} | " + " | ".join(cells))
    at80 = [n for n in names if n.endswith("80")]
    if at80:
        lines.append("")
        lines.append(f"Target < {TARGET_US_80:g} us per call at 80 points ({', '.join(at80)}):")
        for m in (m for m in METHODS if m != "ml"):  # the closed-form methods
            worst = max(at80, key=lambda n, m=m: timings[n][m]["median_us"])
            t, ref = timings[worst][m]["median_us"], timings[worst]["align_vectors"]["median_us"]
            lines.append(f"{m:>20} | slowest median {t:8.1f} us: {target_verdict(t, ref)}")
    lines.append("align_vectors: scipy Rotation.align_vectors, pre-centred points, rotation only")
    lines.append("paper: Liu et al. 2016 Table 4 execution times on the 5 common points.")
    return "\n".join(lines)


def main(argv: list[str] | None = None) -> None:
    """Command-line entry: print the timing table."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="fewer repeats")
    parser.add_argument("--seed", type=int, default=0, help="seed of the synthetic data")
    args = parser.parse_args(argv)
    print(format_table(run(quick=args.quick, seed=args.seed)))


if __name__ == "__main__":
    main()
