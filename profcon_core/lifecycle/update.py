"""Profile update of the life-cycle loop: moving average, removal along the normal, smoothing.

Braghin et al. (2006) §4.4 compare smoothing strategies and keep a moving average of the wear
depth followed by a cubic smoothing spline on the updated profile. Here both filters act on the
*wear increment* as a function of arc length, before it is removed along the profile normal:

- the moving average is taken over a window of arc length (exact on a non-uniform grid), with
  triangular weights of the same second moment as the flat window of the given width (see
  :func:`triangular_average`);
- the smoothing spline is :func:`scipy.interpolate.make_smoothing_spline` with its penalty set
  from a cut-off length (see :func:`smoothing_penalty`), each point weighed by its control
  volume;
- the result is scaled to the increment's area, so the update removes the volume the wear
  law deposited (:meth:`SmoothingUpdater.smooth`).

Notes
-----
Departure from the paper: smoothing the increment instead of the profile coordinates gives the
same low-pass effect on the worn region but leaves an unworn profile exactly unchanged (no wear,
no change — the corners of the S1002 definition and the vertical flange back are not rounded off
by a smoother that knows nothing of them).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from scipy.interpolate import make_smoothing_spline

from profcon_core.lifecycle.loop import LifecycleDivergence
from profcon_core.lifecycle.state import FloatArray
from profcon_core.profiles import Profile, ProfileError
from profcon_core.wear.depth import control_volume_edges


def arc_length_parameter(points_mm: FloatArray) -> FloatArray:
    """Chord-length parameter of ordered profile points, starting at 0. [mm]"""
    step = np.hypot(*np.diff(points_mm, axis=0).T)
    return np.concatenate(([0.0], np.cumsum(step)))


def moving_average(s_mm: FloatArray, values: FloatArray, window_mm: float) -> FloatArray:
    """Average of ``values`` over ``[s - w/2, s + w/2]`` (clipped to the profile), per point.

    The values are taken as piecewise linear between points, so the average is exact on a
    non-uniform grid and a constant stays constant.

    Parameters
    ----------
    s_mm : numpy.ndarray, shape (n,)
        Increasing arc length of the points. [mm]
    values : numpy.ndarray, shape (n,)
        Values at the points (wear depth [mm]).
    window_mm : float
        Full width of the window; 0 returns the values unchanged. [mm]
    """
    if window_mm == 0.0:
        return np.array(values, dtype=np.float64)
    integral = np.concatenate(([0.0], np.cumsum(0.5 * (values[1:] + values[:-1]) * np.diff(s_mm))))
    lower = np.clip(s_mm - 0.5 * window_mm, s_mm[0], s_mm[-1])
    upper = np.clip(s_mm + 0.5 * window_mm, s_mm[0], s_mm[-1])
    width = upper - lower
    return np.asarray(
        (np.interp(upper, s_mm, integral) - np.interp(lower, s_mm, integral)) / width,
        dtype=np.float64,
    )


def triangular_average(s_mm: FloatArray, values: FloatArray, window_mm: float) -> FloatArray:
    """Return the moving average of ``values`` with triangular weights, as wide as a flat window.

    Two passes of :func:`moving_average` over ``window_mm / √2``: triangular weights over a
    support of ``√2 · window_mm``, with the second moment ``window_mm² / 12`` of the flat
    window, so waves longer than the window are damped alike. The flat window's transfer
    function ``sin(π w/λ) / (π w/λ)`` is negative for wavelengths λ between w/2 and w: it
    returns such a ripple of the wear with its sign turned, so the loop's wear, which falls
    most on a profile's crests, would deepen a ripple of the profile instead of levelling it.
    (Measured on the Direttissima life with the flat 2 mm window: a 1.3–1.7 mm ripple of the
    worn tread grew update by update until the update folded the profile, docs/lifecycle.md.)
    The triangle's transfer ``(sin(π w'/λ) / (π w'/λ))²``, w' = w/√2, is never negative.

    Parameters
    ----------
    s_mm : numpy.ndarray, shape (n,)
        Increasing arc length of the points. [mm]
    values : numpy.ndarray, shape (n,)
        Values at the points (wear depth [mm]).
    window_mm : float
        Width of the flat window of the same second moment; 0 returns the values unchanged.
        [mm]
    """
    half = window_mm / math.sqrt(2.0)
    return moving_average(s_mm, moving_average(s_mm, values, half), half)


def smoothing_penalty(s_mm: FloatArray, cutoff_length_mm: float) -> float:
    """Penalty ``lam`` of :func:`scipy.interpolate.make_smoothing_spline` for a cut-off length.

    The smoothing spline minimises ``sum w_i (y_i - f(s_i))² + lam ∫ f''² ds``, with ``w_i``
    each point's control volume over the mean spacing ``h`` (:meth:`SmoothingUpdater.smooth`),
    so the sum is about ``(1/h) ∫ (y - f)² ds`` on any spacing and a sinusoid of wavenumber ``k`` is
    passed with the factor ``1 / (1 + lam h k⁴)``: half is passed at the cut-off wavelength
    ``L = 2π (lam h)^(1/4)``, hence ``lam = (L / 2π)⁴ / h``. [mm³]
    """
    spacing = float(np.mean(np.diff(s_mm)))
    return (cutoff_length_mm / (2.0 * math.pi)) ** 4 / spacing


@dataclass(frozen=True)
class SmoothingUpdater:
    """Removes a wear increment along the profile normal, after smoothing it.

    Attributes
    ----------
    moving_average_window_mm : float
        Width of the moving average of the increment, >= 0: triangular weights of the second
        moment of a flat window this wide (:func:`triangular_average`). [mm]
    smoothing_cutoff_mm : float
        Cut-off wavelength of the smoothing spline on the increment; 0 disables it. [mm]

    Raises
    ------
    LifecycleDivergence
        When the updated profile is not a valid wheel profile (non-finite, self-intersecting:
        the threshold is too large for the local curvature of the profile).
    """

    moving_average_window_mm: float = 2.0
    smoothing_cutoff_mm: float = 2.0

    def __post_init__(self) -> None:
        for name in ("moving_average_window_mm", "smoothing_cutoff_mm"):
            value = getattr(self, name)
            if not (math.isfinite(value) and value >= 0.0):
                raise ValueError(f"{name} must be finite and >= 0, got {value!r}")

    def smooth(self, s_mm: FloatArray, increment_mm: FloatArray) -> FloatArray:
        """Return the smoothed, non-negative increment at the points. [mm]

        The result removes the increment's area, ``Σ depth·Δs`` over the points' control
        volumes (:func:`profcon_core.wear.depth.control_volume_edges`, the quadrature in
        which the deposit conserves the wear law's mass), to round-off.

        Notes
        -----
        The spline weighs each point by its control volume, so its fit term is
        ``∫ (y - f)² ds`` on any spacing and, a constant having no curvature, its residuals
        sum to zero in that quadrature: it keeps the area. Unit weights kept the points'
        plain sum instead, which on the spacing of a deeply worn profile (the loop moves each
        point along its normal: 0.25 to 1.9 mm apart at the bottom of the rig run's groove)
        took up to 10 % of an update's area away. The moving average's sampling and the clip
        of the undershoots (which added 0.1-0.8 % per update on the rig) are then balanced
        by one factor, so the removed area is the deposited one.

        Raises
        ------
        ValueError
            If the increment is negative anywhere: wear only removes material, and the area
            factor of a partly negative increment could turn the removal into a deposit.
        """
        lowest = float(np.min(increment_mm)) if np.size(increment_mm) else 0.0
        if lowest < 0.0:
            raise ValueError(
                f"increment_mm must be >= 0 (wear only removes material), got {lowest!r}"
            )
        widths = np.diff(control_volume_edges(s_mm))
        smoothed = triangular_average(s_mm, increment_mm, self.moving_average_window_mm)
        if self.smoothing_cutoff_mm > 0.0 and np.any(smoothed != 0.0):
            lam = smoothing_penalty(s_mm, self.smoothing_cutoff_mm)
            weights = widths / float(np.mean(np.diff(s_mm)))  # 1 inside a uniform grid
            spline = make_smoothing_spline(s_mm, smoothed, w=weights, lam=lam)
            smoothed = np.asarray(spline(s_mm))
        # wear only removes material: the filters' small undershoots must not add any
        smoothed = np.maximum(smoothed, 0.0)
        removed = float(np.dot(widths, smoothed))
        if removed > 0.0:  # a ratio of areas: positively homogeneous, as the loop needs
            smoothed *= float(np.dot(widths, increment_mm)) / removed
        return smoothed

    def removed_depth(self, points_mm: FloatArray, increment_mm: FloatArray) -> FloatArray:
        """Return the depth :meth:`__call__` would remove at each point (no update). [mm]

        Positively homogeneous in ``increment_mm`` (the filters are linear, the clip at 0
        commutes with a positive factor and the area factor is a ratio), so the loop can size
        the update on one mission.
        """
        increment = np.asarray(increment_mm, dtype=np.float64)
        if not np.any(increment != 0.0):
            return np.zeros_like(increment)
        return self.smooth(self._current(points_mm).knots_mm, increment)

    @staticmethod
    def _current(points_mm: FloatArray) -> Profile:
        try:
            return Profile(points_mm, kind="wheel", source="current worn profile")
        except ProfileError as error:
            raise LifecycleDivergence(f"the current profile is not valid: {error}") from error

    def __call__(
        self, points_mm: FloatArray, increment_mm: FloatArray
    ) -> tuple[FloatArray, FloatArray]:
        """Remove ``increment_mm`` (per point, smoothed) along the profile normal.

        Parameters
        ----------
        points_mm : numpy.ndarray, shape (n, 2)
            Current wheel profile. [mm]
        increment_mm : numpy.ndarray, shape (n,)
            Wear depth to remove at each point, >= 0. [mm]

        Returns
        -------
        (numpy.ndarray, numpy.ndarray)
            The new profile, shape (n, 2), and the depth removed at each point after
            smoothing, shape (n,). [mm]
        """
        increment = np.asarray(increment_mm, dtype=np.float64)
        if not np.any(increment != 0.0):
            return np.array(points_mm, dtype=np.float64), np.zeros_like(increment)
        profile = self._current(points_mm)
        s = profile.knots_mm
        depth = self.smooth(s, increment)
        # Profile.normals point to +z, towards larger radius: material is removed the other way
        new_points = profile.points_mm - depth[:, None] * profile.normals(s)
        try:
            Profile(new_points, kind="wheel", source="updated profile")
        except ProfileError as error:
            raise LifecycleDivergence(
                f"the profile update produced an invalid profile ({error}); lower the update "
                "threshold or widen the smoothing"
            ) from error
        return np.asarray(new_points, dtype=np.float64), depth
