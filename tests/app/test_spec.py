"""SimulationSpec validators, versions 2 and 1 (Hypothesis on a fixed profile; no physics)."""

from __future__ import annotations

import json
import math
from typing import Any

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from pydantic import ValidationError

from app.spec import (
    SimulationSpec,
    field_path,
    parse_spec,
    problem_loc,
    problem_message,
    version_1_document,
)
from tests.app.conftest import quick_spec

finite = st.floats(allow_nan=False, allow_infinity=False)


def _fields(error: ValidationError) -> list[str]:
    return [field_path(e["loc"]) for e in error.errors()]


def test_defaults_are_the_papers() -> None:
    spec = parse_spec(quick_spec())
    # Braghin et al. 2006 section 4.4 (0.1 mm update threshold); EN 15313 limits as given in
    # METHOD.md section 7 (Sd 22 mm, qR 6.5 mm, Sh 36 mm); Table 2 wear regimes.
    assert spec.update.threshold_mm == 0.1
    assert (spec.stop.sd_min_mm, spec.stop.qr_min_mm, spec.stop.sh_max_mm) == (22.0, 6.5, 36.0)
    assert [r.name for r in spec.wear_law.regimes] == ["mild", "intermediate", "severe"]
    assert [r.lower_n_per_mm2 for r in spec.wear_law.regimes] == [0.0, 10.4, 77.2]


def test_every_field_states_a_description() -> None:
    schema = SimulationSpec.model_json_schema()
    missing = []
    for name, definition in schema["$defs"].items():
        for field, prop in definition.get("properties", {}).items():
            if "description" not in prop:
                missing.append(f"{name}.{field}")
    assert missing == []


@given(
    value=st.sampled_from([math.nan, math.inf, -math.inf]),
    field=st.sampled_from(["length_m", "speed_kmh", "cant_mm", "radius_m", "occurrence"]),
)
@settings(max_examples=25, derandomize=True)
def test_nan_and_inf_are_rejected_naming_the_field(value: float, field: str) -> None:
    spec = quick_spec()
    spec["mission"]["track"]["sections"][0][field] = value
    with pytest.raises(ValidationError) as raised:
        parse_spec(spec)
    assert f"mission.track.sections.0.{field}" in _fields(raised.value)


@given(radius=st.floats(max_value=0.0, allow_nan=False, allow_infinity=False))
@settings(max_examples=25, derandomize=True)
def test_non_positive_curve_radius_is_rejected(radius: float) -> None:
    spec = quick_spec()
    spec["mission"]["track"]["sections"][0]["radius_m"] = radius
    with pytest.raises(ValidationError) as raised:
        parse_spec(spec)
    assert _fields(raised.value) == ["mission.track.sections.0.radius_m"]


@given(scale=st.floats(min_value=1e-4, max_value=1e-2))
@settings(max_examples=25, derandomize=True)
def test_profile_points_in_metres_are_rejected(scale: float) -> None:
    # a 120 mm wide profile given in metres spans 0.12, well below the 5 mm plausibility floor
    points = [[(-60.0 + 3.0 * i) * scale, 0.0] for i in range(41)]
    with pytest.raises(ValidationError) as raised:
        parse_spec(quick_spec(profiles={"wheel": {"points": points}}))
    assert _fields(raised.value) == ["profiles.wheel.points"]
    assert "millimetres" in str(raised.value)


@st.composite
def _runnable_curves(draw: st.DrawFn) -> tuple[float, float, float]:
    """A speed, radius and cant whose unbalanced acceleration a SPEC takes (at most 2.5 m/s²)."""
    speed = draw(st.floats(min_value=1.0, max_value=400.0))
    cant = draw(st.one_of(st.just(0.0), st.floats(min_value=1.0, max_value=200.0)))
    smallest = max(50.0, (speed / 3.6) ** 2 / (2.5 + 9.81 * cant / 1500) * (1 + 1e-9))
    return speed, draw(st.floats(min_value=smallest, max_value=1e5)), cant


