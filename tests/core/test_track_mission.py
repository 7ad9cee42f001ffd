"""Mission track: Table 3 of Braghin et al. 2006, geometry sampling, irregularities."""

from __future__ import annotations

import dataclasses
import math
from typing import Any

import numpy as np
import pytest
from numpy.testing import assert_allclose

from profcon_core.track import (
    DIRETTISSIMA_TABLE3,
    IrregularitySpec,
    MissionCase,
    TrackSection,
    direttissima_mission,
    mirror_partners,
    psd_erri_b176,
    sample_track,
    speed_for_cant_deficiency,
)


def test_direttissima_has_the_five_curves_of_table3_in_both_directions() -> None:
    # Braghin et al. 2006, Table 3 (radii, cant, lengths, occurrence, a_nc)
    mission = direttissima_mission()
    assert len(mission.cases) == 10
    assert math.isclose(sum(c.share for c in mission.cases), 1.0, rel_tol=1e-12)
    radii = [row[0] for row in DIRETTISSIMA_TABLE3]
    assert radii == [2900.0, 3000.0, 3700.0, 4000.0, 5800.0]
    assert [row[4] for row in DIRETTISSIMA_TABLE3] == [0.33, 0.28, 0.16, 0.17, 0.06]
    first = mission.cases[0]
    curve = [s for s in first.sections if s.kind == "curve"][0]
    assert (curve.radius_m, curve.cant_mm, curve.length_m) == (2900.0, 125.0, 720.0)
    assert [s.length_m for s in first.sections if s.kind == "transition"] == [230.0, 230.0]
    directions = {[s for s in c.sections if s.kind == "curve"][0].direction for c in mission.cases}
    assert directions == {1, -1}


def test_tangent_share_is_the_straight_fraction_of_the_line_length() -> None:
    # the mission stands for Σ share·length of line: the straight case must be that fraction
    # of it, and the curves keep Table 3's relative occurrence
    plain = direttissima_mission()
    mission = direttissima_mission(tangent_share=0.6, tangent_case_m=800.0)
    assert len(mission.cases) == 11
    assert math.isclose(sum(c.share for c in mission.cases), 1.0, rel_tol=1e-12)
    tangent = mission.cases[-1]
    assert [s.kind for s in tangent.sections] == ["tangent"]
    line_m = sum(c.share * c.length_m for c in mission.cases)
    assert math.isclose(tangent.share * tangent.length_m / line_m, 0.6, rel_tol=1e-12)
    ratios = [a.share / b.share for a, b in zip(mission.cases[:-1], plain.cases, strict=True)]
    assert max(ratios) - min(ratios) < 1e-12
    with pytest.raises(ValueError, match="tangent_share"):
        direttissima_mission(tangent_share=1.0)


def test_speed_reproduces_the_non_compensated_acceleration() -> None:
    # METHOD.md §1: a_nc = v²/R − g h/s with s = 1.5 m; inverse of the function under test
    for radius, cant, _, _, _, a_nc in DIRETTISSIMA_TABLE3:
        v = speed_for_cant_deficiency(radius, cant, a_nc)
        assert math.isclose(v * v / radius - 9.80665 * cant / 1500.0, a_nc, rel_tol=1e-12)
    # all five curves of the line are run at about 250 km/h (paper §6.1: mean prescribed speeds)
    speeds = [speed_for_cant_deficiency(r[0], r[1], r[5]) * 3.6 for r in DIRETTISSIMA_TABLE3]
    assert_allclose(speeds, 250.0, atol=1.0)


def test_sampled_curve_turns_by_its_angle_and_cant_has_the_right_sign() -> None:
    # heading after a curve with linear transitions: (L_curve + L_transition)/R (integral of κ)
    sections = [
        TrackSection("transition", 100.0),
        TrackSection("curve", 300.0, 1000.0, 120.0, 1),
        TrackSection("transition", 100.0),
    ]
    track = sample_track(sections, step_m=0.25, lead_m=20.0)
    assert_allclose(track.heading_rad[-1], (300.0 + 100.0) / 1000.0, rtol=1e-3)
    mid = np.searchsorted(track.s_m, 20.0 + 250.0)
    assert math.isclose(track.curvature_per_m[mid], 1e-3)
    # left curve: the outer (right) rail is raised → negative track roll (module convention)
    assert math.isclose(track.roll_rad[mid], -math.asin(0.120 / 1.5))


