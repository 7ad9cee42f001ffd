"""Convergence of a life in one numerical setting: the same SPEC run at several of its values.

``python -m bench.convergence --set update.threshold_mm=0.05,0.1,0.2,0.3 --km 40000`` runs
``examples/direttissima_etr500.json`` (or ``--spec``) once per value of the field, each with
``profcon simulate`` to the mileage cap (resumable: a run interrupted, or asked for again with a
larger cap, goes on where it stopped), and prints, at each of ``--marks``, what a life is
judged by: the profile updates taken, the mass removed from all wheels, the deepest wear of
any wheel, the largest diameter difference of a wheelset at the tread datum and the treads'
short-wave ripple (:func:`bench.validation.tread_ripple_deg`, worst wheel); then how each
run ended and the mileage at which the first wheel reached each limit. The figures go to
``bench/results/convergence.json`` under the SPEC's and the field's names (a value run again
replaces its entry; each entry keeps a digest of its SPEC, and runs of a SPEC changed since,
an example edited, are refused under the same name). ``--validation-case`` starts from a
case of :mod:`bench.validation` instead (e.g. ``rail-inclination-spread``, the life that
reaches a limit). Used for the update
threshold and the RK4 step (``numerics.step_s``); ``seed`` gives the spread that the irregular
track alone makes, to judge the others by. ``--with FIELD=VALUE`` (repeatable) sets a field of
every run first, e.g. ``--with update.scheme=heun`` to study the threshold under another update
scheme; the results are then kept under ``SOURCE[FIELD=VALUE,...]:FIELD``.

Usage::

    python -m bench.convergence --set FIELD=V1,V2,... [--spec SPEC | --validation-case NAME]
        [--with FIELD=VALUE ...] [--km KM] [--marks KM,KM,...] [--threads N] [--work DIR]
"""

from __future__ import annotations

import argparse
import copy
import hashlib
import json
from collections.abc import Sequence
from pathlib import Path
from typing import Any

from bench.validation import (
    EXAMPLES,
    ROOT,
    Case,
    diameter_differences_mm,
    records_to,
    run_case,
)
from profcon_core.lifecycle.studies import set_field

RESULTS = ROOT / "bench" / "results" / "convergence.json"
WORK = ROOT / "build" / "convergence"


def _value(text: str) -> Any:
    """Parse a value of the command line: JSON (numbers, true, null), else the text itself."""
    try:
        return json.loads(text)
    except json.JSONDecodeError:
        return text


def with_fields(spec: dict[str, Any], settings: Sequence[str]) -> dict[str, Any]:
    """Return ``spec`` with each ``FIELD=VALUE`` of ``settings`` set, validated as a SPEC.

    All are set before the one check, so that their order does not matter (a field that
    needs another, as ``mission.track_samples`` needs random track, may come first).
    """
    document = spec
    for setting in settings:
        name, _, text = setting.partition("=")
        if not name or not text:
            raise ValueError(f"--with must be FIELD=VALUE, got {setting!r}")
        document = set_field(document, name, _value(text), add_missing=True)
    if settings:
        check_spec(document)
    return document


def check_spec(document: dict[str, Any]) -> None:
    """Raise ValueError, naming the field, if ``document`` is not a valid SPEC."""
    from pydantic import ValidationError

    from app.spec import parse_spec

    try:
        parse_spec(copy.deepcopy(document))
    except ValidationError as error:
        raise ValueError(f"invalid SPEC: {error}") from error


def variant_cases(spec: dict[str, Any], field: str, values: Sequence[Any], km: float) -> list[Case]:
    """One case per value: ``spec`` with ``field`` set to it and the mileage cap ``km``."""
    cases = []
    for value in values:
        document = set_field(spec, field, value, validate=check_spec)
        document["stop"] = dict(document.get("stop") or {}, max_mileage_km=float(km))
        document["name"] = f"Convergence study: {field} = {value}"
        cases.append(Case(f"{field}={value}", f"{field} = {value}", document))
    return cases