@given(curve=_runnable_curves())
@settings(max_examples=50, derandomize=True)
def test_valid_sections_round_trip_through_json(curve: tuple[float, float, float]) -> None:
    speed, radius, cant = curve
    spec = quick_spec()
    spec["mission"]["track"]["sections"][0].update(speed_kmh=speed, radius_m=radius, cant_mm=cant)
    parsed = parse_spec(spec)
    again = SimulationSpec.model_validate(json.loads(parsed.model_dump_json()))
    assert again == parsed


@pytest.mark.parametrize(
    ("speed", "radius", "cant", "refused"),
    [
        (400.0, 1500.0, 100.0, True),  # 7.58 m/s², 1,160 mm of cant deficiency (a review's case)
        (250.0, 2900.0, 0.0, False),  # Table 3's sharpest curve with no cant: 1.66 m/s²
        (300.0, 1500.0, 150.0, True),  # 3.65 m/s²
        (200.0, 1000.0, 160.0, False),  # 2.04 m/s², a tilting train's 310 mm
    ],
)
def test_a_curve_run_past_any_lines_limit_is_refused_naming_the_speed(
    speed: float, radius: float, cant: float, refused: bool
) -> None:
    # unbalanced lateral acceleration v²/R − g h/1500 mm above 2.5 m/s² (about 380 mm of cant
    # deficiency; EN 13803: about 150 mm, tilting trains about 300 mm) ran silently before
    spec = quick_spec()
    spec["mission"]["track"]["sections"][0].update(speed_kmh=speed, radius_m=radius, cant_mm=cant)
    if not refused:
        parse_spec(spec)
        return
    with pytest.raises(ValidationError) as raised:
        parse_spec(spec)
    assert _fields(raised.value) == ["mission.track.sections.0.speed_kmh"]
    assert "m/s² unbalanced" in str(raised.value) and "cant deficiency" in str(raised.value)


