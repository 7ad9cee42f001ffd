"""The roller-rig mission: the roller's Hertz curvature against closed forms, and its wiring.

Contact on rollers: Hertz against the crossed-cylinder solutions (Johnson, *Contact Mechanics*,
1985, §4.2). Mission: wiring and invariants on a short, coarse run (pvlib's practice): wear
only removes material, the recorded mass is the mass missing from the profile, the tread/flange
split adds up, the wear of a steady condition scales with its distance, and mirrored
conditions wear the wheels mirror-wise.
"""

from __future__ import annotations

import copy
import dataclasses
import json
import math
from typing import Any

import numpy as np
import pytest
from numpy.testing import assert_allclose

from app.spec import parse_spec
from profcon_core import geometry, profiles
from profcon_core.contact.hertz import effective_modulus_mpa
from profcon_core.dynamics import from_geometry
from profcon_core.lifecycle import LifecycleState, WheelState, runner
from profcon_core.lifecycle.rig import (
    RollerRigMission,
    roller_contact_geometry,
    roller_rolling_curvature_per_mm,
)
from profcon_core.lifecycle.update import arc_length_parameter
from profcon_core.lifecycle.zones import tread_flange_split
from profcon_core.profiles import Profile
from profcon_core.reference.contact_closed_form import hertz_circular
from tests.core import naive

E_MPA, NU = 210e3, 0.3  # METHOD.md §1
R0_MM = 460.0
CROWN_MM = 300.0  # EN 13674-1 60E1 head: R300 crown (shared/data/rail_head_geometry.csv)


def _cylinder_on_crown() -> geometry.ContactTable:
    # a wheel whose tread is a cylinder (z = 0 for y >= -26 mm; the S1002 flange, shifted to
    # join, further in) on the upright 60E1 head: the centred contact is the cylinder r0 crossed
    # with the R300 crown (the contact lies at |y_rail| < 1 mm, inside the R300 arc)
    s1002 = profiles.builtin("s1002").points_mm
    y, z = s1002[:, 0], s1002[:, 1]
    k = int(np.argmin(np.abs(y + 26.0)))
    points = np.column_stack([y, np.where(y >= y[k], 0.0, z - z[k])])
    wheel = Profile(points, kind="wheel", source="cylindrical tread")
    return geometry.contact_table(
        wheel,
        profiles.builtin("uic60"),
        rail_inclination=0.0,
        nominal_rolling_radius_mm=R0_MM,
        y_min_mm=-1.0,
        y_max_mm=1.0,
        y_step_mm=0.5,
    )


@pytest.fixture(scope="module")
def crossed() -> tuple[geometry.ContactTable, int]:
    table = _cylinder_on_crown()
    i = int(np.argmin(np.abs(table.lateral_shift_mm)))
    # the oracle's inputs, from the geometry: A = 1/(2 r0), B = 1/(2 R_crown); the contact
    # search resolves an exact arc to ~1e-8 relative, far below the 1e-6 asked here
    for wheel in (table.left, table.right):
        assert wheel.valid[i, 0]
        assert_allclose(wheel.relative_curvature_rolling_per_mm[i, 0], 0.5 / R0_MM, rtol=1e-6)
        assert_allclose(wheel.relative_curvature_lateral_per_mm[i, 0], 0.5 / CROWN_MM, rtol=1e-6)
        assert abs(wheel.contact_angle_rad[i, 0]) < 1e-9
        assert abs(wheel.z_track_mm[i, 0]) < 1e-6
    return table, i


def _hertz_at_centre(table: geometry.ContactTable, i: int) -> tuple[float, float, float]:
    dyn = from_geometry(table, youngs_modulus_mpa=E_MPA, poisson_ratio=NU)
    j = int(np.argmin(np.abs(dyn.lateral_shift_mm)))
    a, b, stiffness = dyn.data[j, 0, 0, 6:9]
    return float(a), float(b), float(stiffness)


def test_equal_crossed_cylinders_on_a_roller_give_the_circle(crossed: Any) -> None:
    # Johnson (1985) §4.2: two cylinders of equal radius R crossed at right angles touch like a
    # sphere of radius R on a plane (A = B = 1/(2R)), a = (3NR/(4E*))^(1/3), δ = a²/R
    # (eqs. 4.22-4.23). On a roller of radius Rr the wheel and roller together are a cylinder
    # of radius 1/(1/r0 + 1/Rr) in the rolling direction; Rr = 1/(1/300 - 1/460) makes it
    # equal to the 300 mm crown. Values per N^(1/3) at N = 1 N; rtol 1e-6: the inputs above.
    table, i = crossed
    roller_mm = 1.0 / (1.0 / CROWN_MM - 1.0 / R0_MM)
    a, b, stiffness = _hertz_at_centre(roller_contact_geometry(table, roller_mm), i)
    radius, _, approach = hertz_circular(CROWN_MM, 1.0, effective_modulus_mpa(E_MPA, NU))
    assert_allclose([a, b], [radius, radius], rtol=1e-6)
    assert_allclose(stiffness, approach**-1.5, rtol=1e-6)


