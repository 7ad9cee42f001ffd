"""Time integration of a vehicle over a mission, and the roller-rig mode.

Model (equations in docs/dynamics.md): rigid car body and bogie frames with lateral, yaw and
roll; wheelsets with lateral and yaw (plus a spin perturbation), their roll from the contact
constraint (the table's roll against lateral shift) and their wheel loads from quasi-static
vertical and roll equilibrium (suspension forces, the roll moment of the lateral contact forces,
the gyroscopic moment), all in track frames that follow the centre line (curvature, cant,
transitions). Wheel–rail forces: multi-Hertz normal loads shared by penetration among the
contacts of each wheel, Kalker linear creep forces with spin, Shen–Hedrick–Elkins saturation.
Integration: classical RK4 with a fixed step in a numba kernel (``method="rk4"``), or scipy's
``solve_ivp`` with the same numba right-hand side (``method="scipy-<name>"``).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np
import numpy.typing as npt

from profcon_core.dynamics import _dynamics_kernels as _kernels
from profcon_core.dynamics.contact_table import DynamicsContactTable
from profcon_core.dynamics.model import VehicleModel
from profcon_core.track import Mission, MissionCase, TrackGeometry, TrackSection, sample_track
from profcon_core.units import STANDARD_GRAVITY_M_PER_S2

FloatArray = npt.NDArray[np.float64]
_k: Any = _kernels  # numba dispatchers: untyped for mypy

__all__ = [
    "CONTACT_OUTPUTS",
    "creep_step_limit",
    "DynamicsResult",
    "OffTableError",
    "RigCondition",
    "TrackFlexibility",
    "simulate_case",
    "simulate_mission",
    "simulate_roller_rig",
    "wheelset_tables",
]

CONTACT_OUTPUTS: tuple[str, ...] = (
    "normal_force_n",
    "a_mm",
    "b_mm",
    "creepage_long",
    "creepage_lat",
    "spin_per_mm",
    "rolling_radius_mm",
    "wheel_position_mm",
    "rail_position_mm",
    "contact_angle_rad",
    "creep_force_long_n",
    "creep_force_lat_n",
    "speed_m_per_s",
    "active",
)
"""Names of the last axis of :attr:`DynamicsResult.contact`. Creepages are Kalker's
(slip of the wheel relative to the rail over v; lateral in the contact plane), spin in 1/mm,
creep forces on the wheel in the contact plane (Fx forward, Fy along the contact-plane lateral
axis), wheel/rail positions in each profile's own coordinates."""

WHEEL_OUTPUTS: tuple[str, ...] = ("lateral_force_n", "vertical_force_n", "y_over_q", "unloading")
"""Per wheel: Y (rail on wheel, positive towards the track centre = against the flange), Q,
the derailment ratio Y/Q, and the unloading ratio (Q0 − Q)/Q0."""


@dataclass(frozen=True, slots=True)
class TrackFlexibility:
    """Lumped lateral track flexibility under each wheelset (both rails together).

    Attributes
    ----------
    mass_kg : float
        Participating track mass. [kg]
    stiffness_n_per_m : float
        Lateral stiffness. [N m⁻¹]
    damping_n_s_per_m : float
        Lateral damping. [N s m⁻¹]
    """

    mass_kg: float = 200.0
    stiffness_n_per_m: float = 40e6
    damping_n_s_per_m: float = 200e3

    def __post_init__(self) -> None:
        for name in ("mass_kg", "stiffness_n_per_m", "damping_n_s_per_m"):
            value = getattr(self, name)
            if not (math.isfinite(value) and value > 0.0):
                raise ValueError(f"TrackFlexibility.{name} must be finite and > 0, got {value!r}")


