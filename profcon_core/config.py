"""Numba flags and named numerical tolerances, in one place.

Every kernel in ``profcon_core`` is compiled through :func:`kernel` so that caching, the GIL
policy and the fast-math policy are the same everywhere (cf. stumpy's ``config.py``). A test
fails on any ``njit`` decorator that sets its own flags.

Fast-math policy
----------------
``FASTMATH_FLAGS`` allows re-association-free relaxations only: no signed zeros (``nsz``),
reciprocal approximation (``arcp``), fused multiply-add contraction (``contract``) and
approximate library functions (``afn``). It deliberately leaves out ``nnan`` and ``ninf``: the
public functions rely on NaN and infinity surviving a kernel so that bad input is reported as an
error, never as a silently wrong finite number. ``reassoc`` is left out so that sums are
reproducible run to run (the life-cycle loop must resume bit-for-bit).
"""

from __future__ import annotations

import hashlib
import os
from collections.abc import Callable
from pathlib import Path
from typing import Any, TypeVar

FASTMATH_FLAGS: frozenset[str] = frozenset({"nsz", "arcp", "contract", "afn"})
"""LLVM fast-math flags every kernel is compiled with (see the module docstring)."""

NJIT_OPTIONS: dict[str, Any] = {
    "cache": True,  # compile once per machine; never re-JIT per call
    "nogil": True,  # kernels may run in threads (the embedded dispatcher, Celery threads)
    "error_model": "numpy",  # 1/0 gives inf, not an exception inside a hot loop
    "fastmath": set(FASTMATH_FLAGS),
}
"""Keyword arguments given to :func:`numba.njit` by :func:`kernel`."""

# ---------------------------------------------------------------- named tolerances
GEOMETRY_TOLERANCE_MM = 1e-9
"""Coordinates closer than this are the same point [mm]."""

ROOT_TOLERANCE = 1e-12
"""Relative tolerance of scalar root finding (Hertz eccentricity, contact search) [-]."""

MODEL_POSITION_TOLERANCE_M = 1e-9
"""Positions and attachment points of a vehicle model closer than this are equal [m]."""

MODEL_VALUE_RTOL = 1e-12
"""Relative tolerance of a vehicle model's masses, inertias, stiffnesses, dampings, preloads and
tables taken as equal (the front-to-back symmetry check) [-]."""

WEAR_UPDATE_THRESHOLD_MM = 0.1
"""Default maximum wear depth between two profile updates [mm] (Braghin et al. 2006, §4.4)."""

F = TypeVar("F", bound=Callable[..., Any])


def kernel(function: F) -> F:
    """Compile ``function`` as a ProfCon numba kernel with :data:`NJIT_OPTIONS`.

    Use as a decorator in ``_kernels`` modules. Kernels take float64/int64 arrays and scalars,
    never validate and never allocate Python objects. The kernel is cached in
    :func:`numba_cache_dir`; numba fixes a function's cache directory when it is decorated, so
    numba's setting is restored at once and other libraries' kernels are not affected.
    """
    import numba
    from numba.core import config as numba_config

    previous = numba_config.CACHE_DIR  # type: ignore[attr-defined]
    numba_config.CACHE_DIR = numba_cache_dir()  # type: ignore[attr-defined]
    try:
        return numba.njit(**NJIT_OPTIONS)(function)  # type: ignore[no-any-return]
    finally:
        numba_config.CACHE_DIR = previous  # type: ignore[attr-defined]


def kernel_sources_digest(package: Path | None = None) -> str:
    """Return a digest of every kernel module's source and of this module (12 hex digits).

    Numba keys a cached kernel on its own file only; a kernel that calls one from another
    module keeps the callee's old machine code when only the callee's file changes. The
    kernels live in ``_*kernels.py`` modules, so a digest of those files (and of the flags
    here) names a cache that no edit to any kernel can leave stale. ``package``: the package
    directory to digest (default: ``profcon_core`` itself).
    """
    package = package or Path(__file__).resolve().parent
    digest = hashlib.sha256()
    for path in [package / "config.py", *sorted(package.rglob("_*kernels.py"))]:
        digest.update(path.relative_to(package).as_posix().encode())
        digest.update(path.read_bytes())
    return digest.hexdigest()[:12]


def numba_cache_dir() -> str:
    """Return the directory ProfCon's compiled kernels are cached in.

    ``<base>/profcon-<digest>`` (:func:`kernel_sources_digest`). The base is numba's own cache
    directory setting (``NUMBA_CACHE_DIR`` or numba's configuration file), else
    ``$XDG_CACHE_HOME/profcon/numba`` (``~/.cache/profcon/numba``); clear the base to drop the
    caches of earlier sources.
    """
    if not _cache_dir_in_use:
        from numba.core import config as numba_config

        base = numba_config.CACHE_DIR or os.path.join(  # type: ignore[attr-defined]
            os.environ.get("XDG_CACHE_HOME") or os.path.join(os.path.expanduser("~"), ".cache"),
            "profcon",
            "numba",
        )
        _cache_dir_in_use.append(os.path.join(base, f"profcon-{kernel_sources_digest()}"))
    return _cache_dir_in_use[0]


_cache_dir_in_use: list[str] = []
