"""The roller-rig form of the SPEC's mission: valid documents and absurd ones (no physics)."""

from __future__ import annotations

import copy
import json
from pathlib import Path
from typing import Any

import pytest
from pydantic import ValidationError

from app.simulate_cli import SpecFileError, read_spec
from app.spec import field_path, parse_spec, problem_loc
from tests.app.conftest import Api, quick_spec

RIG: dict[str, Any] = {
    "roller_radius_m": 0.7,
    "speed_kmh": 100.0,
    "friction": 0.3,
    "conditions": [
        {"left_load_n": 52e3, "right_load_n": 52e3, "share": 0.5},
        {
            "left_load_n": 45e3,
            "right_load_n": 60e3,
            "lateral_force_n": -9e3,
            "yaw_angle_rad": -1e-3,
            "share": 0.5,
        },
    ],
}


def _rig_spec(**rig_changes: Any) -> dict[str, Any]:
    rig = copy.deepcopy(RIG)
    rig.update(rig_changes)
    return {"spec_version": 1, "mission": {"rig": rig}}


def _condition(**changes: Any) -> dict[str, Any]:
    return _rig_spec(
        conditions=[{"left_load_n": 52e3, "right_load_n": 52e3, "share": 1.0, **changes}]
    )


def _problems(document: dict[str, Any]) -> list[tuple[str, str]]:
    with pytest.raises(ValidationError) as raised:
        parse_spec(document)
    return [(field_path(problem_loc(e)), e["msg"]) for e in raised.value.errors()]


def test_a_rig_document_is_valid_and_keeps_its_values() -> None:
    spec = parse_spec(_rig_spec())
    assert spec.mission.track is None and spec.mission.rig is not None
    assert [c.share for c in spec.mission.rig.conditions] == [0.5, 0.5]
    dumped = spec.model_dump(mode="json")
    # the dump names only the form given (a track SPEC's dump is unchanged by the rig form)
    assert "track" not in dumped["mission"]
    assert dumped["mission"]["rig"]["conditions"][1]["yaw_angle_rad"] == -1e-3
    assert parse_spec(dumped) == spec


def test_a_track_document_dumps_as_before() -> None:
    dumped = parse_spec(quick_spec()).model_dump(mode="json")
    assert "rig" not in dumped["mission"]
    assert set(dumped["mission"]) == {"track", "both_directions", "irregularities"}


def test_distances_instead_of_shares_are_valid() -> None:
    spec = parse_spec(
        _rig_spec(
            conditions=[
                {"left_load_n": 52e3, "right_load_n": 52e3, "distance_km": 3.0},
                {"left_load_n": 52e3, "right_load_n": 52e3, "distance_km": 1.0},
            ]
        )
    )
    assert spec.mission.rig is not None
    assert [c.distance_km for c in spec.mission.rig.conditions] == [3.0, 1.0]


