"""The asymmetry experiment's helpers: the offset and the sign of D - D'."""

from __future__ import annotations

from bench.asymmetry import at_marks, diameter_differences_mm, offset_left_wheels


def test_a_smaller_left_wheel_gives_a_negative_difference() -> None:
    state = {
        "loop": {
            "wheels": [
                {"name": "ws1-left", "points_mm": [[-30.0, -20.0], [0.0, 0.0]]},
                {"name": "ws1-right", "points_mm": [[-30.0, -20.0], [0.0, 0.0]]},
            ]
        }
    }
    offset_left_wheels(state, 0.05)
    left, right = state["loop"]["wheels"]
    assert left["points_mm"] == [[-30.0, -19.95], [0.0, 0.05]]  # z grows towards the axle
    assert right["points_mm"] == [[-30.0, -20.0], [0.0, 0.0]]
    # measured at the tread datum, where each wheel's z is its profile's there
    record = {
        "wheels": [
            {"wheel": "ws1-left", "datum_z_mm": 0.05},
            {"wheel": "ws1-right", "datum_z_mm": 0.0},
        ]
    }
    assert diameter_differences_mm(record) == [-0.1]


def test_the_marks_take_the_nearest_update_of_those_reached() -> None:
    rows = [
        {"mileage_km": 4_000.0, "diameter_difference_mm": [-0.1]},
        {"mileage_km": 5_500.0, "diameter_difference_mm": [-0.2]},
        {"mileage_km": 9_000.0, "diameter_difference_mm": [-0.3]},
    ]
    assert at_marks(rows) == {"5000": [-0.2]}  # 10,000 km not reached
