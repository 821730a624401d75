"""Registration warnings reach the reports and results.json, each with its meaning and action."""

from __future__ import annotations

import json
import warnings

import numpy as np

from calib.registration import register
from scenarios.registration_warnings import EXPLANATIONS, add_to_report, collect, explain
from scenarios.report import CONSOLE_WIDTH, Report


def _unit_mixup_registration():
    """svd of a cloud in metres against the same cloud in millimetres: a scale warning."""
    rng = np.random.default_rng(5)
    src = rng.uniform(-0.1, 0.1, (30, 3))
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        return register(src, src * 1e3, "svd")


def _mirrored_registration():
    rng = np.random.default_rng(6)
    src = rng.uniform(-0.1, 0.1, (30, 3))
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        return register(src, src * np.array([1.0, 1.0, -1.0]), "svd")


def test_real_warnings_are_recognised_and_explained():
    scale = _unit_mixup_registration()
    mirror = _mirrored_registration()
    assert scale.warnings and mirror.warnings
    assert explain(scale.warnings[0])[0] == "scale"
    assert explain(mirror.warnings[0])[0] == "mirrored data"
    # an unknown text still gets a meaning and an action, not a blank
    kind, meaning, action = explain("something new: odd")
    assert kind == "other" and meaning and action
    found = collect({"tracker": {"svd": scale, "ml": mirror}, "camera_rig": {"svd": mirror}})
    n_s, n_m = len(scale.warnings), len(mirror.warnings)
    assert [(f["registration"], f["method"]) for f in found] == (
        [("tracker", "svd")] * n_s + [("tracker", "ml")] * n_m + [("camera_rig", "svd")] * n_m
    )
    assert {f["kind"] for f in found} >= {"scale", "mirrored data"}
    assert all(f["meaning"] == EXPLANATIONS[f["kind"]][0] for f in found)
    json.dumps(found)  # JSON-ready


def test_report_prints_each_warning_with_meaning_and_action_within_the_console():
    reg = _unit_mixup_registration()
    found = collect({"tracker": {"svd": reg}})
    rep = Report("t")
    add_to_report(rep, found, "1 registration")
    text = rep.text()
    assert "WARNING (tracker, svd): scale" in text
    flat = " ".join(text.split())
    assert "Means: " + EXPLANATIONS["scale"][0] in flat
    assert "Do: check the length units" in flat
    assert max(len(line) for line in text.splitlines()) <= CONSOLE_WIDTH
    assert "WARNING (tracker, svd)" in rep.markdown()
    quiet = Report("t")
    add_to_report(quiet, [], "12 registrations")
    assert "None: the scale, residual, mirror and convergence checks passed" in quiet.text()


def test_cube_results_and_report_carry_the_warnings(small_run):
    import dataclasses

    from scenarios.cube.report import build_report

    res = small_run.results
    assert res["registration_warnings"] == collect(
        {s: r.registrations for s, r in small_run.sensors.items()}
        | {"station_transfer": small_run.transfer.registrations}
    )
    injected = dataclasses.replace(
        small_run.science,
        registration_warnings=collect({"tracker": {"ml": _mirrored_registration()}}),
    )
    from tests.scenarios.conftest import small_cube_config

    injected = dataclasses.replace(
        injected, config=small_cube_config(small_run.files["results"].parent)
    )
    rep = build_report(injected)
    text = rep.text()
    assert "WARNING (tracker, ml): mirrored data" in text
    assert "Means: a mirror image fits" in " ".join(text.split())
    assert max(len(line) for line in text.splitlines()) <= CONSOLE_WIDTH
    written = json.loads(small_run.files["results"].read_text())
    assert "registration_warnings" in written