@dataclass(frozen=True)
class DynamicsResult:
    """Time histories of one run.

    Attributes
    ----------
    name : str
        Case or condition label.
    time_s : ndarray, shape (n_out,)
        Output times. [s]
    distance_m : ndarray, shape (n_out,)
        Distance run by the vehicle reference point since the start. [m]
    state : ndarray, shape (n_out, n_states)
        State vector (see :mod:`profcon_core.dynamics._dynamics_kernels`).
    contact : ndarray, shape (n_out, n_wheelsets, 2, n_contacts, len(CONTACT_OUTPUTS))
        Per output step, wheelset (the model's order, front to rear: index w used
        ``table[w]`` when one table per wheelset was given), wheel (0 left, 1 right) and
        contact slot of that table. Inactive slots are all zeros.
    wheel : ndarray, shape (n_out, n_wheelsets, 2, len(WHEEL_OUTPUTS))
        Y, Q, Y/Q, unloading ratio per wheel.
    wheelset_lateral_m, angle_of_attack_rad : ndarray, shape (n_out, n_wheelsets)
        Lateral displacement relative to the design centre line and yaw relative to the track
        tangent. [m], [rad]
    wheelset_shift_m : ndarray, shape (n_out, n_wheelsets)
        Lateral shift relative to the actual rails (design line + alignment irregularity +
        track deflection): the argument of the contact table. [m]
    share : float
        Weight of this run in its mission. [-]
    speed_m_per_s, friction_coefficient : float
        Running conditions.
    step_s, output_step_s : float
        Integration and output steps. [s]
    n_steps : int
        Integration steps taken.
    method : str
        Integrator used.
    converged : bool
        True for every returned result: a run whose state becomes non-finite raises
        ``RuntimeError`` instead.
    row_distance_m : ndarray, shape (n_out,), or None
        Distance of rolling each output row stands for in the wear (:meth:`active_contacts`);
        None (as simulated): ``output_step_s × speed_m_per_s`` each, the rectangle rule, which
        suits a window of rows; a whole run is weighted by
        :func:`profcon_core.lifecycle.mission.weighted_to_case`. [m]
    """

    name: str
    time_s: FloatArray
    distance_m: FloatArray
    state: FloatArray
    contact: FloatArray
    wheel: FloatArray
    wheelset_lateral_m: FloatArray
    angle_of_attack_rad: FloatArray
    wheelset_shift_m: FloatArray
    share: float
    speed_m_per_s: float
    friction_coefficient: float
    step_s: float
    output_step_s: float
    n_steps: int
    method: str
    converged: bool
    extra: dict[str, Any] = field(default_factory=dict)
    row_distance_m: FloatArray | None = None

    def output(self, name: str) -> FloatArray:
        """One field of :attr:`contact` by name (see :data:`CONTACT_OUTPUTS`)."""
        if name not in CONTACT_OUTPUTS:
            raise ValueError(f"name must be one of {CONTACT_OUTPUTS}, got {name!r}")
        out: FloatArray = self.contact[..., CONTACT_OUTPUTS.index(name)]
        return out

    def active_contacts(self) -> dict[str, npt.NDArray[Any]]:
        """Flatten the active contacts of every output row into 1-D arrays (for FASTSIM).

        Returns
        -------
        dict of str to ndarray
            ``row``, ``wheelset``, ``wheel`` (0 left, 1 right), ``slot`` (int) and every field
            of :data:`CONTACT_OUTPUTS` except ``active``, plus ``distance_rolled_m``: the
            distance the contact stands for (its row's :attr:`row_distance_m`, by default
            output step × speed; the wear weight). Units as in :data:`CONTACT_OUTPUTS`.

        Notes
        -----
        Mapping a contact back to a profile (the wear step): ``wheelset`` is the index in the
        model's order (and into the per-wheelset table sequence, if one was given), ``wheel``
        picks that wheelset's left (0) or right (1) wheel profile, and ``wheel_position_mm`` /
        ``rail_position_mm`` are the contact point's lateral coordinates in that wheel's and
        that rail's own profile coordinates, as tabulated (for tables made by
        :func:`~profcon_core.dynamics.contact_table.from_geometry`: the geometry module's
        ``y_wheel_mm`` from the tread datum, + towards the field side, and ``y_rail_mm``), so
        the wear of each contact can be distributed on the profile that produced it.
        """
        active = self.contact[..., CONTACT_OUTPUTS.index("active")] > 0.5
        index = np.nonzero(active)
        out: dict[str, npt.NDArray[Any]] = {
            "row": index[0],
            "wheelset": index[1],
            "wheel": index[2],
            "slot": index[3],
        }
        for k, name in enumerate(CONTACT_OUTPUTS):
            if name != "active":
                out[name] = self.contact[..., k][active]
        if self.row_distance_m is None:
            per_row = np.full(self.contact.shape[0], self.output_step_s * self.speed_m_per_s)
        else:
            per_row = np.asarray(self.row_distance_m, dtype=np.float64)
            if per_row.shape != (self.contact.shape[0],):
                raise ValueError(
                    f"row_distance_m has shape {per_row.shape}; the run has "
                    f"{self.contact.shape[0]} rows"
                )
        out["distance_rolled_m"] = per_row[index[0]]
        return out

    @property
    def final_state(self) -> FloatArray:
        """State at the last output. [mixed units]"""
        out: FloatArray = self.state[-1]
        return out


class OffTableError(RuntimeError):
    """A wheelset ran beyond its contact table's lateral range (names case, wheelset, place).

    Past its last shift a table holds its edge's contacts (the kernel clamps the shift to the
    grid), so no flange stops the wheelset and where wheel and rail touch is unknown: a run
    that got there has no meaning from that point on, though it "converged".
    """


def _check_within_tables(
    name: str,
    tables: tuple[DynamicsContactTable, ...],
    shift_mm: FloatArray,
    distance_m: FloatArray,
) -> None:
    """Raise :class:`OffTableError` if an output row's shift [mm] lies beyond its table."""
    for w in range(shift_mm.shape[1]):
        grid = tables[w].lateral_shift_mm
        lo, hi = float(grid[0]), float(grid[-1])
        outside = np.flatnonzero((shift_mm[:, w] < lo) | (shift_mm[:, w] > hi))
        if outside.size:
            row = int(outside[0])
            raise OffTableError(
                f"in case {name!r}, wheelset {w + 1} ran {shift_mm[row, w]:+.1f} mm off centre, "
                f"beyond its contact table's lateral range ({lo:g} to {hi:g} mm), at s = "
                f"{float(distance_m[row]):.1f} m: there the table cannot say where wheel and "
                "rail touch. A track gauge that leaves the wheelset more free play each side "
                "than the table spans (the gauge against the wheelset's own, back-to-back + 2 "
                "Sd) lets it run that far, as does a derailment"
            )


def _check_positive(name: str, value: float, *, allow_zero: bool = False) -> None:
    ok = math.isfinite(value) and (value >= 0.0 if allow_zero else value > 0.0)
    if not ok:
        rule = ">= 0" if allow_zero else "> 0"
        raise ValueError(f"{name} must be finite and {rule}, got {value!r}")


