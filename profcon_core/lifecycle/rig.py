"""The roller-rig mission: one wheelset under imposed steady conditions (Braghin et al. 2006, §5).

The paper validates its model on the BU300 full-scale roller rig: a single ETR500 wheelset
(R8T wheels, ORES 1002 ≈ S1002 profiles) on two rollers carrying UIC60 900A rail-profiled rings,
under imposed vertical wheel loads, a lateral force and a yaw angle (the angle of attack), a
sequence of steady conditions repeated to 10,500 km. The sequence itself is not public
(``shared/data/bu300_wear_test_facts.csv``), so a rig SPEC states its own.

:class:`RollerRigMission` implements the same protocol as
:class:`~profcon_core.lifecycle.mission.WearMission` (``run_mission(state) -> MissionWear``,
``wheel_names()``, ``length_km`` and the track geometry the measurements use): each condition is
run with :func:`profcon_core.dynamics.simulate_roller_rig` until it is steady, and the wear of
its last ``average_distance_m`` — FASTSIM, wear law and deposit exactly as on track
(:func:`profcon_core.lifecycle.deposit.mission_wear_of_runs`) — is scaled to the condition's
share of one cycle of the wear track.

The rollers' curvature in the rolling direction is added to Hertz's A of every contact
(:func:`roller_contact_geometry`): a roller is a convex body of revolution, so on a roller of
radius comparable to the wheel's the contact ellipse is markedly shorter than on a rail.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from profcon_core.dynamics import (
    DynamicsContactTable,
    DynamicsResult,
    RigCondition,
    VehicleModel,
    from_geometry,
    simulate_roller_rig,
    single_wheelset_model,
)
from profcon_core.geometry import ContactTable, WheelContacts
from profcon_core.lifecycle.deposit import MissionSettings, mission_wear_of_runs, wheel_name
from profcon_core.lifecycle.loop import LifecycleDivergence, MissionWear
from profcon_core.lifecycle.state import LifecycleState, WheelState
from profcon_core.vehicle import VehicleParameters

__all__ = [
    "RIG_LATERAL_DAMPING_N_S_PER_M",
    "RollerRigMission",
    "rig_mission_from_spec",
    "roller_contact_geometry",
    "roller_rolling_curvature_per_mm",
]

RIG_LATERAL_DAMPING_N_S_PER_M = 2.0e5
"""Lateral damper from the wheelset to the ground in the rig model. [N s m⁻¹]