@pytest.mark.parametrize(
    ("document", "field"),
    [
        ({"mission": {"track": {"sections": []}}}, "mission.track.sections"),
        (
            {
                "mission": {
                    "track": {
                        "sections": [
                            {"kind": "curve", "length_m": 10, "speed_kmh": 0, "radius_m": 500}
                        ]
                    }
                }
            },
            "mission.track.sections.0.speed_kmh",
        ),
        (
            {
                "mission": {
                    "track": {
                        "sections": [
                            {"kind": "tangent", "length_m": 10, "speed_kmh": 10, "radius_m": 500}
                        ]
                    }
                }
            },
            "mission.track.sections.0.radius_m",
        ),
        ({"mission": {"track": {"id": "trk_1"}}, "spec_version": 3}, "spec_version"),
        ({"mission": {"track": {"id": "trk_1"}}, "spec_version": True}, "spec_version"),
        ({"mission": {"track": {"id": "trk_1"}}, "surprise": 1}, "surprise"),
        (
            {"mission": {"track": {"id": "trk_1"}}, "profiles": {"gauge_mm": 1.435}},
            "profiles.gauge_mm",
        ),
        (
            {
                "mission": {
                    "track": {"id": "trk_1"},
                    "rail_geometries": [{"gauge_mm": 1.437, "rail_inclination": 0.025}],
                }
            },
            "mission.rail_geometries.0.gauge_mm",
        ),
        (
            {
                "mission": {
                    "track": {"id": "trk_1"},
                    "rail_geometries": [{"gauge_mm": 1437, "rail_inclination": 40}],
                }
            },
            "mission.rail_geometries.0.rail_inclination",
        ),
        (
            {"mission": {"track": {"id": "trk_1"}, "rail_geometries": []}},
            "mission.rail_geometries",
        ),
        (
            {
                "mission": {
                    "track": {"id": "trk_1"},
                    "rail_geometries": [
                        {"gauge_mm": 1437, "rail_inclination": 0.025, "occurrence": 1e-9}
                    ],
                }
            },
            "mission.rail_geometries.0.occurrence",
        ),
        (
            {
                "mission": {
                    "track": {"id": "trk_1"},
                    "rail_geometries": [
                        {"gauge_mm": 1437, "rail_inclination": 0.025, "occurrence": 1e300}
                    ],
                }
            },
            "mission.rail_geometries.0.occurrence",
        ),
        (
            {"mission": {"track": {"id": "trk_1"}, "rail_geometry_sampling": "all"}},
            "mission",
        ),
        # a tangent has no cant and no transitions: refused, not dropped
        (
            {
                "mission": {
                    "track": {
                        "sections": [
                            {"kind": "tangent", "length_m": 10, "speed_kmh": 10, "cant_mm": 150}
                        ]
                    }
                }
            },
            "mission.track.sections.0",
        ),
        # the dynamics records every round(output / step) steps
        ({"mission": {"track": {"id": "trk_1"}}, "numerics": {"output_step_s": 0.001}}, "numerics"),
        ({"mission": {"track": {"id": "trk_1"}}, "numerics": {"output_step_s": 0.003}}, "numerics"),
        # the law starts at x = 0 and its regimes go in increasing x
        (
            {
                "mission": {"track": {"id": "trk_1"}},
                "wear_law": {
                    "regimes": [
                        {"name": "a", "lower_n_per_mm2": 50, "slope": 1.0, "intercept": 0.0}
                    ]
                },
            },
            "wear_law.regimes",
        ),
        (
            {
                "mission": {"track": {"id": "trk_1"}},
                "wear_law": {
                    "regimes": [
                        {
                            "name": "a",
                            "lower_n_per_mm2": 0,
                            "upper_n_per_mm2": 10,
                            "slope": 1.0,
                            "intercept": 0.0,
                        },
                        {
                            "name": "b",
                            "lower_n_per_mm2": 10,
                            "upper_n_per_mm2": 5,
                            "slope": 1.0,
                            "intercept": 0.0,
                        },
                        {"name": "c", "lower_n_per_mm2": 5, "slope": 1.0, "intercept": 0.0},
                    ]
                },
            },
            "wear_law.regimes",
        ),
    ],
)
def test_absurd_documents_name_the_field(document: dict[str, Any], field: str) -> None:
    with pytest.raises(ValidationError) as raised:
        parse_spec(document)
    assert field in _fields(raised.value)


def test_the_diameter_rule_is_refused_with_averaged_wheels() -> None:
    # averaged wheels keep one profile per wheelset: the rule could never fire
    document = quick_spec()
    document["stop"] = {"diameter_difference_max_mm": 1.0}
    assert parse_spec(document).stop.diameter_difference_max_mm == 1.0
    document["update"] = {"average_symmetric_wheels": True}
    with pytest.raises(ValidationError, match="average_symmetric_wheels"):
        parse_spec(document)


# ------------------------------------------------------------------ SPEC versions 2 and 1
def _paired_track(version: int | None, **mission: Any) -> dict[str, Any]:
    document = quick_spec()
    document.pop("spec_version", None)
    if version is not None:
        document["spec_version"] = version
    document["mission"] = {**document["mission"], "both_directions": True, **mission}
    return document


def test_a_track_mission_defaults_to_mirrored_pairs_in_version_2_only() -> None:
    # version 2 changes one default (docs/spec.md); a document without a version is 2
    for version, pairs in ((2, "mirrored"), (None, "mirrored"), (1, "independent")):
        spec = parse_spec(_paired_track(version))
        assert spec.mission.direction_pairs == pairs, version
        assert spec.spec_version == (version or 2)
    # version 1 dumps as it always did (the stored jobs' SPECs compare equal on resume)
    assert "direction_pairs" not in parse_spec(_paired_track(1)).model_dump()["mission"]


