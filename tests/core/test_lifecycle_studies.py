"""Design studies: expansion of variations and the comparison table (wiring)."""

from __future__ import annotations

import pytest

from profcon_core.lifecycle.studies import (
    LifeSpread,
    StudyError,
    comparison_table,
    life_spread,
    set_field,
    variants,
)

BASE = {
    "vehicle": {"preset": "etr500-like", "parameters": {"bogie_wheelbase_m": 3.0}},
    "track": {"sections": [{"radius_m": 2900.0}, {"radius_m": 3000.0}]},
}


def test_variants_change_one_field_each_and_leave_the_base_alone() -> None:
    study = variants(
        BASE,
        {"vehicle.parameters.bogie_wheelbase_m": [2.7], "track.sections.1.radius_m": [4000.0]},
    )
    assert [v.label for v in study] == [
        "base",
        "vehicle.parameters.bogie_wheelbase_m=2.7",
        "track.sections.1.radius_m=4000.0",
    ]
    assert study[1].document["vehicle"]["parameters"]["bogie_wheelbase_m"] == 2.7
    assert study[1].document["track"] == BASE["track"]
    assert study[2].document["track"]["sections"][1]["radius_m"] == 4000.0
    assert BASE["vehicle"]["parameters"]["bogie_wheelbase_m"] == 3.0  # type: ignore[index]


@pytest.mark.parametrize(
    "path", ["vehicle.parameters.wheelbase_typo", "track.sections.5.radius_m", "vehicle..x", ""]
)
def test_a_path_that_names_no_field_is_an_error(path: str) -> None:
    with pytest.raises(StudyError):
        set_field(BASE, path, 1.0)


def test_comparison_table_gives_differences_to_the_base() -> None:
    rows = comparison_table(
        ["base", "wheelbase 2.7 m"],
        [{"sd_min": 310_000.0, "qr_min": None}, {"sd_min": 330_000.0, "qr_min": None}],
    )
    assert rows[1]["delta_sd_min_km"] == 20_000.0
    assert rows[1]["delta_qr_min_km"] is None


def _schema(document: dict[str, object]) -> None:
    """A stand-in schema: ``update`` may hold ``scheme`` (euler or heun) and nothing else."""
    update = document.get("update", {})
    assert isinstance(update, dict)
    if set(update) - {"scheme"}:
        raise ValueError(f"update: unknown fields {sorted(set(update) - {'scheme'})}")
    if update.get("scheme", "euler") not in ("euler", "heun"):
        raise ValueError("update.scheme: must be euler or heun")


def test_with_a_schema_a_field_left_out_at_its_default_can_be_varied() -> None:
    # SPEC documents leave choices at their defaults out (e.g. update.scheme): without a schema
    # the path names no field; with one, the field is added and the schema judges the result
    with pytest.raises(StudyError, match="does not exist"):
        set_field(BASE, "update.scheme", "heun")
    study = variants(BASE, {"update.scheme": ["heun"]}, include_base=False, validate=_schema)
    assert study[0].document["update"] == {"scheme": "heun"}
    assert "update" not in BASE


@pytest.mark.parametrize(("path", "value"), [("update.shceme", "heun"), ("update.scheme", "rk4")])
def test_the_schema_refuses_a_misspelt_field_or_a_bad_value(path: str, value: str) -> None:
    with pytest.raises(StudyError, match=f"{path} = '{value}' gives an invalid document"):
        set_field(BASE, path, value, validate=_schema)


def test_life_spread_of_runs_that_all_reached_the_limit() -> None:
    spread = life_spread([(300.0, 300.0), (100.0, 100.0), (200.0, 200.0)])
    assert spread == LifeSpread(3, 3, 100.0, 200.0, 300.0)
    # an even count: the mean of the two middle lives
    assert life_spread([(km, km) for km in (400.0, 100.0, 300.0, 200.0)]).median_km == 250.0


def test_life_spread_keeps_only_what_censored_runs_cannot_change() -> None:
    # a run capped at 500 km without reaching the limit has a life somewhere above 500 km:
    # the two exact lives below it stay the smallest, the largest is unknown
    assert life_spread([(100.0, 100.0), (200.0, 200.0), (None, 500.0)]) == LifeSpread(
        3, 2, 100.0, 200.0, None
    )
    # capped at 50 km, its life may be anything above 50 km: below 100, between, or above
    # 200 km, so neither the shortest life nor the median is known
    assert life_spread([(None, 50.0), (100.0, 100.0), (200.0, 200.0)]) == LifeSpread(
        3, 2, None, None, None
    )
    # most runs censored: the shortest life is known, the median is not
    assert life_spread([(None, 500.0), (None, 600.0), (100.0, 100.0)]) == LifeSpread(
        3, 1, 100.0, None, None
    )
    assert life_spread([]) == LifeSpread(0, 0, None, None, None)