The rig's lateral actuator imposes a force (no stiffness), so the steady lateral position is set
by the contact forces alone; this damper only settles the wheelset faster and does not move a
steady state (:func:`profcon_core.dynamics.single_wheelset_model`). It is of the order of the
creep damping 2 f22 / v at 100 km/h."""


def roller_rolling_curvature_per_mm(
    roller_radius_mm: float, contact_height_mm: Any, contact_angle_rad: Any
) -> Any:
    """Return the normal curvature of a roller in the rolling direction at a contact point.

    Parameters
    ----------
    roller_radius_mm : float
        Radius of the roller at the top of its rail-profiled ring (the rail-top plane), > 0. [mm]
    contact_height_mm : array_like of float
        Height of the contact point above the rail-top plane (≤ 0). [mm]
    contact_angle_rad : array_like of float
        Contact angle δ: the angle of the ring's profile tangent with the roller axis. [rad]

    Returns
    -------
    numpy.ndarray
        cos δ / (R + z): the curvature of the parallel circle through the point, seen in the
        plane of the common normal and the rolling direction. [mm⁻¹]

    Notes
    -----
    A roller is a surface of revolution about an axis parallel to the wheelset axle; along a
    parallel circle of radius ρ = R + z its normal curvature is sin φ / ρ, with φ the angle
    between the surface normal and the axis, and φ = 90° − δ (Meusnier's theorem; the same
    relation as the wheel's own ``cos α / r`` in :mod:`profcon_core.geometry`). At a flange
    contact (δ ≈ 60-70°) this is 0.3-0.5 times the tread value 1/R.
    """
    z = np.asarray(contact_height_mm, dtype=np.float64)
    delta = np.asarray(contact_angle_rad, dtype=np.float64)
    return np.cos(delta) / (roller_radius_mm + z)


def _on_roller(wheel: WheelContacts, roller_radius_mm: float) -> WheelContacts:
    roller = roller_rolling_curvature_per_mm(
        roller_radius_mm, wheel.z_track_mm, wheel.contact_angle_rad
    )
    return dataclasses.replace(
        wheel,
        relative_curvature_rolling_per_mm=wheel.relative_curvature_rolling_per_mm + 0.5 * roller,
    )


def roller_contact_geometry(table: ContactTable, roller_radius_mm: float) -> ContactTable:
    """Return the contact table of the same wheelset on rollers of radius ``roller_radius_mm``.

    Parameters
    ----------
    table : profcon_core.geometry.ContactTable
        Contact table of the wheelset on straight rails with the rollers' ring profile.
    roller_radius_mm : float
        Roller radius at the top of the ring (the rail-top plane), finite and > 0. [mm]

    Returns
    -------
    profcon_core.geometry.ContactTable
        The same table with Hertz's A of every contact increased by half the roller's
        rolling-direction curvature (:func:`roller_rolling_curvature_per_mm`):
        A = (cos α / r_wheel + cos δ / (R + z)) / 2. ``parameters["roller_radius_mm"]`` records
        the radius.

    Notes
    -----
    The contact points are those of straight rails: on a roller the points move by second-order
    amounts (the roller's surface drops by x²/(2R) ahead of its top, which matters only where
    the wheelset's yaw moves the contact forward or back, i.e. at the flange). The rolling
    kinematics of a wheelset on rollers (the small difference in the yaw-induced creepages,
    Jaschinski et al., Vehicle System Dynamics 31, 1999) are not modelled either.

    ``profcon_core.dynamics.from_geometry(..., roller_radius_mm=R)`` adds the tread value
    1/(2R) to every contact, flange contacts included; this function supersedes it for the
    rig (call ``from_geometry`` on its result without ``roller_radius_mm``).
    """
    radius = float(roller_radius_mm)
    if not (math.isfinite(radius) and radius > 0.0):
        raise ValueError(f"roller_radius_mm must be finite and > 0, got {roller_radius_mm!r}")
    parameters = dict(table.parameters)
    parameters["roller_radius_mm"] = radius
    return dataclasses.replace(
        table,
        left=_on_roller(table.left, radius),
        right=_on_roller(table.right, radius),
        parameters=parameters,
    )


@dataclass(frozen=True, kw_only=True)
class RollerRigMission(MissionSettings):
    """One cycle of a roller-rig wear track: steady conditions, each with its share.

    Keyword-only. ``rail`` is the profile of the rollers' rings; the geometry (of the rings
    and of the wheelset, as on track), wear law, elastic constants, steps, FASTSIM options and
    table step are those of :class:`~profcon_core.lifecycle.deposit.MissionSettings`.

    Attributes
    ----------
    wheelset : VehicleModel
        A single wheelset (:func:`profcon_core.dynamics.single_wheelset_model`).
    conditions : tuple of RigCondition
        The imposed conditions in the order the rig runs them; each condition's own
        ``distance_m`` is how far the dynamics runs it (settling included). [-]
    shares : tuple of float
        Fraction of the cycle's distance under each condition; > 0, summing to 1. [-]
    cycle_length_km : float
        Distance of one cycle of the wear track (the mission length of the loop). [km]
    roller_radius_mm : float
        Roller radius at the top of the ring. [mm]
    average_distance_m : float
        The wear of a condition is that of its last ``average_distance_m`` (after settling),
        scaled to its share of the cycle. [m]
    """

    wheelset: VehicleModel
    conditions: tuple[RigCondition, ...]
    shares: tuple[float, ...]
    cycle_length_km: float
    roller_radius_mm: float
    average_distance_m: float = 10.0

    def __post_init__(self) -> None:
        if self.wheelset.n_wheelsets != 1 or self.wheelset.n_rigid != 0:
            raise ValueError("wheelset must be a single wheelset (single_wheelset_model)")
        if not self.conditions:
            raise ValueError("conditions must not be empty")
        if len(self.shares) != len(self.conditions):
            raise ValueError(
                f"shares must give one share per condition: {len(self.shares)} shares for "
                f"{len(self.conditions)} conditions"
            )
        for i, share in enumerate(self.shares):
            if not (math.isfinite(share) and share > 0.0):
                raise ValueError(f"shares[{i}] must be finite and > 0, got {share!r}")
        if abs(math.fsum(self.shares) - 1.0) > 1e-9:
            raise ValueError(f"shares must sum to 1, got {math.fsum(self.shares)!r}")
        for name in ("cycle_length_km", "roller_radius_mm", "average_distance_m"):
            value = getattr(self, name)
            if not (math.isfinite(value) and value > 0.0):
                raise ValueError(f"{name} must be finite and > 0, got {value!r}")
        for i, condition in enumerate(self.conditions):
            if condition.distance_m is None or condition.distance_m <= self.average_distance_m:
                raise ValueError(
                    f"conditions[{i}] must run a distance_m longer than average_distance_m "
                    f"({self.average_distance_m} m), got {condition.distance_m!r}"
                )

    @property
    def length_km(self) -> float:
        """Distance one run of the mission stands for: one cycle of the wear track. [km]"""
        return self.cycle_length_km

    def wheel_names(self) -> list[str]:
        """Return the names of the two wheels: ``ws1-left``, ``ws1-right``."""
        return [wheel_name(0, 0), wheel_name(0, 1)]

    def contact_table(self, wheels: Sequence[WheelState]) -> DynamicsContactTable:
        """Return the dynamics table of the wheels' current profiles on the rollers."""
        by_name = {wheel.name: wheel for wheel in wheels}
        geometry = self.geometry_table(by_name[wheel_name(0, 0)], by_name[wheel_name(0, 1)])
        return from_geometry(
            roller_contact_geometry(geometry, self.roller_radius_mm),
            youngs_modulus_mpa=self.youngs_modulus_mpa,
            poisson_ratio=self.poisson_ratio,
            # merged near-conforming patches are sized at the rig's mean wheel load
            reference_wheel_load_n=float(self.wheelset.static_wheel_load_n[0]),
        )

    def steady_part(self, run: DynamicsResult, share: float) -> DynamicsResult:
        """Return the last ``average_distance_m`` of a condition's run, weighted to its share.

        Returns the run's last rows with ``share`` set so that the rows' rolled distance
        (output step × speed each) times ``share`` is the condition's distance in one cycle,
        ``share × cycle_length_km``: the wear of a steady condition is proportional to the
        distance run under it.
        """
        rolled_per_row_m = run.output_step_s * run.speed_m_per_s
        rows = max(1, int(round(self.average_distance_m / rolled_per_row_m)))
        if rows >= run.time_s.size:
            raise LifecycleDivergence(
                f"{run.name!r} has {run.time_s.size} output rows, too few to average "
                f"{self.average_distance_m} m after settling"
            )
        tail = slice(-rows, None)
        return dataclasses.replace(
            run,
            time_s=run.time_s[tail],
            distance_m=run.distance_m[tail],
            state=run.state[tail],
            contact=run.contact[tail],
            wheel=run.wheel[tail],
            wheelset_lateral_m=run.wheelset_lateral_m[tail],
            angle_of_attack_rad=run.angle_of_attack_rad[tail],
            wheelset_shift_m=run.wheelset_shift_m[tail],
            row_distance_m=None,  # the rectangle rule, which `share` is sized on
            share=share * self.cycle_length_km * 1000.0 / (rows * rolled_per_row_m),
        )

    def run_conditions(self, state: LifecycleState) -> list[DynamicsResult]:
        """Run every condition on the wheels of ``state``; one result per condition."""
        table = self.contact_table(state.wheels)
        try:
            return simulate_roller_rig(
                self.wheelset,
                table,
                self.conditions,
                step_s=self.step_s,
                output_step_s=self.output_step_s,
                shear_modulus_mpa=self.shear_modulus_mpa,
                adapt_step=True,  # as the track mission (WearMission._case_wear)
            )
        except RuntimeError as error:
            raise LifecycleDivergence(f"the rig dynamics diverged: {error}") from error
        except ValueError as error:  # e.g. an RK4 step too long for a low rig speed
            raise LifecycleDivergence(
                f"the rig dynamics cannot run these conditions (numerics.step_s, "
                f"mission.rig.speed_kmh): {error}"
            ) from error

    def run_mission(self, state: LifecycleState) -> MissionWear:
        """Return the wear of one cycle of the wear track on the wheels of ``state``."""
        names = self.wheel_names()
        missing = [name for name in names if name not in {w.name for w in state.wheels}]
        if missing:
            raise ValueError(f"the state has no wheels {missing}")
        runs = self.run_conditions(state)
        steady = [
            self.steady_part(run, share) for run, share in zip(runs, self.shares, strict=True)
        ]
        return mission_wear_of_runs(
            steady,
            state,
            n_wheelsets=1,
            length_km=self.length_km,
            local=self.local,
            shear_modulus_mpa=self.shear_modulus_mpa,
            poisson_ratio=self.poisson_ratio,
            wear_law=self.wear_law,
            density_kg_per_m3=self.density_kg_per_m3,
        )


def rig_mission_from_spec(
    document: Mapping[str, Any],
    vehicle: VehicleParameters,
    **options: Any,
) -> RollerRigMission:
    """Build the rig mission of a SPEC ``mission.rig`` (validated by ``app.spec``).

    Parameters
    ----------
    document : mapping
        The ``mission.rig`` object of a SPEC (docs/spec.md, ``RollerRig``).
    vehicle : VehicleParameters
        The SPEC's vehicle: its wheelset mass, inertias, nominal rolling radius and contact
        spacing make the rig's wheelset.
    **options
        Further fields of :class:`RollerRigMission` (rail, track geometry, wear law, numerics).

    Returns
    -------
    RollerRigMission
        Conditions run for ``settle_distance_m + average_distance_m`` each.
    """
    speed = float(document["speed_kmh"]) / 3.6
    friction = float(document.get("friction", 0.3))
    settle = float(document.get("settle_distance_m", 60.0))
    average = float(document.get("average_distance_m", 10.0))
    entries = list(document["conditions"])
    conditions = tuple(
        RigCondition(
            left_load_n=float(c["left_load_n"]),
            right_load_n=float(c["right_load_n"]),
            lateral_force_n=float(c.get("lateral_force_n", 0.0)),
            yaw_angle_rad=float(c.get("yaw_angle_rad", 0.0)),
            speed_m_per_s=speed,
            distance_m=settle + average,
            friction_coefficient=friction,
            name=str(c.get("name") or f"condition {i + 1}"),
        )
        for i, c in enumerate(entries)
    )
    if all(c.get("distance_km") is not None for c in entries):
        distances = [float(c["distance_km"]) for c in entries]
        cycle_km = math.fsum(distances)
        shares = tuple(d / cycle_km for d in distances)
    else:
        shares = tuple(float(c["share"]) for c in entries)
        cycle_km = float(document.get("cycle_length_km") or 1.0)
    # renormalise the shares the SPEC accepted within its tolerance so they sum to 1 exactly
    total = math.fsum(shares)
    shares = tuple(s / total for s in shares)
    loads = [load for c in conditions for load in (c.left_load_n, c.right_load_n)]
    wheelset = single_wheelset_model(
        mass_kg=vehicle.wheelset_mass_kg,
        yaw_inertia_kg_m2=vehicle.wheelset_yaw_inertia_kg_m2,
        spin_inertia_kg_m2=vehicle.wheelset_spin_inertia_kg_m2,
        nominal_rolling_radius_m=vehicle.nominal_rolling_radius_m,
        contact_semi_spacing_m=vehicle.contact_semi_spacing_m,
        static_wheel_load_n=math.fsum(loads) / len(loads),
        lateral_damping_n_s_per_m=RIG_LATERAL_DAMPING_N_S_PER_M,
    )
    return RollerRigMission(
        wheelset=wheelset,
        conditions=conditions,
        shares=shares,
        cycle_length_km=cycle_km,
        roller_radius_mm=float(document["roller_radius_m"]) * 1000.0,
        average_distance_m=average,
        **options,
    )
