"""A fixed reference workload that measures the machine's speed next to each benchmark.

The machine's own speed changed by a factor of two within one session (5.77 s, then 2.57 s
per profile update, with nothing else of ours running: docs/lifecycle.md, Performance), and
three repeats inside one run do not show it. The harness therefore times this kernel before
and after every timed call of a benchmark and reports the benchmark's value in units of it
as well as in seconds. The kernel is like the dynamics' hot loop in kind (scalar float64
arithmetic, square roots, short loops over small arrays, an RK4 step) and must never change:
a changed kernel is a new reference with a new :data:`REFERENCE_NAME`.
"""

import math

import numpy as np

from profcon_core.config import kernel

REFERENCE_NAME = "rk4-duffing-chain-24x600000/1"
"""Names this workload (and its version) in the result files."""

N_OSCILLATORS = 24
STEPS = 600_000


@kernel
def _rhs(x: np.ndarray, dx: np.ndarray, n: int) -> None:
    """Write dx = f(x) of a chain of Duffing oscillators with clipped couplings (branches)."""
    for i in range(n):
        y = x[i]
        v = x[n + i]
        left = x[i - 1] if i > 0 else 0.0
        right = x[i + 1] if i < n - 1 else 0.0
        stretch = left + right - 2.0 * y
        coupling = stretch if abs(stretch) < 0.5 else math.copysign(0.5, stretch)
        force = -y - 0.3 * y * y * y + 40.0 * coupling - 0.05 * v
        force += 0.01 * math.sqrt(1.0 + y * y)
        dx[i] = v
        dx[n + i] = force


@kernel
def reference_workload(steps: int) -> float:
    """Integrate the chain over ``steps`` RK4 steps from a fixed state; return a checksum."""
    n = N_OSCILLATORS
    h = 1e-3
    x = np.empty(2 * n)
    for i in range(n):
        x[i] = 0.1 * math.sin(0.7 * i)
        x[n + i] = 0.0
    k1 = np.empty(2 * n)
    k2 = np.empty(2 * n)
    k3 = np.empty(2 * n)
    k4 = np.empty(2 * n)
    tmp = np.empty(2 * n)
    for _ in range(steps):
        _rhs(x, k1, n)
        for j in range(2 * n):
            tmp[j] = x[j] + 0.5 * h * k1[j]
        _rhs(tmp, k2, n)
        for j in range(2 * n):
            tmp[j] = x[j] + 0.5 * h * k2[j]
        _rhs(tmp, k3, n)
        for j in range(2 * n):
            tmp[j] = x[j] + h * k3[j]
        _rhs(tmp, k4, n)
        for j in range(2 * n):
            x[j] += h / 6.0 * (k1[j] + 2.0 * k2[j] + 2.0 * k3[j] + k4[j])
    total = 0.0
    for j in range(2 * n):
        total += x[j]
    return total
