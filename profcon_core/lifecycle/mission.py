"""The physical mission model of the life-cycle loop (Braghin et al. 2006, §4, Fig. 8).

:class:`WearMission` implements :class:`profcon_core.lifecycle.MissionModel`: from the current
wheel profiles it builds one rigid contact table per wheelset (:mod:`profcon_core.geometry`),
runs the vehicle over every case of the mission (:mod:`profcon_core.dynamics`), solves FASTSIM
on every active contact of every output step (:func:`profcon_core.contact.fastsim_batch`), turns
each cell's wear index Tγ/A into removed material with the wear law and lays the depth along
each wheel's profile (:func:`profcon_core.wear.depth.accumulate_profile_wear`).

A mission is a weighted set of cases (the paper's Table 3: each curve with its share of
occurrence). One run of the mission stands for ``Σ shareᵢ · lengthᵢ`` of line, and its wear is
``Σ shareᵢ · wearᵢ``: the line is taken to be made of the cases in proportion to their shares
(add a tangent case with its share if the line's straight track should count).

The rails of a line are not all laid at one gauge and inclination. ``rail_geometries`` gives
the line's spread (:class:`profcon_core.track.RailGeometry`, each with its share): with
``rail_geometry_sampling="all"`` every case runs on every geometry, its share split in
proportion (one dynamics run per case and geometry); with ``"draw"`` each case of each
iteration runs on one geometry drawn from the spread with the iteration's seed, so the wheels
meet the spread over the iterations at the cost of one run per case (as they meet a new stretch
of irregular track each iteration). Contact tables are built per wheelset and geometry.

One iteration's mission is a sample of a few kilometres of random track that the loop counts n
times (hundreds of kilometres): whatever the sample holds more of on one side than the other,
the loop multiplies by n. A mission run both ways holds each curve twice, once per hand; with
``direction_pairs="mirrored"`` the second runs on the mirror image of the first's
irregularities and on the same drawn rail geometry (:func:`profcon_core.track.mirror_partners`
finds the pairs), so the sample is symmetric left to right and its error no longer drives the
two wheels of a wheelset apart (they still part, from the update's own sensitivity to small
differences of the profiles: docs/lifecycle.md). ``"independent"`` (default, so far) seeds
and draws every case on its own. ``track_samples=k`` runs every case on k independent
stretches of random track per iteration (their own seeds and draws, each at a k-th of the
case's share): the update then takes their mean wear, whose sampling error has a k-th of the
variance, at k times the dynamics. It is the lever on that error that does not change the
update threshold (docs/lifecycle.md).

A vehicle that is not turned at the end of the line (a push-pull trainset, a multiple unit)
runs half its trips with the other end leading: its first wheelset leads one way and trails
the other, on the other side of the direction of travel. ``vehicle_orientation`` says how the
mission meets that: ``"forward"`` (wheelset 1 always leads), ``"both"`` (every case also runs
with the vehicle turned, each at half its share) or ``"alternate"`` (the vehicle is turned
every other iteration, as a shuttle turns at each terminus, at the cost of one run per case).
Turned, the vehicle is the same model with its wheels relabelled: physical wheelset k of N
runs as wheelset N + 1 − k, its left wheel on the right, which is exact for a vehicle that is
symmetric front to back (checked on the bodies and the suspension elements:
:func:`_check_front_back_symmetric`).
"""

from __future__ import annotations

import dataclasses
from collections.abc import Sequence
from concurrent.futures import ThreadPoolExecutor
from dataclasses import dataclass, field
from typing import Any, Literal

import numpy as np

from profcon_core import config
from profcon_core.dynamics import DynamicsContactTable, OffTableError, VehicleModel, from_geometry
from profcon_core.dynamics.simulate import DynamicsResult, simulate_case
from profcon_core.lifecycle.deposit import (
    SIDES,
    MissionSettings,
    RunWear,
    _grid,
    _ProfileGrid,
    run_wear,
    sum_wear,
    wheel_name,
)
from profcon_core.lifecycle.loop import LifecycleDivergence, MissionWear
from profcon_core.lifecycle.state import FloatArray, LifecycleState, WheelState
from profcon_core.track import IrregularitySpec, Mission, MissionCase, RailGeometry, mirror_partners

