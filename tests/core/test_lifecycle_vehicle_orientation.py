"""A vehicle that runs with either end leading (``mission.vehicle_orientation``).

Identities, not values: turned, the vehicle is the same model with its wheels relabelled
(physical wheelset k of N runs as wheelset N + 1 - k, its left wheel on the right), so a turned
run must wear each physical wheel exactly as the forward run wears the wheel in its travel
position when the profiles are placed there; 'both' is the half-and-half sum and 'alternate'
turns the vehicle every other iteration.
"""

from __future__ import annotations

import copy
import dataclasses
import json
from pathlib import Path
from typing import Any

import numpy as np
import pytest
from pydantic import ValidationError

from app.spec import parse_spec
from profcon_core.lifecycle import LifecycleState, WheelState, runner
from profcon_core.lifecycle.loop import MissionWear
from profcon_core.lifecycle.mission import WearMission
from profcon_core.lifecycle.update import SmoothingUpdater
from tests.core.test_lifecycle_runner import SMALL


def small_mission() -> tuple[WearMission, LifecycleState]:
    """The small test mission and its state with new wheels."""
    spec = parse_spec(copy.deepcopy(SMALL)).model_dump(mode="json")
    mission = runner.simulation(spec).mission
    assert isinstance(mission, WearMission)
    return mission, LifecycleState.from_dict(runner.initial_state(spec)["loop"])


@pytest.fixture(scope="module")
def setting() -> tuple[WearMission, LifecycleState]:
    """The small mission and a state whose wheels all differ (so a mix-up shows)."""
    mission, state = small_mission()
    wheels = []
    for k, wheel in enumerate(state.wheels):
        y = wheel.points_mm[:, 0]
        bump = 0.02 * (k + 1) * np.exp(-(((y - 2.0 * k) / 4.0) ** 2))  # tread wear, its own
        points, removed = SmoothingUpdater()(wheel.points_mm, bump)
        wheels.append(WheelState(wheel.name, points, removed))
    return mission, dataclasses.replace(state, wheels=tuple(wheels))


def _depths(wear: MissionWear) -> dict[str, np.ndarray]:
    return {name: np.asarray(w.depth_mm) for name, w in wear.wheels.items()}


def test_travel_names_turn_the_vehicle(setting: Any) -> None:
    mission, _ = setting
    assert mission.travel_name("ws1-left", True) == "ws4-right"
    assert mission.travel_name("ws3-right", True) == "ws2-left"
    assert mission.travel_name("ws2-left", False) == "ws2-left"
    for name in mission.wheel_names():  # turning twice is no turn
        assert mission.travel_name(mission.travel_name(name, True), True) == name


def test_a_turned_run_is_the_forward_run_on_the_relabelled_wheels(setting: Any) -> None:
    mission, state = setting
    alternate = dataclasses.replace(mission, vehicle_orientation="alternate")
    # the second iteration runs turned
    turned = _depths(alternate.run_mission(dataclasses.replace(state, iteration=1)))
    placed = dataclasses.replace(
        state,
        wheels=tuple(
            WheelState(mission.travel_name(w.name, True), w.points_mm, w.cumulative_depth_mm)
            for w in state.wheels
        ),
    )
    forward_on_placed = _depths(mission.run_mission(placed))
    for name in mission.wheel_names():
        assert np.array_equal(turned[name], forward_on_placed[mission.travel_name(name, True)])
    # and turning matters: the leading wheelset wears otherwise than the trailing one
    forward = _depths(mission.run_mission(state))
    assert not np.allclose(turned["ws1-left"], forward["ws1-left"])
    # the first iteration of 'alternate' runs forward
    first = _depths(alternate.run_mission(state))
    for name in mission.wheel_names():
        assert np.array_equal(first[name], forward[name])


def test_both_is_half_forward_and_half_turned(setting: Any) -> None:
    mission, state = setting
    both = dataclasses.replace(mission, vehicle_orientation="both").run_mission(state)
    forward = _depths(mission.run_mission(state))
    turned = _depths(
        dataclasses.replace(mission, vehicle_orientation="alternate").run_mission(
            dataclasses.replace(state, iteration=1)
        )
    )
    assert both.length_km == pytest.approx(mission.length_km, rel=1e-15)
    for name, depth in _depths(both).items():
        expected = 0.5 * forward[name] + 0.5 * turned[name]
        np.testing.assert_allclose(depth, expected, rtol=1e-12, atol=1e-15 * expected.max())


def test_a_vehicle_not_symmetric_front_to_back_is_not_turned(setting: Any) -> None:
    mission, _ = setting
    loads = np.array(mission.vehicle.static_wheel_load_n, dtype=np.float64)
    loads[0] *= 1.1
    heavy_front = dataclasses.replace(mission.vehicle, static_wheel_load_n=loads)
    with pytest.raises(ValueError, match="symmetric front to back"):
        dataclasses.replace(mission, vehicle=heavy_front, vehicle_orientation="both")
    dataclasses.replace(mission, vehicle=heavy_front)  # forward needs no symmetry


def test_the_spec_reaches_the_mission_and_is_left_out_at_its_default() -> None:
    document = copy.deepcopy(SMALL)
    assert "vehicle_orientation" not in parse_spec(document).model_dump(mode="json")["mission"]
    document["mission"]["vehicle_orientation"] = "alternate"
    spec = parse_spec(document).model_dump(mode="json")
    mission = runner.simulation(json.loads(json.dumps(spec))).mission
    assert isinstance(mission, WearMission) and mission.vehicle_orientation == "alternate"


def test_a_rig_refuses_a_vehicle_orientation() -> None:
    rig = Path(__file__).resolve().parents[2] / "examples" / "roller_rig_validation.json"
    document = json.loads(rig.read_text())
    document["mission"]["vehicle_orientation"] = "both"
    with pytest.raises(ValidationError, match="vehicle_orientation applies to a track"):
        parse_spec(document)
