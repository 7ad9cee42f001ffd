"""Tread/flange split of a wheel's removed material: the region, partition and boundary."""

from __future__ import annotations

import csv
import math
from pathlib import Path

import numpy as np
import pytest
from numpy.testing import assert_allclose

import profcon_core
from profcon_core.lifecycle import WheelState
from profcon_core.lifecycle.update import arc_length_parameter
from profcon_core.lifecycle.zones import (
    PAPER_FLANGE_BAND_MM,
    PAPER_TREAD_BAND_MM,
    TREAD_FLANGE_BOUNDARY_Y_MM,
    WearSplit,
    tread_flange_split,
    wear_in_band,
)
from profcon_core.profiles import Profile, builtin

S1002 = np.asarray(builtin("s1002").resample(0.25))


def test_the_boundary_is_the_start_of_the_s1002_tread() -> None:
    # the Netter/DLR analytic S1002 (profcon_core/data/s1002_analytic_sections.csv, a copy of
    # shared/data/): section B, the tread polynomial, starts where section C, the flange root,
    # ends; the source's bounds are exact decimals
    path = Path(profcon_core.__file__).parent / "data" / "s1002_analytic_sections.csv"
    lines = path.read_text(encoding="utf-8").splitlines()
    rows = list(csv.DictReader(line for line in lines if not line.startswith("#")))
    section = {row["section"]: row for row in rows}
    assert float(section["B"]["y_from_mm"]) == TREAD_FLANGE_BOUNDARY_Y_MM
    assert float(section["C"]["y_to_mm"]) == TREAD_FLANGE_BOUNDARY_Y_MM


def _worn(points: np.ndarray, depth: np.ndarray) -> np.ndarray:
    """The points moved by ``depth`` along the profile's normal, into the wheel, as the loop."""
    profile = Profile(points, kind="wheel", source="test")
    return np.asarray(points - depth[:, None] * profile.normals(profile.knots_mm))


def _split(points: np.ndarray, worn: np.ndarray, **options: float) -> WearSplit:
    wheel = WheelState("w", worn, np.zeros(points.shape[0]))
    return tread_flange_split(wheel, new_points_mm=points, **options)


def test_a_thin_layer_on_a_cylinder_is_its_shell_mass() -> None:
    # a cylinder of radius r, length L worn by a layer d: the region removed is a rectangle,
    # area d L, and the shell's volume π (r² − (r − d)²) L, exact here to round-off (the
    # region's polygon is exact); ρ 7800 kg/m³ = 7.8e-3 g/mm³
    y = np.linspace(-20.0, 60.0, 321)
    points = np.column_stack([y, np.zeros_like(y)])
    d, r = 0.01, 460.0
    split = _split(points, points - [0.0, d], nominal_rolling_radius_mm=r)
    shell_g = 7.8e-3 * math.pi * (r**2 - (r - d) ** 2) * 80.0
    assert_allclose(split.tread_area_mm2, d * 80.0, rtol=1e-9)
    assert_allclose(split.tread_mass_g, shell_g, rtol=1e-9)
    assert split.flange_mass_g == 0.0 and split.flange_area_mm2 == 0.0


def test_a_groove_worn_deeper_is_the_annulus_between_its_arcs() -> None:
    # A groove, an arc of radius R0 about a centre above the profile, worn by h along its
    # normals (which meet at the centre): the worn profile is the concentric arc R0 + h and
    # the region removed the annular sector between them, area θ h (R0 + h/2), first moment
    # ∬ z dA = zc A − (R2³ − R1³)/3 · 2 sin(θ/2) (polar about the centre, the arc below it).
    # The points part as they move (θ (R0 + h) of arc instead of θ R0): the depth integrated
    # over the worn profile, the former quadrature, gave θ h (R0 + h), here 14 % too much.
    # The chords of 1-mrad steps fall short of the arcs by (Δφ)²/12 of their area: rtol 1e-6.
    r0_groove, h, theta, zc = 12.0, 4.0, 2.2, 16.0
    phi = np.linspace(-theta / 2.0, theta / 2.0, 2201)
    arc = np.column_stack([np.sin(phi), -np.cos(phi)])
    new = [0.0, zc] + r0_groove * arc
    worn = [0.0, zc] + (r0_groove + h) * arc
    radius = 460.0
    split = _split(new, worn, nominal_rolling_radius_mm=radius, boundary_y_mm=-100.0)
    area = theta * h * (r0_groove + 0.5 * h)
    moment = zc * area - ((r0_groove + h) ** 3 - r0_groove**3) / 3.0 * 2.0 * math.sin(theta / 2)
    mass_g = 7.8e-3 * 2.0 * math.pi * (radius * area + moment)
    assert_allclose(split.tread_area_mm2, area, rtol=1e-6)
    assert_allclose(split.tread_mass_g, mass_g, rtol=1e-6)


