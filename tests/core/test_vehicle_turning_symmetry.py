"""The front-to-back symmetry a turned vehicle needs, checked against the equations of motion.

``mission.vehicle_orientation`` turns the vehicle by relabelling its wheels, which is exact only
if the model is unchanged by a half turn about its vertical axis. ``_check_front_back_symmetric``
states what that takes of the bodies and suspension elements (partner bodies, attachment points
(-x, -y, z), preloads and tables along x and y of the opposite sign). Independently of those
rules, a half turn of the vehicle in place maps a state to another (body b to its partner;
lateral displacements and roll angles change sign, yaw angles do not), and a model unchanged by
the turn has equations of motion that commute with it: f(T x) = T f(x). On straight ideal track
at standstill (the creep forces depend on the direction of travel, which the turn keeps; the
suspension, the masses and the normal contact forces of new, symmetric wheels do not) that is
checked on the kernel's right-hand side: a model the check accepts commutes, and each change
it refuses breaks the commutation. So the check's rules are the kernel's conventions.
"""

from __future__ import annotations

import dataclasses
from typing import Any

import numpy as np
import pytest

from profcon_core.dynamics import _dynamics_kernels as kernels
from profcon_core.dynamics import simulate
from profcon_core.dynamics.model import VehicleModel
from profcon_core.lifecycle.mission import WearMission, _check_front_back_symmetric
from profcon_core.track import TrackSection, sample_track
from tests.core.test_lifecycle_vehicle_orientation import small_mission

SPEED_M_PER_S = 0.0


@pytest.fixture(scope="module")
def mission_and_tables() -> tuple[WearMission, Any]:
    mission, state = small_mission()
    return mission, tuple(mission.contact_tables(state.wheels))  # new wheels: symmetric


def _half_turn(model: VehicleModel, x: np.ndarray, partner: list[int]) -> np.ndarray:
    """The state of the turned vehicle: y and phi change sign, psi does not; b -> partner."""
    nw, nr = model.n_wheelsets, model.n_rigid
    nq = model.n_positions
    it = 2 * nw + 3 * nr
    turned = np.empty_like(x)
    for half in (0, nq):  # positions, then rates
        for w in range(nw):
            p = partner[w]
            turned[half + 2 * p] = -x[half + 2 * w]
            turned[half + 2 * p + 1] = x[half + 2 * w + 1]
            turned[half + it + p] = -x[half + it + w]
        for r in range(nr):
            o = 2 * nw + 3 * r
            q = 2 * nw + 3 * (partner[nw + r] - nw)
            turned[half + q] = -x[half + o]
            turned[half + q + 1] = x[half + o + 1]
            turned[half + q + 2] = -x[half + o + 2]
    return turned


def _rhs(model: VehicleModel, tables: Any, x: np.ndarray) -> np.ndarray:
    track = sample_track((TrackSection("tangent", 100.0),), step_m=0.5, lead_m=40.0)
    args = simulate._kernel_args(
        model,
        tuple(tables),
        track,
        speed=SPEED_M_PER_S,
        friction=0.3,
        shear_modulus_mpa=80_000.0,
        s0=50.0,
        flexibility=None,
        rig=False,
        lateral_force=np.zeros(model.n_wheelsets),
        imposed_loads=np.zeros((model.n_wheelsets, 2)),
        fixed=np.zeros(model.n_positions, dtype=np.bool_),
    )
    return np.asarray(kernels.rhs_once(0.0, x, *args))


def _commutes(model: VehicleModel, tables: Any) -> bool:
    rng = np.random.default_rng(7)
    partner = [model.n_wheelsets - 1 - k for k in range(model.n_wheelsets)]
    partner += [5, 4, 6]  # the bogies swap, the car body stays
    nq = model.n_positions
    x = np.zeros(model.n_states)
    x[:nq] = rng.uniform(-1.0, 1.0, nq) * 2e-3  # mm-scale displacements, mrad-scale angles
    x[nq:] = rng.uniform(-1.0, 1.0, nq) * 2e-2
    x[2 * model.n_wheelsets + 3 * model.n_rigid : nq] = 0.0  # no track displacement
    x[nq + 2 * model.n_wheelsets + 3 * model.n_rigid :] = 0.0
    forward = _rhs(model, tables, x)
    turned = _rhs(model, tables, _half_turn(model, x, partner))
    expected = _half_turn(model, forward, partner)
    scale = np.abs(forward).max()
    return bool(np.allclose(turned, expected, rtol=0.0, atol=1e-9 * scale))


def _with(model: VehicleModel, e: int, **changes: float) -> VehicleModel:
    fields = {}
    for name, value in changes.items():
        array = np.array(getattr(model, name), dtype=np.float64)
        array[e] = value
        fields[name] = array
    return dataclasses.replace(model, **fields)


def _first_element(model: VehicleModel, wanted: Any) -> int:
    """The first element k of the model with ``wanted(k)``."""
    return next(k for k in range(len(model.element_i)) if wanted(k))


def _refused_and_not_symmetric(model: VehicleModel, tables: Any, match: str) -> None:
    """The check refuses ``model`` and its equations of motion do not commute with the turn."""
    with pytest.raises(ValueError, match=match):
        _check_front_back_symmetric(model)
    assert not _commutes(model, tables)


def test_the_preset_is_accepted_and_commutes_with_the_half_turn(mission_and_tables: Any) -> None:
    mission, tables = mission_and_tables
    model = mission.vehicle
    assert model.body_names[4:] == ("front bogie", "rear bogie", "car body")
    _check_front_back_symmetric(model)
    assert _commutes(model, tables)