def test_the_lead_track_carries_on_a_curve_that_begins_or_ends_the_sections() -> None:
    # the lead is for the bodies ahead of and behind the reference point: straight after a
    # transition that runs out to straight track, the curve itself after a curve (a step
    # to straight track there would be a kink no real track has)
    curve = TrackSection("curve", 200.0, 1000.0, 120.0, 1)
    ending = sample_track([TrackSection("transition", 100.0), curve], step_m=0.5, lead_m=20.0)
    after = ending.s_m >= 20.0 + 300.0
    assert np.all(ending.curvature_per_m[after] == 1e-3)
    assert np.all(ending.roll_rad[after] == curve.track_roll_rad)
    assert np.all(ending.curvature_per_m[ending.s_m < 20.0] == 0.0)  # before the transition
    starting = sample_track([curve, TrackSection("transition", 100.0)], step_m=0.5, lead_m=20.0)
    assert np.all(starting.curvature_per_m[starting.s_m < 20.0] == 1e-3)
    assert np.all(starting.curvature_per_m[starting.s_m >= 20.0 + 300.0] == 0.0)


def test_mirrored_case_flips_curvature_and_cant() -> None:
    case = direttissima_mission(directions=(1,)).cases[0]
    a = sample_track(case.sections)
    b = sample_track(case.mirrored().sections)
    assert_allclose(a.curvature_per_m, -b.curvature_per_m)
    assert_allclose(a.roll_rad, -b.roll_rad)


def test_mirrored_case_runs_on_the_mirror_image_of_its_irregularities() -> None:
    # y -> -y: the curve turns the other way, alignment and cross-level change sign
    spec = IrregularitySpec(seed=5)
    case = direttissima_mission(directions=(1,), irregularities=spec).cases[0]
    mirror = case.mirrored()
    assert mirror.irregularities == IrregularitySpec(seed=5, mirrored=True)
    assert mirror.mirrored().irregularities == spec
    a = sample_track(case.sections, irregularities=case.irregularities)
    b = sample_track(mirror.sections, irregularities=mirror.irregularities)
    # exactly: negating a float only flips its sign bit, and the cant sums alike
    assert np.array_equal(a.alignment_m, -b.alignment_m)
    assert np.array_equal(a.roll_rad, -b.roll_rad)
    assert np.array_equal(a.lateral_m, -b.lateral_m)
    # only the curves turn: a tangent or a transition has no hand
    assert [s.direction for s in mirror.sections] == [
        -s.direction if s.kind == "curve" else s.direction for s in case.sections
    ]


def test_a_longer_tail_extends_the_track_and_changes_nothing_before_it() -> None:
    # The dynamics integrate to a whole output step past a case's end and sample that much
    # more track (a 0.5 s output step ran the leading wheelsets 20 m off a 16 m lead); the
    # track the runs already had must stay the same to the bit, or every result moves.
    case = direttissima_mission(directions=(1,), irregularities=IrregularitySpec(seed=3)).cases[0]
    short = sample_track(case.sections, lead_m=16.0, irregularities=case.irregularities)
    long = sample_track(case.sections, lead_m=16.0, tail_m=51.0, irregularities=case.irregularities)
    n = short.s_m.size
    assert long.s_m[-1] == pytest.approx(short.s_m[-1] + 35.0, abs=0.5)
    for name in ("s_m", "curvature_per_m", "roll_rad", "heading_rad", "lateral_m", "alignment_m"):
        assert np.array_equal(getattr(long, name)[:n], getattr(short, name)), name
    with pytest.raises(ValueError, match="tail_m"):
        sample_track(case.sections, tail_m=-1.0)