def wheelset_tables(
    model: VehicleModel,
    table: DynamicsContactTable | Sequence[DynamicsContactTable],
) -> tuple[DynamicsContactTable, ...]:
    """Return one contact table per wheelset of ``model``, validated.

    Parameters
    ----------
    model : VehicleModel
        The vehicle (its ``n_wheelsets``).
    table : DynamicsContactTable or sequence of DynamicsContactTable
        One table for every wheelset, or one per wheelset in the model's order (front to
        rear; element w is wheelset w of :attr:`DynamicsResult.contact`).

    Returns
    -------
    tuple of DynamicsContactTable
        Length ``model.n_wheelsets``; a single table is repeated (the same object).

    Raises
    ------
    TypeError
        If ``table`` or an element is not a :class:`DynamicsContactTable`.
    ValueError
        If the sequence's length is not ``model.n_wheelsets``, or a wheelset's table is not on
        wheelset 0's lateral-shift grid (same size, every shift within 1e-6 of a step) or has
        a different number of contact slots: the kernel interpolates all tables with one
        index and sizes its work arrays once. The message names the wheelset.

    Notes
    -----
    ``nominal_rolling_radius_mm`` of the tables is not used by the dynamics (the model's
    ``nominal_rolling_radius_m`` is), so it may differ between wheelsets (worn wheels).
    """
    if isinstance(table, DynamicsContactTable):
        return (table,) * model.n_wheelsets
    if isinstance(table, str | bytes) or not isinstance(table, Sequence):
        raise TypeError(
            "table must be a DynamicsContactTable or a sequence of them (one per wheelset), "
            f"got {type(table).__name__}"
        )
    tables = tuple(table)
    if len(tables) != model.n_wheelsets:
        raise ValueError(
            f"table must hold one DynamicsContactTable per wheelset: got {len(tables)} tables "
            f"for a model with {model.n_wheelsets} wheelsets"
        )
    for w, t in enumerate(tables):
        if not isinstance(t, DynamicsContactTable):
            raise TypeError(
                f"table[{w}] (wheelset {w}) must be a DynamicsContactTable, got {type(t).__name__}"
            )
    ref = tables[0]
    y_ref = ref.lateral_shift_mm
    tol = 1e-6 * float(y_ref[1] - y_ref[0])
    for w, t in enumerate(tables[1:], start=1):
        y = t.lateral_shift_mm
        if y.shape != y_ref.shape or float(np.max(np.abs(y - y_ref))) > tol:
            raise ValueError(
                f"table[{w}] (wheelset {w}) must be on wheelset 0's lateral-shift grid "
                f"({y_ref.size} shifts from {y_ref[0]:g} to {y_ref[-1]:g} mm), got {y.size} "
                f"shifts from {y[0]:g} to {y[-1]:g} mm"
            )
        if t.n_contacts != ref.n_contacts:
            raise ValueError(
                f"table[{w}] (wheelset {w}) must have wheelset 0's number of contact slots "
                f"({ref.n_contacts}), got {t.n_contacts}"
            )
    return tables


def _kernel_args(
    model: VehicleModel,
    tables: tuple[DynamicsContactTable, ...],
    track: TrackGeometry,
    *,
    speed: float,
    friction: float,
    shear_modulus_mpa: float,
    s0: float,
    flexibility: TrackFlexibility | None,
    rig: bool,
    lateral_force: FloatArray,
    imposed_loads: FloatArray,
    fixed: npt.NDArray[np.bool_],
) -> tuple[Any, ...]:
    par = np.zeros(_k.N_PAR)
    par[_k.P_SPEED] = speed
    par[_k.P_GRAVITY] = STANDARD_GRAVITY_M_PER_S2
    par[_k.P_FRICTION] = friction
    par[_k.P_SHEAR_MPA] = shear_modulus_mpa
    par[_k.P_R0] = model.nominal_rolling_radius_m
    par[_k.P_L0] = model.contact_semi_spacing_m
    if flexibility is not None:
        par[_k.P_TRACK_K] = flexibility.stiffness_n_per_m
        par[_k.P_TRACK_C] = flexibility.damping_n_s_per_m
        par[_k.P_TRACK_M] = flexibility.mass_kg
    par[_k.P_RIG] = 1.0 if rig else 0.0
    par[_k.P_S0] = s0
    # distinct tables (by identity) stacked on a leading axis; ct_map[w] picks wheelset w's
    unique: list[DynamicsContactTable] = []
    ct_map = np.zeros(max(1, model.n_wheelsets), dtype=np.int64)
    for w, t in enumerate(tables):
        for index, u in enumerate(unique):
            if u is t:
                ct_map[w] = index
                break
        else:
            ct_map[w] = len(unique)
            unique.append(t)
    ref = unique[0]
    ct_roll = np.ascontiguousarray(np.stack([t.roll_rad for t in unique]), dtype=np.float64)
    ct_data = np.ascontiguousarray(
        np.stack([_k.kernel_table(t.data, t.interpolation_gap_mm()) for t in unique])
    )
    m = model
    return (
        par,
        m.mass_kg,
        m.roll_inertia_kg_m2,
        m.yaw_inertia_kg_m2,
        m.spin_inertia_kg_m2,
        m.longitudinal_position_m,
        m.n_wheelsets,
        m.n_rigid,
        m.element_i,
        m.element_j,
        m.element_axis,
        m.element_point_i_m,
        m.element_point_j_m,
        m.element_stiffness,
        m.element_damping,
        m.element_preload_n,
        m.element_nonlinear_kind,
        m.element_table,
        m.table_x,
        m.table_f,
        m.table_n,
        track.step_m,
        track.curvature_per_m,
        track.roll_rad,
        track.heading_rad,
        track.lateral_m,
        track.alignment_m,
        float(ref.lateral_shift_mm[0]),
        float(ref.lateral_shift_mm[1] - ref.lateral_shift_mm[0]),
        ct_roll,
        ct_data,
        ct_map,
        lateral_force,
        imposed_loads,
        m.static_wheel_load_n,
        fixed.astype(np.bool_),
    )