@pytest.mark.parametrize("roller_mm", [350.0, 700.0, 1500.0])
def test_unequal_crossed_cylinders_on_a_roller_match_hertz(crossed: Any, roller_mm: float) -> None:
    # Johnson (1985) eqs. 4.39-4.41 for the curvatures A = (1/r0 + 1/Rr)/2 (wheel and roller
    # in the rolling direction) and B = 1/(2 R_crown), solved by the naive elliptic-integral
    # oracle of tests/core/naive.py (scipy's K(m), E(m) and a root finder; no shared code);
    # rtol 1e-6 as above
    table, i = crossed
    a, b, stiffness = _hertz_at_centre(roller_contact_geometry(table, roller_mm), i)
    curv_x = 0.5 * (1.0 / R0_MM + 1.0 / roller_mm)
    curv_y = 0.5 / CROWN_MM
    a_ref, b_ref, _, approach = naive.hertz(curv_x, curv_y, 1.0, effective_modulus_mpa(E_MPA, NU))
    assert_allclose([a, b], [a_ref, b_ref], rtol=1e-6)
    assert_allclose(stiffness, approach**-1.5, rtol=1e-6)
    assert a < _hertz_at_centre(table, i)[0]  # the roller shortens the patch's length


def test_a_very_large_roller_is_a_rail(crossed: Any) -> None:
    # limit Rr -> infinity: the table of straight rails (1e12 mm adds 5e-13 to A ~ 1e-3)
    table, i = crossed
    assert_allclose(
        _hertz_at_centre(roller_contact_geometry(table, 1e12), i),
        _hertz_at_centre(table, i),
        rtol=1e-9,
    )


def test_roller_curvature_at_a_flange_contact_follows_meusnier() -> None:
    # a surface of revolution: normal curvature along a parallel = cos(δ)/ρ (Meusnier), so at
    # the 70° S1002 flank it is cos 70° = 0.342 times the crown value; ρ = R + z
    assert_allclose(roller_rolling_curvature_per_mm(700.0, 0.0, 0.0), 1.0 / 700.0, rtol=1e-15)
    assert_allclose(
        roller_rolling_curvature_per_mm(700.0, -10.0, math.radians(70.0)),
        math.cos(math.radians(70.0)) / 690.0,
        rtol=1e-15,
    )
    with pytest.raises(ValueError, match="roller_radius_mm"):
        roller_contact_geometry(_cylinder_on_crown(), -1.0)


# ------------------------------------------------------------------ the mission, through the SPEC
RIG_SPEC: dict[str, Any] = {
    "name": "rig wiring test",
    "profiles": {"rail_inclination": 0.025},
    "mission": {
        "rig": {
            "roller_radius_m": 0.7,
            "speed_kmh": 100.0,
            "cycle_length_km": 1.0,
            "settle_distance_m": 40.0,
            "average_distance_m": 5.0,
            "conditions": [
                {"left_load_n": 52e3, "right_load_n": 52e3, "share": 0.4},
                {
                    "left_load_n": 44e3,
                    "right_load_n": 60e3,
                    "lateral_force_n": -9e3,
                    "yaw_angle_rad": -1e-3,
                    "share": 0.6,
                },
            ],
        }
    },
    "stop": {"max_iterations": 2},
    # coarse numerics: this tests wiring; the physics is tested in its own modules
    "numerics": {"output_step_s": 0.02, "table_step_mm": 0.1, "fastsim_cells": 8},
}


def _spec(**rig_changes: Any) -> dict[str, Any]:
    document = copy.deepcopy(RIG_SPEC)
    document["mission"]["rig"].update(rig_changes)
    return parse_spec(document).model_dump(mode="json")


def _mission(**rig_changes: Any) -> RollerRigMission:
    mission = runner.simulation(_spec(**rig_changes)).mission
    assert isinstance(mission, RollerRigMission)
    return mission


def _new_state(mission: RollerRigMission) -> LifecycleState:
    points = runner.simulation(_spec()).new_wheel_points_mm
    zeros = np.zeros(points.shape[0])
    wheels = tuple(WheelState(name, points, zeros) for name in mission.wheel_names())
    return LifecycleState(0, 0.0, wheels, rng_seed=0)


@pytest.fixture(scope="module")
def two_steps() -> tuple[dict[str, Any], dict[str, Any], list[dict[str, Any]]]:
    start = runner.initial_state(_spec())
    state, records = start, []
    for _ in range(2):
        state, record = runner.step(json.loads(json.dumps(state)))
        records.append(record)
    return start, state, records


