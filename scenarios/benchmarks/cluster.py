"""Throughput of the Monte Carlo Dask backend with 1 and 2 workers, on its own (issue 14).

The measurement is :func:`scenarios.benchmarks.studies.dask_scaling` (both clusters started
and warmed first, the worker counts alternating over rounds, throughput after the client's
connection, plus CPU-free sleeping trials that measure the backend's own overhead), as
``python -m scenarios.benchmarks`` runs it; this module runs only that row. On a machine with
fewer free cores than workers, or loaded by other processes, the ratio says so: it is a
measurement, not a promise. Run ``python -m scenarios.benchmarks.cluster [--quick]``.
"""

from __future__ import annotations

import argparse
from collections.abc import Sequence
from typing import Any

from scenarios.benchmarks.studies import bench_cluster

__all__ = ["run"]


def run(quick: bool = False) -> dict[str, Any]:
    """The benchmark-table entry (:func:`scenarios.benchmarks.studies.bench_cluster`)."""
    return bench_cluster(quick)


def main(argv: Sequence[str] | None = None) -> int:
    """Print the figures."""
    p = argparse.ArgumentParser(prog="python -m scenarios.benchmarks.cluster", description=__doc__)
    p.add_argument("--quick", action="store_true", help="12 cheap trials, 2 rounds")
    args = p.parse_args(argv)
    res = run(quick=args.quick)
    print(f"Dask backend, {res['study']} study, {res['trials']} trials x {res['rounds']} rounds")
    for n, rate in res["trials_per_s"].items():
        print(f"  {n} worker(s): {rate:6.2f} trials/s  ({res['elapsed_s'][n]:.1f} s)")
    print(f"  speed-up x{res['speedup']:.2f} (per round {res['speedup_per_round']})")
    print(f"  sleeping trials' speed-up x{res['sleeping']['speedup']:.2f} (the backend's own)")
    print(f"  same results: {res['same_results']}; usable cores: {res['usable_cores']}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
