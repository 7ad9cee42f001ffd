"""The asymmetry experiment's helpers: the offset and the sign of D - D'."""

from __future__ import annotations

from bench.asymmetry import at_marks, diameter_differences_mm, offset_left_wheels


def test_a_smaller_left_wheel_gives_a_negative_difference() -> None:
    # z is the radius less the nominal rolling radius: S1002's flange tip is at z = +28 mm
    # (conventions in profcon_core/profiles), so a smaller wheel has its whole profile lower in z
    flange_and_tread = [[-32.0, 28.0], [-20.0, 2.0], [0.0, 0.0]]
    state = {
        "loop": {
            "wheels": [
                {"name": "ws1-left", "points_mm": [list(p) for p in flange_and_tread]},
                {"name": "ws1-right", "points_mm": [list(p) for p in flange_and_tread]},
            ]
        }
    }
    offset_left_wheels(state, 0.05)
    left, right = state["loop"]["wheels"]
    assert left["points_mm"] == [[-32.0, 27.95], [-20.0, 1.95], [0.0, -0.05]]
    assert right["points_mm"] == flange_and_tread
    # measured at the tread datum, where each wheel's z is its profile's there
    record = {
        "wheels": [
            {"wheel": "ws1-left", "datum_z_mm": -0.05},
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