def _partner_of(model: VehicleModel, e: int) -> int:
    # the element of the rear bogie that mirrors element e of the front one (same axis, the
    # attachment points mirrored): the presets list them in the same order per bogie
    flip = np.array([-1.0, -1.0, 1.0])
    for c in range(len(model.element_i)):
        if (
            c != e
            and model.element_axis[c] == model.element_axis[e]
            and np.allclose(model.element_point_i_m[c], flip * model.element_point_i_m[e])
            and np.allclose(model.element_point_j_m[c], flip * model.element_point_j_m[e])
            and model.element_i[c] != model.element_i[e]
        ):
            return c
    raise AssertionError(f"element {e} has no partner")


@pytest.mark.parametrize("axis", [0, 1, 2])
def test_preloads_must_be_mirrored_as_the_check_says(mission_and_tables: Any, axis: int) -> None:
    mission, tables = mission_and_tables
    model = mission.vehicle
    # a secondary element of the front bogie on this axis, and its rear partner
    e = _first_element(
        model,
        lambda k: (
            model.element_i[k] == 4
            and model.element_axis[k] == axis
            and model.element_nonlinear_kind[k] == 0
        ),
    )
    c = _partner_of(model, e)
    preload = 2_000.0  # N
    mirrored_sign = -1.0 if axis in (0, 1) else 1.0
    good = _with(_with(model, e, element_preload_n=preload), c,
                 element_preload_n=mirrored_sign * preload)  # fmt: skip
    bad = _with(_with(model, e, element_preload_n=preload), c,
                element_preload_n=-mirrored_sign * preload)  # fmt: skip
    _check_front_back_symmetric(good)
    assert _commutes(good, tables)
    _refused_and_not_symmetric(bad, tables, f"suspension element {e} ")


def test_a_stiffer_element_at_one_end_is_refused_and_breaks_the_half_turn(
    mission_and_tables: Any,
) -> None:
    mission, tables = mission_and_tables
    model = mission.vehicle
    e = 0  # a primary element of wheelset 1
    stiffer = _with(model, e, element_stiffness=1.5 * float(model.element_stiffness[e]))
    _refused_and_not_symmetric(stiffer, tables, "suspension element 0 .*'wheelset 1'")


def test_each_element_pairs_with_one_partner_only(mission_and_tables: Any) -> None:
    mission, tables = mission_and_tables
    model = mission.vehicle
    # a second copy of a primary element of wheelset 1: the front is stiffer than the rear,
    # though each copy alone has its partner
    doubled = dataclasses.replace(
        model,
        **{
            name: np.concatenate([getattr(model, name), getattr(model, name)[:1]])
            for name in (
                "element_i", "element_j", "element_axis", "element_point_i_m",
                "element_point_j_m", "element_stiffness", "element_damping",
                "element_preload_n", "element_nonlinear_kind", "element_table",
            )
        },
    )  # fmt: skip
    _refused_and_not_symmetric(doubled, tables, "each element at most one")


def test_attachment_points_must_be_mirrored_in_y_too(mission_and_tables: Any) -> None:
    mission, tables = mission_and_tables
    model = mission.vehicle
    # a lateral primary element of the rear bogie moved to the other side: it now sits where
    # its left/right sibling sits, and two front elements would want one rear element
    e = _first_element(model, lambda k: model.element_i[k] == 0 and model.element_axis[k] == 1)
    c = _partner_of(model, e)
    points_i = np.array(model.element_point_i_m)
    points_j = np.array(model.element_point_j_m)
    points_i[c, 1] *= -1.0
    points_j[c, 1] *= -1.0
    moved = dataclasses.replace(model, element_point_i_m=points_i, element_point_j_m=points_j)
    _refused_and_not_symmetric(moved, tables, "mirrored")


def test_a_lateral_table_must_be_the_odd_mirror_of_its_partner(mission_and_tables: Any) -> None:
    mission, tables = mission_and_tables
    model = mission.vehicle
    # the lateral bump stop of the front bogie (a table of deflection): made one-sided
    e = _first_element(
        model, lambda k: model.element_axis[k] == 1 and model.element_nonlinear_kind[k] == 1
    )
    c = _partner_of(model, e)
    assert model.element_nonlinear_kind[c] == 1
    x = np.array([-0.05, -0.002, 0.001, 0.05])  # [m]
    f = np.array([-3e4, 0.0, 0.0, 4e4])  # [N]; clearances and rates differ each way: not odd
    n = model.table_x.shape[1]
    assert n >= len(x)

    def with_tables(
        table_e: tuple[np.ndarray, np.ndarray], table_c: tuple[np.ndarray, np.ndarray]
    ) -> VehicleModel:
        tx = np.zeros((model.table_x.shape[0] + 2, n))
        tf = np.zeros_like(tx)
        tn = np.zeros(tx.shape[0], dtype=model.table_n.dtype)
        tx[:-2], tf[:-2], tn[:-2] = model.table_x, model.table_f, model.table_n
        for row, (xs, fs) in ((-2, table_e), (-1, table_c)):
            tx[row, : len(xs)] = xs
            tx[row, len(xs) :] = xs[-1]
            tf[row, : len(xs)] = fs
            tf[row, len(xs) :] = fs[-1]
            tn[row] = len(xs)
        tables_of = np.array(model.element_table)
        tables_of[e], tables_of[c] = tx.shape[0] - 2, tx.shape[0] - 1
        return dataclasses.replace(
            model, table_x=tx, table_f=tf, table_n=tn, element_table=tables_of
        )

    odd_mirror = (-x[::-1], -f[::-1])
    good = with_tables((x, f), odd_mirror)
    bad = with_tables((x, f), (x, f))
    _check_front_back_symmetric(good)
    assert _commutes(good, tables)
    _refused_and_not_symmetric(bad, tables, f"suspension element {e} ")
