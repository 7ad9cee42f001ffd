"""Where a result was computed: the CPU, the compile target of the kernels, the library versions.

A life to a limit is deterministic on one machine (the same SPEC and code repeat to the last
digit), but the compiled kernels of two CPUs differ in the last digits, and the wheelsets'
asymmetric wear mode grows that difference like a change of irregularity seed: the same SPEC
and code reached the Sh limit at 278,908 km on one CPU and 259,114 km on another
(docs/lifecycle.md, Performance and Status of the physics 12). Each iteration's record
therefore names the environment it was computed in (:func:`environment`), so that two runs,
or the two parts of a run resumed on another worker, can be told apart.
"""

from __future__ import annotations

import hashlib
import json
import os
import platform
from collections.abc import Iterable, Mapping
from functools import cache
from typing import Any

ENVIRONMENT_KEYS = (
    "cpu",
    "kernel_target",
    "kernels",
    "profcon",
    "numba",
    "llvmlite",
    "numpy",
    "scipy",
    "python",
    "platform",
)
"""The fields of :func:`environment`, in the order they are documented."""


def _cpu_model() -> str:
    """Return the CPU's model name (``/proc/cpuinfo``), else what :mod:`platform` knows."""
    try:
        with open("/proc/cpuinfo", encoding="utf-8") as cpuinfo:
            for line in cpuinfo:
                if line.startswith("model name"):
                    return line.split(":", 1)[1].strip()
    except OSError:
        pass
    return platform.processor() or platform.machine() or "unknown"


def kernel_target() -> str:
    """Return the CPU the numba kernels are compiled for.

    numba's ``NUMBA_CPU_NAME`` setting (``generic`` gives machine code that is the same on
    every x86-64 CPU, about 3 % slower here: docs/lifecycle.md) or, when unset, the host CPU
    as LLVM names it (e.g. ``znver3``, ``skylake-avx512``).
    """
    from numba.core import config as numba_config

    name = getattr(numba_config, "CPU_NAME", None)
    if name:
        return str(name)
    import llvmlite.binding as llvm

    return str(llvm.get_host_cpu_name())


@cache
def environment() -> dict[str, str]:
    """Describe the environment this process computes in (keys: :data:`ENVIRONMENT_KEYS`).

    ``cpu``: the CPU model; ``kernel_target``: :func:`kernel_target`; ``kernels``: the digest
    of the kernel sources (:func:`profcon_core.config.kernel_sources_digest`); then the
    versions of ProfCon, numba, llvmlite, NumPy, SciPy and Python, and the platform string.
    The number of threads is left out: results do not depend on it.
    """
    import llvmlite
    import numba
    import numpy
    import scipy

    from profcon_core import __version__
    from profcon_core.config import kernel_sources_digest

    return {
        "cpu": _cpu_model(),
        "kernel_target": kernel_target(),
        "kernels": kernel_sources_digest(),
        "profcon": __version__,
        "numba": numba.__version__,
        "llvmlite": llvmlite.__version__,
        "numpy": numpy.__version__,
        "scipy": scipy.__version__,
        "python": platform.python_version(),
        "platform": platform.platform(),
    }


def environment_id(description: Mapping[str, Any]) -> str:
    """Return a short digest (12 hex digits) of an environment description.

    Two iterations with the same id were computed by the same machine code on the same kind
    of CPU; different ids may differ in the last digits (and a life by several per cent).
    """
    canonical = json.dumps(dict(description), sort_keys=True, separators=(",", ":"))
    return hashlib.sha256(canonical.encode()).hexdigest()[:12]


def environment_segments(records: Iterable[Mapping[str, Any]]) -> list[dict[str, Any]]:
    """Group iteration documents into runs of the same environment, in iteration order.

    ``records``: documents with ``iteration`` and, where known, ``environment`` (a
    description from :func:`environment`; documents written before ProfCon recorded it have
    none and form segments with ``environment`` null). Returns one dict per segment:
    ``first_iteration``, ``last_iteration``, ``environment_id`` (or null) and ``environment``.
    A run resumed on another machine has several segments.
    """
    segments: list[dict[str, Any]] = []
    for record in sorted(records, key=lambda r: int(r["iteration"])):
        description = record.get("environment")
        ident = environment_id(description) if description else None
        if segments and segments[-1]["environment_id"] == ident:
            segments[-1]["last_iteration"] = int(record["iteration"])
            continue
        segments.append(
            {
                "first_iteration": int(record["iteration"]),
                "last_iteration": int(record["iteration"]),
                "environment_id": ident,
                "environment": dict(description) if description else None,
            }
        )
    return segments


def threads_setting() -> int:
    """Return numba's thread count (``NUMBA_NUM_THREADS``), for benchmark reports."""
    from numba.core import config as numba_config

    return int(getattr(numba_config, "NUMBA_NUM_THREADS", os.cpu_count() or 1))