TRACK_SAMPLE_STREAM = 0x73616D70
"""Second word of the seed of an iteration's further track samples (``track_samples`` > 1)."""
RAIL_GEOMETRY_STREAM = 0x7261696C
"""Second word of the seed of the rail-geometry draws, so they never share a stream with the
irregularities' draws (which are seeded by the iteration's seed plus the case index)."""


TableArg = DynamicsContactTable | list[DynamicsContactTable]
"""One contact table for every wheelset, or one per wheelset (:func:`simulate_case`)."""


@dataclass(frozen=True, kw_only=True)
class WearMission(MissionSettings):
    """Runs the mission on the current profiles and returns each wheel's wear.

    Keyword-only. The contact, wear and numerics settings (``rail``, geometry, wear law,
    elastic constants, steps, FASTSIM options, table step) are those of
    :class:`~profcon_core.lifecycle.deposit.MissionSettings`.

    Attributes
    ----------
    vehicle : VehicleModel
        The multibody model (:func:`profcon_core.dynamics.build_vehicle_model`).
    mission : Mission
        Weighted cases (track, speed, friction, irregularities).
    dynamics_options : dict
        Further keyword arguments of :func:`profcon_core.dynamics.simulate_case`.
    threads : int
        Cases run at once (threads); an execution setting that never changes the result.
    rail_geometries : tuple of RailGeometry
        The line's spread of gauge and rail inclination (empty: every case on the nominal
        ``gauge_mm`` and ``rail_inclination``, which also stay the geometry the conicity is
        measured on). A case that names its own ``rail_geometry`` keeps it.
    rail_geometry_sampling : {"draw", "all"}
        How the cases meet the spread (module docstring).
    vehicle_orientation : {"forward", "both", "alternate"}
        Which end of the vehicle leads (module docstring).
    direction_pairs : {"mirrored", "independent"}
        How the two directions of a curve meet the random track in one iteration (module
        docstring): ``"mirrored"`` runs the second on the mirror image of the first's
        irregularities and on the same drawn rail geometry; ``"independent"`` gives every case
        its own seed and draw.
    track_samples : int
        Stretches of random track (irregularities, rail-geometry draws) each case runs per
        iteration, each at a k-th of its share, >= 1 (module docstring).
    """

    vehicle: VehicleModel
    mission: Mission
    dynamics_options: dict[str, Any] = field(default_factory=dict)
    threads: int = 1
    rail_geometries: tuple[RailGeometry, ...] = ()
    rail_geometry_sampling: Literal["draw", "all"] = "draw"
    vehicle_orientation: Literal["forward", "both", "alternate"] = "forward"
    direction_pairs: Literal["mirrored", "independent"] = "independent"
    track_samples: int = 1

    def __post_init__(self) -> None:
        count = self.track_samples
        if isinstance(count, bool) or not isinstance(count, int) or count < 1:
            raise ValueError(f"track_samples must be an integer >= 1, got {self.track_samples!r}")
        if self.direction_pairs not in ("mirrored", "independent"):
            raise ValueError(
                f"direction_pairs must be 'mirrored' or 'independent', got {self.direction_pairs!r}"
            )
        if self.rail_geometry_sampling not in ("draw", "all"):
            raise ValueError(
                "rail_geometry_sampling must be 'draw' or 'all', got "
                f"{self.rail_geometry_sampling!r}"
            )
        if self.vehicle_orientation not in ("forward", "both", "alternate"):
            raise ValueError(
                "vehicle_orientation must be 'forward', 'both' or 'alternate', got "
                f"{self.vehicle_orientation!r}"
            )
        if self.vehicle_orientation != "forward":
            _check_front_back_symmetric(self.vehicle)

    def orientations(self, iteration: int) -> tuple[tuple[bool, float], ...]:
        """Return ``(turned, weight)`` for each orientation the vehicle runs the mission in.

        ``iteration`` is the number of iterations already taken (the state's): with
        ``"alternate"`` the first iteration runs forward, the second turned, and so on.
        """
        if self.vehicle_orientation == "both":
            return ((False, 0.5), (True, 0.5))
        if self.vehicle_orientation == "alternate":
            return ((iteration % 2 == 1, 1.0),)
        return ((False, 1.0),)

    def travel_name(self, name: str, turned: bool) -> str:
        """Name in the direction of travel of the physical wheel ``name`` (itself if forward)."""
        if not turned:
            return name
        wheelset, side = name.removeprefix("ws").split("-")
        return wheel_name(
            self.vehicle.n_wheelsets - int(wheelset),
            1 - SIDES.index(side),
        )

    @property
    def length_km(self) -> float:
        """Line length one run of the mission stands for: Σ shareᵢ · lengthᵢ. [km]"""
        return float(sum(case.share * case.length_m for case in self.mission.cases)) / 1000.0

    def mission_for_seed(self, seed: int) -> Mission:
        """Return the mission as iteration ``seed`` runs it: irregularities and rail geometries.

        Each iteration of the loop passes its own seed, so the wheels meet a new stretch of
        irregular track (and, with ``rail_geometry_sampling="draw"``, new rail geometries) each
        time, while a resumed run repeats exactly.
        """
        cases = self.mission.cases
        partners = self.partners()
        if any(case.irregularities is not None for case in cases):
            cases = tuple(
                case
                if case.irregularities is None
                else dataclasses.replace(
                    case, irregularities=self._irregularities(cases, i, partners[i], seed)
                )
                for i, case in enumerate(cases)
            )
        cases = self._with_rail_geometries(cases, seed, partners)
        if cases is self.mission.cases:
            return self.mission
        return dataclasses.replace(self.mission, cases=cases)

    def sample_seeds(self, seed: int) -> tuple[int, ...]:
        """Seeds of the ``track_samples`` stretches of track iteration ``seed`` runs.

        The first is ``seed`` itself, so one sample is the mission of :meth:`mission_for_seed`;
        the others come from their own stream of ``seed``.
        """
        further = np.random.SeedSequence([seed, TRACK_SAMPLE_STREAM]).generate_state(
            self.track_samples - 1, dtype=np.uint32
        )
        return (seed, *(int(s) for s in further))

    def partners(self) -> tuple[int | None, ...]:
        """Index of each case's mirror partner run before it (``None``: its own draws)."""
        if self.direction_pairs == "independent":
            return (None,) * len(self.mission.cases)
        return mirror_partners(self.mission.cases)

    @staticmethod
    def _irregularities(
        cases: tuple[MissionCase, ...], i: int, partner: int | None, seed: int
    ) -> IrregularitySpec:
        own = cases[i].irregularities
        assert own is not None
        if partner is None:
            return dataclasses.replace(own, seed=seed + i, mirrored=False)
        # the partner's stretch of track seen from the other side: one iteration's mission is
        # then symmetric left to right, so its sampling error, which the loop multiplies by n,
        # does not push the two wheels of a wheelset apart (docs/lifecycle.md)
        return dataclasses.replace(own, seed=seed + partner, mirrored=True)

    def _with_rail_geometries(
        self, cases: tuple[MissionCase, ...], seed: int, partners: tuple[int | None, ...]
    ) -> tuple[MissionCase, ...]:
        geometries = self.rail_geometries
        if not geometries:
            return cases
        weights = np.array([g.share for g in geometries], dtype=np.float64)
        weights /= weights.sum()
        if self.rail_geometry_sampling == "all":
            expanded: list[MissionCase] = []
            for case in cases:
                if case.rail_geometry is not None:
                    expanded.append(case)
                    continue
                for k, (geometry, weight) in enumerate(zip(geometries, weights, strict=True)):
                    expanded.append(
                        dataclasses.replace(
                            case,
                            name=f"{case.name}@{k}",
                            share=case.share * float(weight),
                            rail_geometry=geometry,
                        )
                    )
            return tuple(expanded)
        rng = np.random.default_rng(np.random.SeedSequence([seed, RAIL_GEOMETRY_STREAM]))
        drawn = rng.choice(len(geometries), size=len(cases), p=weights)
        for i, partner in enumerate(partners):
            if partner is not None:
                drawn[i] = drawn[partner]
        return tuple(
            case
            if case.rail_geometry is not None
            else dataclasses.replace(case, rail_geometry=geometries[int(k)])
            for case, k in zip(cases, drawn, strict=True)
        )

    def wheel_names(self) -> list[str]:
        """Names of every wheel of the vehicle, wheelset by wheelset, left then right."""
        return [wheel_name(w, s) for w in range(self.vehicle.n_wheelsets) for s in (0, 1)]

    def contact_tables(
        self, wheels: Sequence[WheelState], rail_geometry: RailGeometry | None = None
    ) -> list[DynamicsContactTable]:
        """One dynamics contact table per wheelset, from the wheels' current profiles.

        On the track of ``rail_geometry`` (``None``: the nominal gauge and inclination).
        Wheelsets whose left and right profiles and static wheel load are identical share one
        table (computed once).
        """
        by_name = {wheel.name: wheel for wheel in wheels}
        built: dict[tuple[bytes, bytes, float], DynamicsContactTable] = {}
        tables = []
        for w in range(self.vehicle.n_wheelsets):
            left, right = by_name[wheel_name(w, 0)], by_name[wheel_name(w, 1)]
            load = float(self.vehicle.static_wheel_load_n[w])
            key = (left.points_mm.tobytes(), right.points_mm.tobytes(), load)
            if key not in built:
                built[key] = from_geometry(
                    self.geometry_table(left, right, rail_geometry),
                    youngs_modulus_mpa=self.youngs_modulus_mpa,
                    poisson_ratio=self.poisson_ratio,
                    # merged near-conforming patches are sized at this wheelset's own load
                    reference_wheel_load_n=load,
                )
            tables.append(built[key])
        return tables

    def run_mission(self, state: LifecycleState) -> MissionWear:
        """Return the wear of one run of the mission on the wheels of ``state``.

        With ``threads`` > 1 the cases (dynamics, then FASTSIM and wear) run in that many
        threads; the kernels release the GIL. The cases' wear is summed in the mission's order
        either way, so the result is bit-for-bit the same for any number of threads.
        """
        threads = self.threads
        names = self.wheel_names()
        missing = [name for name in names if name not in {w.name for w in state.wheels}]
        if missing:
            raise ValueError(f"the state has no wheels {missing}")
        if threads < 1:
            raise ValueError(f"threads must be >= 1, got {threads}")
        samples = [self.mission_for_seed(seed).cases for seed in self.sample_seeds(state.rng_seed)]
        runs: list[tuple[MissionCase, bool]] = []
        for turned, weight in self.orientations(state.iteration):
            weight /= len(samples)
            runs += [
                (
                    case if weight == 1.0 else dataclasses.replace(case, share=case.share * weight),
                    turned,
                )
                for cases in samples
                for case in cases
            ]
        # the wheels as each orientation meets them: turned, physical wheel k runs as N + 1 - k
        seen = {
            turned: tuple(
                WheelState(self.travel_name(w.name, turned), w.points_mm, w.cumulative_depth_mm)
                for w in state.wheels
            )
            for turned in {turned for _, turned in runs}
        }
        # one table set per orientation and rail geometry the cases use, in the cases' order
        tables: dict[tuple[bool, tuple[float, float]], TableArg] = {}
        for case, turned in runs:
            key = (turned, self.laid_at(case.rail_geometry))
            if key not in tables:
                per_wheelset = self.contact_tables(seen[turned], case.rail_geometry)
                shared = all(t is per_wheelset[0] for t in per_wheelset)
                # one table for all wheelsets: the common case of new wheels
                tables[key] = per_wheelset[0] if shared else per_wheelset
        grids = {turned: {w.name: _grid(w) for w in wheels} for turned, wheels in seen.items()}

        def case_wear(run: tuple[MissionCase, bool]) -> RunWear:
            case, turned = run
            wear = self._case_wear(
                case, tables[(turned, self.laid_at(case.rail_geometry))], grids[turned]
            )
            if not turned:
                return wear
            # back to the physical wheels (relabelling is its own inverse)
            return {self.travel_name(name, True): value for name, value in wear.items()}

        if threads == 1 or len(runs) == 1:
            per_case = [case_wear(run) for run in runs]
        else:
            with ThreadPoolExecutor(max_workers=min(threads, len(runs))) as pool:
                per_case = list(pool.map(case_wear, runs))
        return sum_wear(per_case, state, names, length_km=self.length_km, law=self.wear_law)

    def _case_wear(
        self,
        case: MissionCase,
        table: TableArg,
        grids: dict[str, _ProfileGrid],
    ) -> RunWear:
        """Share-weighted wear depth [mm] and mass per regime [µg] of each wheel in one case."""
        try:
            run = simulate_case(
                self.vehicle,
                table,
                case,
                step_s=self.step_s,
                output_step_s=self.output_step_s,
                shear_modulus_mpa=self.shear_modulus_mpa,
                # worn, conforming profiles stiffen the creep damping as the life goes on: a
                # case beyond the step's stability limit runs at a shorter step, not at all
                **{"adapt_step": True, **self.dynamics_options},
            )
        except OffTableError as error:
            raise LifecycleDivergence(str(error)) from error
        except RuntimeError as error:
            raise LifecycleDivergence(f"the dynamics diverged: {error}") from error
        except ValueError as error:  # e.g. a step too large for the creep damping at low speed
            raise LifecycleDivergence(
                f"case {case.name!r} cannot be run with these numerics ({error}); lower "
                "numerics.step_s"
            ) from error
        return run_wear(
            weighted_to_case(run, case),
            grids,
            n_wheelsets=self.vehicle.n_wheelsets,
            local=self.local,
            shear_modulus_mpa=self.shear_modulus_mpa,
            poisson_ratio=self.poisson_ratio,
            wear_law=self.wear_law,
            density_kg_per_m3=self.density_kg_per_m3,
        )


