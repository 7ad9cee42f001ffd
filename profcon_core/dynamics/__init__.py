"""Vehicle dynamics over a mission track, and the roller-rig mode (Braghin et al. 2006, §4.1)."""

from profcon_core.dynamics.contact_table import (
    FIELDS,
    NO_CONTACT_GAP_MM,
    DynamicsContactTable,
    from_geometry,
)
from profcon_core.dynamics.model import VehicleModel, build_vehicle_model, single_wheelset_model
from profcon_core.dynamics.simulate import (
    CONTACT_OUTPUTS,
    WHEEL_OUTPUTS,
    DynamicsResult,
    OffTableError,
    RigCondition,
    TrackFlexibility,
    simulate_case,
    simulate_mission,
    simulate_roller_rig,
    wheelset_tables,
)

__all__ = [
    "CONTACT_OUTPUTS",
    "FIELDS",
    "NO_CONTACT_GAP_MM",
    "WHEEL_OUTPUTS",
    "DynamicsContactTable",
    "DynamicsResult",
    "OffTableError",
    "RigCondition",
    "TrackFlexibility",
    "VehicleModel",
    "build_vehicle_model",
    "from_geometry",
    "simulate_case",
    "simulate_mission",
    "simulate_roller_rig",
    "single_wheelset_model",
    "wheelset_tables",
]
