"""Several stretches of random track per profile update (``mission.track_samples``).

One iteration's mission is a sample of random track that the loop counts n times; with k
samples the update takes their mean wear (each sample at a k-th of the cases' shares). The
wear is linear in the shares (the wear law acts per cell on Tγ/A, which the share does not
change), so a k-sample mission must wear exactly as the mean of the k one-sample missions run
on those samples' seeds.
"""

from __future__ import annotations

import copy
import dataclasses
import json
from pathlib import Path

import numpy as np
import pytest
from pydantic import ValidationError

from app.spec import parse_spec
from profcon_core.lifecycle import LifecycleState, runner
from profcon_core.lifecycle.mission import WearMission
from tests.core.test_lifecycle_runner import SMALL


def _setting(**mission: object) -> tuple[WearMission, LifecycleState]:
    document = copy.deepcopy(SMALL)
    document["mission"].update(mission)
    spec = parse_spec(document).model_dump(mode="json")
    model = runner.simulation(spec).mission
    assert isinstance(model, WearMission)
    return model, LifecycleState.from_dict(runner.initial_state(spec)["loop"])


def test_the_spec_chooses_the_samples_and_leaves_one_out() -> None:
    model, _ = _setting(irregularities="low", track_samples=3)
    assert model.track_samples == 3
    spec = parse_spec(copy.deepcopy(SMALL)).model_dump(mode="json")
    assert "track_samples" not in spec["mission"]  # earlier SPECs dump and compare as before
    assert runner.simulation(spec).mission.track_samples == 1  # type: ignore[union-attr]


@pytest.mark.parametrize("samples", [0, 17, 2.0, True])
def test_a_bad_count_is_refused(samples: object) -> None:
    document = copy.deepcopy(SMALL)
    document["mission"].update(irregularities="low", track_samples=samples)
    with pytest.raises(ValidationError, match="track_samples"):
        parse_spec(document)


def test_ideal_track_refuses_more_than_one_sample() -> None:
    document = copy.deepcopy(SMALL)
    document["mission"].update(irregularities="none", track_samples=2)
    with pytest.raises(ValidationError, match="every sample is the same"):
        parse_spec(document)
    # a draw from a single rail geometry is that geometry every time: still ideal track
    one = [{"gauge_mm": 1435.0, "rail_inclination": 0.025}]
    document["mission"]["rail_geometries"] = one
    with pytest.raises(ValidationError, match="every sample is the same"):
        parse_spec(document)
    document["mission"]["rail_geometries"] = [*one, dict(one[0], rail_inclination=1 / 30)]
    assert parse_spec(document).mission.track_samples == 2


def test_a_rig_refuses_track_samples() -> None:
    rig = Path(__file__).resolve().parents[2] / "examples" / "roller_rig_validation.json"
    document = json.loads(rig.read_text(encoding="utf-8"))
    document["mission"]["track_samples"] = 2
    with pytest.raises(ValidationError, match="a rig runs no random track"):
        parse_spec(document)


def test_the_loop_refuses_a_count_that_is_not_an_integer() -> None:
    model, _ = _setting(irregularities="low")
    for count in (2.0, True, 0):
        with pytest.raises(ValueError, match="track_samples must be an integer >= 1"):
            dataclasses.replace(model, track_samples=count)  # type: ignore[arg-type]


def test_one_sample_is_the_iteration_seed_and_the_others_differ() -> None:
    model, _ = _setting(irregularities="low")
    assert model.sample_seeds(12345) == (12345,)
    three = dataclasses.replace(model, track_samples=3).sample_seeds(12345)
    assert three[0] == 12345 and len(set(three)) == 3
    assert three == dataclasses.replace(model, track_samples=3).sample_seeds(12345)


def test_the_samples_wear_as_the_mean_of_their_missions() -> None:
    one, state = _setting(irregularities="low")
    two = dataclasses.replace(one, track_samples=2)
    seeds = two.sample_seeds(state.rng_seed)
    mean = two.run_mission(state)
    first = one.run_mission(state)
    second = one.run_mission(dataclasses.replace(state, rng_seed=seeds[1]))
    assert mean.length_km == first.length_km
    differ = 0.0
    for name, wheel in mean.wheels.items():
        a, b = first.wheels[name], second.wheels[name]
        expected = 0.5 * (a.depth_mm + b.depth_mm)
        # summed in another order: round-off only
        np.testing.assert_allclose(wheel.depth_mm, expected, rtol=1e-12, atol=1e-15)
        np.testing.assert_allclose(
            wheel.mass_g, 0.5 * (np.asarray(a.mass_g) + b.mass_g), rtol=1e-12
        )
        differ = max(differ, float(np.max(np.abs(a.depth_mm - b.depth_mm)) / np.max(a.depth_mm)))
    # the two stretches of track are different samples, or the mean would prove nothing
    assert differ > 1e-3
