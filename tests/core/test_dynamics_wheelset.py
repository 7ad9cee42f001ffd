"""Single-wheelset dynamics against closed-form results for conical wheels (and the rig mode)."""

from __future__ import annotations

import math

import numpy as np
import pytest
from numpy.testing import assert_allclose

from profcon_core.dynamics import (
    CONTACT_OUTPUTS,
    RigCondition,
    simulate_case,
    simulate_roller_rig,
    single_wheelset_model,
)
from profcon_core.dynamics.simulate import MAX_STEP_REDUCTION, creep_step_limit
from profcon_core.reference.conical_wheelset import (
    conical_contact_table,
    klingel_wavelength_m,
    klingel_wavelength_with_roll_m,
    pure_rolling_shift_m,
)
from profcon_core.track import MissionCase, TrackSection, speed_for_cant_deficiency

R0, L0, LAMBDA = 0.46, 0.75, 0.2


def _wavelength(result) -> np.ndarray:
    y = result.wheelset_lateral_m[:, 0]
    s = result.distance_m
    i = np.flatnonzero((y[:-1] < 0.0) & (y[1:] >= 0.0))
    crossings = s[i] - y[i] * (s[i + 1] - s[i]) / (y[i + 1] - y[i])
    return np.diff(crossings)


def _free_run(table, speed=5.0, length=45.0):
    model = single_wheelset_model()
    x0 = np.zeros(model.n_states)
    x0[0] = 1e-4  # 0.1 mm: small amplitude, linear creep regime
    case = MissionCase("free", (TrackSection("tangent", length),), speed)
    return simulate_case(model, table, case, step_s=5e-4, output_step_s=2e-3, initial_state=x0)


def test_klingel_wavelength_of_a_free_conical_wheelset() -> None:
    # Klingel (1883): L = 2π √(r0 l0 / λ) = 8.25 m for r0 0.46, l0 0.75, λ 0.2, from the
    # kinematic model (no roll). At 5 m/s inertia is negligible against the creep forces, and
    # linear interpolation of the crossings on a 1 cm output grid is far below 0.5 %.
    table = conical_contact_table(conicity=LAMBDA, include_roll=False)
    result = _free_run(table)
    assert result.converged
    waves = _wavelength(result)
    assert waves.size >= 3
    expected = klingel_wavelength_m(R0, L0, LAMBDA)
    assert math.isclose(expected, 8.25, abs_tol=0.005)
    assert_allclose(waves, expected, rtol=5e-3)


def test_kinematic_wavelength_with_roll_follows_the_roll_corrected_formula() -> None:
    # With the rigid knife-edge roll φ = λ y / l0 the contact points slip laterally faster,
    # L = 2π √(r0 l0 (1 + r0 λ/l0 + λ²)/λ) (derived in profcon_core.reference.conical_wheelset);
    # same numerical tolerance as the Klingel test.
    result = _free_run(conical_contact_table(conicity=LAMBDA))
    assert_allclose(_wavelength(result), klingel_wavelength_with_roll_m(R0, L0, LAMBDA), rtol=5e-3)


def _curving(direction: int, speed: float, cant_mm: float, radius=1000.0):
    table = conical_contact_table(conicity=LAMBDA)
    # a yaw spring and a lateral damper to the track frame keep the wheelset stable; with no
    # lateral load they do not move the steady state (ψ → 0, ξ → 0 on both wheels)
    model = single_wheelset_model(lateral_damping_n_s_per_m=1e5, yaw_stiffness_n_m_per_rad=1e6)
    sections = (
        TrackSection("tangent", 5.0),
        TrackSection("transition", 20.0),
        TrackSection("curve", 200.0, radius, cant_mm, direction),
    )
    result = simulate_case(
        model, table, MissionCase("c", sections, speed), step_s=1e-3, output_step_s=0.1
    )
    assert result.converged
    return result


@pytest.mark.parametrize("direction", [1, -1])
def test_pure_rolling_line_in_a_curve(direction: int) -> None:
    # |y0| = r0 l0 / (λ R) towards the outer rail (Wickens 2003 §2.2). 5 m/s on a 1000 m curve
    # without cant: lateral load m v²/R = 45 N, whose creep-force balance moves y by < 0.1 %;
    # read 150 m into the full curve, once transients have decayed. Tolerance: the 1 %.
    result = _curving(direction, 5.0, 0.0)
    expected = -direction * pure_rolling_shift_m(R0, L0, LAMBDA, 1000.0)
    rows = (result.distance_m > 150.0) & (result.distance_m < 215.0)
    assert_allclose(result.wheelset_lateral_m[rows, 0], expected, rtol=1e-2)


