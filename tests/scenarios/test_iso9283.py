"""``python -m scenarios.iso9283``: the virtual arm's ISO 9283 figures beside its data sheet."""

import numpy as np
import pytest

from scenarios.iso9283.config import DATASHEET_RP_MM, IsoConfig
from scenarios.iso9283.run import run

SEEDS = range(10)


@pytest.fixture(scope="module")
def results(tmp_path_factory):
    out = []
    for seed in SEEDS:
        folder = tmp_path_factory.mktemp(f"iso{seed}")
        out.append(run(IsoConfig(seed=seed, out_dir=folder, quiet=True)).results)
    return out


def test_rp_of_the_default_cell_is_the_data_sheet_figure_on_every_seed(results):
    """Every source on, measured by the tracker: RP (worst point) within 25 % on each seed.

    The jitter is sized so that the median over seeds is the data sheet's 0.04 mm
    (``sim.robot_errors.ISO_TEST_CORRECTION``); one 30-cycle estimate scatters by about 10 %.
    """
    rp = np.array([r["rp_mm"] for r in results])
    assert np.all(np.abs(rp / DATASHEET_RP_MM - 1.0) < 0.25), np.round(rp, 4)
    assert np.median(rp) == pytest.approx(DATASHEET_RP_MM, rel=0.10), np.round(rp, 4)


def test_every_point_reports_ap_and_rp_and_the_worst_is_the_headline(results):
    for r in results:
        points = r["points"]
        assert sorted(points) == ["P1", "P2", "P3", "P4", "P5"]
        assert r["rp_mm"] == max(p["rp_mm"] for p in points.values())
        assert r["ap_mm"] == max(p["ap_mm"] for p in points.values())
        # AP is the uncalibrated arm's accuracy (about a millimetre), far above its RP
        assert all(p["ap_mm"] > 5 * p["rp_mm"] for p in points.values())
        assert r["error_budget"] and all(row["basis"] for row in r["error_budget"])
