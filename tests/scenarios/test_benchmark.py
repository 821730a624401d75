"""The benchmark runs in quick mode and writes well-formed output (no timed assertions)."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import pytest

from scenarios.benchmarks.machine import machine_info
from scenarios.benchmarks.measure import measure_subprocess, time_call
from scenarios.benchmarks.suite import run
from scenarios.benchmarks.table import format_table

REPO = Path(__file__).resolve().parents[2]
FAST_SECTIONS = (
    "registration",
    "registration_batch",
    "forward_kinematics",
    "identification",
    "sensors",
)


def _is_timing(d):
    return (
        set(d) >= {"median_s", "min_s", "max_s", "repeats"}
        and 0 < d["min_s"] <= d["median_s"] <= d["max_s"]
        and d["repeats"] >= 1
    )


@pytest.fixture(scope="module")
def quick_run(tmp_path_factory):
    out = tmp_path_factory.mktemp("bench")
    proc = subprocess.run(
        [
            sys.executable,
            "-m",
            "scenarios.benchmarks",
            "--quick",
            "--out",
            str(out),
            "--sections",
            *FAST_SECTIONS,
        ],
        cwd=REPO,
        capture_output=True,
        text=True,
        timeout=300,
    )
    return out, proc


def test_quick_benchmark_writes_json_and_table(quick_run):
    out, proc = quick_run
    assert proc.returncode == 0, proc.stderr[-3000:]
    res = json.loads((out / "benchmark.json").read_text())
    assert res["quick"] is True and res["errors"] == {}
    m = res["machine"]
    assert m["cpu_model"] and m["logical_cores"] >= 1 and m["usable_cores"] >= 1
    assert set(res["sections"]) == set(FAST_SECTIONS)
    md = (out / "benchmark.md").read_text()
    assert md.startswith("Benchmark (quick) on ") and "| benchmark | median |" in md
    assert "FK mujoco.batch" in proc.stdout and "us/config" in proc.stdout


def test_quick_benchmark_sections_are_well_formed(quick_run):
    out, _ = quick_run
    sec = json.loads((out / "benchmark.json").read_text())["sections"]
    from calib.registration import METHODS

    reg = sec["registration"]["timings"]
    for size in ("random5", "random80", "random1000"):
        assert set(reg[size]) == {*METHODS, "align_vectors"}
        for t in reg[size].values():
            assert 0 < t["min_us"] <= t["median_us"] <= t["max_us"]
    batch = sec["registration_batch"]
    assert batch["points"] == 80
    for r in batch["methods"].values():
        assert _is_timing(r["batch_per_problem"]) and _is_timing(r["loop_per_problem"])
        assert r["problems_per_s"] > 0 and r["speedup_vs_loop"] > 0
        assert r["max_rotation_entry_difference_vs_loop"] < 1e-9  # same problems, same answers
    fk = sec["forward_kinematics"]
    for key in ("numpy_batch", "mj_kinematics_loop", "mujoco_batch"):
        assert _is_timing(fk[key])
    # the three computed the same flange positions
    assert fk["max_position_difference_m"]["mj_kinematics_vs_numpy"] < 1e-9
    assert fk["max_position_difference_m"]["mujoco_batch_vs_numpy"] < 1e-9
    assert sec["identification"]
    for key in ("tracker_measure_ms", "rig_measure_ms"):
        t = sec["sensors"][key]
        assert 0 < t["min"] <= t["median"] <= t["max"]


def test_subprocess_measurement_reports_that_child_alone(tmp_path):
    import numpy as np

    grow = "import numpy as np; a = np.ones(40_000_000); print(a.sum())"  # 320 MB
    small = "pass"
    ballast = np.ones(50_000_000)  # this process is big: a forked child would inherit its peak
    big = measure_subprocess([sys.executable, "-c", grow], repeats=1, warmup=0)
    tiny = measure_subprocess([sys.executable, "-c", small], repeats=2, warmup=1)
    assert ballast.sum() == 50_000_000
    assert big["returncode"] == 0 and tiny["returncode"] == 0
    assert big["peak_rss_mb"]["median"] > 300
    assert tiny["peak_rss_mb"]["max"] < 100  # neither the earlier child nor this process
    assert tiny["wall"]["repeats"] == 2
    fail = measure_subprocess([sys.executable, "-c", "raise SystemExit('no')"], repeats=2, warmup=0)
    assert fail["returncode"] == 1 and "no" in fail["stderr_tail"] and "wall" not in fail


def test_table_and_argument_errors():
    with pytest.raises(ValueError, match="sections"):
        run(True, sections=["nope"])
    with pytest.raises(ValueError, match="repeats"):
        time_call(lambda: None, repeats=0)
    t = time_call(lambda: sum(range(100)), repeats=5, warmup=1, number=10)
    assert _is_timing(t) and t["repeats"] == 5
    table = format_table(
        {
            "machine": machine_info(),
            "quick": True,
            "sections": {},
            "errors": {"scenarios": "Boom: x\n"},
        }
    )
    assert "not measured" in table and "logical cores" in table


def test_registration_target_is_judged_here_and_as_the_ratio_where_it_was_set():
    from scenarios.benchmarks.registration import TARGET_RATIO_80, target_verdict

    assert TARGET_RATIO_80 == pytest.approx(100.0 / 54.8)
    # a machine twice as slow as the one the target was set on: 150 us is 1.5x align_vectors
    assert target_verdict(150.0, 100.0).endswith(
        "MISSED here; <= 1.82x align_vectors (100 us where it was set): met"
    )
    assert target_verdict(190.0, 100.0).endswith("set): MISSED")
    assert target_verdict(90.0, 60.0).startswith("< 100 us: met here")
