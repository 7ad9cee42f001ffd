"""Instructions per RK4 step of the dynamics kernel by callgrind (``profcon bench instructions``).

Wall times on this kind of machine drift by a factor of two within a session, and even in
reference units they agree only to about 7 % (docs/lifecycle.md, Performance). A change to the
kernel that saves 5 % cannot be seen that way. This benchmark counts the instructions one RK4
step executes instead: callgrind gives the same count for the same binary and inputs whatever
else the machine is doing, so a kernel change is judged by the change in the count alone.

Input: the ``etr500-like`` vehicle on S1002 wheels and 60E1 rails 1:20 (as ``profcon bench
dynamics``), over the mission's sharpest curve (R 2900 m, left, at its Table 3 speed, 100 m of
tangent before and after), every step of the case. The kernel's arguments are taken exactly as
:func:`~profcon_core.dynamics.simulate_case` passes them, saved, and run in a child process
(:mod:`bench._instruction_driver`) under ``valgrind --tool=callgrind`` twice: for no step and
for the whole case. The difference over the steps removes the interpreter, the imports and the
loading of the kernels from the figure.

The kernels are compiled for ``NUMBA_CPU_NAME=generic`` (x86-64 without extensions) in the
count, whatever the host: valgrind does not run AVX-512 code, and the count is then one of the
source code and the compiler, comparable between machines with the same numba and LLVM. One
compile gives the same count run after run (to under one instruction per step); compiling the
same source again moved it by 0.03 %, with the same results to the bit. The child keeps
OpenBLAS to one thread: its idle worker threads spin, for a count that follows the wall time.
Needs valgrind (Debian's package).
"""

from __future__ import annotations

import os
import re
import shutil
import subprocess
import sys
import tempfile
from pathlib import Path
from typing import Any
from unittest import mock

from bench._harness import Benchmark, Measurement
from bench._instruction_driver import save_arguments

ROOT = Path(__file__).resolve().parents[1]
CASE_INDEX = 0
"""``direttissima_mission().cases[0]``: R 2900 m, left (Table 3's sharpest curve)."""
STEP_S = 2e-3
OUTPUT_STEP_S = 0.02
KERNEL_TARGET = "generic"


def _child_environment() -> dict[str, str]:
    env = dict(os.environ)
    env["NUMBA_CPU_NAME"] = KERNEL_TARGET
    env.pop("NUMBA_CPU_FEATURES", None)  # generic implies none
    env["PYTHONHASHSEED"] = "0"  # the imports' dictionaries take the same paths every run
    # NumPy's and SciPy's OpenBLAS start worker threads at import that spin while idle: their
    # instructions depend on the wall time, tens of millions a run (seen with callgrind)
    for name in ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS"):
        env[name] = "1"
    return env


def _valgrind_version() -> str:
    done = subprocess.run(["valgrind", "--version"], capture_output=True, text=True, check=True)
    return done.stdout.strip()


def kernel_arguments(
    model: Any, table: Any, case: Any, *, step_s: float, output_step_s: float
) -> tuple[Any, ...]:
    """Return the arguments :func:`~profcon_core.dynamics.simulate_case` gives the RK4 kernel.

    The case is run once with the kernel wrapped to record its one call (a case the steady
    shortcut or a step adaptation splits into several calls is refused).
    """
    from profcon_core.dynamics import _dynamics_kernels, simulate_case

    captured: list[tuple[Any, ...]] = []
    real: Any = _dynamics_kernels.integrate_rk4

    def capture(*arguments: Any) -> Any:
        captured.append(arguments)
        return real(*arguments)

    with mock.patch.object(_dynamics_kernels, "integrate_rk4", capture):
        simulate_case(model, table, case, step_s=step_s, output_step_s=output_step_s)
    if len(captured) != 1:
        raise RuntimeError(f"expected one kernel call for the case, saw {len(captured)}")
    return captured[0]


def _setup() -> dict[str, Any]:
    from profcon_core import geometry, profiles
    from profcon_core.dynamics import build_vehicle_model
    from profcon_core.dynamics.contact_table import from_geometry
    from profcon_core.track import direttissima_mission
    from profcon_core.vehicle import vehicle_preset

    if shutil.which("valgrind") is None:
        raise RuntimeError(
            "profcon bench instructions needs valgrind on the PATH (Debian: apt install valgrind)"
        )
    geo = geometry.contact_table(
        profiles.builtin("s1002"), profiles.builtin("60e1"), rail_inclination=1.0 / 20.0
    )
    table = from_geometry(geo)
    model = build_vehicle_model(vehicle_preset("etr500-like"))
    case = direttissima_mission().cases[CASE_INDEX]
    arguments = kernel_arguments(model, table, case, step_s=STEP_S, output_step_s=OUTPUT_STEP_S)
    workdir = tempfile.TemporaryDirectory(prefix="profcon-instructions-")
    path = str(Path(workdir.name) / "arguments.npz")
    save_arguments(path, arguments)
    inputs = {
        "workdir": workdir,
        "arguments": path,
        "steps": int(arguments[3]),
        "case": case.name,
        "speed_m_per_s": case.speed_m_per_s,
    }
    # compile (or load) the generic kernels outside valgrind, where it takes seconds, not hours
    _driver(inputs, 10, valgrind=False)
    return inputs


def _driver(inputs: dict[str, Any], steps: int, *, valgrind: bool) -> int:
    """Run the driver for ``steps`` steps; under callgrind, return the instructions it ran."""
    command = [sys.executable, "-m", "bench._instruction_driver", inputs["arguments"], str(steps)]
    out = Path(inputs["workdir"].name) / f"callgrind.{steps}.out"
    if valgrind:
        command = [
            "valgrind",
            "--tool=callgrind",
            f"--callgrind-out-file={out}",
            *command,
        ]
    done = subprocess.run(
        command, cwd=ROOT, env=_child_environment(), capture_output=True, text=True
    )
    if done.returncode != 0:
        raise RuntimeError(
            f"the instruction driver failed ({done.returncode}) for {steps} steps: "
            f"{done.stderr.strip()[-2000:]}"
        )
    if not valgrind:
        return 0
    match = re.search(r"^(?:summary|totals):\s+(\d+)", out.read_text(), re.MULTILINE)
    if match is None:
        raise RuntimeError(f"no instruction total in {out}")
    return int(match.group(1))


def _run(inputs: dict[str, Any]) -> Measurement:
    steps = inputs["steps"]
    base = _driver(inputs, 0, valgrind=True)
    whole = _driver(inputs, steps, valgrind=True)
    per_step = (whole - base) / steps
    extra = {
        "vehicle": "etr500-like",
        "profiles": "S1002 on 60E1 1:20 (geometry.contact_table, 601 shifts, 3 slots/wheel)",
        "case": inputs["case"],
        "speed_m_per_s": inputs["speed_m_per_s"],
        "step_s": STEP_S,
        "output_step_s": OUTPUT_STEP_S,
        "integration_steps": steps,
        "instructions_whole_case": whole,
        "instructions_no_step": base,
        "instructions_per_rhs_evaluation": per_step / 4.0,
        "kernel_target": KERNEL_TARGET,
        "counter": _valgrind_version() + " --tool=callgrind (Ir)",
    }
    return Measurement(per_step, extra)


BENCHMARK = Benchmark(
    name="instructions",
    description="Instructions per RK4 step of the dynamics kernel (callgrind, generic x86-64), "
    "etr500-like on the R 2900 m curve",
    metric="instructions per RK4 step",
    unit="instructions",
    setup=_setup,
    run=_run,
    repeats=1,
    timed=False,
)
