"""Re-profiling analysis of a stored run (``GET /simulations/{id}/maintenance``).

Thin: reads the job's history, snapshots and SPEC, and calls
:mod:`profcon_core.lifecycle.maintenance`.
"""

from __future__ import annotations

from typing import Any

import numpy as np
from sqlalchemy.orm import Session

from app.problems import ProblemError
from app.services.new_wheels import new_wheel_metrics, nominal_points
from app.services.simulations import (
    all_snapshots,
    history,
    history_records,
    no_iterations,
    spec_of,
)


def maintenance(
    session: Session,
    owner_id: str,
    simulation_id: str,
    *,
    new_diameter_mm: float,
    scrap_diameter_mm: float,
    allowance_mm: float,
    cost_reprofiling: float | None,
    cost_wheelset: float | None,
) -> dict[str, Any]:
    """Limit mileages per wheel and the best re-profiling interval per wheel."""
    from profcon_core.lifecycle.documents import stop_rules_from_spec
    from profcon_core.lifecycle.maintenance import limit_mileages, plan_reprofiling

    spec = spec_of(session, owner_id, simulation_id)
    records = history_records(history(session, owner_id, simulation_id))
    if not records:
        raise no_iterations("the maintenance analysis")
    nominal = nominal_points(spec)
    wheels = sorted({w.wheel for r in records for w in r.wheels})
    initial = new_wheel_metrics(spec, wheels)
    limits = limit_mileages(records, initial, stop_rules_from_spec(spec))
    snapshots = all_snapshots(session, owner_id, simulation_id)
    plans: dict[str, Any] = {}
    for wheel in wheels:
        series = [
            (s.mileage_km, np.asarray(s.wheels[wheel].points, dtype=np.float64))
            for s in snapshots
            if wheel in s.wheels
        ]
        try:
            options, best = plan_reprofiling(
                series,
                nominal,
                new_diameter_mm=new_diameter_mm,
                scrap_diameter_mm=scrap_diameter_mm,
                allowance_mm=allowance_mm,
                cost_reprofiling=cost_reprofiling,
                cost_wheelset=cost_wheelset,
            )
        except ValueError as error:
            raise ProblemError(
                422, "Cannot plan re-profiling", str(error), type_="/problems/maintenance"
            ) from error
        plans[wheel] = {
            "best": best.__dict__,
            "options": [option.__dict__ for option in options],
        }
    return {
        "simulation_id": simulation_id,
        "new_diameter_mm": new_diameter_mm,
        "scrap_diameter_mm": scrap_diameter_mm,
        "allowance_mm": allowance_mm,
        "limits_km": limits,
        "wheels": plans,
        "assumptions": (
            "turning restores the nominal profile shape at a smaller radius; after each "
            "re-profiling the wheel wears as it did the first time"
        ),
    }