def weighted_to_case(run: DynamicsResult, case: MissionCase) -> DynamicsResult:
    """Return ``run`` with its output rows weighted to integrate its wear over the case.

    The rows sample the run at times 0 … T, one output step apart, T the case's duration
    rounded up to whole output steps: N + 1 rows over N steps. Each row stood for one output
    step of rolling (the rectangle rule, right for a window of rows, as the rig's steady
    part), which counted the rows at both ends in full: one output step more than the case
    (its rows rolled 0.14 % more than the line on the Direttissima's cases, 0.27 % on
    quick.json's). Here the rows take the trapezoidal rule's weights, half at each end, scaled
    so that they roll the case's length: ``case.length_m / N`` each, half that at the ends
    (:attr:`~profcon_core.dynamics.simulate.DynamicsResult.row_distance_m`). [m]
    """
    rows = run.contact.shape[0]
    if rows < 2:
        weights = np.full(rows, case.length_m)
    else:
        weights = np.full(rows, case.length_m / (rows - 1))
        weights[[0, -1]] *= 0.5
    return dataclasses.replace(run, row_distance_m=weights)


def _check_front_back_symmetric(vehicle: VehicleModel) -> None:
    """Refuse to turn a vehicle that is not symmetric front to back.

    Turning relabels the wheels of the same model, which is the turned vehicle only if the
    model is unchanged by a half turn about the vertical axis (x -> -x, y -> -y). Under it a
    lateral displacement and a roll angle change sign and a yaw angle does not, so:

    - wheelset k of N is wheelset N + 1 - k (positions mirrored, equal loads and inertias);
    - every other body has a partner at the mirrored position with the same inertias;
    - every suspension element has a partner between the partner bodies, in the same order,
      on the same axis, with attachment points (-x, -y, z) and the same stiffness and damping.
      Along x and y the relative displacement changes sign, so the partner's preload is the
      negative and its non-linear table the odd mirror, f'(u) = -f(-u); along z they are equal.

    Raises
    ------
    ValueError
        Naming the first body or element without a partner.
    """
    n = vehicle.n_wheelsets
    position = np.asarray(vehicle.longitudinal_position_m, dtype=np.float64)
    load = np.asarray(vehicle.static_wheel_load_n[:n], dtype=np.float64)
    if not (
        np.allclose(
            position[:n], -position[:n][::-1], rtol=0.0, atol=config.MODEL_POSITION_TOLERANCE_M
        )
        and np.allclose(load, load[::-1], rtol=config.MODEL_VALUE_RTOL, atol=0.0)
    ):
        raise ValueError(
            "vehicle_orientation 'both' or 'alternate' needs a vehicle symmetric front to back "
            f"(wheelsets at {position[:n].tolist()} m with static wheel loads {load.tolist()} N)"
        )
    partner = _turned_bodies(vehicle)
    _check_turned_elements(vehicle, partner)