def test_the_rig_runs_one_wheelset_through_the_runner(two_steps: Any) -> None:
    start, after, records = two_steps
    assert [w["wheel"] for w in records[0]["wheels"]] == ["ws1-left", "ws1-right"]
    # mileage = Σ n × cycle length (1 km)
    assert after["mileage_km"] == sum(r["n"] for r in records) * 1.0
    assert runner.finished(after) == "max_iterations"
    assert LifecycleState.from_dict(start["loop"]).mileage_km == 0.0


def test_rig_wear_only_removes_material(two_steps: Any) -> None:
    start, after, _ = two_steps
    new = LifecycleState.from_dict(start["loop"])
    worn = LifecycleState.from_dict(after["loop"])
    for a, b in zip(new.wheels, worn.wheels, strict=True):
        assert np.all(b.cumulative_depth_mm >= 0.0) and b.cumulative_depth_mm.max() > 0.0
        # the worn tread lies inside the new one (z at the same y, up to round-off)
        z_worn = np.interp(a.points_mm[:, 0], b.points_mm[:, 0], b.points_mm[:, 1])
        tread = a.points_mm[:, 0] > -20.0
        assert np.all(z_worn[tread] <= a.points_mm[tread, 1] + 1e-9)


def test_recorded_mass_is_the_mass_missing_from_the_profile(two_steps: Any) -> None:
    # the wear law's mass (the records, n × one cycle per update) against the mass of the
    # region between the new and the worn profile turned round the axle, ρ 2π ∬ (r0 + z) dA:
    # the deposit spreads each strip over 2π R_contact where the region has r0 + z of each
    # point (~1 % apart at the flange root, z ≈ 4 mm on 445 mm), and the smoothing clips its
    # undershoots; 2 % covers both (seen: 0.05 % and 0.8 % after these two updates)
    _, after, records = two_steps
    worn = LifecycleState.from_dict(after["loop"])
    sim = runner.simulation(_spec())
    flange_areas = []
    for wheel in worn.wheels:
        recorded = sum(
            sum(w["mass_g"].values())
            for r in records
            for w in r["wheels"]
            if w["wheel"] == wheel.name
        )
        split = tread_flange_split(
            wheel,
            new_points_mm=sim.new_wheel_points_mm,
            nominal_rolling_radius_mm=sim.mission.nominal_rolling_radius_mm,
        )
        assert_allclose(split.total_mass_g, recorded, rtol=0.02)
        # two updates of 0.1 mm barely bend the profile: the region is ∫ d ds to first order
        s = arc_length_parameter(wheel.points_mm)
        total = float(np.trapezoid(wheel.cumulative_depth_mm, s))
        assert_allclose(split.tread_area_mm2 + split.flange_area_mm2, total, rtol=0.01)
        assert split.tread_area_mm2 > 0.0
        flange_areas.append(split.flange_area_mm2)
    # one wheel's flange has worn (0.13 mm on ws1-right); the other's depth there is 5e-25 mm,
    # which moves no point
    assert max(flange_areas) > 0.0 and min(flange_areas) >= 0.0


def test_steady_wear_scales_with_the_distance_run() -> None:
    # a steady condition wears in proportion to the distance run under it: three times the
    # cycle, three times the wear of the cycle (the weights are exact), the same wear per km
    one, three = _mission(), _mission(cycle_length_km=3.0)
    state = _new_state(one)
    wear_one, wear_three = one.run_mission(state), three.run_mission(state)
    assert wear_three.length_km == 3.0 * wear_one.length_km
    for name in one.wheel_names():
        assert_allclose(wear_three.wheels[name].depth_mm, 3.0 * wear_one.wheels[name].depth_mm)
        assert_allclose(
            wear_three.wheels[name].mass_g, 3.0 * np.array(wear_one.wheels[name].mass_g)
        )
    # ... and does not depend on the stretch it is averaged over once steady (40 m settled;
    # the contact outputs then repeat to round-off). This failed at the 0.3 % level while a
    # contact could change slot between two shifts with no slot live at both (the wheel then
    # lost its contact in between and chattered); the hand-over gaps of the table fixed it.
    longer = _mission(average_distance_m=8.0).run_mission(state)
    for name in one.wheel_names():
        assert_allclose(
            longer.wheels[name].depth_mm, wear_one.wheels[name].depth_mm, rtol=1e-6, atol=1e-15
        )
        assert_allclose(longer.wheels[name].mass_g, wear_one.wheels[name].mass_g, rtol=1e-6)


def test_the_steady_part_is_weighed_by_the_rectangle_rule_it_is_sized_on() -> None:
    # its share assumes output step × speed per row; weights a run brought along (a track
    # case's trapezoid) were left unsliced, and active_contacts refused their shape (a review)
    mission = _mission()
    run = mission.run_conditions(_new_state(mission))[0]
    weighted = dataclasses.replace(run, row_distance_m=np.full(run.contact.shape[0], 1.0))
    part = mission.steady_part(weighted, 0.5)
    assert part.row_distance_m is None
    rolled = part.active_contacts()["distance_rolled_m"]
    assert_allclose(rolled, part.output_step_s * part.speed_m_per_s)