@pytest.mark.parametrize(
    ("document", "field", "words"),
    [
        (_condition(left_load_n=-5e4), "mission.rig.conditions.0.left_load_n", "greater than 0"),
        (_condition(right_load_n=52.0), "mission.rig.conditions.0.right_load_n", "kilonewtons"),
        (_condition(left_load_n=5e5), "mission.rig.conditions.0.left_load_n", "250 kN"),
        (_condition(yaw_angle_rad=0.05), "mission.rig.conditions.0.yaw_angle_rad", "0.02 rad"),
        (_condition(yaw_angle_rad=-2.0), "mission.rig.conditions.0.yaw_angle_rad", "degrees"),
        (_condition(lateral_force_n=2e5), "mission.rig.conditions.0.lateral_force_n", "Nadal"),
        (_condition(distance_km=1.0), "mission.rig.conditions.0", "exactly one of share"),
        (_condition(share=None), "mission.rig.conditions.0", "exactly one of share"),
        (_condition(share=0.0), "mission.rig.conditions.0.share", "greater than 0"),
        (_condition(share=0.9), "mission.rig.conditions", "sum to 0.9"),
        (_rig_spec(roller_radius_m=700.0), "mission.rig.roller_radius_m", "millimetres"),
        (_rig_spec(roller_radius_m=0.0235), "mission.rig.roller_radius_m", "full-scale"),
        (_rig_spec(speed_kmh=0.0), "mission.rig.speed_kmh", "greater than 0"),
        (_rig_spec(friction=1.5), "mission.rig.friction", "less than or equal to 1"),
        (_rig_spec(conditions=[]), "mission.rig.conditions", "at least 1"),
        (_rig_spec(average_distance_m=-1.0), "mission.rig.average_distance_m", "greater than 0"),
        (
            _rig_spec(
                conditions=[
                    {"left_load_n": 52e3, "right_load_n": 52e3, "share": 0.5},
                    {"left_load_n": 52e3, "right_load_n": 52e3, "distance_km": 5.0},
                ]
            ),
            "mission.rig.conditions",
            "every condition a share",
        ),
        (
            _rig_spec(
                cycle_length_km=5.0,
                conditions=[{"left_load_n": 52e3, "right_load_n": 52e3, "distance_km": 5.0}],
            ),
            "mission.rig.cycle_length_km",
            "omit it",
        ),
        ({"mission": {}}, "mission", "exactly one of 'track' and 'rig'"),
        (
            {"mission": {"rig": RIG, "track": quick_spec()["mission"]["track"]}},
            "mission",
            "exactly one of 'track' and 'rig'",
        ),
        (
            {"mission": {"rig": RIG, "both_directions": True}},
            "mission.both_directions",
            "mirrored",
        ),
        (
            {"mission": {"rig": RIG, "irregularities": "low"}},
            "mission.irregularities",
            "a rig has none",
        ),
        (
            {
                "mission": {
                    "rig": RIG,
                    "rail_geometries": [{"gauge_mm": 1437.0, "rail_inclination": 0.025}],
                }
            },
            "mission.rail_geometries",
            "rail_geometries apply to a track",
        ),
        ({"mission": {"rig": {**RIG, "surprise": 1}}}, "mission.rig.surprise", "not permitted"),
    ],
)
def test_absurd_rig_documents_name_the_field(
    document: dict[str, Any], field: str, words: str
) -> None:
    problems = _problems(document)
    assert any(where == field and words in message for where, message in problems), problems


def test_the_cli_names_the_file_and_the_field(tmp_path: Path) -> None:
    path = tmp_path / "rig.json"
    path.write_text(json.dumps(_condition(yaw_angle_rad=0.2)), encoding="utf-8")
    with pytest.raises(SpecFileError) as raised:
        read_spec(path)
    message = str(raised.value)
    assert str(path) in message and "mission.rig.conditions.0.yaw_angle_rad" in message


def test_the_rig_example_parses_and_states_its_assumptions() -> None:
    path = Path(__file__).resolve().parents[2] / "examples" / "roller_rig_validation.json"
    spec = parse_spec(json.loads(path.read_text(encoding="utf-8")))
    rig = spec.mission.rig
    assert rig is not None
    # the paper's test ran to 10,500 km (Braghin et al. 2006 sec. 5.1)
    assert spec.stop.max_mileage_km == 10_500.0
    assert spec.name is not None and "ASSUMED" in spec.name
    assert rig.name is not None and "ASSUMED" in rig.name
    assert all(c.name for c in rig.conditions)


def test_the_service_accepts_a_rig_spec(api: Api) -> None:
    response = api.client.post("/api/v1/simulations", json=_rig_spec(), headers=api.headers())
    assert response.status_code == 202, response.text


def test_a_rig_has_independent_pairs_in_either_spec_version() -> None:
    # version 2 makes "mirrored" the default of a track mission only: a rig has no curves
    for version in (1, 2):
        spec = parse_spec({**_rig_spec(), "spec_version": version})
        assert spec.mission.direction_pairs == "independent"
        assert "direction_pairs" not in spec.model_dump(mode="json")["mission"]
