"""Child process of the ``instructions`` benchmark: the dynamics' RK4 kernel on saved arguments.

``python -m bench._instruction_driver ARGS.npz STEPS`` loads the arguments
:func:`profcon_core.dynamics.simulate.simulate_case` gave ``integrate_rk4`` (saved by
:mod:`bench.instructions`), runs ``STEPS`` steps and exits. It runs under callgrind, so it
imports as little as it can and prints nothing but the step count it ran.
"""

from __future__ import annotations

import sys
from typing import Any

import numpy as np

SCALAR_PREFIX = "scalar_"
ARRAY_PREFIX = "array_"


def save_arguments(path: str, arguments: tuple[Any, ...]) -> None:
    """Write ``integrate_rk4``'s arguments to ``path`` (.npz), scalars kept as scalars."""
    named = {}
    for index, value in enumerate(arguments):
        prefix = ARRAY_PREFIX if isinstance(value, np.ndarray) else SCALAR_PREFIX
        named[f"{prefix}{index:03d}"] = np.asarray(value)
    np.savez(path, **named)  # type: ignore[arg-type]


def load_arguments(path: str) -> list[Any]:
    """Read the arguments :func:`save_arguments` wrote, in their order."""
    with np.load(path) as saved:
        names = sorted(saved.files, key=lambda name: int(name.rsplit("_", 1)[1]))
        return [
            saved[name].item() if name.startswith(SCALAR_PREFIX) else saved[name].copy()
            for name in names
        ]


def main(argv: list[str]) -> int:
    from profcon_core.dynamics import _dynamics_kernels as kernels

    path, steps = argv[0], int(argv[1])
    arguments = load_arguments(path)
    # integrate_rk4(x0, t0, dt, n_steps, n_every, *model_and_track, oc, ow, os_, ox, ot)
    x0, t0, dt, case_steps, n_every = arguments[:5]
    if not 0 <= steps <= case_steps:
        raise SystemExit(f"steps must be in 0..{case_steps}, got {steps}")
    body = arguments[5:-5]
    # the whole case's output arrays, as loaded, whatever the steps: allocating arrays sized
    # by the steps would put the allocator's work (whose memset depends on its history) into
    # the difference between two runs
    outputs = arguments[-5:]
    integrate: Any = kernels.integrate_rk4  # a numba dispatcher: its signature is the kernel's
    _, _, converged = integrate(x0, t0, dt, steps, n_every, *body, *outputs)
    print(steps if converged else -1)
    return 0 if converged else 1


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