def creep_step_limit(
    model: VehicleModel,
    tables: tuple[DynamicsContactTable, ...],
    speed: float,
    shear_modulus_mpa: float,
) -> float:
    """Largest RK4 step that the wheelsets' creep damping allows at ``speed``. [s]

    The lateral and yaw creep damping of a wheelset, 2 f22 / (m v) and 2 f11 l0² / (I v), are
    the stiffest modes at low speed; RK4 is stable for dt·λ ≤ 2.78 on the negative real axis.
    f = G c² C is estimated at the rigid contact of the centred wheelset under the static load,
    so worn, conforming profiles (a larger contact patch, a larger f) lower the limit.
    ``inf`` at standstill or without wheelsets.
    """
    if speed <= 0.0 or model.n_wheelsets == 0:
        return math.inf
    rate = 0.0
    for w in range(model.n_wheelsets):
        table = tables[w]
        i = int(np.argmin(np.abs(table.lateral_shift_mm)))
        load = float(model.static_wheel_load_n[w])
        for side in range(2):
            slot = int(np.argmin(table.data[i, side, :, 0]))
            d = table.data[i, side, slot]
            c2 = d[6] * d[7] * load ** (2.0 / 3.0)
            f11 = shear_modulus_mpa * c2 * d[9]
            f22 = shear_modulus_mpa * c2 * d[10]
            lat = 2.0 * f22 / (model.mass_kg[w] * speed)
            yaw = 2.0 * f11 * model.contact_semi_spacing_m**2 / (model.yaw_inertia_kg_m2[w] * speed)
            rate = max(rate, lat, yaw)
    return 2.78 / rate if rate > 0.0 else math.inf


def _creep_step(
    model: VehicleModel,
    tables: tuple[DynamicsContactTable, ...],
    speed: float,
    step_s: float,
    output_step_s: float,
    shear_modulus_mpa: float,
    adapt_step: bool,
) -> float:
    """Return the RK4 step to run at: ``step_s``, or with ``adapt_step`` a shorter one.

    Beyond the stability limit (:func:`creep_step_limit`) the saturated creep forces keep the
    run bounded but wrong, so a step above it is an error; with ``adapt_step`` the run takes
    instead the longest step within the limit that divides ``output_step_s`` (so the output
    rows fall at the same times), when the limit is at least ``step_s`` /
    :data:`MAX_STEP_REDUCTION`.
    A step within the limit is kept as given, to the bit. A step far beyond the limit (a low
    speed: the limit grows with v, the steps a distance takes fall with it) stays an error, so
    that a case does not silently cost a hundred times more.
    """
    limit = creep_step_limit(model, tables, speed, shear_modulus_mpa)
    if step_s <= limit:
        return step_s
    if adapt_step and step_s <= MAX_STEP_REDUCTION * limit:
        output_step = max(step_s, output_step_s)
        return output_step / math.ceil(output_step / limit)
    raise ValueError(
        f"step_s must be <= {limit:.3g} s at {speed:.3g} m/s: RK4 stability of the "
        "wheelsets' creep damping (2 f22/(m v)); use a smaller step at low speed"
    )


MAX_STEP_REDUCTION = 4.0
"""Most that ``adapt_step`` shortens the RK4 step by (:func:`simulate_case`). [-]"""


def _run(
    name: str,
    model: VehicleModel,
    tables: tuple[DynamicsContactTable, ...],
    track: TrackGeometry,
    *,
    speed: float,
    friction: float,
    duration_s: float,
    step_s: float,
    output_step_s: float,
    shear_modulus_mpa: float,
    s0: float,
    flexibility: TrackFlexibility | None,
    initial_state: FloatArray | None,
    rig: bool,
    lateral_force: FloatArray,
    imposed_loads: FloatArray,
    fixed: npt.NDArray[np.bool_],
    share: float,
    method: str,
    t_start: float = 0.0,
) -> DynamicsResult:
    _check_positive("step_s", step_s)
    _check_positive("output_step_s", output_step_s)
    _check_positive("duration_s", duration_s)
    _check_positive("shear_modulus_mpa", shear_modulus_mpa)
    _check_positive("friction_coefficient", friction)
    _check_positive("speed_m_per_s", speed, allow_zero=True)
    n_every = max(1, int(round(output_step_s / step_s)))
    # whole output steps to cover the duration; a round-off above a whole number is none
    n_steps = int(math.ceil(duration_s / step_s / n_every - 1e-9)) * n_every
    n_out = n_steps // n_every + 1
    nx = model.n_states
    if initial_state is None:
        x0 = np.zeros(nx)
    else:
        x0 = np.array(initial_state, dtype=np.float64)
        if x0.shape != (nx,) or not np.all(np.isfinite(x0)):
            raise ValueError(f"initial_state must be {nx} finite numbers")
    args = _kernel_args(
        model,
        tables,
        track,
        speed=speed,
        friction=friction,
        shear_modulus_mpa=shear_modulus_mpa,
        s0=s0,
        flexibility=flexibility,
        rig=rig,
        lateral_force=lateral_force,
        imposed_loads=imposed_loads,
        fixed=fixed,
    )
    kc = tables[0].n_contacts
    nw = model.n_wheelsets
    oc = np.zeros((n_out, nw, 2, kc, _k.N_OC))
    ow = np.zeros((n_out, nw, 2, _k.N_OW))
    os_ = np.zeros((n_out, nw, _k.N_OS))
    ox = np.zeros((n_out, nx))
    ot = np.zeros(n_out)
    dt = step_s
    if method == "rk4":
        _, rows, converged = _k.integrate_rk4(
            x0, t_start, dt, n_steps, n_every, *args, oc, ow, os_, ox, ot
        )
        steps_taken = n_steps
    elif method.startswith("scipy-"):
        from scipy.integrate import solve_ivp

        t_eval = t_start + np.arange(n_out) * (n_every * dt)
        sol = solve_ivp(
            lambda t, y: _k.rhs_once(t, y, *args),
            (t_start, t_eval[-1]),
            x0,
            method=method[6:],
            t_eval=t_eval,
            rtol=1e-6,
            atol=1e-9,
        )
        converged = bool(sol.success)
        rows = sol.t.size
        ox[:rows] = sol.y.T
        ot[:rows] = sol.t
        for row in range(rows):
            _k.record_once(ot[row], ox[row], *args, row, oc, ow, os_)
        steps_taken = int(sol.nfev)
    else:
        raise ValueError(f"method must be 'rk4' or 'scipy-<solve_ivp method>', got {method!r}")
    rows = int(rows)
    if not converged:
        last = float(ot[rows - 1]) if rows else t_start
        raise RuntimeError(
            f"dynamics of {name!r} diverged (non-finite state) after t = {last:.4g} s with "
            f"step_s = {step_s:g} s and method {method!r}; reduce step_s"
        )
    _check_within_tables(name, tables, os_[:rows, :, _k.OS_YREL] * 1e3, ot[:rows] * speed)
    return DynamicsResult(
        name=name,
        time_s=ot[:rows],
        distance_m=ot[:rows] * speed,
        state=ox[:rows],
        contact=oc[:rows],
        wheel=ow[:rows],
        wheelset_lateral_m=os_[:rows, :, _k.OS_Y],
        angle_of_attack_rad=os_[:rows, :, _k.OS_YAW],
        wheelset_shift_m=os_[:rows, :, _k.OS_YREL],
        share=share,
        speed_m_per_s=speed,
        friction_coefficient=friction,
        step_s=dt,
        output_step_s=n_every * dt,
        n_steps=steps_taken,
        method=method,
        converged=bool(converged),
        extra={"skipped_m": 0.0},
    )


