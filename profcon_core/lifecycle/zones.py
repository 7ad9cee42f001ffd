"""Tread and flange wear: the material a wheel has lost, split at a lateral coordinate.

Braghin et al. (2006), §5.2 and Fig. 10, compare the model and the rig test by the amount of
wear on the tread and on the flange (the model's tread wear is 5 % low, its flange wear about
30 % high); the two regions of their Fig. 10 are −40 to −30 mm (flange) and 0 to 30 mm (tread)
from the rolling circle. This module splits a wheel's removed material the same way.

The boundary is the start of the tread in the S1002 definition: the S1002 tread (section B of
the Netter/DLR analytic definition, EN 13715) runs from y = −26 mm to +32.16 mm; the flange
root (section C, −35 to −26 mm), the throat arc, the 70° flank and the tip lie at y < −26 mm.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from profcon_core.lifecycle.state import FloatArray, WheelState

__all__ = [
    "PAPER_FLANGE_BAND_MM",
    "PAPER_TREAD_BAND_MM",
    "TREAD_FLANGE_BOUNDARY_Y_MM",
    "WearSplit",
    "tread_flange_split",
    "wear_in_band",
]

TREAD_FLANGE_BOUNDARY_Y_MM = -26.0
"""Lateral coordinate where the S1002 tread (y ≥ −26 mm) meets the flange root (y < −26 mm),
from the tread datum, + towards the field side (shared/data/s1002_analytic_sections.csv:
section B starts at −26 mm). [mm]"""


PAPER_FLANGE_BAND_MM = (-40.0, -30.0)
"""The flange wear region of Braghin et al. (2006), §5.2 and Fig. 10 (y from the rolling
circle, the tread datum). [mm]"""

PAPER_TREAD_BAND_MM = (0.0, 30.0)
"""The tread wear region of Braghin et al. (2006), §5.2 and Fig. 10. [mm]"""


@dataclass(frozen=True)
class WearSplit:
    """Cumulative wear of one wheel on its tread and on its flange.

    Attributes
    ----------
    wheel : str
        Wheel name.
    boundary_y_mm : float
        Points with y ≥ this are tread, the others flange. [mm]
    tread_area_mm2, flange_area_mm2 : float
        Area of the profile's cross-section between the new and the worn profile, over each
        zone. [mm²]
    tread_mass_g, flange_mass_g : float
        Mass of that region turned round the axle: ρ 2π ∬ (r0 + z) dA over each zone
        (Pappus). [g]
    """

    wheel: str
    boundary_y_mm: float
    tread_area_mm2: float
    flange_area_mm2: float
    tread_mass_g: float
    flange_mass_g: float

    @property
    def total_area_mm2(self) -> float:
        """Tread plus flange area. [mm²]"""
        return self.tread_area_mm2 + self.flange_area_mm2

    @property
    def total_mass_g(self) -> float:
        """Tread plus flange mass. [g]"""
        return self.tread_mass_g + self.flange_mass_g

    @property
    def flange_share(self) -> float:
        """Flange share of the removed area (NaN without wear). [-]"""
        total = self.total_area_mm2
        return self.flange_area_mm2 / total if total > 0.0 else math.nan


def tread_flange_split(
    wheel: WheelState,
    *,
    new_points_mm: FloatArray,
    nominal_rolling_radius_mm: float,
    density_kg_per_m3: float = 7800.0,
    boundary_y_mm: float = TREAD_FLANGE_BOUNDARY_Y_MM,
) -> WearSplit:
    """Split the material a wheel has lost into its tread and flange parts.

    Parameters
    ----------
    wheel : WheelState
        Current (worn) profile; its points are the new profile's points moved by the loop,
        point for point. [mm]
    new_points_mm : numpy.ndarray, shape (n, 2), keyword-only
        The new profile the wheel started from, on the same points (the run's grid,
        :func:`profcon_core.lifecycle.runner.new_wheel_points_mm`). [mm]
    nominal_rolling_radius_mm : float, keyword-only
        r0: the radius of the tread datum, so a point at z lies on the circle r0 + z. [mm]
    density_kg_per_m3 : float, keyword-only
        Wheel steel density. [kg m⁻³]
    boundary_y_mm : float, keyword-only
        Lateral coordinate of the boundary on the current profile; default the S1002 tread
        start :data:`TREAD_FLANGE_BOUNDARY_Y_MM`. [mm]

    Returns
    -------
    WearSplit
        Areas and masses per zone. Every point belongs to exactly one zone, so the two parts
        sum to the whole region between the two profiles.

    Notes
    -----
    The removed material is the region between the new profile and the worn one, and its
    mass is that region turned round the axle, ρ 2π ∬ (r0 + z) dA (Pappus), exact for the
    polygons the points make. The region is cut into one cell per point: the polygon between
    the point's control volume on the new profile (half-way to its neighbours, the loop's
    quadrature, :func:`profcon_core.wear.depth.control_volume_edges`) and the same control
    volume on the worn profile. A cell is classified by the point's lateral coordinate on the
    current profile: wear moves points by tenths of a millimetre laterally, which matters only
    for a wear band straddling y = −26 mm.

    The cumulative depth of the state (the sum of each update's depth along its normal) is
    not integrated here: the loop moves every point along the normal of the profile it has,
    so where deep wear bends the profile the points part (a groove's bottom points, 0.25 mm
    apart on the new profile, were 1.9 mm apart after the 154 updates of
    ``examples/roller_rig_validation.json``), and ∫ depth ds on the worn profile counted the
    rig's removed mass 15-22 % high (0.6-1.1 % while the wear was 0.9 mm deep); on the new
    profile's points it counted 4-6 % low, the normals having turned. This region agreed with
    the wear law's recorded masses to 0.9 % and 0.1 % on that run, and to 0.2 % and 0.1 %
    since the update keeps the deposited area
    (:meth:`profcon_core.lifecycle.update.SmoothingUpdater.smooth`; the rest is the deposit's
    contact radius against each point's r0 + z).
    """
    if not math.isfinite(boundary_y_mm):
        raise ValueError(f"boundary_y_mm must be finite, got {boundary_y_mm!r}")
    area, mass = _per_point(wheel, new_points_mm, nominal_rolling_radius_mm, density_kg_per_m3)
    tread = wheel.points_mm[:, 0] >= boundary_y_mm
    return WearSplit(
        wheel=wheel.name,
        boundary_y_mm=float(boundary_y_mm),
        tread_area_mm2=float(area[tread].sum()),
        flange_area_mm2=float(area[~tread].sum()),
        tread_mass_g=float(mass[tread].sum()),
        flange_mass_g=float(mass[~tread].sum()),
    )


def _control_volume_edges(points_mm: FloatArray) -> FloatArray:
    """Return the ends of each point's control volume on the polyline (chord midpoints). [mm]"""
    middle = 0.5 * (points_mm[1:] + points_mm[:-1])
    return np.concatenate((points_mm[:1], middle, points_mm[-1:]))


def _per_point(
    wheel: WheelState,
    new_points_mm: FloatArray,
    nominal_rolling_radius_mm: float,
    density_kg_per_m3: float,
) -> tuple[FloatArray, FloatArray]:
    """Return the removed area [mm²] and mass [g] of each point's cell (see the Notes above)."""
    for name, value in (
        ("nominal_rolling_radius_mm", nominal_rolling_radius_mm),
        ("density_kg_per_m3", density_kg_per_m3),
    ):
        if not (math.isfinite(value) and value > 0.0):
            raise ValueError(f"{name} must be finite and > 0, got {value!r}")
    worn = wheel.points_mm
    new = np.asarray(new_points_mm, dtype=np.float64)
    if new.shape != worn.shape:
        raise ValueError(
            f"new_points_mm must have the shape of wheel {wheel.name!r}'s points {worn.shape} "
            f"(the same points before wear), got {new.shape}"
        )
    if not np.all(np.isfinite(new)):
        raise ValueError("new_points_mm must be finite")
    new_edges, worn_edges = _control_volume_edges(new), _control_volume_edges(worn)
    # each point's cell: along its control volume on the new profile (y increasing), back
    # along the same control volume on the worn profile, which lies inside the wheel
    cell = np.stack(
        [new_edges[:-1], new, new_edges[1:], worn_edges[1:], worn, worn_edges[:-1]], axis=1
    )
    y, z = cell[..., 0], cell[..., 1]
    y_next, z_next = np.roll(y, -1, axis=1), np.roll(z, -1, axis=1)
    cross = y * z_next - y_next * z
    # the cell runs clockwise when the worn profile lies below the new one: minus the
    # shoelace sums give its area and its first moment ∬ z dA
    area = -0.5 * cross.sum(axis=1)
    moment = -(cross * (z + z_next)).sum(axis=1) / 6.0
    ring = 2.0 * math.pi * (nominal_rolling_radius_mm * area + moment)  # ∬ 2π r dA [mm³]
    mass = density_kg_per_m3 * 1e-6 * ring  # 1 kg/m³ = 1e-6 g/mm³
    return np.asarray(area, dtype=np.float64), np.asarray(mass, dtype=np.float64)


def wear_in_band(
    wheel: WheelState,
    y_min_mm: float,
    y_max_mm: float,
    *,
    new_points_mm: FloatArray,
    nominal_rolling_radius_mm: float,
    density_kg_per_m3: float = 7800.0,
) -> tuple[float, float]:
    """Return the wear of the points with ``y_min_mm <= y < y_max_mm``: area and mass.

    Parameters
    ----------
    wheel : WheelState
        Current (worn) profile. [mm]
    y_min_mm, y_max_mm : float
        Lateral band on the current profile, e.g. :data:`PAPER_FLANGE_BAND_MM`. [mm]
    new_points_mm : numpy.ndarray, shape (n, 2), keyword-only
        The new profile on the same points, as in :func:`tread_flange_split`. [mm]
    nominal_rolling_radius_mm, density_kg_per_m3 : float, keyword-only
        As in :func:`tread_flange_split`. [mm], [kg m⁻³]

    Returns
    -------
    (float, float)
        Removed area [mm²] and mass [g] of the band's points (cells as in
        :func:`tread_flange_split`).
    """
    if not (math.isfinite(y_min_mm) and math.isfinite(y_max_mm) and y_min_mm < y_max_mm):
        raise ValueError(
            f"the band must be finite with y_min_mm < y_max_mm, got {y_min_mm!r}, {y_max_mm!r}"
        )
    area, mass = _per_point(wheel, new_points_mm, nominal_rolling_radius_mm, density_kg_per_m3)
    y = wheel.points_mm[:, 0]
    inside = (y >= y_min_mm) & (y < y_max_mm)
    return float(area[inside].sum()), float(mass[inside].sum())
