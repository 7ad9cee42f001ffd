"""The convergence study's figures, read from a run's history records."""

from __future__ import annotations

import json
from typing import Any

import pytest

import bench.convergence
from bench.convergence import (
    figures_at,
    spec_fingerprint,
    variant_cases,
    vehicle_life_km,
    with_fields,
)
from bench.validation import EXAMPLES


def _record(km: float, masses_g: tuple[float, float], z: tuple[float, float], depth: float) -> Any:
    return {
        "iteration": int(km),
        "mileage_km": km,
        "wheels": [
            {"wheel": "ws1-left", "max_depth_mm": depth, "datum_z_mm": z[0],
             "mass_g": {"mild": masses_g[0], "intermediate": 0.0, "severe": 0.0}},
            {"wheel": "ws1-right", "max_depth_mm": 0.5 * depth, "datum_z_mm": z[1],
             "mass_g": {"mild": masses_g[1], "intermediate": 0.0, "severe": 0.0}},
        ],
    }  # fmt: skip


def test_figures_count_the_updates_and_sum_the_mass_to_the_mark() -> None:
    records = [
        _record(400.0, (300.0, 200.0), (-0.1, -0.1), 0.1),
        _record(1000.8, (600.0, 400.0), (-0.2, -0.5), 0.2),  # lands just past the mark
        _record(1600.0, (700.0, 700.0), (-0.3, -0.9), 0.3),
    ]
    at = figures_at(records, 1000.0)
    assert at is not None
    assert at["updates"] == 2
    assert at["removed_mass_kg"] == pytest.approx(1.5)  # 0.5 + 1.0 kg
    assert at["deepest_wear_mm"] == pytest.approx(0.2)
    assert at["largest_diameter_difference_mm"] == pytest.approx(0.6)  # 2 |-0.2 - -0.5|
    assert figures_at(records, 2000.0) is None  # not reached
    # D - D' = 2 (z_left - z_right): 0 new, 0, +0.6, +1.2 mm; one pair, steps squared per km
    assert at["diameter_difference_walk_mm2_per_10000_km"] == pytest.approx(0.36 / 1000.8 * 1e4)
    walk = figures_at(records, 1600.0)
    assert walk is not None
    assert walk["diameter_difference_walk_mm2_per_10000_km"] == pytest.approx(
        (0.6**2 + 0.6**2) / 1600.0 * 1e4
    )


def test_each_value_is_one_case_with_the_cap() -> None:
    spec = json.loads((EXAMPLES / "quick.json").read_text(encoding="utf-8"))
    threshold = spec["update"]["threshold_mm"]
    cases = variant_cases(spec, "update.threshold_mm", [0.05, 0.2], 40_000.0)
    assert [c.spec["update"]["threshold_mm"] for c in cases] == [0.05, 0.2]
    assert all(c.spec["stop"] == dict(spec["stop"], max_mileage_km=40_000.0) for c in cases)
    assert spec["update"]["threshold_mm"] == threshold  # the base is not changed
    # a choice left out at its default can be varied too; a misspelt one is refused
    schemes = variant_cases(spec, "update.scheme", ["euler", "heun"], 40_000.0)
    assert [c.spec["update"]["scheme"] for c in schemes] == ["euler", "heun"]
    assert "scheme" not in spec["update"]
    with pytest.raises(ValueError, match="(?s)update.shceme.*Extra inputs are not permitted"):
        variant_cases(spec, "update.shceme", ["heun"], 40_000.0)


def test_the_vehicle_life_is_its_earliest_wheel() -> None:
    summary = {
        "life_to_limits_km": {
            "ws1-left": {"sd_min": None, "sh_max": 250.0},
            "ws1-right": {"sd_min": None, "sh_max": 200.0},
        }
    }
    assert vehicle_life_km(summary) == {"sd_min": None, "sh_max": 200.0}


def test_fixed_fields_are_set_before_the_variants() -> None:
    spec = json.loads((EXAMPLES / "quick.json").read_text(encoding="utf-8"))
    fixed = with_fields(spec, ["update.scheme=heun", "mission.direction_pairs=independent"])
    assert fixed["update"] == {**spec["update"], "scheme": "heun"}
    assert fixed["mission"]["direction_pairs"] == "independent"
    assert "scheme" not in spec["update"]  # the base is not changed
    assert with_fields(spec, ["seed=3"])["seed"] == 3  # values parse as JSON
    with pytest.raises(ValueError, match="FIELD=VALUE"):
        with_fields(spec, ["update.scheme"])
    with pytest.raises(ValueError, match="(?s)update.shceme.*Extra inputs are not permitted"):
        with_fields(spec, ["update.shceme=heun"])  # a typo is not added silently


def test_fixed_fields_are_checked_together_in_any_order() -> None:
    # quick.json runs on ideal track, where track_samples > 1 alone is refused (app/spec.py)
    spec = json.loads((EXAMPLES / "quick.json").read_text(encoding="utf-8"))
    assert spec["mission"].get("irregularities", "none") == "none"
    settings = ["mission.track_samples=3", "mission.irregularities=low"]
    for order in (settings, settings[::-1]):
        assert with_fields(spec, order)["mission"]["track_samples"] == 3
    with pytest.raises(ValueError, match="track_samples > 1 needs random track"):
        with_fields(spec, settings[:1])


def test_the_fingerprint_ignores_the_name_and_the_cap_only() -> None:
    spec = json.loads((EXAMPLES / "quick.json").read_text(encoding="utf-8"))
    renamed = {**spec, "name": "another", "stop": {**spec["stop"], "max_mileage_km": 9.0}}
    assert spec_fingerprint(renamed) == spec_fingerprint(spec)
    assert spec_fingerprint(with_fields(spec, ["seed=3"])) != spec_fingerprint(spec)
    assert "max_mileage_km" not in spec["stop"]  # the base is not changed


def test_results_of_another_version_of_the_spec_are_not_merged(
    tmp_path: Any, monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str]
) -> None:
    results = tmp_path / "convergence.json"
    results.write_text(json.dumps({"quick.json:seed": {"runs": [], "spec_sha256": "0" * 64}}))
    monkeypatch.setattr(bench.convergence, "RESULTS", results)

    def no_run(*_: Any) -> None:
        raise AssertionError("refused before any run starts")

    monkeypatch.setattr(bench.convergence, "run_case", no_run)
    argv = ["--set", "seed=0,1", "--spec", str(EXAMPLES / "quick.json"), "--work", str(tmp_path)]
    with pytest.raises(SystemExit) as exit_info:
        bench.convergence.main(argv)
    assert exit_info.value.code == 2
    assert "holds 'quick.json:seed' from another version of the SPEC" in capsys.readouterr().err
