"""Profile update: smoothing of the wear increment and removal along the normal (S1002)."""

from __future__ import annotations

import numpy as np
import pytest

from profcon_core.lifecycle import LifecycleDivergence
from profcon_core.lifecycle.update import (
    SmoothingUpdater,
    arc_length_parameter,
    moving_average,
    triangular_average,
)
from profcon_core.profiles import builtin
from profcon_core.wear.depth import control_volume_edges


@pytest.fixture(scope="module")
def s1002() -> np.ndarray:
    return np.asarray(builtin("s1002").points_mm)


def test_no_wear_leaves_a_new_profile_unchanged(s1002: np.ndarray) -> None:
    # issue 6: "smoothing keeps a new profile unchanged (no wear -> no change)"
    points, removed = SmoothingUpdater()(s1002, np.zeros(len(s1002)))
    np.testing.assert_array_equal(points, s1002)
    assert not removed.any()


def test_moving_average_keeps_constants_and_area_on_a_non_uniform_grid() -> None:
    s = np.cumsum(np.random.default_rng(1).uniform(0.05, 0.3, 400))
    np.testing.assert_allclose(moving_average(s, np.full(s.size, 0.7), 2.0), 0.7, rtol=1e-12)
    bump = np.exp(-(((s - s.mean()) / 3.0) ** 2))
    averaged = moving_average(s, bump, 2.0)
    # a centred box filter keeps the area of a bump far from the ends (trapezoid rule on both)
    assert np.trapezoid(averaged, s) == pytest.approx(np.trapezoid(bump, s), rel=1e-3)


def test_tread_wear_lowers_the_tread_by_its_depth(s1002: np.ndarray) -> None:
    y = s1002[:, 0]
    increment = 0.1 * np.exp(-(((y - 5.0) / 6.0) ** 2))  # a smooth bump of tread wear
    points, removed = SmoothingUpdater()(s1002, increment)
    s = arc_length_parameter(s1002)
    # the filters are low-pass; a 6 mm wide bump is well above their 2 mm cut-off, so its
    # area along the profile is kept within 1 %
    assert np.trapezoid(removed, s) == pytest.approx(np.trapezoid(increment, s), rel=1e-2)
    at = np.argmin(np.abs(y - 5.0))
    # on the tread the normal is almost radial (slope < 1:20): z drops by the depth
    assert s1002[at, 1] - points[at, 1] == pytest.approx(removed[at], rel=2e-3)
    assert np.all(removed >= 0.0)


def test_removed_depth_is_what_the_update_removes_and_scales_with_the_increment(
    s1002: np.ndarray,
) -> None:
    # the loop sizes n on one mission's removed depth (loop.ProfileUpdater): that needs the
    # filters to be linear and the clip at 0 to commute with a positive factor
    y = s1002[:, 0]
    spike = np.where(np.abs(y - 12.0) < 0.3, 0.01, 0.0)  # a narrow deposit, mostly spread out
    deposit = spike + 0.002 * np.exp(-(((y + 30.0) / 3.0) ** 2))
    updater = SmoothingUpdater()
    one = updater.removed_depth(s1002, deposit)
    # linear up to round-off, measured against the peak (the spline's tails are tiny)
    scaled = updater.removed_depth(s1002, 37.0 * deposit)
    np.testing.assert_allclose(scaled, 37.0 * one, rtol=0.0, atol=1e-12 * 37.0 * one.max())
    _, removed = updater(s1002, deposit)
    np.testing.assert_array_equal(removed, one)
    assert one.max() < 0.5 * deposit.max()  # the spike is spread: the raw peak overstates it


def test_smoothing_damps_point_to_point_noise(s1002: np.ndarray) -> None:
    y = s1002[:, 0]
    smooth = 0.05 * np.exp(-(((y + 40.0) / 4.0) ** 2))
    noise = 0.02 * np.random.default_rng(7).uniform(0.0, 1.0, len(y))
    _, removed = SmoothingUpdater()(s1002, smooth + noise)
    residual = removed - smooth - 0.01  # the noise has mean 0.01 mm
    assert np.std(residual) < 0.2 * np.std(noise)


def test_an_impossible_update_is_a_divergence_error(s1002: np.ndarray) -> None:
    y = s1002[:, 0]
    # 30 mm removed around the flange tip (radius 12 mm) folds the offset curve on itself
    increment = np.where(np.abs(y + 55.0) < 6.0, 30.0, 0.0)
    with pytest.raises(LifecycleDivergence, match="lower the update threshold"):
        SmoothingUpdater(moving_average_window_mm=0.0, smoothing_cutoff_mm=0.0)(s1002, increment)


def _wave_response(filtered: np.ndarray, wave: np.ndarray, inner: np.ndarray) -> float:
    """Projection of a filtered wave on the wave, away from the ends (the transfer function)."""
    return float(np.dot(filtered[inner], wave[inner]) / np.dot(wave[inner], wave[inner]))


