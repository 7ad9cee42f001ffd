"""The two hands of a curve on mirrored track (``mission.direction_pairs``).

One iteration's mission is a sample of random track that the loop counts n times. With
``"mirrored"`` the right-hand curve runs on the mirror image of the left-hand curve's
irregularities and rail geometry, so the sample is symmetric left to right: on a vehicle that
is symmetric left to right, with the same profile on every wheel, the left wheel of each
wheelset must then wear as the right one does (the mirror image of a solution of the equations
of motion is the solution for the mirror-image track). With ``"independent"`` the two hands
meet different track and the wheels of a wheelset wear apart.
"""

from __future__ import annotations

import copy
import dataclasses
from typing import Any

import numpy as np
import pytest
from pydantic import ValidationError

from app.spec import parse_spec
from profcon_core.lifecycle import LifecycleState, runner
from profcon_core.lifecycle.mission import WearMission
from profcon_core.track import RailGeometry
from tests.core.test_lifecycle_runner import SMALL


def _setting(pairs: str) -> tuple[WearMission, LifecycleState]:
    document = copy.deepcopy(SMALL)
    document["mission"].update(irregularities="low", direction_pairs=pairs)
    spec = parse_spec(document).model_dump(mode="json")
    mission = runner.simulation(spec).mission
    assert isinstance(mission, WearMission)
    return mission, LifecycleState.from_dict(runner.initial_state(spec)["loop"])


@pytest.fixture(scope="module")
def mirrored() -> tuple[WearMission, LifecycleState]:
    return _setting("mirrored")


def test_the_spec_chooses_the_pairing() -> None:
    assert _setting("mirrored")[0].direction_pairs == "mirrored"
    # SPEC version 1's default, left out of the dumped document so earlier SPECs compare as
    # before; version 2's, written out (left out, it would read back as version 1's)
    for version, pairs in ((1, "independent"), (2, "mirrored")):
        document = {**copy.deepcopy(SMALL), "spec_version": version}
        spec = parse_spec(document).model_dump(mode="json")
        assert spec["mission"].get("direction_pairs") == (None if version == 1 else pairs)
        assert runner.simulation(spec).mission.direction_pairs == pairs  # type: ignore[union-attr]


def test_partners_share_the_seed_mirrored_and_the_drawn_geometry(mirrored: Any) -> None:
    mission, _ = mirrored
    geometries = (RailGeometry(1435.0, 0.025), RailGeometry(1435.0, 1.0 / 30.0))
    spread = dataclasses.replace(mission, rail_geometries=geometries)
    assert spread.partners() == (None, 0)
    parted = 0
    for seed in range(40):
        left, right = spread.mission_for_seed(seed).cases
        assert left.irregularities is not None and right.irregularities is not None
        assert (left.irregularities.seed, left.irregularities.mirrored) == (seed, False)
        assert (right.irregularities.seed, right.irregularities.mirrored) == (seed, True)
        assert left.rail_geometry is right.rail_geometry
        independent = dataclasses.replace(spread, direction_pairs="independent")
        left, right = independent.mission_for_seed(seed).cases
        assert right.irregularities is not None and right.irregularities.seed == seed + 1
        assert not right.irregularities.mirrored
        parted += left.rail_geometry is not right.rail_geometry
    # independent draws of two equal shares part about half the time (40 seeds)
    assert 5 <= parted <= 35


def test_mirrored_pairs_wear_the_two_wheels_of_a_wheelset_alike(mirrored: Any) -> None:
    mission, state = mirrored
    independent = dataclasses.replace(mission, direction_pairs="independent")
    for model, symmetric in ((mission, True), (independent, False)):
        wear = model.run_mission(state)
        for ws in range(1, model.vehicle.n_wheelsets + 1):
            left, right = wear.wheels[f"ws{ws}-left"], wear.wheels[f"ws{ws}-right"]
            scale = float(np.max(left.depth_mm))
            assert scale > 0.0
            apart = float(np.max(np.abs(left.depth_mm - right.depth_mm)))
            if symmetric:
                # round-off only: the kernels sum the two sides in other orders (measured
                # 1e-9 of the deepest wear)
                assert apart <= 1e-7 * scale, (ws, apart, scale)
                np.testing.assert_allclose(left.mass_g, right.mass_g, rtol=1e-7)
            else:
                # measured 2 % of the deepest wear on the leading wheelsets, 100 % trailing
                assert apart >= 1e-3 * scale, (ws, apart, scale)


def test_a_rig_refuses_the_pairing() -> None:
    from tests.core.test_lifecycle_rig import RIG_SPEC

    document = copy.deepcopy(RIG_SPEC)
    document["mission"]["direction_pairs"] = "mirrored"
    with pytest.raises(ValidationError, match="direction_pairs applies to a track"):
        parse_spec(document)