def test_mirrored_conditions_wear_the_wheels_mirror_wise() -> None:
    # S1002 on UIC60 is a mirror-symmetric pair (the geometry adapter keeps it to 1e-6 mm,
    # tests/core/test_dynamics_wheelset.py): a condition and its mirror image (loads swapped,
    # force and yaw negated) wear the left wheel in one as the right wheel in the other
    condition = {
        "left_load_n": 44e3,
        "right_load_n": 60e3,
        "lateral_force_n": -9e3,
        "yaw_angle_rad": -1e-3,
        "share": 1.0,
    }
    mirror = dict(
        condition,
        left_load_n=condition["right_load_n"],
        right_load_n=condition["left_load_n"],
        lateral_force_n=9e3,
        yaw_angle_rad=1e-3,
    )
    one = _mission(conditions=[condition])
    state = _new_state(one)
    wear = one.run_mission(state)
    mirrored = _mission(conditions=[mirror]).run_mission(state)
    for a, b in (("ws1-left", "ws1-right"), ("ws1-right", "ws1-left")):
        depth = wear.wheels[a].depth_mm
        assert depth.max() > 0.0
        assert_allclose(mirrored.wheels[b].depth_mm, depth, rtol=1e-5, atol=1e-6 * depth.max())
        assert_allclose(mirrored.wheels[b].mass_g, wear.wheels[a].mass_g, rtol=1e-5)


def test_a_rig_mission_refuses_inconsistent_inputs() -> None:
    mission = _mission()
    with pytest.raises(ValueError, match="sum to 1"):
        dataclasses.replace(mission, shares=(0.5, 0.6))
    with pytest.raises(ValueError, match="one share per condition"):
        dataclasses.replace(mission, shares=(1.0,))
    with pytest.raises(ValueError, match="longer than average_distance_m"):
        dataclasses.replace(mission, average_distance_m=1e4)
    with pytest.raises(ValueError, match="state has no wheels"):
        mission.run_mission(LifecycleState(0, 0.0, (), rng_seed=0))


def test_the_shared_wear_chain_gives_the_track_missions_numbers_to_the_bit() -> None:
    # lifecycle/deposit.py is WearMission's FASTSIM + wear + deposit body, factored out for the
    # rig: on a track mission it must give WearMission.run_mission's result exactly (same
    # operations in the same order), so WearMission can be folded onto it
    from profcon_core.dynamics import simulate_case
    from profcon_core.lifecycle.deposit import mission_wear_of_runs
    from profcon_core.lifecycle.mission import WearMission, weighted_to_case

    document = {
        "mission": {
            "track": {
                "sections": [
                    {
                        "kind": "curve",
                        "length_m": 100.0,
                        "radius_m": 1200.0,
                        "cant_mm": 80.0,
                        "transition_length_m": 40.0,
                        "speed_kmh": 120.0,
                    }
                ]
            },
            "both_directions": True,
        },
        "numerics": {"output_step_s": 0.05, "table_step_mm": 0.1, "fastsim_cells": 8},
    }
    spec = parse_spec(document).model_dump(mode="json")
    sim = runner.simulation(spec)
    mission = sim.mission
    assert isinstance(mission, WearMission)
    state = LifecycleState.from_dict(runner.initial_state(spec)["loop"])
    expected = mission.run_mission(state)
    tables = mission.contact_tables(state.wheels)
    runs = [
        weighted_to_case(
            simulate_case(
                mission.vehicle,
                tables,
                case,
                step_s=mission.step_s,
                output_step_s=mission.output_step_s,
                shear_modulus_mpa=mission.shear_modulus_mpa,
            ),
            case,
        )
        for case in mission.mission_for_seed(state.rng_seed).cases
    ]
    got = mission_wear_of_runs(
        runs,
        state,
        n_wheelsets=mission.vehicle.n_wheelsets,
        length_km=mission.length_km,
        local=mission.local,
        shear_modulus_mpa=mission.shear_modulus_mpa,
        poisson_ratio=mission.poisson_ratio,
        wear_law=mission.wear_law,
        density_kg_per_m3=mission.density_kg_per_m3,
    )
    assert got.length_km == expected.length_km
    assert set(got.wheels) == set(expected.wheels)
    assert max(w.depth_mm.max() for w in expected.wheels.values()) > 0.0
    for name, wear in expected.wheels.items():
        assert np.array_equal(got.wheels[name].depth_mm, wear.depth_mm)
        assert got.wheels[name].mass_g == wear.mass_g
