"""The lifecycle benchmark's whole-life figures, read from the validation report's results."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from bench.lifecycle import TARGET_WHOLE_LIFE_S, whole_lives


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
