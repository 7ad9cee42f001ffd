"""The SPEC-driven life-cycle runner with the real physics, on a small, cheap case.

Orchestration is tested for wiring and invariants (pvlib's practice), not for values: state
round trips through JSON, resume bit-for-bit, wear only removes material, records carry what
the service stores, and a bad SPEC is a clear error.
"""

from __future__ import annotations

import copy
import json
from typing import Any

import numpy as np
import pytest

from app.spec import parse_spec
from profcon_core.lifecycle import LifecycleDivergence, LifecycleState, runner

SMALL = {
    "name": "runner test: one short curve",
    "mission": {
        "track": {
            "sections": [
                {
                    "kind": "curve",
                    "length_m": 150.0,
                    "radius_m": 1200.0,
                    "cant_mm": 80.0,
                    "transition_length_m": 50.0,
                    "speed_kmh": 120.0,
                }
            ]
        },
        "both_directions": True,
    },
    "stop": {"max_iterations": 4},
    # coarse numerics: this test checks wiring, the physics is tested elsewhere
    "numerics": {"output_step_s": 0.05, "table_step_mm": 0.1, "fastsim_cells": 8},
    "seed": 7,
}


def _spec(**changes: Any) -> dict[str, Any]:
    document = copy.deepcopy(SMALL)
    document.update(changes)
    return parse_spec(document).model_dump(mode="json")


def _advance(state: dict[str, Any], count: int) -> tuple[dict[str, Any], list[dict[str, Any]]]:
    records = []
    for _ in range(count):
        state, record = runner.step(json.loads(json.dumps(state)))
        records.append(record)
    return state, records


@pytest.fixture(scope="module")
def two_steps() -> tuple[dict[str, Any], dict[str, Any], list[dict[str, Any]]]:
    start = runner.initial_state(_spec())
    after, records = _advance(start, 2)
    return start, after, records


def test_records_carry_what_the_service_stores(two_steps: Any) -> None:
    _, _, records = two_steps
    first = records[0]
    assert first["iteration"] == 1 and first["n"] >= 1 and first["mileage_km"] > 0.0
    names = {w["wheel"] for w in first["wheels"]}
    assert names == {f"ws{i}-{side}" for i in range(1, 5) for side in ("left", "right")}
    for wheel in first["wheels"]:
        for key in ("sd_mm", "sh_mm", "qr_mm", "conicity", "max_depth_mm"):
            assert np.isfinite(wheel[key])
        assert set(wheel["mass_g"]) == {"mild", "intermediate", "severe"}
    snapshot = first["snapshot"]["ws1-left"]
    assert len(snapshot["points"]) == len(snapshot["wear_mm"])
    # METHOD.md §6: the deepest wear of the iteration is at most the threshold (0.1 mm);
    # the smoothing can only lower the peak
    assert max(w["max_depth_mm"] for w in first["wheels"]) <= 0.1 + 1e-12


def test_the_datum_ordinate_falls_by_the_wear_at_the_datum(two_steps: Any) -> None:
    # EN 15313 measures the wheel diameter at the tread datum (y = 0, 70 mm from the back
    # face): a profile lowered by 0.5 mm everywhere has its datum 0.5 mm lower, and one worn
    # 0.3 mm deep along its normal is 0.3 mm lower there, up to the 1/cos of the tread slope
    # (S1002 is about 1:40 at the datum: 1/cos - 1 = 3e-4)
    start, _, records = two_steps
    sim = runner.simulation(start["spec"])
    new = LifecycleState.from_dict(start["loop"]).wheels[0]
    z_new = sim.measure(new).datum_z_mm
    assert abs(z_new) < 1e-9  # S1002 passes through the datum point (0, 0) (EN 13715)
    lowered = new.points_mm - np.array([0.0, 0.5])
    shifted = sim.measure(type(new)(new.name, lowered, new.cumulative_depth_mm)).datum_z_mm
    assert shifted == pytest.approx(z_new - 0.5, abs=1e-9)
    # 0.3 mm worn off along the normal over the tread (the update's own smoothing included)
    tread = np.where(np.abs(new.points_mm[:, 0]) < 25.0, 0.3, 0.0)
    points, removed = sim.updater(new.points_mm, tread)
    # the update keeps the deposit's area: the undershoots of the box's edges, clipped at 0,
    # are paid for by the whole box, 2.3e-4 of its 50 mm at 0.3 mm (seen): rel 5e-4
    assert removed[np.argmin(np.abs(new.points_mm[:, 0]))] == pytest.approx(0.3, rel=5e-4)
    worn = sim.measure(type(new)(new.name, points, removed)).datum_z_mm
    assert worn == pytest.approx(z_new - 0.3, rel=1e-3)
    assert all(row["datum_z_mm"] <= z_new for row in records[-1]["wheels"])


