"""Does a diameter difference on new wheels grow? The wheelsets' asymmetric mode from its start.

Every whole life measured so far ends after the two wheels of the wheelsets part in diameter
(docs/lifecycle.md, Performance). ``python -m bench.asymmetry --offset-mm 0.05 --km 40000``
runs the rail-inclination spread case of :mod:`bench.validation` with the mirrored track
sample (``mission.direction_pairs``), so the track alone cannot part the wheels, from new
wheels of which every left wheel is ``--offset-mm`` smaller in radius (its whole profile moved
along z; a wheelset's diameter difference D - D' is then -2 offset), and records D - D' of
each wheelset (2 (z_left - z_right) at the tread datum, z being the radius there less the
nominal rolling radius) after every update. An
offset that grows says the symmetric wear of new wheels is unstable; one that stays, or decays,
that what parts the wheels in a life is the updates' own scatter (the run with offset 0 shows
it). ``--with FIELD=VALUE`` sets further fields (``update.threshold_mm=0.3``). Results go to
``bench/results/asymmetry.json`` under the settings (a setting run again replaces its entry).
Usage:: python -m bench.asymmetry [--offset-mm MM] [--km KM] [--with FIELD=VALUE ...]
"""

from __future__ import annotations

import argparse
import json
from collections.abc import Sequence
from typing import Any

from bench.convergence import with_fields
from bench.validation import ROOT

RESULTS = ROOT / "bench" / "results" / "asymmetry.json"
MARKS_KM = (5_000.0, 10_000.0, 20_000.0, 30_000.0, 40_000.0)


def offset_left_wheels(state: dict[str, Any], offset_mm: float) -> dict[str, Any]:
    """Return ``state`` with every left wheel ``offset_mm`` [mm] smaller in radius.

    A profile's z is the wheel's radius less the nominal rolling radius (the flange tip is at
    z = +28 mm on S1002), so the whole profile moves by -``offset_mm`` along z.
    """
    for wheel in state["loop"]["wheels"]:
        if wheel["name"].endswith("-left"):
            wheel["points_mm"] = [[y, z - offset_mm] for y, z in wheel["points_mm"]]
    return state


def diameter_differences_mm(record: dict[str, Any]) -> list[float]:
    """D - D' of each wheelset of an iteration record, left minus right, signed. [mm]"""
    z = {w["wheel"]: w["datum_z_mm"] for w in record["wheels"]}
    wheelsets = sorted({name.rpartition("-")[0] for name in z})
    return [2.0 * (z[f"{ws}-left"] - z[f"{ws}-right"]) for ws in wheelsets]


def at_marks(rows: Sequence[dict[str, Any]]) -> dict[str, list[float]]:
    """D - D' at the update nearest each of :data:`MARKS_KM` reached. [mm]"""
    out = {}
    for km in MARKS_KM:
        if rows and rows[-1]["mileage_km"] >= km:
            nearest = min(rows, key=lambda row: abs(row["mileage_km"] - km))
            out[f"{km:.0f}"] = nearest["diameter_difference_mm"]
    return out


def main(argv: Sequence[str] | None = None) -> None:
    """Run the experiment of the module docstring and store its figures."""
    from app.spec import parse_spec
    from bench.validation import service_cases
    from profcon_core.lifecycle import runner

    parser = argparse.ArgumentParser(
        description=(__doc__ or "").split("\n\n")[0],
        usage="python -m bench.asymmetry [--offset-mm MM] [--km KM] [--with FIELD=VALUE ...]",
    )
    parser.add_argument(
        "--offset-mm",
        type=float,
        default=0.05,
        help="how much smaller in radius every left wheel starts [mm] (default 0.05)",
    )
    parser.add_argument(
        "--km", type=float, default=40_000.0, help="mileage to run to [km] (default 40000)"
    )
    parser.add_argument(
        "--with",
        dest="fixed",
        action="append",
        default=[],
        metavar="FIELD=VALUE",
        help="set a SPEC field of the run (repeatable), e.g. update.threshold_mm=0.3",
    )
    args = parser.parse_args(argv)
    case = {c.name: c for c in service_cases(None)}["rail-inclination-spread"]
    settings = ["mission.direction_pairs=mirrored", *args.fixed]
    try:
        document = with_fields(case.spec, settings)
    except ValueError as error:
        parser.error(f"--with: {error}")
    spec = parse_spec(document).model_dump(mode="json")
    state = offset_left_wheels(runner.initial_state(spec), args.offset_mm)
    rows = []
    while state["mileage_km"] < args.km and not runner.finished(state):
        state, record = runner.step(state)
        rows.append(
            {
                "iteration": record["iteration"],
                "mileage_km": record["mileage_km"],
                "diameter_difference_mm": diameter_differences_mm(record),
            }
        )
        print(
            record["iteration"],
            f"{record['mileage_km']:.0f} km",
            " ".join(f"{d:+.3f}" for d in rows[-1]["diameter_difference_mm"]),
            flush=True,
        )
    key = f"offset {args.offset_mm} mm, {args.km:.0f} km [{','.join(settings)}]"
    results = json.loads(RESULTS.read_text(encoding="utf-8")) if RESULTS.exists() else {}
    results[key] = {
        "command": "python -m bench.asymmetry "
        + " ".join([f"--offset-mm {args.offset_mm}", f"--km {args.km:.0f}"])
        + "".join(f" --with {s}" for s in args.fixed),
        "initial_diameter_difference_mm": -2.0 * args.offset_mm + 0.0,  # not -0.0 at offset 0
        "at_km": at_marks(rows),
        "updates": rows,
    }
    RESULTS.write_text(json.dumps(dict(sorted(results.items())), indent=2) + "\n", "utf-8")


if __name__ == "__main__":
    main()