def test_pure_rolling_line_at_the_balancing_speed_with_cant() -> None:
    # Cant 100 mm at the speed with a_nc = 0 (25.6 m/s): again r0 l0 / (λ R), 1 %.
    speed = speed_for_cant_deficiency(1000.0, 100.0, 0.0)
    result = _curving(1, speed, 100.0)
    rows = (result.distance_m > 150.0) & (result.distance_m < 215.0)
    assert_allclose(
        result.wheelset_lateral_m[rows, 0], -pure_rolling_shift_m(R0, L0, LAMBDA, 1000.0), rtol=1e-2
    )


def test_left_and_right_curves_are_mirror_images() -> None:
    # symmetry of the equations: y → −y, ψ → −ψ, left ↔ right wheel; round-off only
    left = _curving(1, 20.0, 0.0)
    right = _curving(-1, 20.0, 0.0)
    assert_allclose(left.wheelset_lateral_m, -right.wheelset_lateral_m, atol=1e-12)
    assert_allclose(left.angle_of_attack_rad, -right.angle_of_attack_rad, atol=1e-12)
    n = CONTACT_OUTPUTS.index("normal_force_n")
    assert_allclose(left.contact[:, 0, 0, :, n], right.contact[:, 0, 1, :, n], rtol=1e-9)


def test_centred_wheelset_on_ideal_straight_track_has_no_creepage() -> None:
    # ideal straight track, centred: ξ = η = 0 and no longitudinal force; each wheel carries
    # only the spin creep force of its cone, equal and opposite, so the net lateral force is 0
    table = conical_contact_table(conicity=LAMBDA)
    model = single_wheelset_model()
    result = simulate_case(model, table, MissionCase("s", (TrackSection("tangent", 50.0),), 30.0))
    xi = result.output("creepage_long")
    eta = result.output("creepage_lat")
    assert np.max(np.abs(xi)) < 1e-12 and np.max(np.abs(eta)) < 1e-12
    assert np.max(np.abs(result.output("creep_force_long_n"))) < 1e-6
    fy = result.output("creep_force_lat_n")
    assert_allclose(fy[:, 0, 0], -fy[:, 0, 1], atol=1e-6)
    assert np.max(np.abs(result.wheelset_lateral_m)) < 1e-12


def test_roller_rig_lateral_force_balance_and_flange_contact() -> None:
    # Roller rig: imposed loads, lateral force and yaw. In the steady state the lateral contact
    # forces balance the applied force (quasi-static equilibrium, to 1 %); the flanged wheel
    # takes Y/Q > 0 on its flange side.
    table = conical_contact_table(conicity=0.05, flange_clearance_mm=7.0)
    model = single_wheelset_model(lateral_damping_n_s_per_m=2e5)
    conditions = [
        RigCondition(60e3, 60e3, 0.0, 0.0, speed_m_per_s=10.0, distance_m=20.0, name="centred"),
        RigCondition(60e3, 60e3, 20e3, 0.0, speed_m_per_s=10.0, distance_m=60.0, name="push"),
    ]
    first, second = simulate_roller_rig(model, table, conditions, output_step_s=0.05)
    assert first.converged and second.converged
    assert np.max(np.abs(first.output("creep_force_long_n"))) < 1e-6
    y_side = second.wheel[-1, 0, :, 0]  # Y per wheel, positive towards the track centre
    lateral = -y_side[0] + y_side[1]  # in track axes (+ left)
    assert_allclose(lateral, -20e3, rtol=1e-2)
    assert second.wheelset_lateral_m[-1, 0] > 7e-3  # pushed left onto the left flange
    assert second.wheel[-1, 0, 0, 2] > 0.2  # Y/Q of the flanging wheel
    assert second.output("wheel_position_mm")[-1, 0, 0, 0] < -7.0  # on the flange root side
    assert_allclose(second.wheel[-1, 0, :, 1].sum(), 120e3, rtol=1e-2)


