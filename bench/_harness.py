"""Benchmark registry and runner shared by every benchmark module."""

from __future__ import annotations

import importlib
import json
import os
import pkgutil
import statistics
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from bench._reference_kernels import REFERENCE_NAME, STEPS, reference_workload

RESULTS_DIR = Path(__file__).resolve().parent / "results"


@dataclass(frozen=True)
class Measurement:
    """What one timed call of a benchmark reports.

    Attributes
    ----------
    value : float
        The metric of this call, in ``unit`` (e.g. seconds, cells per second).
    extra : dict
        Additional figures worth recording (step counts, sizes); the last call's are kept.
    """

    value: float
    extra: dict[str, Any] = field(default_factory=dict)


@dataclass(frozen=True)
class Benchmark:
    """One named benchmark.

    Attributes
    ----------
    name : str
        Name used on the command line (``profcon bench NAME``) and for the result file.
    description : str
        One line saying what is measured.
    metric : str
        What ``value`` is, e.g. ``"wall time per table"``.
    unit : str
        Unit of the metric, e.g. ``"s"`` or ``"cells/s"``.
    setup : callable
        Builds the inputs once (not timed); its return value is passed to ``run``.
    run : callable
        Performs the work once and returns a :class:`Measurement`; when it returns ``None`` the
        harness uses the call's wall time in seconds.
    repeats : int
        Timed calls after the warm-up.
    higher_is_better : bool
        Whether a larger value is an improvement (throughputs) or not (times).
    write_csv : callable or None
        For benchmarks with a per-case table (``profcon bench NAME --csv FILE``): called once
        after the timed runs with the setup's inputs and the path to write.
    timed : bool
        Whether ``value`` depends on the machine's speed (a time or a throughput). A count
        (instructions) does not: it has no warm-up call and no reference timing, and its
        result's ``reference`` is null.
    """

    name: str
    description: str
    metric: str
    unit: str
    setup: Callable[[], Any]
    run: Callable[[Any], Measurement | None]
    repeats: int = 7
    higher_is_better: bool = False
    write_csv: Callable[[Any, Path], None] | None = None
    timed: bool = True


REFERENCE_CALLS = 4
"""Calls of the reference workload per timing (about 0.6 s in all): the machine's speed
changes within a fraction of a second, which one 0.15 s call catches at random."""


def _time_reference() -> float:
    """Mean wall time of one call of the fixed reference workload [s]."""
    start = time.perf_counter()
    for _ in range(REFERENCE_CALLS):
        reference_workload(STEPS)
    return (time.perf_counter() - start) / REFERENCE_CALLS


def machine_description() -> dict[str, Any]:
    """Describe the machine a result was measured on.

    The core's computing environment (:func:`profcon_core.provenance.environment`: CPU,
    kernel compile target, library versions), the logical cores and numba's thread count.
    """
    from profcon_core.provenance import environment, threads_setting

    return {
        **environment(),
        "logical_cores": os.cpu_count(),
        "numba_threads": threads_setting(),
    }


def discover() -> dict[str, Benchmark]:
    """Import every benchmark module of this package and return its benchmarks by name."""
    found: dict[str, Benchmark] = {}
    package_dir = Path(__file__).resolve().parent
    for info in pkgutil.iter_modules([str(package_dir)]):
        if info.name.startswith("_"):
            continue
        module = importlib.import_module(f"bench.{info.name}")
        benchmark = getattr(module, "BENCHMARK", None)
        if isinstance(benchmark, Benchmark):
            found[benchmark.name] = benchmark
    return dict(sorted(found.items()))


def _in_reference_units(
    benchmark: Benchmark, values: list[float], reference_s: list[float]
) -> dict[str, Any]:
    """Return the ``reference`` part of a timed result: each value in reference units."""
    # each call against the mean of the reference timed just before and just after it: the
    # machine's speed changes within seconds, a run's median reference follows it less closely
    adjacent = [0.5 * (a + b) for a, b in zip(reference_s[:-1], reference_s[1:], strict=True)]
    in_reference_units = [
        v * r if benchmark.higher_is_better else v / r
        for v, r in zip(values, adjacent, strict=True)
    ]
    return {
        "workload": REFERENCE_NAME,
        "seconds": reference_s,
        "median_s": statistics.median(reference_s),
        # times divide by the reference's time, throughputs multiply: either way the figure
        # no longer moves with the machine's speed, as far as the two share it
        "values_in_reference_units": in_reference_units,
        "value_in_reference_units": statistics.median(in_reference_units),
    }


def run_benchmark(
    benchmark: Benchmark,
    *,
    repeats: int | None = None,
    results_dir: Path = RESULTS_DIR,
    csv_path: Path | None = None,
) -> dict[str, Any]:
    """Run ``benchmark`` (one warm-up, then ``repeats`` timed calls) and write its JSON result.

    Returns the result document, also written to ``results_dir / f"{name}.json"``. With
    ``csv_path`` the benchmark's per-case table is written there too.
    """
    if csv_path is not None and benchmark.write_csv is None:
        raise ValueError(f"benchmark {benchmark.name!r} has no per-case table to write as CSV")
    count = benchmark.repeats if repeats is None else repeats
    if count < 1:
        raise ValueError(f"repeats must be >= 1, got {count}")
    inputs = benchmark.setup()
    if benchmark.timed:
        benchmark.run(inputs)  # warm-up: numba cache load or compile, page faults, allocator
        reference_workload(10)  # its warm-up
    values: list[float] = []
    reference_s = [_time_reference()] if benchmark.timed else []
    extra: dict[str, Any] = {}
    for _ in range(count):
        start = time.perf_counter()
        measured = benchmark.run(inputs)
        elapsed = time.perf_counter() - start
        if measured is None:
            values.append(elapsed)
        else:
            values.append(measured.value)
            extra = measured.extra
        if benchmark.timed:
            reference_s.append(_time_reference())
    value = statistics.median(values)
    result = {
        "name": benchmark.name,
        "description": benchmark.description,
        "metric": benchmark.metric,
        "value": value,
        "unit": benchmark.unit,
        "repeats": count,
        "min": min(values),
        "max": max(values),
        "higher_is_better": benchmark.higher_is_better,
        "values": values,
        "extra": extra,
        "machine": machine_description(),
        "reference": (
            _in_reference_units(benchmark, values, reference_s) if benchmark.timed else None
        ),
        "measured_at": time.strftime("%Y-%m-%dT%H:%M:%SZ", time.gmtime()),
    }
    if csv_path is not None and benchmark.write_csv is not None:
        benchmark.write_csv(inputs, csv_path)
        result["csv"] = str(csv_path)
    results_dir.mkdir(parents=True, exist_ok=True)
    path = results_dir / f"{benchmark.name}.json"
    path.write_text(json.dumps(result, indent=2) + "\n", encoding="utf-8")
    return result