def test_wear_only_removes_material(two_steps: Any) -> None:
    start, after, _ = two_steps
    new = LifecycleState.from_dict(start["loop"])
    worn = LifecycleState.from_dict(after["loop"])
    for a, b in zip(new.wheels, worn.wheels, strict=True):
        assert np.all(b.cumulative_depth_mm >= 0.0)
        # the worn surface lies inside the new one: at every new point, z of the worn profile
        # (interpolated at the same y) is not above the new one by more than round-off
        z_worn = np.interp(a.points_mm[:, 0], b.points_mm[:, 0], b.points_mm[:, 1])
        tread = np.abs(a.points_mm[:, 0]) < 30.0
        assert np.all(z_worn[tread] <= a.points_mm[tread, 1] + 1e-9)


def test_resume_from_a_stored_state_repeats_bit_for_bit(two_steps: Any) -> None:
    # issue 6: a job checkpointed after every iteration resumes exactly (here 2 + 1 == 3)
    start, after, _ = two_steps
    straight, _ = _advance(start, 3)
    resumed, _ = _advance(json.loads(json.dumps(after)), 1)
    assert LifecycleState.from_dict(resumed["loop"]).equals(
        LifecycleState.from_dict(straight["loop"])
    )


def test_threads_do_not_change_the_result(two_steps: Any) -> None:
    # the cases run in threads are summed in the mission's order: the same bits as one thread
    start, after, records = two_steps
    threaded, threaded_record = runner.step(json.loads(json.dumps(start)), threads=2)
    serial = LifecycleState.from_dict(_advance(start, 1)[0]["loop"])
    assert LifecycleState.from_dict(threaded["loop"]).equals(serial)
    assert threaded_record["n"] == records[0]["n"]


def test_runs_to_its_stop_rule() -> None:
    state = runner.initial_state(_spec(stop={"max_iterations": 1}))
    assert runner.finished(state) is None
    state, record = runner.step(state)
    assert runner.finished(state) == "max_iterations" == record["stop_reason"]


def test_an_unknown_builtin_is_a_spec_error() -> None:
    spec = _spec()
    spec["profiles"]["wheel"] = {"builtin": "no-such-profile"}
    with pytest.raises(runner.SpecError, match="profiles.wheel"):
        runner.initial_state(spec)


def test_a_run_stopped_at_its_cap_resumes_under_a_larger_one() -> None:
    # the stop rules decide when a run ends, never what an iteration computes: a run capped at
    # 2 iterations and taken on to 3 repeats the straight run of 3 bit for bit
    capped, _ = _advance(runner.initial_state(_spec(stop={"max_iterations": 2})), 2)
    assert runner.finished(capped) == "max_iterations"
    resumed = runner.resume_state(capped, _spec(stop={"max_iterations": 3}))
    assert runner.finished(resumed) is None
    resumed, records = _advance(resumed, 1)
    straight, _ = _advance(runner.initial_state(_spec(stop={"max_iterations": 3})), 3)
    assert runner.finished(resumed) == "max_iterations" == records[-1]["stop_reason"]
    assert LifecycleState.from_dict(resumed["loop"]).equals(
        LifecycleState.from_dict(straight["loop"])
    )


def test_a_tighter_rule_stops_a_resumed_run(two_steps: Any) -> None:
    _, after, records = two_steps
    mileage = records[-1]["mileage_km"]
    stopped = runner.resume_state(after, _spec(stop={"max_mileage_km": mileage}))
    assert runner.finished(stopped) == "max_mileage" and stopped["progress_fraction"] == 1.0
    # Sd of every wheel is above 22 mm: a minimum above the worn wheels' Sd stops at that wheel
    sd = {w["wheel"]: w["sd_mm"] for w in records[-1]["wheels"]}
    first = next(iter(sd))
    limit = runner.resume_state(after, _spec(stop={"max_iterations": 4, "sd_min_mm": 40.0}))
    assert runner.finished(limit) == "sd_min"
    assert LifecycleState.from_dict(limit["loop"]).stop_wheel == first


