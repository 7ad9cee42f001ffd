"""Benchmark: profile updates of the Direttissima life (etr500-like), time per update.

Runs ``UPDATES`` iterations of the life-cycle loop on ``examples/direttissima_etr500.json``
(the paper's service case) after a warm-up, and reports the wall time per profile update with
the mileage each update covers. The full life is not run here: the ``extra`` figures take the
number of updates of each whole life of the validation report (``bench/results/validation.json``,
the runs of ``python -m bench.validation`` that ended on a wheel's limit) and give the wall
time that life would take at the measured rate, beside the 60 s target (issue 6), and
``stage_seconds_of_one_update`` splits the second update by part (:data:`STAGES`), profiled
outside the timed ones.
"""

from __future__ import annotations

import cProfile
import json
import os
import pstats
import time
from pathlib import Path
from typing import Any

from bench._harness import Benchmark, Measurement

ROOT = Path(__file__).resolve().parents[1]
SPEC_PATH = ROOT / "examples" / "direttissima_etr500.json"
VALIDATION_RESULTS = ROOT / "bench" / "results" / "validation.json"
UPDATES = 5
TARGET_WHOLE_LIFE_S = 60.0
"""Issue 6: a full Direttissima life on one core in under 60 s of wall time."""
LIMIT_STOPS = ("sd_min", "qr_min", "sh_max")
"""Stop reasons that end a life on a wheel's limit (``profcon_core.lifecycle.maintenance``)."""
STAGES: dict[str, tuple[str, str]] = {
    "whole_update": ("profcon_core/lifecycle/runner.py", "step"),
    "contact_tables": ("profcon_core/lifecycle/mission.py", "contact_tables"),
    "dynamics": ("profcon_core/dynamics/simulate.py", "simulate_case"),
    "dynamics_rk4_kernel": ("profcon_core/dynamics/_dynamics_kernels.py", "integrate_rk4"),
    "fastsim_and_deposit": ("profcon_core/lifecycle/deposit.py", "run_wear"),
    "update_sizing": ("profcon_core/lifecycle/loop.py", "_scale_factor"),
    "profile_update": ("profcon_core/lifecycle/loop.py", "_updated"),
    "measures": ("profcon_core/lifecycle/runner.py", "measure"),
}
"""The parts of one profile update: each the cumulative time of one function, named by its
source file (from the repository's root) and name. The RK4 kernel is part of the dynamics,
the whole update holds every other part; measures are Sd, Sh, qR and the conicity."""


def stage_seconds(
    stats: pstats.Stats, stages: dict[str, tuple[str, str]] = STAGES
) -> dict[str, float]:
    """Return the cumulative seconds of each stage's function in a profile. [s]

    Raises LookupError for a stage whose function the profile never called (renamed or
    moved), rather than reporting it as taking no time.
    """
    totals = dict.fromkeys(stages, 0.0)
    found: set[str] = set()
    # Stats.stats, keyed by (file, line, name): get_stats_profile() keys by name alone, and
    # runner.step and loop.step would collide
    for (filename, _line, function), timing in stats.stats.items():  # type: ignore[attr-defined]
        path = filename.replace(os.sep, "/")
        for stage, (suffix, name) in stages.items():
            if function == name and path.endswith(suffix):
                totals[stage] += float(timing[3])  # cumulative time
                found.add(stage)
    missing = sorted(set(stages) - found)
    if missing:
        raise LookupError(f"no call of these stages' functions in the profile: {missing}")
    return totals


def whole_lives(seconds_per_update: float, path: Path = VALIDATION_RESULTS) -> dict[str, Any]:
    """Return, per validation case that ended on a limit, its updates and time at this rate.

    ``seconds_per_update`` [s] is the benchmark's one-thread figure; the result holds the
    case's updates, mileage [km], stop reason, the sum of its updates' recorded wall times [s]
    (another machine's load, for reference) and ``at_measured_rate_s``, updates times rate.
    """
    if not path.exists():
        return {}
    cases = json.loads(path.read_text(encoding="utf-8"))
    lives = {}
    for name, figures in cases.items():
        if figures.get("stop_reason") not in LIMIT_STOPS:
            continue
        lives[name] = {
            "updates": figures["updates"],
            "mileage_km": figures["mileage_km"],
            "stop_reason": figures["stop_reason"],
            "recorded_update_wall_time_s": figures.get("update_wall_time_s"),
            "at_measured_rate_s": figures["updates"] * seconds_per_update,
            "target_s": TARGET_WHOLE_LIFE_S,
        }
    return lives


def _setup() -> dict[str, Any]:
    from app.spec import parse_spec
    from profcon_core.lifecycle import runner

    spec = parse_spec(json.loads(SPEC_PATH.read_text(encoding="utf-8"))).model_dump(mode="json")
    return {"spec": spec, "state": runner.initial_state(spec)}


def _updates(state: dict[str, Any], threads: int) -> tuple[float, list[float]]:
    from profcon_core.lifecycle import runner

    started = time.perf_counter()
    mileage = []
    for _ in range(UPDATES):
        state, record = runner.step(state, threads=threads)
        mileage.append(record["mileage_km"])
        if runner.finished(state):
            break
    return (time.perf_counter() - started) / len(mileage), mileage


def _profiled_update(state: dict[str, Any]) -> dict[str, float]:
    """Return :func:`stage_seconds` of the second update from ``state`` on one thread. [s]

    The second: the first update's wheels are all new and alike, so they share their contact
    tables (a quarter of the tables' time of a later update, measured).
    """
    from profcon_core.lifecycle import runner

    state, _ = runner.step(state, threads=1)
    profile = cProfile.Profile()
    profile.enable()
    try:
        runner.step(state, threads=1)
    finally:
        profile.disable()
    return stage_seconds(pstats.Stats(profile))


def _run(inputs: dict[str, Any]) -> Measurement:
    # the target is one core: the metric is one thread; two threads (the cases in parallel,
    # same results) are measured too when the process may run on two cores (pinned to one,
    # the two threads share it and the figure means nothing)
    seconds, mileage = _updates(inputs["state"], threads=1)
    affinity = getattr(os, "sched_getaffinity", None)  # Linux; elsewhere all the cores
    cores = len(affinity(0)) if affinity is not None else (os.cpu_count() or 1)
    threaded = _updates(inputs["state"], threads=2)[0] if cores >= 2 else None
    km_per_update = mileage[-1] / len(mileage)
    if "stages" not in inputs:  # once, in the warm-up call; the profiler slows what it sees
        inputs["stages"] = _profiled_update(inputs["state"])
    return Measurement(
        seconds,
        {
            "updates": len(mileage),
            "mileage_km_after_updates": mileage,
            "mean_km_per_update": km_per_update,
            "wall_s_per_1000_km": 1000.0 * seconds / km_per_update,
            "wall_s_per_update_two_threads": threaded,
            "cores_available": cores,
            "whole_lives_of_the_validation_report": whole_lives(seconds),
            "stage_seconds_of_one_update": inputs["stages"],
            "note": "the first UPDATES updates of a new wheel; the full life is not run; the "
            "stages are the second update's, under cProfile (which adds its overhead)",
        },
    )


BENCHMARK = Benchmark(
    name="lifecycle",
    description="Direttissima life (etr500-like): wall time per profile update",
    metric="wall time per profile update",
    unit="s",
    setup=_setup,
    run=_run,
    repeats=3,
)
