"""Re-profiling analysis of a stored run (``GET /simulations/{id}/maintenance``).

Thin: reads the job's history, snapshots and SPEC, and calls
:mod:`profcon_core.lifecycle.maintenance`.
"""

from __future__ import annotations

from typing import Any

import numpy as np
from sqlalchemy.orm import Session

from app.problems import ProblemError, validation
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
    new_diameter_mm: float | None,
    scrap_diameter_mm: float,
    allowance_mm: float,
    cost_reprofiling: float | None,
    cost_wheelset: float | None,
) -> dict[str, Any]:
    """Limit mileages per wheel and the best re-profiling interval per wheelset.

    The two wheels of a wheelset are turned together (one diameter, the deeper cut) and up to
    the first flange limit of either; both wheels' entries give the wheelset's plan. A wheel
    without a partner is planned alone. ``new_diameter_mm`` None takes twice the SPEC's
    rolling radius.
    """
    from profcon_core.lifecycle import runner
    from profcon_core.lifecycle.documents import stop_rules_from_spec
    from profcon_core.lifecycle.loop import wheelset_pairs
    from profcon_core.lifecycle.maintenance import limit_mileages, plan_reprofiling

    spec = spec_of(session, owner_id, simulation_id)
    records = history_records(history(session, owner_id, simulation_id))
    if not records:
        raise no_iterations("the maintenance analysis")
    if new_diameter_mm is None:
        new_diameter_mm = runner.new_wheel_diameter_mm(spec)
    if not new_diameter_mm > scrap_diameter_mm:
        raise validation(
            "query.scrap_diameter_mm",
            f"must be smaller than the new diameter, {new_diameter_mm:g} mm",
        )
    nominal = nominal_points(spec)
    wheels = sorted({w.wheel for r in records for w in r.wheels})
    initial = new_wheel_metrics(spec, wheels)
    limits = limit_mileages(records, initial, stop_rules_from_spec(spec))
    snapshots = all_snapshots(session, owner_id, simulation_id)
    paired = wheelset_pairs([(w, initial[w]) for w in wheels])
    groups: list[tuple[str, ...]] = [(left, right) for (left, _), (right, _) in paired]
    grouped = {name for group in groups for name in group}
    groups += [(w,) for w in wheels if w not in grouped]
    plans: dict[str, Any] = {}
    for group in groups:
        reached = [km for w in group for km in limits[w].values() if km is not None]
        series = [
            (s.mileage_km, [np.asarray(s.wheels[w].points, dtype=np.float64) for w in group])
            for s in snapshots
            if all(w in s.wheels for w in group)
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
                up_to_km=min(reached) if reached else None,
            )
        except ValueError as error:
            raise ProblemError(
                422,
                "Cannot plan re-profiling",
                f"{' and '.join(group)}: {error}",
                type_="/problems/maintenance",
            ) from error
        plan = {
            "turned_with": list(group),
            "up_to_km": min(reached) if reached else None,
            "best": best.__dict__,
            "options": [option.__dict__ for option in options],
        }
        for wheel in group:
            plans[wheel] = plan
    return {
        "simulation_id": simulation_id,
        "new_diameter_mm": new_diameter_mm,
        "scrap_diameter_mm": scrap_diameter_mm,
        "allowance_mm": allowance_mm,
        "limits_km": limits,
        "wheels": plans,
        "assumptions": (
            "turning restores the nominal profile shape at a smaller radius, both wheels of a "
            "wheelset to one diameter (the deeper cut); an interval ends before the first "
            "flange limit of either wheel, and above the scrap diameter at the tread datum; "
            "after each re-profiling the wheel wears as it did the first time"
        ),
    }