def test_a_uniform_layer_splits_at_the_boundary() -> None:
    # depth d along the normals of S1002: the region is d × arc length to first order (the
    # curvature term d κ / 2 is below 0.25 % for d = 0.05 mm and radii of 10 mm and more);
    # the boundary point's cell straddles y = -26 mm, so the zones are exact to half a step
    depth = 0.05
    split = _split(S1002, _worn(S1002, np.full(S1002.shape[0], depth)),
                   nominal_rolling_radius_mm=460.0)  # fmt: skip
    s = arc_length_parameter(S1002)
    assert_allclose(split.total_area_mm2, depth * s[-1], rtol=2.5e-3)
    tread = S1002[:, 0] >= -26.0
    first = int(np.flatnonzero(tread)[0])
    assert_allclose(
        split.tread_area_mm2, depth * (s[-1] - s[first]), atol=depth * 0.25, rtol=2.5e-3
    )
    assert split.flange_share == pytest.approx(split.flange_area_mm2 / split.total_area_mm2)


def test_flange_wear_is_flange_and_no_wear_has_no_share() -> None:
    depth = np.where(S1002[:, 0] < -30.0, 0.2, 0.0)
    split = _split(S1002, _worn(S1002, depth), nominal_rolling_radius_mm=460.0)
    assert split.tread_area_mm2 == 0.0 and split.flange_area_mm2 > 0.0
    assert split.flange_share == 1.0
    none = _split(S1002, S1002, nominal_rolling_radius_mm=460.0)
    assert none.total_area_mm2 == 0.0 and math.isnan(none.flange_share)


def test_bad_arguments_name_themselves() -> None:
    wheel = WheelState("w", S1002, np.zeros(S1002.shape[0]))
    with pytest.raises(ValueError, match="nominal_rolling_radius_mm"):
        tread_flange_split(wheel, new_points_mm=S1002, nominal_rolling_radius_mm=-1.0)
    with pytest.raises(ValueError, match="density_kg_per_m3"):
        tread_flange_split(
            wheel, new_points_mm=S1002, nominal_rolling_radius_mm=460.0, density_kg_per_m3=math.nan
        )
    with pytest.raises(ValueError, match="boundary_y_mm"):
        tread_flange_split(
            wheel, new_points_mm=S1002, nominal_rolling_radius_mm=460.0, boundary_y_mm=math.inf
        )
    with pytest.raises(ValueError, match="new_points_mm must have the shape"):
        tread_flange_split(wheel, new_points_mm=S1002[1:], nominal_rolling_radius_mm=460.0)


def test_bands_partition_the_wear() -> None:
    # the paper's Fig. 10 bands and the rest of the profile add up to the total
    depth = np.exp(-(((S1002[:, 0] + 35.0) / 4.0) ** 2)) + 0.5 * np.exp(
        -((S1002[:, 0] / 10.0) ** 2)
    )
    wheel = WheelState("w", _worn(S1002, 0.1 * depth), 0.1 * depth)
    split = tread_flange_split(wheel, new_points_mm=S1002, nominal_rolling_radius_mm=460.0)
    edges = [-71.0, PAPER_FLANGE_BAND_MM[0], PAPER_FLANGE_BAND_MM[1], PAPER_TREAD_BAND_MM[0]]
    edges += [PAPER_TREAD_BAND_MM[1], 61.0]
    parts = [
        wear_in_band(wheel, lo, hi, new_points_mm=S1002, nominal_rolling_radius_mm=460.0)
        for lo, hi in zip(edges[:-1], edges[1:], strict=True)
    ]
    assert_allclose(sum(p[0] for p in parts), split.total_area_mm2, rtol=1e-12)
    assert_allclose(sum(p[1] for p in parts), split.total_mass_g, rtol=1e-12)
    with pytest.raises(ValueError, match="y_min_mm < y_max_mm"):
        wear_in_band(wheel, 0.0, -1.0, new_points_mm=S1002, nominal_rolling_radius_mm=460.0)