def simulate_case(
    model: VehicleModel,
    table: DynamicsContactTable | Sequence[DynamicsContactTable],
    case: MissionCase,
    *,
    step_s: float = 1e-3,
    output_step_s: float = 0.01,
    shear_modulus_mpa: float = 80.8e3,
    track_flexibility: TrackFlexibility | None = None,
    initial_state: FloatArray | None = None,
    track_step_m: float = 0.5,
    method: str = "rk4",
    steady_shortcut: bool = False,
    settle_m: float = 150.0,
    steady_tolerance: float = 1e-3,
    adapt_step: bool = False,
) -> DynamicsResult:
    """Run a vehicle over one mission case at the case's constant speed.

    Parameters
    ----------
    model : VehicleModel
        From :func:`~profcon_core.dynamics.model.build_vehicle_model` (or a single wheelset).
    table : DynamicsContactTable or sequence of DynamicsContactTable
        Contact table of the wheel/rail pair used by every wheelset, or one table per
        wheelset (front to rear, ``model.n_wheelsets`` of them, on one lateral-shift grid with
        one number of contact slots; see :func:`wheelset_tables`), e.g. each wheelset's worn
        left/right profiles on the rails.
    case : MissionCase
        Track sections, speed, friction, irregularities.
    step_s : float, keyword-only
        Fixed integration step (RK4). [s]
    output_step_s : float, keyword-only
        Output step, rounded to a multiple of ``step_s``. [s]
    shear_modulus_mpa : float, keyword-only
        Combined shear modulus G of Kalker's theory (METHOD.md §1: 80.8 GPa). [N mm⁻²]
    track_flexibility : TrackFlexibility or None, keyword-only
        Lumped lateral track under each wheelset; ``None`` = rigid track. The light track mass
        under the creep damping 2 f22 / v is a stiff mode: RK4 needs
        ``step_s <= v · m_track / 8e6`` (dt · 2 f22 / (v m) ≤ 2.5 with f22 ≤ 1e7 N), checked.
    initial_state : ndarray or None, keyword-only
        Start state (default: all zero, centred on the track).
    track_step_m : float, keyword-only
        Grid step on which the track is sampled. [m]
    method : str, keyword-only
        ``"rk4"`` (numba fixed step) or ``"scipy-RK45"``, ``"scipy-LSODA"`` … (comparison).
    steady_shortcut : bool, keyword-only
        On ideal track (no irregularities), once the whole vehicle has run ``settle_m`` into a
        full curve, integrate 20 m more; if the contact outputs have not changed over those
        20 m (see ``steady_tolerance``) the rest of the full curve, up to 20 m before the
        leading wheelset leaves it, is filled with copies of the last output row instead of
        being integrated. Otherwise (hunting, irregular track) nothing is skipped.
    settle_m : float, keyword-only
        Distance into the full curve before the steadiness check. [m]
    steady_tolerance : float, keyword-only
        Steady means: over the last 20 m every normal force changed by less than this times
        the static wheel load, and every creepage by less than this times the largest
        creepage (at least 1e-4). [-]
    adapt_step : bool, keyword-only
        When ``step_s`` exceeds the RK4 stability limit of the creep damping
        (:func:`creep_step_limit`) by at most :data:`MAX_STEP_REDUCTION` times, run at the
        longest step within it that divides ``output_step_s`` instead of refusing
        (``DynamicsResult.step_s`` says which). The life-cycle loop sets it: wear makes the
        profiles conform, which raises the creep coefficients as a life goes on.

    Returns
    -------
    DynamicsResult
        The vehicle reference point runs the case's length, starting on straight track with
        every wheelset behind the first section. ``extra["skipped_m"]`` is the distance
        filled by the shortcut (0 without it).

    Raises
    ------
    RuntimeError
        If the state becomes non-finite (step too large for the model); the message names the
        case, the time reached, the step and the method.
    OffTableError
        If a wheelset's shift leaves its contact table's lateral range (a ``RuntimeError``).
    """
    if not isinstance(model, VehicleModel):
        raise TypeError("model must be a VehicleModel")
    tables = wheelset_tables(model, table)
    if case.speed_m_per_s <= 0.0:
        raise ValueError(f"case {case.name!r}: speed_m_per_s must be > 0 to run over a track")
    if method == "rk4":
        step_s = _creep_step(
            model,
            tables,
            case.speed_m_per_s,
            step_s,
            output_step_s,
            shear_modulus_mpa,
            adapt_step,
        )
    if track_flexibility is not None and method == "rk4":
        limit = case.speed_m_per_s * track_flexibility.mass_kg / 8e6
        if step_s > limit:
            raise ValueError(
                f"step_s must be <= {limit:.3g} s with track_flexibility (RK4 stability of the "
                f"{track_flexibility.mass_kg} kg track mass at {case.speed_m_per_s:.3g} m/s)"
            )
    reach = float(np.max(np.abs(model.longitudinal_position_m))) + 5.0
    # the integration runs on to a whole output step past the case's end (_run): the track
    # runs on that far too, or with a long output step the leading wheelsets left it (0.5 s at
    # 40 m/s: 20 m past a 16 m lead, and the job failed off its contact table; a review)
    track = sample_track(
        case.sections,
        step_m=track_step_m,
        lead_m=reach,
        tail_m=reach + output_step_s * case.speed_m_per_s,
        irregularities=case.irregularities,
    )
    nw = model.n_wheelsets
    common: dict[str, Any] = dict(
        speed=case.speed_m_per_s,
        friction=case.friction_coefficient,
        step_s=step_s,
        output_step_s=output_step_s,
        shear_modulus_mpa=shear_modulus_mpa,
        s0=reach,
        flexibility=track_flexibility,
        rig=False,
        lateral_force=np.zeros(nw),
        imposed_loads=np.zeros((nw, 2)),
        fixed=np.zeros(model.n_positions, dtype=np.bool_),
        share=case.share,
        method=method,
    )
    duration = case.length_m / case.speed_m_per_s
    windows = []
    if steady_shortcut and case.irregularities is None:
        _check_positive("settle_m", settle_m)
        x_front = float(np.max(model.longitudinal_position_m))
        x_rear = float(np.min(model.longitudinal_position_m))
        start = reach
        for section in case.sections:
            end = start + section.length_m
            if section.kind == "curve":
                d_a = start + settle_m - x_rear - reach + _PROBE_M
                d_b = end - _PROBE_M - x_front - reach
                if d_b - d_a > 2.0 * _PROBE_M:
                    windows.append((d_a, d_b))
            start = end
    if not windows:
        return _run(
            case.name,
            model,
            tables,
            track,
            duration_s=duration,
            initial_state=initial_state,
            **common,
        )
    _check_positive("steady_tolerance", steady_tolerance)
    return _run_with_shortcut(
        case, model, tables, track, duration, windows, initial_state, common, steady_tolerance
    )