def test_a_limit_crossed_long_before_is_named_by_the_wheel_that_crossed_it_first() -> None:
    # A review: extended with an Sh limit that ws3-left had crossed at 108 km and ws1-left at
    # 186 km, the job stopped naming ws1-left (the wheels' order), where a straight run of the
    # same SPEC names ws3-left. With the run's history the resumed state names the wheel whose
    # crossing (interpolated, maintenance.limit_mileages) comes first, as the straight run does.
    start = runner.initial_state(_spec(stop={"max_iterations": 3}))
    after, records = _advance(start, 3)
    new_sh = runner.initial_metrics(start)
    final = {w["wheel"]: w["sh_mm"] for w in records[-1]["wheels"]}
    # a limit every wheel had passed by the end, so each has a crossing; the order of the
    # crossings is the history's, not the wheels'
    limit = min(final.values()) - 1e-9
    assert limit > max(m.sh_mm for m in new_sh.values())
    spec = _spec(stop={"max_iterations": 8, "sh_max_mm": limit})
    with_history = runner.resume_state(after, spec, history=records)
    crossings = {
        w["wheel"]: next(r["mileage_km"] for r in records for x in r["wheels"]
                         if x["wheel"] == w["wheel"] and x["sh_mm"] > limit)
        for w in records[-1]["wheels"]
    }  # fmt: skip
    named = LifecycleState.from_dict(with_history["loop"]).stop_wheel
    assert runner.finished(with_history) == "sh_max"
    assert crossings[named] == min(crossings.values())
    straight = runner.initial_state(spec)
    while runner.finished(straight) is None:
        straight, _ = runner.step(straight)
    assert LifecycleState.from_dict(straight["loop"]).stop_wheel == named


def test_resume_refuses_a_spec_that_changes_the_physics(two_steps: Any) -> None:
    _, after, _ = two_steps
    with pytest.raises(runner.SpecError, match="seed"):
        runner.resume_state(after, _spec(seed=8))
    changed = _spec()
    changed["numerics"]["step_s"] = 1e-3
    with pytest.raises(runner.SpecError, match="numerics"):
        runner.resume_state(after, changed)
    # the label may change
    renamed = runner.resume_state(after, _spec(name="renamed"))
    assert renamed["spec"]["name"] == "renamed" and runner.finished(renamed) is None


def test_a_gauge_the_new_wheelset_does_not_fit_is_named_before_anything_is_built() -> None:
    # EN 15313: the wheelset's own gauge SR = back-to-back (1360 mm) + 2 Sd; S1002's Sd is
    # 32.5 mm (EN 13715), so SR = 1425 mm and a track gauge must be wider
    mission = copy.deepcopy(SMALL["mission"])
    mission["rail_geometries"] = [
        {"gauge_mm": 1435.0, "rail_inclination": 0.025},
        {"gauge_mm": 1424.0, "rail_inclination": 0.025},
    ]
    refused = r"^mission\.rail_geometries\.1\.gauge_mm: .*1425\.0"
    with pytest.raises(runner.SpecError, match=refused):
        runner.check_spec(_spec(mission=mission))
    with pytest.raises(runner.SpecError, match=r"^profiles\.gauge_mm: the wheelset does not fit"):
        runner.simulation(_spec(profiles={"gauge_mm": 1425.0}))
    runner.check_spec(_spec(profiles={"gauge_mm": 1426.0}))  # 1 mm of free play fits
    # the widest: SR + 2 (15 - 2) mm = 1451 mm, the ±15 mm tables less the flange contact's
    # reach; quick.json ran at 1450 mm and ran off its table at 1453 mm (session 19)
    runner.check_spec(_spec(profiles={"gauge_mm": 1451.0}))
    with pytest.raises(runner.SpecError, match=r"^profiles\.gauge_mm: .*widest gauge .* 1451\.0"):
        runner.check_spec(_spec(profiles={"gauge_mm": 1452.0}))


