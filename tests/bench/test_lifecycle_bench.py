"""The lifecycle benchmark's whole-life figures (from the validation report) and its stages."""

from __future__ import annotations

import ast
import cProfile
import json
import pstats
from pathlib import Path

import pytest

from bench.lifecycle import ROOT, STAGES, TARGET_WHOLE_LIFE_S, stage_seconds, whole_lives


def test_only_the_lives_that_ended_on_a_limit_are_counted(tmp_path: Path) -> None:
    results = tmp_path / "validation.json"
    results.write_text(
        json.dumps(
            {
                "life": {"updates": 439, "mileage_km": 80001.0, "stop_reason": "max_mileage"},
                "spread": {
                    "updates": 648,
                    "mileage_km": 278908.0,
                    "stop_reason": "sh_max",
                    "update_wall_time_s": 2000.0,
                },
                "rig": {"updates": 138, "mileage_km": 10500.0},  # no stop reason: not a life
            }
        )
    )
    lives = whole_lives(2.5, results)
    assert list(lives) == ["spread"]
    assert lives["spread"]["at_measured_rate_s"] == pytest.approx(648 * 2.5)
    assert lives["spread"]["recorded_update_wall_time_s"] == 2000.0
    assert lives["spread"]["target_s"] == TARGET_WHOLE_LIFE_S == 60.0
    assert whole_lives(2.5, tmp_path / "missing.json") == {}


def _inner() -> int:
    return sum(i * i for i in range(20_000))


def _outer() -> int:
    return _inner() + _inner()


def test_a_stage_is_its_function_s_cumulative_time_and_a_missing_one_is_an_error() -> None:
    profile = cProfile.Profile()
    profile.enable()
    _outer()
    profile.disable()
    stats = pstats.Stats(profile)
    here = "tests/bench/test_lifecycle_bench.py"
    seconds = stage_seconds(stats, {"outer": (here, "_outer"), "inner": (here, "_inner")})
    assert seconds["outer"] >= seconds["inner"] > 0.0
    with pytest.raises(LookupError, match="never_called"):
        stage_seconds(stats, {"outer": (here, "_outer"), "never_called": (here, "_absent")})


@pytest.mark.parametrize("stage", sorted(STAGES))
def test_every_stage_names_a_function_of_its_file(stage: str) -> None:
    # a renamed function would fail the benchmark only when it is run: caught here instead
    suffix, name = STAGES[stage]
    tree = ast.parse((ROOT / suffix).read_text(encoding="utf-8"))
    defined = {node.name for node in ast.walk(tree) if isinstance(node, ast.FunctionDef)}
    assert name in defined