def test_standing_wheelset_has_no_creep_forces_and_carries_the_imposed_loads() -> None:
    # v = 0: no rolling, no creepage (Kalker's theory is for rolling); the imposed wheel loads
    # are carried as normal forces N cos δ = Q (single tread contact, no creep force). The
    # unequal loads on the cone push the wheelset sideways and nothing resists at v = 0: it
    # leaves the +-20 mm table after 0.13 s, so the test stops at 0.05 s (about 3 mm)
    table = conical_contact_table(conicity=LAMBDA)
    model = single_wheelset_model()
    (result,) = simulate_roller_rig(
        model, table, [RigCondition(50e3, 70e3, speed_m_per_s=0.0, duration_s=0.05)]
    )
    assert np.all(result.output("creep_force_long_n") == 0.0)
    assert np.all(result.output("creep_force_lat_n") == 0.0)
    delta = result.output("contact_angle_rad")[-1, 0, :, 0]
    n = result.output("normal_force_n")[-1, 0, :, 0]
    assert_allclose(n * np.cos(delta), [50e3, 70e3], rtol=1e-9)


def test_roller_radius_shrinks_the_contact_ellipse_in_the_rolling_direction() -> None:
    # Hertz: a larger A (wheel + roller curvature in the rolling direction) shortens a; with a
    # roller as large as the wheel (A doubled) a/b must fall (Hertz's ellipse, METHOD.md §2)
    from profcon_core import geometry, profiles
    from profcon_core.dynamics.contact_table import from_geometry

    geo = geometry.contact_table(
        profiles.builtin("s1002"),
        profiles.builtin("60e1"),
        y_min_mm=-2.0,
        y_max_mm=2.0,
        y_step_mm=0.5,
    )
    track = from_geometry(geo)
    rig = from_geometry(geo, roller_radius_mm=460.0)
    i = int(np.argmin(np.abs(track.lateral_shift_mm)))
    ratio_track = track.data[i, 0, 0, 6] / track.data[i, 0, 0, 7]
    ratio_rig = rig.data[i, 0, 0, 6] / rig.data[i, 0, 0, 7]
    assert ratio_rig < ratio_track
    with pytest.raises(ValueError, match="roller_radius_mm"):
        from_geometry(geo, roller_radius_mm=-1.0)


def test_geometry_table_adapter_keeps_the_pair_symmetric() -> None:
    # S1002 on 60E1 is a symmetric pair: after the convention change (y to the left) the
    # table must equal its own mirror image (left ↔ right, y → −y) up to the contact search's
    # resolution (0.1 mm grid, 1e-10 mm roll tolerance of profcon_core.geometry)
    from profcon_core import geometry, profiles
    from profcon_core.dynamics.contact_table import from_geometry

    geo = geometry.contact_table(
        profiles.builtin("s1002"),
        profiles.builtin("60e1"),
        y_min_mm=-10.0,
        y_max_mm=10.0,
        y_step_mm=0.5,
    )
    table = from_geometry(geo)
    mirror = table.mirrored()
    assert_allclose(mirror.lateral_shift_mm, table.lateral_shift_mm)
    assert_allclose(mirror.roll_rad, table.roll_rad, atol=1e-9)

    # the rigid contact (smallest gap) of each wheel: same radius and angle in both tables
    def rigid(t, field):
        k = np.argmin(t.data[..., 0], axis=-1)
        return np.take_along_axis(t.data[..., field], k[..., None], axis=-1)[..., 0]

    for field in (1, 2):
        assert_allclose(rigid(mirror, field), rigid(table, field), atol=1e-6)
    # y > 0 moves the wheelset LEFT: the left wheel rolls on the larger radius
    i = int(np.searchsorted(table.lateral_shift_mm, 5.0))
    active = table.data[i, :, :, 0] < 1e-9
    assert table.data[i, 0, :, 2][active[0]].max() > table.data[i, 1, :, 2][active[1]].max()
    assert table.roll_rad[i] > 0.0