def test_a_long_output_step_runs_on_track_to_the_end_of_its_last_step() -> None:
    # At 120 km/h the 250.3 m case takes 7.509 s, integrated to 8.0 s with 0.5 s output
    # steps: 16.3 m past its end, where the leading wheelsets, 5 m inside the lead track, ran
    # off the sampled track and their contact table (a review: "ran +95.1 mm off centre at
    # s = 506.7 m" on quick.json's 500 m track)
    mission = copy.deepcopy(SMALL["mission"])
    mission["track"]["sections"][0]["length_m"] = 150.3
    numerics = dict(SMALL["numerics"], output_step_s=0.5)
    state, record = runner.step(runner.initial_state(_spec(mission=mission, numerics=numerics)))
    assert record["mileage_km"] > 0.0


@pytest.mark.parametrize(
    ("stop", "refused"),
    [
        ({"sd_min_mm": 33.0}, r"^stop\.sd_min_mm: the new wheel's Sd is 32\.50 mm, already below"),
        ({"qr_min_mm": 11.0}, r"^stop\.qr_min_mm: the new wheel's qR is 10\.\d+ mm, already"),
        ({"sh_max_mm": 27.5}, r"^stop\.sh_max_mm: the new wheel's Sh is 28\.00 mm, already above"),
    ],
    ids=["sd", "qr", "sh"],
)
def test_a_limit_the_new_wheel_already_breaks_is_named_before_anything_is_built(
    stop: dict[str, float], refused: str
) -> None:
    # EN 13715 S1002: Sd 32.5 mm, Sh 28 mm, qR about 10.8 mm at the tread datum (EN 15313's
    # measuring points); such a run stopped at its first update and gave the limit at 0 km
    with pytest.raises(runner.SpecError, match=refused):
        runner.check_spec(_spec(stop=stop))


def test_a_limit_the_new_wheel_meets_exactly_is_not_broken() -> None:
    # the loop stops on Sd < limit, not Sd = limit: the same comparison refuses at submission
    new = next(iter(runner.initial_state(_spec())["initial"].values()))  # as the loop measures
    runner.check_spec(_spec(stop={"sd_min_mm": new["sd_mm"], "sh_max_mm": new["sh_mm"]}))
    with pytest.raises(runner.SpecError, match=r"^stop\.sd_min_mm"):
        runner.check_spec(_spec(stop={"sd_min_mm": new["sd_mm"] + 1e-9}))


def test_a_wheelset_beyond_its_contact_table_stops_the_life_with_the_reason(
    monkeypatch: pytest.MonkeyPatch,
) -> None:
    # On a gauge of 1465 mm the new S1002 wheelset has 40 mm of free play (SR = 1425 mm,
    # EN 15313), 20 mm each side, beyond the life's tables of +-15 mm: past the edge a table
    # holds the edge's contacts, no flange stops the wheelset, and the wear would be computed
    # on contacts that are not there (the Direttissima mission at this gauge ran on,
    # unchecked, to 121 m off the track). The SPEC check now refuses such a gauge for the new
    # wheels; it is relaxed here to reach the guard behind it, which a wheelset whose flanges
    # wear thin can still meet.
    monkeypatch.setattr(runner, "LATERAL_SHIFT_RANGE_MM", 30.0)
    state = runner.initial_state(_spec(profiles={"gauge_mm": 1465.0}))
    with pytest.raises(LifecycleDivergence, match=r"beyond its contact table's lateral range"):
        runner.step(state)
    runner.step(runner.initial_state(_spec(profiles={"gauge_mm": 1440.0})))  # within it


# A metre-gauge wheelset with the free play of the standard one: EN 15313's SR = AR + 2 Sd,
# S1002's Sd 32.5 mm, so AR 925 mm on a 1000 mm gauge leaves 10 mm as 1360 mm on 1435 mm
# does; its tread datums (70 mm outside the back faces) are 1065 mm apart, l0 = 0.5325 m.
METRE_GAUGE = {"gauge_mm": 1000.0, "back_to_back_mm": 925.0}
METRE_VEHICLE = {"base_preset": "etr500-like", "overrides": {"contact_semi_spacing_m": 0.5325}}