_PROBE_M = 20.0


def _probe_rows(speed_m_per_s: float, output_step_s: float) -> int:
    """Output rows the steadiness check spans: about :data:`_PROBE_M` of track, at least one.

    At least one, so that the check compares two rows: where one output step rolls more than
    twice the probe length, the rounding gave none, and a single row compared with itself
    declared any state steady.
    """
    return max(1, int(round(_PROBE_M / speed_m_per_s / output_step_s)))


def _tail(pieces: list[DynamicsResult], rows: int) -> DynamicsResult | None:
    """Return the last ``rows`` output rows of the integrated pieces (contact only)."""
    blocks = []
    count = 0
    for index, piece in enumerate(reversed(pieces)):
        block = piece.contact if index == len(pieces) - 1 else piece.contact[1:]
        blocks.append(block)
        count += block.shape[0]
        if count >= rows:
            break
    if count < rows:
        return None
    contact = np.concatenate(blocks[::-1], axis=0)[-rows:]
    last = pieces[-1]
    return DynamicsResult(
        name=last.name,
        time_s=last.time_s,
        distance_m=last.distance_m,
        state=last.state,
        contact=contact,
        wheel=last.wheel,
        wheelset_lateral_m=last.wheelset_lateral_m,
        angle_of_attack_rad=last.angle_of_attack_rad,
        wheelset_shift_m=last.wheelset_shift_m,
        share=last.share,
        speed_m_per_s=last.speed_m_per_s,
        friction_coefficient=last.friction_coefficient,
        step_s=last.step_s,
        output_step_s=last.output_step_s,
        n_steps=0,
        method=last.method,
        converged=True,
    )


def _is_steady(part: DynamicsResult, rows: int, model: VehicleModel, tolerance: float) -> bool:
    window = part.contact[-1 - rows :]
    i_n = CONTACT_OUTPUTS.index("normal_force_n")
    q0 = float(np.min(model.static_wheel_load_n))
    if np.ptp(window[..., i_n], axis=0).max() > tolerance * q0:
        return False
    for name in ("creepage_long", "creepage_lat"):
        values = window[..., CONTACT_OUTPUTS.index(name)]
        scale = max(float(np.max(np.abs(values))), 1e-4)
        if np.ptp(values, axis=0).max() > tolerance * scale:
            return False
    return True


