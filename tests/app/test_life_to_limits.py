"""The study table's life to each limit, read from stored history rows."""

from __future__ import annotations

from typing import Any

import pytest

from app.schemas import StudyVariantPublic
from app.services.simulations import life_to_limits, study_spread

STOP = {"sd_min_mm": 22.0, "qr_min_mm": 6.5, "sh_max_mm": 36.0}


def _row(sd: float, z_left: float, z_right: float) -> dict[str, Any]:
    return {
        "wheels": [
            {"wheel": "ws1-left", "sd_mm": sd, "sh_mm": 28.0, "qr_mm": 10.0, "datum_z_mm": z_left},
            {
                "wheel": "ws1-right",
                "sd_mm": 32.0,
                "sh_mm": 28.0,
                "qr_mm": 10.0,
                "datum_z_mm": z_right,
            },
        ]
    }


def test_the_table_interpolates_the_crossing_as_the_run_summary_does() -> None:
    # Sd 30 mm at 100 km, 21 mm at 200 km: 22 mm is crossed at 100 + (8 / 9) 100 km (the old
    # table gave 200 km, the first row past the limit); the right wheel never reaches it
    rows = [_row(30.0, 0.0, 0.0), _row(21.0, 0.0, 0.0)]
    life = life_to_limits({"stop": STOP}, rows, [100.0, 200.0])
    assert life == {"sd_min": pytest.approx(100.0 + 800.0 / 9.0), "qr_min": None, "sh_max": None}


def test_the_first_stretch_starts_from_the_new_wheel() -> None:
    # one row only, already past the limit: the crossing lies between the new S1002 wheel at
    # 0 km (Sd 32.5 mm, EN 13715 nominal) and 21 mm at 115 km: 115 * (32.5 - 22) / 11.5 = 105
    life = life_to_limits({"stop": STOP}, [_row(21.0, 0.0, 0.0)], [115.0])
    assert life["sd_min"] == pytest.approx(105.0, rel=1e-6)


def test_rows_the_table_cannot_read_and_an_unmeasurable_new_wheel_give_no_limit() -> None:
    # a row without wheels, a wheel without its name, and a SPEC whose new wheel cannot be
    # measured (here two points; the job failed on it): no error, the table of a study loads
    assert life_to_limits({"stop": STOP}, [{}, {"wheels": None}, {"wheels": [{}]}], [1, 2, 3]) == {
        "sd_min": None,
        "qr_min": None,
        "sh_max": None,
    }
    flat = {"stop": STOP, "profiles": {"wheel": {"points": [[-60.0, 0.0], [60.0, 0.0]]}}}
    life = life_to_limits(flat, [_row(30.0, 0.0, 0.0), _row(21.0, 0.0, 0.0)], [100.0, 200.0])
    assert life["sd_min"] == pytest.approx(100.0 + 800.0 / 9.0)  # from the rows alone


def test_the_diameter_difference_is_listed_only_when_the_spec_sets_it() -> None:
    # diameters at the datum differ by 2 |z_left - z_right|: 0 mm new, 0.4 mm at 100 km,
    # 1.2 mm at 200 km; a 1 mm limit is crossed at 100 + (0.6 / 0.8) 100 = 175 km
    rows = [_row(30.0, -0.1, -0.3), _row(30.0, -0.2, -0.8)]
    mileages = [100.0, 200.0]
    plain = life_to_limits({"stop": STOP}, rows, mileages)
    assert plain == {"sd_min": None, "qr_min": None, "sh_max": None}
    ruled = life_to_limits({"stop": {**STOP, "diameter_difference_max_mm": 1.0}}, rows, mileages)
    assert ruled["diameter_difference"] == pytest.approx(175.0)
    # a row stored before the datum was recorded never counts
    old = [{"wheels": [{k: v for k, v in w.items() if k != "datum_z_mm"} for w in r["wheels"]]}
           for r in rows]  # fmt: skip
    assert life_to_limits({"stop": {"diameter_difference_max_mm": 1.0}}, old, mileages) == {
        "sd_min": None,
        "qr_min": None,
        "sh_max": None,
        "diameter_difference": None,
    }


def test_a_job_without_records_has_no_life_to_any_limit() -> None:
    assert life_to_limits({"stop": STOP}, [], []) == {
        "sd_min": None,
        "qr_min": None,
        "sh_max": None,
    }


def test_study_spread_groups_by_variant_and_counts_finished_runs_only() -> None:
    def job(variant: dict[str, Any], status: str, km: float, sh: float | None) -> Any:
        return StudyVariantPublic(
            simulation_id=f"sim-{status}-{variant.get('seed')}",
            variant=variant,
            status=status,
            finish_reason=None,
            mileage_km=km,
            life_km={"sd_min": None, "sh_max": sh},
        )

    jobs = [
        job({"seed": 1}, "succeeded", 250_000.0, 250_000.0),
        job({"seed": 2}, "succeeded", 270_000.0, 270_000.0),
        job({"seed": 3}, "succeeded", 500_000.0, None),  # capped: life beyond 500,000 km
        job({"x": 2.7, "seed": 1}, "succeeded", 200_000.0, 200_000.0),
        job({"x": 2.7, "seed": 2}, "running", 100_000.0, None),  # not counted yet
        job({"x": 2.7, "seed": 3}, "failed", 150_000.0, None),  # not counted, but listed
    ]
    base, variant = study_spread(jobs, [1, 2, 3, 1, 2, 3])
    assert (base.variant, base.seeds, base.finished, base.not_counted) == ({}, [1, 2, 3], 3, [])
    sh = base.life_km["sh_max"]
    assert (sh.runs, sh.reached, sh.min_km, sh.median_km, sh.max_km) == (
        3,
        2,
        250_000.0,
        270_000.0,
        None,
    )
    assert base.life_km["sd_min"].reached == 0 and base.life_km["sd_min"].min_km is None
    assert (variant.variant, variant.finished) == ({"x": 2.7}, 1)
    assert [(r.seed, r.status, r.simulation_id) for r in variant.not_counted] == [
        (2, "running", "sim-running-2"),
        (3, "failed", "sim-failed-3"),
    ]
    assert variant.life_km["sh_max"].median_km == 200_000.0