def test_another_gauge_needs_its_back_to_back_and_its_contact_spacing() -> None:
    # the standard back-to-back does not fit a metre gauge at all
    with pytest.raises(runner.SpecError, match=r"^profiles\.gauge_mm: .*1360 mm"):
        runner.check_spec(_spec(profiles={"gauge_mm": 1000.0}))
    # with its back-to-back, the standard l0 of 0.75 m is refused, naming the value to set
    with pytest.raises(
        runner.SpecError, match=r"^vehicle\.overrides\.contact_semi_spacing_m: .*about 0\.5325 m"
    ):
        runner.check_spec(_spec(profiles=METRE_GAUGE))
    runner.check_spec(_spec(profiles=METRE_GAUGE, vehicle=METRE_VEHICLE))
    # and the standard wheelset keeps working with AR given or left out
    runner.check_spec(_spec(profiles={"back_to_back_mm": 1360.0}))


def test_a_metre_gauge_life_runs_on_the_tables_of_its_own_wheelset() -> None:
    spec = _spec(profiles=METRE_GAUGE, vehicle=METRE_VEHICLE)
    assert runner.simulation(spec).mission.back_to_back_mm == 925.0
    start = runner.initial_state(spec)
    # Each wheel meets its rail as on standard gauge when the free play is the same: only the
    # wheelset's roll, (z_left - z_right) / (AR + 140 mm), differs, and within the tread it
    # is of order 1e-5 rad. So the new wheels' equivalent conicity at 3 mm (EN 15302) is the
    # standard gauge's to well under 1 %, which it would not be had the tables been built
    # for 1360 mm (they would not fit the track at all).
    metre = runner.initial_metrics(start)
    standard = runner.initial_metrics(runner.initial_state(_spec()))
    for name, figures in metre.items():
        assert figures.conicity == pytest.approx(standard[name].conicity, rel=1e-2), name
    state, records = _advance(start, 1)
    (record,) = records
    assert record["mileage_km"] > 0.0 and runner.finished(state) is None
    for wheel in record["wheels"]:
        for key in ("sd_mm", "sh_mm", "qr_mm", "conicity", "max_depth_mm"):
            assert np.isfinite(wheel[key]), (wheel["wheel"], key)


def test_the_back_to_back_is_left_out_of_a_dumped_spec_when_it_is_not_given() -> None:
    # stored jobs and checkpoints of standard-gauge SPECs keep their documents unchanged
    assert "back_to_back_mm" not in _spec()["profiles"]
    assert _spec(profiles=METRE_GAUGE)["profiles"]["back_to_back_mm"] == 925.0


@pytest.mark.parametrize(
    ("version", "pairs"), [(None, "mirrored"), (2, "mirrored"), (1, "independent")]
)
def test_a_document_without_direction_pairs_runs_its_versions_default(
    version: int | None, pairs: str
) -> None:
    # docs/spec.md: version 2 made "mirrored" the default. The library takes documents that
    # were never validated, and ran those as "independent" whatever their version.
    raw = copy.deepcopy(SMALL)
    if version is not None:
        raw["spec_version"] = version
    assert "direction_pairs" not in raw["mission"]
    validated = parse_spec(copy.deepcopy(raw)).model_dump(mode="json")
    assert validated["mission"].get("direction_pairs", "independent") == pairs
    assert runner.simulation(raw).mission.direction_pairs == pairs


def test_the_fastsim_flexibility_reaches_the_local_analysis_and_is_left_out_at_its_default() -> (
    None
):
    numerics = dict(SMALL["numerics"])  # type: ignore[call-overload]
    assert "fastsim_flexibility" not in _spec()["numerics"]  # old SPECs dump and compare as before
    assert runner.simulation(_spec()).mission.local.flexibility == "weighted"
    three = _spec(numerics={**numerics, "fastsim_flexibility": "three"})
    assert three["numerics"]["fastsim_flexibility"] == "three"
    assert runner.simulation(three).mission.local.flexibility == "three"


def test_a_bounded_last_wear_regime_is_named_for_what_it_is() -> None:
    # the message said "only the last regime is unbounded" for a last regime with a bound
    regime = {"name": "a", "lower_n_per_mm2": 0.0, "slope": 1.0, "intercept": 0.0}
    bounded = {"regimes": [{**regime, "upper_n_per_mm2": 10.0}]}
    with pytest.raises(runner.SpecError, match=r"regimes\.0: the last regime must be unbounded"):
        runner.wear_law_from_spec(bounded)
    open_first = {"regimes": [regime, {**regime, "name": "b", "lower_n_per_mm2": 10.0}]}
    with pytest.raises(runner.SpecError, match=r"regimes\.0: only the last regime is unbounded"):
        runner.wear_law_from_spec(open_first)