def _run_with_shortcut(
    case: MissionCase,
    model: VehicleModel,
    tables: tuple[DynamicsContactTable, ...],
    track: TrackGeometry,
    duration: float,
    windows: list[tuple[float, float]],
    initial_state: FloatArray | None,
    common: dict[str, Any],
    tolerance: float,
) -> DynamicsResult:
    v = case.speed_m_per_s
    n_every = max(1, int(round(common["output_step_s"] / common["step_s"])))
    out_dt = n_every * common["step_s"]
    pieces: list[DynamicsResult] = []
    t = 0.0
    state = initial_state
    skipped = 0.0
    steps = 0
    for d_a, d_b in windows:
        t_check = math.ceil(d_a / v / out_dt) * out_dt
        t_resume = math.floor(d_b / v / out_dt) * out_dt
        if t_check <= t + 2.0 * _PROBE_M / v or t_resume <= t_check:
            continue
        probe_rows = _probe_rows(v, out_dt)
        steady = False
        target = t_check
        while target < t_resume:
            part = _run(
                case.name,
                model,
                tables,
                track,
                duration_s=target - t,
                initial_state=state,
                t_start=t,
                **common,
            )
            pieces.append(part)
            steps += part.n_steps
            state = part.final_state
            t = float(part.time_s[-1])
            if not part.converged:
                break
            recent = _tail(pieces, probe_rows + 1)
            if recent is not None and _is_steady(recent, probe_rows, model, tolerance):
                steady = True
                break
            target = t + probe_rows * out_dt
        if not steady:
            if pieces and not pieces[-1].converged:
                break
            continue
        # steady: the track-frame state repeats, so do the outputs
        n_fill = int(round((t_resume - t) / out_dt))
        if n_fill < 1:
            continue
        last = slice(-1, None)
        times = t + out_dt * np.arange(1, n_fill + 1)
        filler = DynamicsResult(
            name=case.name,
            time_s=times,
            distance_m=times * v,
            state=np.repeat(part.state[last], n_fill, axis=0),
            contact=np.repeat(part.contact[last], n_fill, axis=0),
            wheel=np.repeat(part.wheel[last], n_fill, axis=0),
            wheelset_lateral_m=np.repeat(part.wheelset_lateral_m[last], n_fill, axis=0),
            angle_of_attack_rad=np.repeat(part.angle_of_attack_rad[last], n_fill, axis=0),
            wheelset_shift_m=np.repeat(part.wheelset_shift_m[last], n_fill, axis=0),
            share=part.share,
            speed_m_per_s=v,
            friction_coefficient=part.friction_coefficient,
            step_s=part.step_s,
            output_step_s=part.output_step_s,
            n_steps=0,
            method=part.method,
            converged=True,
        )
        pieces.append(filler)
        skipped += (times[-1] - t) * v
        t = float(times[-1])
    # the pieces' times add up with round-off: 15.000000000000002 s of a 15 s case ran a row on
    if duration - t > 1e-9 * out_dt and (not pieces or pieces[-1].converged):
        part = _run(
            case.name,
            model,
            tables,
            track,
            duration_s=duration - t,
            initial_state=state,
            t_start=t,
            **common,
        )
        pieces.append(part)
        steps += part.n_steps
    # join: each integrated piece repeats the previous piece's last row as its first row
    keep = [pieces[0]] + [p if p.n_steps == 0 else _drop_first(p) for p in pieces[1:]]
    first = keep[0]

    def cat(name: str) -> FloatArray:
        return np.concatenate([getattr(p, name) for p in keep], axis=0)

    return DynamicsResult(
        name=case.name,
        time_s=cat("time_s"),
        distance_m=cat("distance_m"),
        state=cat("state"),
        contact=cat("contact"),
        wheel=cat("wheel"),
        wheelset_lateral_m=cat("wheelset_lateral_m"),
        angle_of_attack_rad=cat("angle_of_attack_rad"),
        wheelset_shift_m=cat("wheelset_shift_m"),
        share=first.share,
        speed_m_per_s=v,
        friction_coefficient=first.friction_coefficient,
        step_s=first.step_s,
        output_step_s=first.output_step_s,
        n_steps=steps,
        method=first.method,
        converged=all(p.converged for p in pieces),
        extra={"skipped_m": skipped},
    )


def _drop_first(p: DynamicsResult) -> DynamicsResult:
    return DynamicsResult(
        name=p.name,
        time_s=p.time_s[1:],
        distance_m=p.distance_m[1:],
        state=p.state[1:],
        contact=p.contact[1:],
        wheel=p.wheel[1:],
        wheelset_lateral_m=p.wheelset_lateral_m[1:],
        angle_of_attack_rad=p.angle_of_attack_rad[1:],
        wheelset_shift_m=p.wheelset_shift_m[1:],
        share=p.share,
        speed_m_per_s=p.speed_m_per_s,
        friction_coefficient=p.friction_coefficient,
        step_s=p.step_s,
        output_step_s=p.output_step_s,
        n_steps=p.n_steps,
        method=p.method,
        converged=p.converged,
    )


def simulate_mission(
    model: VehicleModel,
    table: DynamicsContactTable | Sequence[DynamicsContactTable],
    mission: Mission,
    **options: Any,
) -> list[DynamicsResult]:
    """Run every case of a mission.

    Parameters
    ----------
    model : VehicleModel
        The vehicle.
    table : DynamicsContactTable or sequence of DynamicsContactTable
        One table for every wheelset, or one per wheelset (as in :func:`simulate_case`).
    mission : Mission
        The cases; each result carries its case's ``share``.
    **options
        Keyword arguments of :func:`simulate_case` (step, output step, shortcut, ...).

    Returns
    -------
    list of DynamicsResult
        One per case, in the mission's order.

    Raises
    ------
    RuntimeError
        If a run diverges (non-finite state) or a wheelset leaves its contact table
        (:class:`OffTableError`); the message names the case.
    """
    tables = wheelset_tables(model, table)
    return [simulate_case(model, tables, case, **options) for case in mission.cases]