def _body_inertias(vehicle: VehicleModel, b: int) -> tuple[float, ...]:
    return (
        float(vehicle.mass_kg[b]),
        float(vehicle.roll_inertia_kg_m2[b]),
        float(vehicle.yaw_inertia_kg_m2[b]),
        float(vehicle.spin_inertia_kg_m2[b]),
    )


def _turned_bodies(vehicle: VehicleModel) -> list[int]:
    """Index of each body's partner in the turned vehicle (wheelset k <-> N + 1 - k)."""
    n = vehicle.n_wheelsets
    position = np.asarray(vehicle.longitudinal_position_m, dtype=np.float64)
    names = vehicle.body_names
    partner = [n - 1 - k for k in range(n)]
    for b in range(n, n + vehicle.n_rigid):
        matches = [
            c
            for c in range(n, n + vehicle.n_rigid)
            if abs(position[c] + position[b]) <= config.MODEL_POSITION_TOLERANCE_M
            and np.allclose(
                _body_inertias(vehicle, c),
                _body_inertias(vehicle, b),
                rtol=config.MODEL_VALUE_RTOL,
                atol=0.0,
            )
        ]
        if not matches:
            raise ValueError(
                "vehicle_orientation 'both' or 'alternate' needs a vehicle symmetric front to "
                f"back: body {names[b]!r} at {position[b]:g} m has no partner of the same "
                f"inertias at {-position[b]:g} m"
            )
        if len(matches) > 1:
            raise ValueError(
                "vehicle_orientation 'both' or 'alternate' cannot pair the bodies of this "
                f"vehicle: {', '.join(repr(names[c]) for c in matches)} are all at "
                f"{-position[b]:g} m with the inertias of {names[b]!r} (bodies of a turned "
                "vehicle are paired by position and inertias)"
            )
        partner.append(matches[0])
    for k in range(n):
        if not np.allclose(
            _body_inertias(vehicle, k),
            _body_inertias(vehicle, partner[k]),
            rtol=config.MODEL_VALUE_RTOL,
            atol=0.0,
        ):
            raise ValueError(
                "vehicle_orientation 'both' or 'alternate' needs a vehicle symmetric front to "
                f"back: {names[k]!r} and {names[partner[k]]!r} differ in mass or inertia"
            )
    return partner