def test_a_wear_law_that_removes_nothing_anywhere_is_named() -> None:
    # K = max(0, slope x + intercept) is <= 0 for every x >= 0 when the slope is 0 (the
    # schema refuses a negative one) and the intercept negative: no wear index removes
    # material, and such a run ended at once, "succeeded" on no_wear
    nothing = {"regimes": [{"name": "a", "lower_n_per_mm2": 0.0, "slope": 0.0, "intercept": -5.0}]}
    with pytest.raises(runner.SpecError, match=r"^wear_law\.regimes: the law removes no material"):
        runner.check_spec(_spec(wear_law=nothing))
    # positive somewhere is a law: at x = 0 (intercept 5), or for large x (slope > 0)
    for slope, intercept in ((0.0, 5.0), (1.0, -5.0)):
        regime = {"name": "a", "lower_n_per_mm2": 0.0, "slope": slope, "intercept": intercept}
        runner.check_spec(_spec(wear_law={"regimes": [regime]}))


def test_a_wheel_radius_below_full_scale_is_named_however_it_is_given() -> None:
    # the SPEC's wheel_radius_m is refused below 0.15 m by the schema; the same parameter set
    # through overrides went by it (a review): 0.0445 m gave an 89 mm wheel
    vehicle = {"base_preset": "etr500-like", "overrides": {"nominal_rolling_radius_m": 0.0445}}
    with pytest.raises(
        runner.SpecError, match=r"^vehicle\.overrides\.nominal_rolling_radius_m: 0\.0445 m is below"
    ):
        runner.check_spec(_spec(vehicle=vehicle))


def test_the_rail_head_check_refuses_a_submission_not_a_stored_job() -> None:
    # a rail from its crown to the field side only: its highest point lies at an end, refused
    # when submitted; a job taken before the check existed is built again to continue it
    from profcon_core.profiles import builtin

    points = builtin("60e1").points_mm
    half = {"points": points[points[:, 0] >= -2.0].tolist()}
    spec = _spec(profiles={"rail": half})
    with pytest.raises(runner.SpecError, match=r"^profiles\.rail\.points: .*an end of the profile"):
        runner.check_spec(spec)
    assert runner.simulation(spec).rail.kind == "rail"


def test_a_worn_wheel_that_loses_its_rail_ends_the_life_as_a_divergence(
    monkeypatch: pytest.MonkeyPatch,
) -> None:
    # Session 19's validation: the spread case's treads wore hollow until, at 196,596 km, a
    # contact table found no contact at one shift (the rail past the wheel's field-side end);
    # the NoContactError escaped 'profcon simulate' as a traceback. It is the life's end now,
    # with the outputs written (the CLI and the service stop on LifecycleDivergence).
    from profcon_core.geometry import NoContactError

    def lose_contact(*_args: Any, **_kwargs: Any) -> Any:
        raise NoContactError("no wheel-rail contact at 1 of 601 lateral shifts (+4.6 mm)")

    state = runner.initial_state(_spec())
    monkeypatch.setattr(runner.loop, "step", lose_contact)
    with pytest.raises(LifecycleDivergence, match=r"worn hollow.*\+4\.6 mm"):
        runner.step(state)


@pytest.mark.parametrize(
    ("vehicle", "field"),
    [
        # what the vehicle model refuses names the SPEC field that set it, not "vehicle"
        ({"overrides": {"carbody_cg_height_m": -0.5}}, "vehicle.overrides.carbody_cg_height_m"),
        ({"wheelbase_m": 20.0}, "vehicle.wheelbase_m"),
        ({"bogie_pivot_distance_m": 2.0}, "vehicle.bogie_pivot_distance_m"),
        ({"wheelbase_m": 3.0, "bogie_pivot_distance_m": 2.0}, "vehicle.wheelbase_m"),
    ],
)
def test_a_vehicle_the_model_refuses_names_the_field(vehicle: dict[str, Any], field: str) -> None:
    with pytest.raises(runner.SpecError) as raised:
        runner.vehicle_from_spec({"base_preset": "etr500-like", **vehicle})
    assert raised.value.field == field, raised.value