def spec_fingerprint(spec: dict[str, Any]) -> str:
    """Return a digest of the study's SPEC, leaving out its name and mileage cap.

    Stored with each study of ``bench/results/convergence.json``, so that runs of a SPEC that
    has since changed (an example edited) are not merged with new runs under the same name.
    Taken on the SPEC's version-1 form (``app.spec.version_1_document``): moving a document to
    version 2 with the same physics keeps its digest.
    """
    from app.spec import version_1_document

    document = version_1_document(spec)
    document.pop("name", None)
    (document.get("stop") or {}).pop("max_mileage_km", None)
    canonical = json.dumps(document, sort_keys=True, separators=(",", ":"))
    return hashlib.sha256(canonical.encode("utf-8")).hexdigest()


def figures_at(records: Sequence[dict[str, Any]], km: float) -> dict[str, float] | None:
    """Return updates, removed mass [kg], deepest wear and largest diameter difference [mm].

    At ``km``, as :func:`bench.validation.records_to` counts the updates; ``None``
    when the run did not reach ``km``. The diameter difference of a wheelset is
    :func:`bench.validation.diameter_differences_mm` in absolute value.
    """
    from profcon_core.lifecycle.documents import record_from_document

    upto = records_to(records, km)
    if upto is None:
        return None
    last = record_from_document(upto[-1])
    differences = [abs(value) for value in diameter_differences_mm(upto[-1]).values()]
    return {
        "updates": len(upto),
        "removed_mass_kg": sum(sum(w["mass_g"].values()) for r in upto for w in r["wheels"])
        / 1000.0,
        "deepest_wear_mm": max(w.max_depth_mm for w in last.wheels),
        "largest_diameter_difference_mm": max(differences, default=float("nan")),
        "diameter_difference_walk_mm2_per_10000_km": diameter_difference_walk(upto),
    }


def diameter_difference_walk(records: Sequence[dict[str, Any]]) -> float:
    """Mean square of the updates' steps of D - D' per 10,000 km, mean over the wheelsets.

    D - D' = 2 (z_left - z_right) at the tread datum, signed, 0 on the new wheels at 0 km. A
    difference that the updates kick at random spreads as a random walk, its mean square
    growing by this much per 10,000 km. [mm²]
    """
    previous: dict[str, float] = {}
    squares = 0.0
    pairs_seen = 0
    for document in records:
        differences = diameter_differences_mm(document)
        pairs_seen = max(pairs_seen, len(differences))
        for name, difference in differences.items():
            squares += (difference - previous.get(name, 0.0)) ** 2
            previous[name] = difference
    km = float(records[-1]["mileage_km"]) if records else 0.0
    if not (pairs_seen and km > 0.0):
        return float("nan")
    return squares / pairs_seen / km * 1.0e4


def _with_ripple(figures: dict[str, float] | None, out: Path) -> dict[str, float] | None:
    """Add the treads' ripple at the mark (``bench.validation.tread_ripple_deg``)."""
    from bench.validation import _snapshot_file, tread_ripple_deg

    if figures is None:
        return None
    snapshot = out / "profiles" / f"iteration_{int(figures['updates']):03d}.csv"
    ripple = tread_ripple_deg(_snapshot_file(snapshot)) if snapshot.exists() else float("nan")
    return {**figures, "tread_ripple_deg": ripple}


def vehicle_life_km(summary: dict[str, Any]) -> dict[str, float | None]:
    """Mileage at which the first wheel reaches each limit, from ``summary.json``. [km]"""
    from profcon_core.lifecycle.maintenance import earliest_over_wheels

    per_wheel = summary["life_to_limits_km"]
    names = sorted({name for limits in per_wheel.values() for name in limits})
    return earliest_over_wheels(per_wheel, names)


def _cell(figures: dict[str, float] | None) -> str:
    if figures is None:
        return "—"
    return (
        f"{figures['updates']}, {figures['removed_mass_kg']:.2f} kg, "
        f"{figures['deepest_wear_mm']:.2f} mm, {figures['largest_diameter_difference_mm']:.2f} mm, "
        f"{figures['tread_ripple_deg']:.2f}°"
    )