def _mirrored_table(vehicle: VehicleModel, t: int, odd: bool) -> tuple[FloatArray, FloatArray]:
    m = int(vehicle.table_n[t])
    x = np.asarray(vehicle.table_x[t, :m], dtype=np.float64)
    f = np.asarray(vehicle.table_f[t, :m], dtype=np.float64)
    return (-x[::-1], -f[::-1]) if odd else (x, f)


def _is_turned_partner(vehicle: VehicleModel, e: int, c: int, partner: list[int]) -> bool:
    """Whether element ``c`` is element ``e`` of the vehicle turned by a half turn."""
    i, j, axis = int(vehicle.element_i[e]), int(vehicle.element_j[e]), int(vehicle.element_axis[e])
    odd = axis in (0, 1)  # along x and y the relative displacement changes sign
    kind = int(vehicle.element_nonlinear_kind[e])
    flip = np.array([-1.0, -1.0, 1.0])
    tol_m, rtol = config.MODEL_POSITION_TOLERANCE_M, config.MODEL_VALUE_RTOL
    if not (
        int(vehicle.element_i[c]) == partner[i]
        and int(vehicle.element_j[c]) == (partner[j] if j >= 0 else j)
        and int(vehicle.element_axis[c]) == axis
        and int(vehicle.element_nonlinear_kind[c]) == kind
        and np.allclose(
            vehicle.element_point_i_m[c], flip * vehicle.element_point_i_m[e], rtol=0.0, atol=tol_m
        )
        and np.allclose(
            vehicle.element_point_j_m[c], flip * vehicle.element_point_j_m[e], rtol=0.0, atol=tol_m
        )
        and np.isclose(vehicle.element_stiffness[c], vehicle.element_stiffness[e], rtol=rtol)
        and np.isclose(vehicle.element_damping[c], vehicle.element_damping[e], rtol=rtol)
        and np.isclose(
            vehicle.element_preload_n[c],
            (-1.0 if odd else 1.0) * vehicle.element_preload_n[e],
            rtol=rtol,
            atol=rtol * max(1.0, abs(float(vehicle.element_preload_n[e]))),
        )
    ):
        return False
    if kind == 0:
        return True
    x_e, f_e = _mirrored_table(vehicle, int(vehicle.element_table[e]), odd)
    x_c, f_c = _mirrored_table(vehicle, int(vehicle.element_table[c]), False)
    scale = max(1.0, float(np.abs(f_e).max(initial=0.0)))
    return x_e.shape == x_c.shape and bool(
        np.allclose(x_c, x_e, rtol=rtol, atol=tol_m)
        and np.allclose(f_c, f_e, rtol=rtol, atol=rtol * scale)
    )


