"""The validation report's wheelset and mass tables, from synthetic run records."""

from __future__ import annotations

from typing import Any

import pytest

from bench.validation import (
    Case,
    Run,
    diameter_differences_mm,
    mass_interval_table,
    wheelset_table,
)


def _record(km: float, z_left: float, z_right: float, mild_g: float, severe_g: float) -> Any:
    def wheel(name: str, z: float) -> dict[str, Any]:
        return {
            "wheel": name,
            "datum_z_mm": z,
            "mass_g": {"mild": mild_g, "intermediate": 0.0, "severe": severe_g},
        }

    wheels = [wheel("ws1-left", z_left), wheel("ws1-right", z_right)]
    return {"iteration": round(km), "mileage_km": km, "wheels": wheels}


def _run(records: list[dict[str, Any]]) -> Run:
    return Run(Case("c", "a case", {}), records, {"stop_reason": "max_mileage"}, {})


def test_the_diameter_difference_is_signed_left_minus_right() -> None:
    # z is the radius less the nominal rolling radius: a left wheel 0.1 mm lower in z is
    # 0.2 mm smaller in diameter (docs/lifecycle.md, bench.asymmetry)
    assert diameter_differences_mm(_record(1.0, -0.3, -0.2, 0.0, 0.0)) == {
        "ws1": pytest.approx(-0.2)
    }


def test_the_wheelset_table_gives_rates_marks_and_first_crossings() -> None:
    # 60 updates of 1,000 km; the left wheel sinks 0.01 mm per update past the right
    records = [_record(1000.0 * k, -0.01 * k, 0.0, 1.0, 0.0) for k in range(1, 61)]
    lines, figures = wheelset_table([_run(records)])
    numbers = figures["c"]
    assert numbers["km_per_update_first_10"] == pytest.approx(1000.0)
    assert numbers["km_per_update_last_50"] == pytest.approx(1000.0)
    at = numbers["largest_diameter_difference_at_km_mm"]
    assert at["20000"] == pytest.approx(0.4)  # 2 x 0.01 x 20
    assert at["40000"] == pytest.approx(0.8)
    assert at["80000"] is None  # beyond the run
    first = numbers["first_diameter_difference_km"]
    assert first["0.5"] == {"km": 25000.0, "wheelset": "ws1", "sign": -1.0}
    assert first["1"]["km"] == 50000.0
    assert first["2"] is None
    assert "25,000 km (ws1, −)" in lines[-2]


def test_the_mass_table_sums_whole_intervals_by_regime() -> None:
    # an update every 12,500 km to 80,000 km: three whole 25,000 km intervals
    records = [_record(12500.0 * k, 0.0, 0.0, 500.0, 100.0) for k in range(1, 7)]
    records.append(_record(80000.0, 0.0, 0.0, 500.0, 100.0))
    lines, figures = mass_interval_table([_run(records)])
    # two updates per interval, two wheels each of 500 g mild and 100 g severe: one wheel
    # (their mean, as the paper's Fig. 13 gives one wheel's) 1000 g mild and 200 g severe
    assert figures["c"] == [pytest.approx([1000.0, 0.0, 200.0])] * 3
    assert "1200 (1000 / 0 / 200)" in lines[-2]
    assert mass_interval_table([_run(records[:5])]) == ([], {})  # 62,500 km: too short


def test_a_run_continues_only_on_the_code_that_began_it(
    tmp_path: Any, monkeypatch: pytest.MonkeyPatch
) -> None:
    # a report once mixed a rig run begun by one version of the profile update with updates
    # of another (166 updates where a straight run took 154); the kernels' digest did not see
    # the change, which was to the loop
    import app.simulate_cli
    import bench.validation

    calls: list[bool] = []
    monkeypatch.setattr(
        app.simulate_cli, "simulate", lambda *_args, resume, **_: calls.append(resume)
    )
    case = Case("c", "a case", {"mission": {"track": {"builtin": "direttissima"}}})
    code = {"digest": "aaaa"}
    monkeypatch.setattr(bench.validation, "core_sources_digest", lambda: code["digest"])
    for digest in ("aaaa", "aaaa", "bbbb", "bbbb"):
        code["digest"] = digest
        bench.validation.run_case(case, tmp_path, threads=1)
    bench.validation.run_case(case, tmp_path, threads=1, resume_other_code=True)
    code["digest"] = "cccc"
    bench.validation.run_case(case, tmp_path, threads=1, resume_other_code=True)
    bench.validation.run_case(case, tmp_path, threads=1)  # "mixed" names no code
    assert calls == [False, True, False, True, True, True, False]
    assert (tmp_path / "c" / "core_sources_digest.txt").read_text().strip() == "cccc"


def test_the_core_digest_sees_a_change_to_the_loop(tmp_path: Any) -> None:
    from bench.validation import core_sources_digest

    (tmp_path / "lifecycle").mkdir()
    (tmp_path / "lifecycle" / "update.py").write_text("a = 1\n")
    before = core_sources_digest(tmp_path)
    (tmp_path / "lifecycle" / "update.py").write_text("a = 2\n")
    assert core_sources_digest(tmp_path) != before