def test_a_step_beyond_the_creep_damping_limit_is_refused() -> None:
    # 50 ms RK4 steps at 2 m/s: the creep damping 2 f22/(m v) ≈ 4700 1/s is far beyond the
    # RK4 stability limit (dt·λ ≤ 2.78); saturation would keep such a run bounded but wrong,
    # so the wrapper refuses it up front, naming the limit
    table = conical_contact_table(conicity=LAMBDA)
    model = single_wheelset_model()
    x0 = np.zeros(model.n_states)
    x0[0] = 1e-3
    case = MissionCase("too-coarse", (TrackSection("tangent", 100.0),), 2.0)
    with pytest.raises(ValueError, match=r"step_s must be <= 0\.000[0-9]+ s at 2 m/s"):
        simulate_case(model, table, case, step_s=0.05, output_step_s=0.05, initial_state=x0)


def test_adapt_step_runs_just_within_the_creep_damping_limit() -> None:
    # The same wheelset at 20 m/s: a step 1.5 times the RK4 limit is refused, but with
    # adapt_step the run takes the longest step within the limit that divides the output
    # step, and then equals a run given that step, to the bit; a step within the limit is
    # kept; one more than MAX_STEP_REDUCTION times the limit stays an error.
    table = conical_contact_table(conicity=LAMBDA)
    model = single_wheelset_model()
    x0 = np.zeros(model.n_states)
    x0[0] = 1e-3
    case = MissionCase("adapt", (TrackSection("tangent", 60.0),), 20.0)
    shear = 80.8e3
    limit = creep_step_limit(model, (table,), 20.0, shear)
    # 2 f22 / (m v) at 20 m/s is of the order of 500 1/s: a limit of a few ms
    assert 1e-3 < limit < 2e-2
    output = 4.5 * limit
    coarse = 1.5 * limit
    with pytest.raises(ValueError, match="step_s must be <="):
        simulate_case(model, table, case, step_s=coarse, output_step_s=output, initial_state=x0)
    adapted = simulate_case(
        model, table, case, step_s=coarse, output_step_s=output, initial_state=x0, adapt_step=True
    )
    assert adapted.step_s == output / 5.0 <= limit < output / 4.0
    given = simulate_case(
        model, table, case, step_s=output / 5.0, output_step_s=output, initial_state=x0
    )
    assert np.array_equal(adapted.state, given.state)
    assert np.array_equal(adapted.time_s, given.time_s)
    fine = 0.5 * limit
    kept = simulate_case(
        model, table, case, step_s=fine, output_step_s=output, initial_state=x0, adapt_step=True
    )
    assert kept.step_s == fine
    with pytest.raises(ValueError, match="step_s must be <="):
        simulate_case(
            model,
            table,
            case,
            step_s=(MAX_STEP_REDUCTION + 0.5) * limit,
            output_step_s=10.0 * limit,
            initial_state=x0,
            adapt_step=True,
        )


def test_roller_rig_with_s1002_on_uic60_balances_the_applied_lateral_force() -> None:
    # The paper's rig (§5.1): S1002-type wheels on UIC60 heads, imposed loads, lateral force
    # and yaw. Invariants: in each steady condition the lateral contact forces balance the
    # applied force (1 %) and the vertical contact forces the imposed loads (1 %); a negative
    # yaw (heading to the right) moves the steady position to the right (−y).
    from profcon_core import geometry, profiles
    from profcon_core.dynamics.contact_table import from_geometry

    geo = geometry.contact_table(profiles.builtin("s1002"), profiles.builtin("uic60"))
    table = from_geometry(geo, roller_radius_mm=700.0)
    model = single_wheelset_model(lateral_damping_n_s_per_m=2e5)
    conditions = [
        RigCondition(80e3, 80e3, 10e3, 0.0, speed_m_per_s=20.0, distance_m=60.0),
        RigCondition(80e3, 80e3, 10e3, -2e-3, speed_m_per_s=20.0, distance_m=80.0),
    ]
    results = simulate_roller_rig(model, table, conditions, output_step_s=0.05)
    for result, condition in zip(results, conditions, strict=True):
        y_wheel = result.wheel[-1, 0, :, 0]
        assert_allclose(-y_wheel[0] + y_wheel[1], -condition.lateral_force_n, rtol=1e-2)
        assert_allclose(result.wheel[-1, 0, :, 1].sum(), 160e3, rtol=1e-2)
    assert np.all(results[1].output("normal_force_n")[-1, 0].sum(axis=-1) > 0.0)
    shift_0 = results[0].wheelset_shift_m[-1, 0]
    shift_1 = results[1].wheelset_shift_m[-1, 0]
    assert shift_1 < shift_0
