"""Bogie vehicle dynamics: curving invariants, symmetry, the real contact table wiring."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest
from numpy.testing import assert_allclose

from profcon_core.dynamics import (
    CONTACT_OUTPUTS,
    build_vehicle_model,
    simulate_case,
)
from profcon_core.reference.conical_wheelset import conical_contact_table, pure_rolling_shift_m
from profcon_core.track import (
    MissionCase,
    TrackSection,
    direttissima_mission,
    sample_track,
    speed_for_cant_deficiency,
)
from profcon_core.units import STANDARD_GRAVITY_M_PER_S2
from profcon_core.vehicle import vehicle_preset

LAMBDA = 0.15
TABLE = conical_contact_table(conicity=LAMBDA, flange_clearance_mm=7.0)


def _curve_case(radius: float, cant_mm: float, a_nc: float, direction: int = 1) -> MissionCase:
    sections = (
        TrackSection("tangent", 30.0),
        TrackSection("transition", 100.0),
        TrackSection("curve", 300.0, radius, cant_mm, direction),
    )
    return MissionCase("curve", sections, speed_for_cant_deficiency(radius, cant_mm, a_nc))


@pytest.fixture(scope="module")
def coach_in_curve():
    vehicle = vehicle_preset("manchester-coach")
    model = build_vehicle_model(vehicle)
    case = _curve_case(1000.0, 100.0, 0.8)
    result = simulate_case(model, TABLE, case, step_s=2e-3, output_step_s=0.02)
    assert result.converged
    steady = (result.distance_m > 330.0) & (result.distance_m < 420.0)  # deep in the curve
    return vehicle, model, case, result, steady


def test_lateral_contact_forces_balance_the_cant_deficiency_load(coach_in_curve) -> None:
    # Quasi-static equilibrium of the whole vehicle in a steady curve: the lateral contact
    # forces (track axes) balance -Σ m a_y with a_y = -(v²κ cos φt + g sin φt) (the track-plane
    # load of profcon_core.track.mission). Averaged over 90 m of steady curve; 1 % (the issue's
    # tolerance; residual body oscillations average out).
    vehicle, model, case, result, steady = coach_in_curve
    y_wheel = result.wheel[steady, :, :, 0]  # positive towards the track centre
    lateral = (-y_wheel[..., 0] + y_wheel[..., 1]).sum(axis=1).mean()  # + left, all wheels
    roll = math.asin(0.1 / 1.5)
    v = case.speed_m_per_s
    a_y = -(v * v / 1000.0 * math.cos(roll)) + STANDARD_GRAVITY_M_PER_S2 * math.sin(roll)
    total_mass = float(model.mass_kg.sum())
    assert_allclose(lateral, -total_mass * a_y, rtol=1e-2)


def test_bogie_runs_outside_the_pure_rolling_line(coach_in_curve) -> None:
    # A bogie vehicle under-steers: every wheelset is further out than r0 l0 / (λ R)
    # (Wickens 2003; Iwnicki 2006 ch. 7). Left curve: outward is -y.
    vehicle, model, case, result, steady = coach_in_curve
    y0 = pure_rolling_shift_m(0.46, 0.75, LAMBDA, 1000.0)
    assert np.all(result.wheelset_lateral_m[steady] < -y0)


def test_wheelset_yaw_difference_in_a_bogie_is_the_chord_angle(coach_in_curve) -> None:
    # With the Manchester primary yaw stiffness (2·31.4 MN/m·1 m² per wheelset) both wheelsets
    # stay parallel to the bogie frame, so relative to their own track tangents they differ by
    # the chord angle 2a/R (a = semi-wheelbase). Primary yaw deflections under the creep yaw
    # moments (< 0.2 mrad) bound the error: 10 % of 2a/R = 0.26 mrad.
    vehicle, model, case, result, steady = coach_in_curve
    psi = result.angle_of_attack_rad[steady].mean(axis=0)
    chord = 2.0 * vehicle.bogie_semi_wheelbase_m / 1000.0
    assert_allclose([psi[1] - psi[0], psi[3] - psi[2]], chord, rtol=0.1)


def test_leading_wheelset_attacks_with_about_semi_wheelbase_over_radius() -> None:
    # Large cant deficiency, leading wheelsets on the flange: the bogie frame lies near the
    # chord of the outer rail, so the leading wheelset's angle of attack is ≈ a/R, outwards
    # (negative in a left curve). "≈": the frame also yaws by its wheelsets' lateral offsets
    # (here ≈ 0.6 a/R), so the band is 0.7…1.6 a/R (not tuned: a geometric bracket).
    vehicle = vehicle_preset("manchester-coach")
    result = simulate_case(
        build_vehicle_model(vehicle),
        TABLE,
        _curve_case(600.0, 100.0, 1.0),
        step_s=2e-3,
        output_step_s=0.05,
    )
    steady = (result.distance_m > 330.0) & (result.distance_m < 420.0)
    lead = result.angle_of_attack_rad[steady][:, [0, 2]].mean(axis=0)
    ratio = -lead / (vehicle.bogie_semi_wheelbase_m / 600.0)
    assert np.all((ratio > 0.7) & (ratio < 1.6)), ratio
    assert np.all(result.wheelset_lateral_m[steady][:, [0, 2]] < -7e-3)  # on the flange
    # the case ends in the curve: the lead track beyond carries it on, and no wheelset leaves
    # the +-20 mm table in the last metres (a step to straight track there threw them 30 mm
    # across, which simulate_case now refuses)
    assert np.max(np.abs(result.wheelset_shift_m)) < 12e-3


def test_left_and_right_curves_mirror_each_other() -> None:
    # Mirror symmetry of model and (symmetric) profiles: y, ψ change sign, wheels swap.
    model = build_vehicle_model(vehicle_preset("etr500-like"))
    left = simulate_case(model, TABLE, _curve_case(1500.0, 120.0, 0.9, 1), output_step_s=0.05)
    right = simulate_case(model, TABLE, _curve_case(1500.0, 120.0, 0.9, -1), output_step_s=0.05)
    assert_allclose(left.wheelset_lateral_m, -right.wheelset_lateral_m, atol=1e-10)
    assert_allclose(left.angle_of_attack_rad, -right.angle_of_attack_rad, atol=1e-10)
    assert_allclose(left.wheel[..., 0, :], right.wheel[..., 1, :], rtol=1e-7, atol=1e-4)


def test_straight_ideal_track_gives_no_creepage() -> None:
    # centred vehicle on ideal straight track: ξ = η = 0 up to round-off (1 − rΩ/v ~ 1e-16),
    # so the longitudinal creep forces are round-off too: 1e-16 × f11 (~1e7 N) → 1e-6 N bound
    model = build_vehicle_model(vehicle_preset("manchester-coach"))
    case = MissionCase("straight", (TrackSection("tangent", 200.0),), 60.0)
    result = simulate_case(model, TABLE, case, output_step_s=0.05)
    for name in ("creepage_long", "creepage_lat"):
        assert np.max(np.abs(result.output(name))) < 1e-12, name
    assert np.max(np.abs(result.output("creep_force_long_n"))) < 1e-6
    assert np.max(np.abs(result.wheelset_lateral_m)) < 1e-12


def test_real_s1002_60e1_table_runs_a_direttissima_curve() -> None:
    # Wiring with the geometry module's S1002 / 60E1 1:20 table: converged run, every wheel in
    # contact, contact outputs consistent (Hertz a, b > 0 where N > 0; sum of vertical loads
    # equals the vehicle weight within 1 % at the tangent before the curve).
    from profcon_core import geometry, profiles
    from profcon_core.dynamics.contact_table import from_geometry

    geo = geometry.contact_table(
        profiles.builtin("s1002"), profiles.builtin("60e1"), rail_inclination=1.0 / 20.0
    )
    table = from_geometry(geo)
    vehicle = vehicle_preset("etr500-like")
    model = build_vehicle_model(vehicle)
    case = direttissima_mission(tangent_m=60.0).cases[0]
    result = simulate_case(model, table, case, step_s=2e-3, output_step_s=0.05)
    assert result.converged
    n = result.output("normal_force_n")
    a = result.output("a_mm")
    assert np.all(n.sum(axis=-1) > 0.0)
    assert np.all(a[n > 0.0] > 0.0)
    first = result.wheel[0, :, :, 1].sum()
    assert_allclose(first, 8 * vehicle.static_wheel_load_n, rtol=1e-2)
    assert len(CONTACT_OUTPUTS) == result.contact.shape[-1]
    track = sample_track(case.sections)
    assert track.s_m[-1] >= case.length_m


def test_lumped_track_deflects_by_the_lateral_force_over_its_stiffness() -> None:
    # Steady curve on a lumped lateral track (k = 40 MN/m per wheelset): each track mass sits
    # at −Y/k (static equilibrium of the spring). 1 %: residual body oscillations.
    from profcon_core.dynamics import TrackFlexibility

    model = build_vehicle_model(vehicle_preset("manchester-coach"))
    flex = TrackFlexibility(mass_kg=200.0, stiffness_n_per_m=40e6, damping_n_s_per_m=200e3)
    case = _curve_case(1000.0, 100.0, 0.8)
    with pytest.raises(ValueError, match="step_s must be <="):
        simulate_case(model, TABLE, case, step_s=2e-3, track_flexibility=flex)
    result = simulate_case(
        model, TABLE, case, step_s=5e-4, output_step_s=0.02, track_flexibility=flex
    )
    steady = (result.distance_m > 330.0) & (result.distance_m < 420.0)
    y_wheel = result.wheel[steady, :, :, 0]
    lateral = (-y_wheel[..., 0] + y_wheel[..., 1]).mean(axis=0)
    it = 2 * model.n_wheelsets + 3 * model.n_rigid
    deflection = result.state[steady, it : it + 4].mean(axis=0)
    assert_allclose(deflection, -lateral / 40e6, rtol=1e-2, atol=2e-6)


def test_irregular_track_gives_small_creepages_and_is_reproducible() -> None:
    # ERRI B176 low-level irregularities on straight track: non-zero but small creepages
    # (< 1 %, far from saturation at 60 m/s), identical for the same seed
    from profcon_core.track import IrregularitySpec

    model = build_vehicle_model(vehicle_preset("etr500-like"))
    spec = IrregularitySpec(level="low", seed=11)
    case = MissionCase("irr", (TrackSection("tangent", 400.0),), 60.0, irregularities=spec)
    a = simulate_case(model, TABLE, case, output_step_s=0.05)
    b = simulate_case(model, TABLE, case, output_step_s=0.05)
    xi = np.abs(a.output("creepage_long"))
    assert 1e-6 < xi.max() < 1e-2
    assert_allclose(a.contact, b.contact)
    assert np.max(np.abs(a.wheelset_shift_m)) < 15e-3  # within the contact table


def test_etr500_like_has_saturating_yaw_dampers_and_bump_stops() -> None:
    # the tabulated laws built from the preset: yaw damper force c·v up to the blow-off force,
    # bump stop zero inside the clearance and k·(Δ − clearance) beyond
    vehicle = vehicle_preset("etr500-like")
    model = build_vehicle_model(vehicle)
    kinds = model.element_nonlinear_kind
    assert np.count_nonzero(kinds == 2) == 4 and np.count_nonzero(kinds == 1) == 2
    yaw_table = int(model.element_table[kinds == 2][0])
    x = model.table_x[yaw_table, : model.table_n[yaw_table]]
    f = model.table_f[yaw_table, : model.table_n[yaw_table]]
    v_s = vehicle.yaw_damper_saturation_force_n / vehicle.yaw_damper_damping_n_s_per_m
    assert_allclose(np.interp(0.5 * v_s, x, f), 0.5 * vehicle.yaw_damper_saturation_force_n)
    assert_allclose(np.interp(v_s, x, f), vehicle.yaw_damper_saturation_force_n)
    bump = int(model.element_table[kinds == 1][0])
    xb = model.table_x[bump, : model.table_n[bump]]
    fb = model.table_f[bump, : model.table_n[bump]]
    c0 = vehicle.lateral_bump_stop_clearance_m
    assert np.interp(0.9 * c0, xb, fb) == 0.0
    assert_allclose(
        np.interp(c0 + 0.01, xb, fb), vehicle.lateral_bump_stop_stiffness_n_per_m * 0.01
    )


def test_steady_curving_shortcut_matches_full_integration() -> None:
    # The shortcut copies the last output row over the steady part of the full curve. Against
    # full time integration: same output times, the same contact outputs outside the skipped
    # span (state identical before it), and the wheel-load-weighted creepage (a wear proxy)
    # within 2 % (the wear tolerance for a shortcut; measured 0.0x % in
    # bench/results/dynamics.json with FASTSIM and the R8T law).
    from profcon_core import geometry, profiles
    from profcon_core.dynamics.contact_table import from_geometry

    geo = geometry.contact_table(
        profiles.builtin("s1002"), profiles.builtin("60e1"), rail_inclination=1.0 / 20.0
    )
    table = from_geometry(geo)
    model = build_vehicle_model(vehicle_preset("etr500-like"))
    case = direttissima_mission(tangent_m=60.0).cases[0]
    full = simulate_case(model, table, case, output_step_s=0.02)
    short = simulate_case(model, table, case, output_step_s=0.02, steady_shortcut=True)
    assert short.extra["skipped_m"] > 100.0
    assert short.n_steps < full.n_steps
    assert_allclose(short.time_s, full.time_s, atol=1e-9)
    first_skip = int(np.argmax(short.state[1:, 0] == short.state[:-1, 0]))
    assert_allclose(short.contact[:first_skip], full.contact[:first_skip], rtol=1e-9, atol=1e-6)
    n_full = full.output("normal_force_n")
    n_short = short.output("normal_force_n")
    proxy_full = (n_full * np.abs(full.output("creepage_lat"))).sum()
    proxy_short = (n_short * np.abs(short.output("creepage_lat"))).sum()
    assert_allclose(proxy_short, proxy_full, rtol=2e-2)


def test_the_shortcut_compares_rows_whatever_the_output_step() -> None:
    # about 20 m of track, and never fewer than one row past the first: at 45 m/s with a 1 s
    # output step the rounding gave none, and one row compared with itself was "steady"
    # (a review skipped 1755 m of a case so, with no probe at all)
    from profcon_core.dynamics.simulate import _probe_rows

    assert _probe_rows(50.0, 0.02) == 20
    assert _probe_rows(45.0, 1.0) == 1
    assert _probe_rows(10.0, 0.5) == 4


def test_active_contacts_flattens_every_recorded_contact() -> None:
    # the flat view for the local contact analysis has one entry per active contact and row,
    # weighted by the distance rolled per output step (v × output step)
    model = build_vehicle_model(vehicle_preset("manchester-coach"))
    result = simulate_case(model, TABLE, _curve_case(1000.0, 100.0, 0.8), output_step_s=0.05)
    flat = result.active_contacts()
    n_active = int((result.output("active") > 0.5).sum())
    assert flat["normal_force_n"].size == n_active
    assert np.all(flat["normal_force_n"] > 0.0) and np.all(flat["a_mm"] > 0.0)
    assert_allclose(flat["distance_rolled_m"], 0.05 * result.speed_m_per_s)
    row, ws, wheel, slot = flat["row"][7], flat["wheelset"][7], flat["wheel"][7], flat["slot"][7]
    assert flat["creepage_lat"][7] == result.output("creepage_lat")[row, ws, wheel, slot]


def test_roll_moment_balance_of_the_whole_vehicle_gives_the_load_transfer() -> None:
    # Statics of the whole vehicle about the track centre line at rail level (no curvature, so
    # all bodies share one frame: a 1e6 m 'curve' with 80 mm cant): the moment of the wheel
    # loads, Σ [l0 (Q_L − Q_R) + y_w (Q_L + Q_R)], balances the moments of the weights at the
    # bodies' lateral offsets and of the lateral load m a_y at the centre-of-gravity heights
    # (lateral contact forces act at rail level). Exact statics; 0.5 % for the residual body
    # oscillations (0.1 % measured). Before the suspension forces were applied at the midpoint
    # of their attachment points this balance was off by 18 % (an element couple P·Δ).
    vehicle = vehicle_preset("manchester-coach")
    model = build_vehicle_model(vehicle)
    sections = (TrackSection("transition", 50.0), TrackSection("curve", 500.0, 1e6, 80.0, 1))
    case = MissionCase("cant", sections, 30.0)
    result = simulate_case(model, TABLE, case, output_step_s=0.02)
    steady = (result.distance_m > 400.0) & (result.distance_m < 520.0)  # all wheelsets in
    q = result.wheel[steady, :, :, 1].mean(axis=0)
    state = result.state[steady].mean(axis=0)
    transfer = (vehicle.contact_semi_spacing_m * (q[:, 0] - q[:, 1])).sum()
    transfer += (state[0:8:2] * q.sum(axis=1)).sum()
    roll = -math.asin(0.08 / 1.5)
    g = STANDARD_GRAVITY_M_PER_S2
    a_y = -(30.0**2 / 1e6) * math.cos(roll) - g * math.sin(roll)
    y = np.concatenate([state[0:8:2], state[8:17:3]])
    heights = np.array(
        [vehicle.nominal_rolling_radius_m] * 4
        + [vehicle.bogie_cg_height_m] * 2
        + [vehicle.carbody_cg_height_m]
    )
    moments = (model.mass_kg * (g * math.cos(roll) * y + heights * a_y)).sum()
    assert_allclose(transfer, moments, rtol=5e-3)


def test_the_rk4_kernel_is_classical_rk4_on_the_right_hand_side_stage_by_stage() -> None:
    # the kernel keeps the track under the bodies between stages at one time (RK4's two
    # mid-step stages): it must still integrate dx/dt = f(t, x) as classical RK4 does, stage
    # by stage from fresh evaluations, here over a transition on irregular track, where the
    # track changes within every step
    from profcon_core.dynamics import _dynamics_kernels as kernels
    from profcon_core.track import IrregularitySpec

    model = build_vehicle_model(vehicle_preset("etr500-like"))
    curve = _curve_case(1000.0, 100.0, 0.8)
    case = dataclasses.replace(  # into the transition only: the conical table spans +-20 mm
        curve, sections=curve.sections[:2], irregularities=IrregularitySpec(level="low", seed=3)
    )
    dt = 2e-3
    from bench.instructions import kernel_arguments

    arguments = kernel_arguments(model, TABLE, case, step_s=dt, output_step_s=dt)
    x0, t0 = arguments[0], arguments[1]
    body = arguments[5:-5]
    start_m = 25.0  # the tangent's end: the transition starts at 30 m
    steps = int((45.0 - start_m) / case.speed_m_per_s / dt)
    state = x0.copy()
    rows = steps + 1
    outputs = [np.zeros((rows, *a.shape[1:])) for a in arguments[-5:-1]] + [np.zeros(rows)]
    t_start = t0 + start_m / case.speed_m_per_s
    final, _, converged = kernels.integrate_rk4(state, t_start, dt, steps, 1, *body, *outputs)
    assert converged

    def rk4(stale_mid_stage: bool) -> np.ndarray:
        x = x0.copy()
        for step in range(steps):
            t = t_start + step * dt
            k1 = kernels.rhs_once(t, x, *body)
            k2 = kernels.rhs_once(t + 0.5 * dt, x + 0.5 * dt * k1, *body)
            t3 = t if stale_mid_stage else t + 0.5 * dt
            k3 = kernels.rhs_once(t3, x + 0.5 * dt * k2, *body)
            k4 = kernels.rhs_once(t + dt, x + dt * k3, *body)
            x = x + dt / 6.0 * (k1 + 2.0 * k2 + 2.0 * k3 + k4)
        return x

    scale = np.maximum(np.abs(rk4(False)), 1e-12)
    error = np.max(np.abs(final - rk4(False)) / scale)
    stale = np.max(np.abs(rk4(True) - rk4(False)) / scale)
    assert error < 1e-9, error
    assert stale > 1e3 * 1e-9, stale  # a stage on a stale track is seen