def test_a_version_2_dump_reads_back_to_the_same_choice() -> None:
    # left out at "independent", a version-2 dump would read back as "mirrored": it is written
    for pairs in ("mirrored", "independent"):
        spec = parse_spec(_paired_track(2, direction_pairs=pairs))
        dumped = json.loads(spec.model_dump_json())
        assert dumped["mission"]["direction_pairs"] == pairs
        assert parse_spec(dumped) == spec


def test_version_1_document_runs_as_the_version_2_one() -> None:
    v2 = _paired_track(2)
    v1 = version_1_document(v2)
    assert v1["spec_version"] == 1 and v1["mission"]["direction_pairs"] == "mirrored"
    assert "direction_pairs" not in v2["mission"]  # a copy: the argument is left alone
    one, two = parse_spec(v1).model_dump(), parse_spec(v2).model_dump()
    assert one.pop("spec_version") == 1 and two.pop("spec_version") == 2
    assert one == two  # what the core runs
    legacy = _paired_track(1)
    assert version_1_document(legacy) == legacy


def test_the_schema_gives_the_pairs_default_by_version() -> None:
    # an OpenAPI client that fills in schema defaults must not write version 1's default
    # into a version-2 document
    mission = SimulationSpec.model_json_schema()["$defs"]["Mission"]["properties"]
    assert "default" not in mission["direction_pairs"]
    assert mission["direction_pairs"]["x-default-by-spec-version"] == {
        "1": "independent",
        "2": "mirrored",
    }


def test_a_bare_value_for_a_reference_is_named_by_its_field_and_told_the_objects_it_takes() -> None:
    with pytest.raises(ValidationError) as raised:
        parse_spec({"vehicle": "etr500-like", "mission": {"track": {"builtin": "direttissima"}}})
    (problem,) = raised.value.errors()
    assert field_path(problem["loc"]) == "vehicle"
    assert '{"preset": "etr500-like"}' in problem_message(problem)


def test_a_validator_message_is_given_without_pydantics_prefix() -> None:
    with pytest.raises(ValidationError) as raised:
        parse_spec({"mission": {"track": {"id": "t"}}, "numerics": {"output_step_s": 0.003}})
    (problem,) = raised.value.errors()
    assert problem_message(problem).startswith("0.003 s must be a whole multiple")
    assert field_path(problem_loc(problem)) == "numerics.output_step_s"


def test_a_tangent_may_say_cant_0_and_a_direction() -> None:
    section = {
        "kind": "tangent",
        "length_m": 10,
        "speed_kmh": 10,
        "cant_mm": 0,
        "direction": "right",
    }
    parse_spec({"mission": {"track": {"sections": [section]}}})


def test_the_schema_asks_for_as_many_profile_points_as_the_core() -> None:
    from app.spec import MIN_POINTS
    from profcon_core.profiles import _model

    assert MIN_POINTS == _model.MIN_POINTS


def test_an_unknown_vehicle_parameter_is_told_the_closest_name() -> None:
    with pytest.raises(ValidationError) as raised:
        parse_spec(
            {
                "vehicle": {"overrides": {"bogie_semi_wheelbase": 1.5}},
                "mission": {"track": {"builtin": "direttissima"}},
            }
        )
    assert "did you mean 'bogie_semi_wheelbase_m'?" in raised.value.errors()[0]["msg"]


def test_the_schema_and_the_core_bound_the_axle_load_alike() -> None:
    from app.spec import MAX_AXLE_LOAD_KN
    from profcon_core.lifecycle import runner

    assert MAX_AXLE_LOAD_KN == runner.MAX_AXLE_LOAD_KN


def test_the_built_in_track_is_named_in_any_case() -> None:
    # as the built-in profiles ("S1002" or "s1002"); an unknown name is still refused
    spec = parse_spec({"mission": {"track": {"builtin": "Direttissima"}}})
    assert spec.model_dump(mode="json")["mission"]["track"]["builtin"] == "direttissima"
    with pytest.raises(ValidationError) as raised:
        parse_spec({"mission": {"track": {"builtin": "Roma-Firenze"}}})
    assert "direttissima" in raised.value.errors()[0]["msg"]