def main(argv: Sequence[str] | None = None) -> int:
    """Run the study and print its table (markdown)."""
    parser = argparse.ArgumentParser(prog="python -m bench.convergence", description=__doc__)
    parser.add_argument("--set", required=True, metavar="FIELD=V1,V2,...", dest="setting")
    parser.add_argument("--spec", type=Path, default=EXAMPLES / "direttissima_etr500.json")
    parser.add_argument(
        "--validation-case",
        default=None,
        help="start from a case of bench.validation instead of --spec (e.g. "
        "rail-inclination-spread)",
    )
    parser.add_argument(
        "--with",
        action="append",
        default=[],
        metavar="FIELD=VALUE",
        dest="fixed",
        help="set a field of every run first (repeatable)",
    )
    parser.add_argument("--km", type=float, default=40_000.0, help="mileage cap of every run")
    parser.add_argument("--marks", default=None, help="mileages of the table [km]")
    parser.add_argument("--threads", type=int, default=1)
    parser.add_argument("--work", type=Path, default=WORK)
    args = parser.parse_args(argv)
    field, _, listed = args.setting.partition("=")
    if not field or not listed:
        parser.error("--set must be FIELD=V1,V2,...")
    values = [_value(v) for v in listed.split(",")]
    marks = (
        [float(m) for m in args.marks.split(",")]
        if args.marks
        else [args.km * k / 4.0 for k in range(1, 5)]
    )
    if args.validation_case:
        from bench.validation import service_cases

        known = {case.name: case for case in service_cases(None)}
        if args.validation_case not in known:
            parser.error(f"--validation-case must be one of {', '.join(known)}")
        spec = known[args.validation_case].spec
        source = args.validation_case
    else:
        spec = json.loads(args.spec.read_text(encoding="utf-8"))
        source = args.spec.name
    if args.fixed:
        try:
            spec = with_fields(spec, args.fixed)
        except ValueError as error:
            parser.error(f"--with: {error}")
        source = f"{source}[{','.join(args.fixed)}]"
    key = f"{source}:{field}"
    fingerprint = spec_fingerprint(spec)
    results = json.loads(RESULTS.read_text(encoding="utf-8")) if RESULTS.exists() else {}
    stored = results.get(key, {}).get("spec_sha256")
    if stored is not None and stored != fingerprint:
        parser.error(
            f"{RESULTS.name} holds '{key}' from another version of the SPEC: rename that "
            "entry, or tell the runs apart with --with"
        )
    try:  # refuse a misspelt field or a bad value before any run starts
        cases = variant_cases(spec, field, values, args.km)
        for case in cases:
            check_spec(case.spec)
    except ValueError as error:
        parser.error(f"--set {args.setting}: {error}")
    rows = []
    for value, case in zip(values, cases, strict=True):
        out = run_case(case, args.work / source / field, args.threads)
        records = [json.loads(line) for line in (out / "history.jsonl").read_text().splitlines()]
        summary = json.loads((out / "summary.json").read_text(encoding="utf-8"))
        rows.append(
            {
                "value": value,
                "at_km": {f"{m:.0f}": _with_ripple(figures_at(records, m), out) for m in marks},
                "life_km": vehicle_life_km(summary),
                "stop_reason": summary["stop_reason"],
                "stop_wheel": summary.get("stop_wheel"),
                "mileage_km": summary["mileage_km"],
                "updates": summary["iterations"],
                "update_wall_time_s": sum(float(r["wall_time_s"]) for r in records),
            }
        )
    header = " | ".join(f"{m:,.0f} km" for m in marks)
    print(  # noqa: T201
        f"Updates, removed mass, deepest wear, largest diameter difference, ripple ({source})"
    )
    print(f"| {field} | {header} | run ends | life to each limit |")  # noqa: T201
    print("|---" * (len(marks) + 3) + "|")  # noqa: T201
    for row in rows:
        cells = " | ".join(_cell(row["at_km"][f"{m:.0f}"]) for m in marks)
        end = f"`{row['stop_reason']}` at {row['mileage_km']:,.0f} km, {row['updates']} updates"
        life = ", ".join(
            f"{name} {km:,.0f} km" for name, km in row["life_km"].items() if km is not None
        )
        print(f"| {row['value']} | {cells} | {end} | {life or 'none reached'} |")  # noqa: T201
    # read again: another study may have written its results while these ran
    results = json.loads(RESULTS.read_text(encoding="utf-8")) if RESULTS.exists() else {}
    study = results.setdefault(key, {"runs": []})
    # a run asked for again replaces its earlier entry; other values are kept
    kept = [r for r in study["runs"] if r["value"] not in values]
    study["runs"] = sorted(kept + rows, key=lambda r: json.dumps(r["value"]))
    study["cap_km"] = args.km
    study["spec_sha256"] = fingerprint
    RESULTS.write_text(json.dumps(results, indent=2) + "\n", encoding="utf-8")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