def test_mirror_partners_are_the_two_hands_of_each_curve() -> None:
    spec = IrregularitySpec(seed=3)
    both = direttissima_mission(irregularities=spec, tangent_share=0.5).cases
    # Table 3 gives each curve left then right; the straight case has no partner
    assert mirror_partners(both) == (None, 0, None, 2, None, 4, None, 6, None, 8, None)
    assert mirror_partners(direttissima_mission(directions=(1,)).cases) == (None,) * 5
    # a seed of its own or another name does not part a pair; any other difference does
    left, right = both[0], both[1]
    reseeded = dataclasses.replace(right, name="x", irregularities=IrregularitySpec(seed=99))
    assert mirror_partners((left, reseeded)) == (None, 0)
    for changed in (
        dataclasses.replace(right, speed_m_per_s=right.speed_m_per_s + 1.0),
        dataclasses.replace(right, friction_coefficient=0.2),
        dataclasses.replace(left, name="x"),  # the same hand
        dataclasses.replace(right, irregularities=IrregularitySpec(level="high")),
    ):
        assert mirror_partners((left, changed)) == (None, None)
    # one partner each: a third copy of the right curve stays alone
    assert mirror_partners((left, right, right)) == (None, 0, None)
    # straight track run both ways is its own mirror image: the two halves pair
    tangent = MissionCase("t", (TrackSection("tangent", 500.0),), 50.0, 0.5)
    assert mirror_partners((tangent, tangent.mirrored())) == (None, 0)


def test_erri_b176_psd_limits_and_seeded_irregularities() -> None:
    # ERRI B176 alignment PSD → A_a/Ω_r² at Ω → 0 (Ω ≪ Ω_r < Ω_c) and A_a Ω_c²/Ω⁴ at Ω ≫ Ω_c;
    # A_a = 2.119e-7 / 6.125e-7 and A_v = 4.032e-7 / 1.080e-6 m rad (low / high), cross-level
    # with A_v: Guo, Xia, De Roeck & Liu, Comput. Struct. 112-113 (2012) 205-216, and the
    # public transcriptions cited in docs/dynamics.md (the B176 report was not reachable)
    a = 2.119e-7
    low, _ = psd_erri_b176([1e-6])
    high, _ = psd_erri_b176([1e3])
    assert_allclose(low, a / 0.0206**2, rtol=1e-6)
    assert_allclose(high, a * 0.8246**2 / 1e12, rtol=1e-5)
    hi_level, hi_cross = psd_erri_b176([0.5], level="high")
    lo_level, lo_cross = psd_erri_b176([0.5])
    assert_allclose(hi_level / lo_level, 6.125 / 2.119, rtol=1e-12)
    assert_allclose(hi_cross / lo_cross, 10.80 / 4.032, rtol=1e-12)
    # cross-level → (A_v/b²) Ω²/(Ω_r² Ω_s²) at Ω ≪ Ω_r (its own low-frequency limit)
    _, cross_low = psd_erri_b176([1e-6])
    assert_allclose(cross_low, 4.032e-7 / 0.75**2 * 1e-12 / (0.0206**2 * 0.438**2), rtol=1e-6)
    spec = IrregularitySpec(seed=3)
    case = MissionCase("t", (TrackSection("tangent", 2000.0),), 50.0, irregularities=spec)
    t1 = sample_track(case.sections, irregularities=spec)
    t2 = sample_track(case.sections, irregularities=spec)
    assert_allclose(t1.alignment_m, t2.alignment_m)
    # the variance of a sum of cosines equals the PSD integral over the band (Parseval)
    w = np.linspace(2 * np.pi / 150.0, 2 * np.pi / 3.0, 20001)
    s_a, _ = psd_erri_b176(w)
    variance = np.trapezoid(s_a, w)
    assert_allclose(np.var(t1.alignment_m), variance, rtol=0.3)  # one random realisation


def test_bad_sections_are_rejected_with_the_field_name() -> None:
    with pytest.raises(ValueError, match="length_m"):
        TrackSection("tangent", -1.0)
    with pytest.raises(ValueError, match="radius_m"):
        TrackSection("curve", 10.0, math.inf)
    with pytest.raises(ValueError, match="direction"):
        TrackSection("curve", 10.0, 100.0, 0.0, 0)
    with pytest.raises(ValueError, match="shares must sum to 1"):
        from profcon_core.track import Mission

        Mission("m", (MissionCase("a", (TrackSection("tangent", 1.0),), 1.0, share=0.5),))