@dataclass(frozen=True, slots=True)
class RigCondition:
    """One steady condition of a roller-rig (or rail) test of a single wheelset.

    Attributes
    ----------
    left_load_n, right_load_n : float
        Imposed vertical loads on the left and right wheel, > 0. [N]
    lateral_force_n : float
        Lateral force applied to the axle, positive to the left. [N]
    yaw_angle_rad : float
        Imposed yaw angle (angle of attack), positive anticlockwise seen from above. [rad]
    speed_m_per_s : float
        Surface speed, ≥ 0 (0: standing, no creep forces; then give ``duration_s``). [m s⁻¹]
    duration_s : float or None
        How long the condition is held; give this or ``distance_m``. [s]
    distance_m : float or None
        Distance rolled under this condition. [m]
    friction_coefficient : float
        μ. [-]
    name : str
        Label.
    """

    left_load_n: float
    right_load_n: float
    lateral_force_n: float = 0.0
    yaw_angle_rad: float = 0.0
    speed_m_per_s: float = 10.0
    duration_s: float | None = None
    distance_m: float | None = None
    friction_coefficient: float = 0.3
    name: str = ""

    def __post_init__(self) -> None:
        _check_positive("RigCondition.left_load_n", self.left_load_n)
        _check_positive("RigCondition.right_load_n", self.right_load_n)
        _check_positive("RigCondition.speed_m_per_s", self.speed_m_per_s, allow_zero=True)
        _check_positive("RigCondition.friction_coefficient", self.friction_coefficient)
        if not math.isfinite(self.lateral_force_n):
            raise ValueError("RigCondition.lateral_force_n must be finite")
        if not (math.isfinite(self.yaw_angle_rad) and abs(self.yaw_angle_rad) < 0.1):
            raise ValueError("RigCondition.yaw_angle_rad must be finite and |yaw| < 0.1 rad")
        if (self.duration_s is None) == (self.distance_m is None):
            raise ValueError("RigCondition: give exactly one of duration_s and distance_m")
        if self.distance_m is not None:
            _check_positive("RigCondition.distance_m", self.distance_m)
            _check_positive("RigCondition.speed_m_per_s (with distance_m)", self.speed_m_per_s)
        else:
            assert self.duration_s is not None
            _check_positive("RigCondition.duration_s", self.duration_s)

    @property
    def duration(self) -> float:
        """Duration of the condition. [s]"""
        if self.duration_s is not None:
            return self.duration_s
        assert self.distance_m is not None
        return self.distance_m / self.speed_m_per_s


def simulate_roller_rig(
    model: VehicleModel,
    table: DynamicsContactTable | Sequence[DynamicsContactTable],
    conditions: Sequence[RigCondition],
    *,
    step_s: float = 1e-3,
    output_step_s: float = 0.01,
    shear_modulus_mpa: float = 80.8e3,
    initial_state: FloatArray | None = None,
    method: str = "rk4",
    adapt_step: bool = False,
) -> list[DynamicsResult]:
    """Run a single wheelset through imposed steady conditions (the paper's §5.1 rig).

    The wheelset rolls on straight, ideal 'rails' (rollers of large radius are treated as
    rails: their longitudinal curvature belongs in the contact table's Hertz constants). In
    each condition the wheel loads are imposed, the yaw is held at the imposed angle and the
    lateral force is applied to the axle; the lateral position and the spin follow from the
    dynamics. Each condition starts from the final state of the previous one.

    Parameters
    ----------
    model : VehicleModel
        A single-wheelset model (:func:`~profcon_core.dynamics.model.single_wheelset_model`).
    table : DynamicsContactTable or sequence of DynamicsContactTable
        Contact table of the wheel/roller pair (or a sequence holding that one table).
    conditions : sequence of RigCondition
        The steady conditions, in order.
    step_s, output_step_s, shear_modulus_mpa, initial_state, method, adapt_step
        As in :func:`simulate_case` (each condition's step is chosen for its speed).

    Returns
    -------
    list of DynamicsResult
        One per condition, with the same outputs as a vehicle run.
    """
    if model.n_wheelsets != 1 or model.n_rigid != 0:
        raise ValueError("model must be a single wheelset (single_wheelset_model)")
    if not conditions:
        raise ValueError("conditions must not be empty")
    tables = wheelset_tables(model, table)
    track = sample_track([TrackSection("tangent", 10.0)], step_m=1.0)
    state = None if initial_state is None else np.asarray(initial_state, dtype=np.float64)
    fixed = np.zeros(model.n_positions, dtype=np.bool_)
    fixed[1] = True  # yaw held
    fixed[2] = True  # no track mass on a rig
    results = []
    total = sum(c.duration for c in conditions)
    steps = [
        _creep_step(
            model,
            tables,
            cond.speed_m_per_s,
            step_s,
            output_step_s,
            shear_modulus_mpa,
            adapt_step,
        )
        if method == "rk4"
        else step_s
        for cond in conditions
    ]
    for index, cond in enumerate(conditions):
        x0 = np.zeros(model.n_states) if state is None else state.copy()
        x0[1] = cond.yaw_angle_rad
        x0[model.n_positions + 1] = 0.0
        result = _run(
            cond.name or f"condition {index + 1}",
            model,
            tables,
            track,
            speed=cond.speed_m_per_s,
            friction=cond.friction_coefficient,
            duration_s=cond.duration,
            step_s=steps[index],
            output_step_s=output_step_s,
            shear_modulus_mpa=shear_modulus_mpa,
            s0=0.0,
            flexibility=None,
            initial_state=x0,
            rig=True,
            lateral_force=np.array([cond.lateral_force_n]),
            imposed_loads=np.array([[cond.left_load_n, cond.right_load_n]]),
            fixed=fixed,
            share=cond.duration / total,
            method=method,
        )
        results.append(result)
        if not result.converged:
            break
        state = result.final_state
    return results


def _warm_up() -> None:
    from profcon_core.dynamics.contact_table import FIELDS
    from profcon_core.dynamics.model import single_wheelset_model

    y = np.linspace(-1.0, 1.0, 3)
    data = np.zeros((3, 2, 1, len(FIELDS)))
    data[..., 1] = 0.05
    data[..., 2] = 460.0
    data[:, 0, 0, 3] = 750.0
    data[:, 1, 0, 3] = -750.0
    data[..., 6] = 0.1
    data[..., 7] = 0.1
    data[..., 8] = 1e5
    data[..., 9:12] = (4.12, 3.67, 1.47)
    table = DynamicsContactTable(y, np.zeros(3), data, 460.0, "warm-up")
    model = single_wheelset_model()
    case = MissionCase("warm-up", (TrackSection("tangent", 1.0),), 10.0)
    simulate_case(model, table, case, step_s=1e-3, output_step_s=0.05)
    simulate_roller_rig(
        model, table, [RigCondition(5e4, 5e4, duration_s=0.1)], step_s=1e-3, output_step_s=0.05
    )
    simulate_case(model, table, case, output_step_s=0.05, method="scipy-RK45")