@pytest.mark.parametrize("wavelength", [0.7, 1.0, 1.2, 1.4, 1.6, 1.8, 2.5, 4.0, 8.0])
def test_the_moving_average_never_returns_a_wave_inverted(wavelength: float) -> None:
    # a flat window of width w passes a sinusoid of wavelength λ with sin(πw/λ)/(πw/λ), which is
    # negative for w/2 < λ < w (-0.22 at λ = 0.7 w): the loop would then deepen a ripple that
    # the wear levels (the 1.3-1.7 mm ripple of the session-4 Direttissima run, 2 mm window)
    s = np.arange(0.0, 120.0, 0.25)
    wave = np.sin(2.0 * np.pi * s / wavelength)
    inner = (s > 10.0) & (s < 110.0)
    flat = _wave_response(moving_average(s, wave, 2.0), wave, inner)
    triangular = _wave_response(triangular_average(s, wave, 2.0), wave, inner)
    assert triangular >= -1e-3
    if 1.0 < wavelength < 2.0:
        assert flat < -0.05  # the defect the triangular weights remove
    # waves longer than the window are damped alike: same second moment, w²/12
    if wavelength >= 4.0:
        assert triangular == pytest.approx(flat, abs=0.03)


def test_a_profile_ripple_that_the_wear_levels_decays_through_the_updates() -> None:
    # linear model of the loop's feedback: a ripple r standing proud of the profile takes more
    # wear where it is higher, w = w0 + beta r; each update removes the smoothed w. With a
    # filter whose transfer is never negative every wavelength decays; with the flat window the
    # waves between w/2 and w grow
    s = np.arange(0.0, 120.0, 0.25)
    ripple = 0.01 * np.sin(2.0 * np.pi * s / 1.4) + 0.01 * np.sin(2.0 * np.pi * s / 1.7)
    inner = (s > 20.0) & (s < 100.0)
    updater = SmoothingUpdater()
    # the earlier filter: the flat 2 mm window, then the same smoothing spline
    spline_only = SmoothingUpdater(moving_average_window_mm=0.0)
    r, r_flat = ripple.copy(), ripple.copy()

    def wear(ripple_now: np.ndarray) -> np.ndarray:
        # none where the ripple sinks below -w0 / beta: wear only removes material (the
        # updater refuses a negative increment), and the growing flat-window waves get there
        return np.maximum(0.05 + 2.0 * ripple_now, 0.0)

    for _ in range(200):
        r = r - updater.smooth(s, wear(r)) + 0.05
        r_flat = r_flat - spline_only.smooth(s, moving_average(s, wear(r_flat), 2.0)) + 0.05
    start = np.max(np.abs(ripple[inner]))
    assert np.max(np.abs(r[inner])) < 0.75 * start
    assert np.max(np.abs(r_flat[inner])) > 2.0 * start


@pytest.mark.parametrize("spacing", ["uniform", "parted"])
def test_the_update_removes_the_deposited_area(spacing: str) -> None:
    # The deposit conserves the wear law's mass in the control-volume quadrature: Σ depth·Δs
    # over the points' control volumes is Σ strip depth·Δη = mass / (ρ 2π R)
    # (wear.depth.deposit_strips, tested there), so the update must remove that area, to
    # round-off, whatever the filters do to its shape. "parted": the points of a worn groove
    # as the loop leaves them, moved along their normals (0.25 mm apart on the new profile,
    # up to 1.9 mm at the bottom of the rig run's groove after 10,500 km); the spline's unit
    # weights took 2.1 % of this deposit's area away. "uniform": a narrow spike, whose
    # undershoots the clip at 0 cut off (1.4 % added).
    profile = builtin("s1002")
    points = np.asarray(profile.resample(0.25))
    if spacing == "parted":
        s = arc_length_parameter(points)
        centre = float(np.interp(-21.0, points[:, 0], s))
        # stretch the arc-length spacing 7-fold over a 3 mm wide band round the groove
        stretch = 1.0 + 6.0 * np.exp(-(((s - centre) / 1.5) ** 2))
        t = np.concatenate(([0.0], np.cumsum(stretch[1:] * np.diff(s))))
        points = np.asarray(profile.evaluate(t * s[-1] / t[-1]))
    s = arc_length_parameter(points)
    y = points[:, 0]
    deposit = 0.1 * np.exp(-(((y + 21.0) / 1.5) ** 2))
    if spacing == "uniform":
        deposit = np.where(np.abs(y - 12.0) < 0.3, 0.1, 0.0)
    widths = np.diff(control_volume_edges(s))
    _, removed = SmoothingUpdater()(points, deposit)
    assert np.dot(widths, removed) == pytest.approx(np.dot(widths, deposit), rel=1e-12)
    assert np.all(removed >= 0.0)


def test_a_negative_increment_is_refused() -> None:
    # the area factor of a partly negative increment can turn the removal into a deposit: a
    # review's spike of 1 among twenty points of -0.1 came out at -0.72 mm, an area of
    # -1.73 mm² (the loop refuses negative deposits before; this is the updater's own guard)
    s = np.linspace(0.0, 20.0, 21)
    increment = np.full(21, -0.1)
    increment[10] = 1.0
    with pytest.raises(ValueError, match="increment_mm must be >= 0"):
        SmoothingUpdater().smooth(s, increment)
