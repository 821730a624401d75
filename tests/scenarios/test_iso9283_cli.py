"""``python -m scenarios.iso9283``'s flags, its outputs and its recording, read back."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

from calib.units import MM_PER_M
from scenarios.iso9283.__main__ import main
from scenarios.iso9283.cli import build_parser, config_from_args
from scenarios.iso9283.config import SPREAD_MAGNIFY, IsoConfig
from sim.cell import CellConfig
from tests.scenarios.rrd import column_rows

POINTS = ("P1", "P2", "P3", "P4", "P5")
#: A short run: 3 cycles of 2 readings (the standard's 30 x 20 is test_iso9283's).
SHORT = ["--cycles", "3", "--repeats", "2", "--quiet"]


def _config(*argv: str) -> IsoConfig:
    return config_from_args(build_parser().parse_args(list(argv)))


def test_defaults_are_the_config_defaults() -> None:
    """No flag: the standard's 30 cycles, 20 readings per visit, the default cell, a recording."""
    got, want = _config(), IsoConfig()
    assert (got.seed, got.cycles, got.repeats) == (0, 30, 20)
    assert (got.cycles, got.repeats, got.centre_mm, got.edge_mm) == (
        want.cycles,
        want.repeats,
        want.centre_mm,
        want.edge_mm,
    )
    assert got.cell == CellConfig()
    assert got.recording and not got.quiet and got.json_path is None
    assert got.out_dir == Path("out/iso9283")
    assert got.recording_path == Path("out/iso9283/iso9283.rrd").absolute()


def test_flags_parse_into_the_config(tmp_path: Path) -> None:
    cfg = _config(
        "--seed",
        "7",
        "--out",
        str(tmp_path),
        "--cycles",
        "12",
        "--repeats",
        "3",
        "--tracker-noise",
        "low",
        "--no-gravity",
        "--no-thermal-drift",
        "--cube-edge",
        "250",
        "--json",
        "-",
        "--no-recording",
        "--quiet",
    )
    assert (cfg.seed, cfg.cycles, cfg.repeats, cfg.edge_mm) == (7, 12, 3, 250.0)
    assert cfg.out_dir == tmp_path and cfg.json_path == "-"
    assert not cfg.recording and cfg.quiet
    assert cfg.cell.tracker_noise == "low" and not cfg.cell.gravity
    assert not cfg.cell.thermal_drift and cfg.cell.repeatability  # one switch, one source
    assert _config("--ideal").cell == CellConfig.ideal()
    save = tmp_path / "elsewhere.rrd"
    assert _config("--save", str(save)).recording_path == save.absolute()


@pytest.mark.parametrize(
    ("argv", "names"),
    [
        (["--cycles", "1"], "--cycles"),  # argparse refuses it
        (["--repeats", "0"], "--repeats"),
        (["--noise", "loud"], "--noise"),
        (["--cube-edge", "5000"], "edge_mm"),  # the config refuses it
    ],
)
def test_a_refused_value_exits_2_with_one_error_line(
    argv: list[str], names: str, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    try:
        status = main([*argv, "--out", str(tmp_path / "out"), *SHORT])
    except SystemExit as exc:  # argparse's own refusal
        status = exc.code
    err = capsys.readouterr().err
    errors = [line for line in err.splitlines() if "error:" in line]
    assert status == 2
    assert len(errors) == 1 and names in errors[0], err
    assert not (tmp_path / "out" / "results.json").exists()


def test_no_recording_writes_no_rrd(tmp_path: Path) -> None:
    assert main([*SHORT, "--out", str(tmp_path), "--no-recording"]) == 0
    results = json.loads((tmp_path / "results.json").read_text())
    assert "recording" not in results["files"]
    assert not list(tmp_path.rglob("*.rrd"))
    assert sorted(p.name for p in tmp_path.iterdir()) == ["report.md", "results.json"]


@pytest.fixture(scope="module")
def recorded(tmp_path_factory: pytest.TempPathFactory) -> tuple[Path, dict]:
    out = tmp_path_factory.mktemp("iso_rec")
    assert main([*SHORT, "--seed", "3", "--out", str(out)]) == 0
    return out / "iso9283.rrd", json.loads((out / "results.json").read_text())


def test_the_recording_is_listed_and_lands_in_the_output_folder(recorded) -> None:
    path, results = recorded
    assert path.is_file() and results["files"]["recording"] == "iso9283.rrd"
    assert not list(path.parent.glob(".iso9283.partial-*"))  # the staging folder is gone


def test_the_recording_holds_the_five_labelled_points(recorded) -> None:
    path, results = recorded
    drawn = []
    for name in POINTS:
        ((_, labels),) = column_rows(path, f"world/iso/{name}/commanded", "Points3D:labels")
        assert labels == [name]
        ((_, pos),) = column_rows(path, f"world/iso/{name}/commanded", "Points3D:positions")
        drawn.append(pos[0])
        ((_, cloud),) = column_rows(path, f"world/iso/{name}/measured", "Points3D:positions")
        assert len(cloud) == results["config"]["cycles"]
    # world = base carried by the (tilted) mounting: the points keep their distances
    commanded = np.array([results["points"][n]["commanded_mm"] for n in POINTS]) / MM_PER_M
    np.testing.assert_allclose(_distances(np.array(drawn)), _distances(commanded), atol=1e-6)


def _distances(p: np.ndarray) -> np.ndarray:
    return np.linalg.norm(p[:, None] - p[None], axis=-1)


def test_the_rp_spheres_are_the_results_rp(recorded) -> None:
    """Radius = RP x SPREAD_MAGNIFY, and the label says RP in mm and the scale."""
    path, results = recorded
    for name in POINTS:
        rp_mm = results["points"][name]["rp_mm"]
        ((_, half),) = column_rows(path, f"world/iso/{name}/rp_sphere", "Ellipsoids3D:half_sizes")
        assert half[0] == pytest.approx([rp_mm / MM_PER_M * SPREAD_MAGNIFY] * 3, rel=1e-6)
        ((_, labels),) = column_rows(path, f"world/iso/{name}/rp_sphere", "Ellipsoids3D:labels")
        assert labels == [f"{name} RP {rp_mm:.4f} mm (radius x{SPREAD_MAGNIFY:g})"]
        ((_, figures),) = column_rows(path, f"world/iso/{name}/figures", "Points3D:labels")
        ap_mm = results["points"][name]["ap_mm"]
        assert f"AP {ap_mm:.3f} mm" in figures[0] and f"RP {rp_mm:.4f} mm" in figures[0]


def test_the_charts_carry_the_values_and_their_unit(recorded) -> None:
    path, results = recorded
    ((_, values),) = column_rows(path, "plots/rp/values", "Points2D:labels")
    assert values == [f"{results['points'][n]['rp_mm']:.4f}" for n in POINTS]
    for chart, what in (("ap", "AP / mm"), ("rp", "RP / mm")):
        ((_, title),) = column_rows(path, f"plots/{chart}/axis", "Points2D:labels")
        assert title[0].startswith(what)
        ((_, names),) = column_rows(path, f"plots/{chart}/names", "Points2D:labels")
        assert names == list(POINTS)


def test_the_robot_visits_the_five_points_on_the_point_timeline(recorded) -> None:
    path, _ = recorded
    rows = column_rows(path, "world/beam", "LineStrips3D:labels", index="point")
    assert [r[0] for r in rows] == [1, 2, 3, 4, 5]
    assert [r[1] for r in rows] == [[f"tracker beam to the SMR at {n}"] for n in POINTS]