def test_rotated_cosine_sum_equals_the_direct_sum() -> None:
    # naive oracle: the textbook sum of cosines with numpy, on a uniform and a non-uniform grid
    from profcon_core.track import _irregularity_kernels as k

    rng = np.random.default_rng(7)
    w = np.linspace(2 * np.pi / 150.0, 2 * np.pi / 3.0, 400)
    amplitude = rng.uniform(0.0, 1e-3, w.size)
    phase = rng.uniform(0.0, 2 * np.pi, w.size)
    s = 120.0 + 0.5 * np.arange(5001)
    direct = np.cos(np.outer(s, w) + phase) @ amplitude
    rotated = k.cosine_sum_uniform(s[0], 0.5, s.size, w, amplitude, phase)
    assert np.max(np.abs(rotated - direct)) < 1e-12 * amplitude.sum()
    uneven = np.sort(rng.uniform(0.0, 900.0, 777))
    assert_allclose(
        k.cosine_sum(uneven, w, amplitude, phase),
        np.cos(np.outer(uneven, w) + phase) @ amplitude,
        rtol=0,
        atol=1e-12 * amplitude.sum(),
    )
    spec = IrregularitySpec(seed=5)
    from profcon_core.track.irregularities import irregularity_profiles

    a_uniform, _ = irregularity_profiles(s, spec)
    a_uneven, _ = irregularity_profiles(np.append(s, s[-1] + 0.75), spec)  # direct path
    assert_allclose(a_uniform, a_uneven[:-1], rtol=0, atol=1e-14)


def _tangent_run(length_m: float) -> tuple[Any, MissionCase]:
    from profcon_core.dynamics import build_vehicle_model
    from profcon_core.dynamics.simulate import simulate_case
    from profcon_core.reference.conical_wheelset import conical_contact_table
    from profcon_core.vehicle import vehicle_preset

    case = MissionCase("tangent", (TrackSection("tangent", length_m),), 40.0, share=0.25)
    model = build_vehicle_model(vehicle_preset("manchester-coach"))
    table = conical_contact_table(conicity=0.15, flange_clearance_mm=7.0)
    return simulate_case(model, table, case, step_s=2e-3, output_step_s=0.05), case


@pytest.mark.parametrize("length_m", [30.0, 31.7])
def test_a_case_run_rolls_the_case_length_in_the_wear(length_m: float) -> None:
    # A run has output rows at both ends of its time (0 and the duration rounded up to whole
    # output steps), and each row stood for one output step of rolling: a case's rows rolled
    # one output step (and the rounding) more than the case. Weighted, they roll its length.
    from profcon_core.lifecycle.mission import weighted_to_case

    run, case = _tangent_run(length_m)
    flat = weighted_to_case(run, case).active_contacts()
    one_wheel = (flat["wheelset"] == 0) & (flat["wheel"] == 0)
    assert np.unique(flat["row"][one_wheel]).size == run.contact.shape[0]  # a contact each row
    assert flat["distance_rolled_m"][one_wheel].sum() == pytest.approx(length_m, rel=1e-12)
    unweighted = run.active_contacts()["distance_rolled_m"][one_wheel].sum()
    assert unweighted > length_m + 0.05 * 40.0 - 1e-9  # the bias the weighting corrects
    assert weighted_to_case(run, case).share == run.share == case.share


def test_the_case_weights_integrate_a_piecewise_linear_wear_rate_exactly() -> None:
    # The trapezoidal rule is exact for a rate linear between the rows: on rows s_i = i h over
    # [0, L] (L = 30 m, 15 steps of 2 m), a rate that starts at s = 10 m, as on a curve after
    # a tangent, f = max(0, s - 10 m), integrates to 20²/2 = 200. The rows counted as whole
    # steps gave 220 (+10 %), and scaled to the case's length only, 206.25 (+3 %).
    from profcon_core.dynamics.simulate import CONTACT_OUTPUTS
    from profcon_core.lifecycle.mission import weighted_to_case

    run, case = _tangent_run(30.0)
    s_m = np.arange(run.contact.shape[0]) * 0.05 * 40.0
    assert s_m[-1] == pytest.approx(30.0)
    rate = np.maximum(0.0, s_m - 10.0)  # any per-row quantity: the wear is linear in rows
    contact = run.contact.copy()
    contact[:, 0, 0, :, CONTACT_OUTPUTS.index("normal_force_n")] = rate[:, None]
    weighted = weighted_to_case(dataclasses.replace(run, contact=contact), case)
    flat = weighted.active_contacts()
    mine = (flat["wheelset"] == 0) & (flat["wheel"] == 0)
    assert mine.sum() == run.contact.shape[0]  # one contact a row: the rate counted once
    total = float(np.sum(flat["distance_rolled_m"][mine] * flat["normal_force_n"][mine]))
    assert total == pytest.approx(20.0**2 / 2.0, rel=1e-12)