def _check_turned_elements(vehicle: VehicleModel, partner: list[int]) -> None:
    """Pair every element with its turned partner, one to one (see _check_front_back_symmetric).

    One to one: two equal elements at one end need two at the other (an element may be its own
    partner, e.g. one on the vehicle's centre lines).
    """
    names = vehicle.body_names
    count = len(vehicle.element_i)
    taken = np.zeros(count, dtype=bool)
    for e in range(count):
        match = next(
            (
                c
                for c in range(count)
                if not taken[c] and _is_turned_partner(vehicle, e, c, partner)
            ),
            None,
        )
        if match is not None:
            taken[match] = True
            continue
        i, j, axis = (
            int(vehicle.element_i[e]),
            int(vehicle.element_j[e]),
            int(vehicle.element_axis[e]),
        )
        other = names[j] if j >= 0 else "the ground"
        want_other = names[partner[j]] if j >= 0 else "the ground"
        raise ValueError(
            "vehicle_orientation 'both' or 'alternate' needs a vehicle symmetric front to "
            f"back: suspension element {e} ({names[i]!r} to {other!r}, axis {'xyz'[axis]}) has "
            f"no partner between {names[partner[i]]!r} and {want_other!r} with its attachment "
            "points mirrored (-x, -y, z) and the same characteristics (each element at most one)"
        )
