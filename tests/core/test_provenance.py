"""Where a result was computed: the environment description and its segments."""

from __future__ import annotations

import json
import os
import subprocess
import sys

from profcon_core import provenance


def test_environment_names_cpu_target_and_versions() -> None:
    env = provenance.environment()
    assert tuple(env) == provenance.ENVIRONMENT_KEYS
    assert all(isinstance(v, str) and v for v in env.values())
    import numba

    assert env["numba"] == numba.__version__


def test_kernel_target_follows_numba_cpu_name() -> None:
    # NUMBA_CPU_NAME=generic compiles for any x86-64 CPU: the record must say so, since
    # generic and host machine code differ in the last digits (docs/lifecycle.md)
    code = "from profcon_core.provenance import kernel_target; print(kernel_target())"
    env = {**os.environ, "NUMBA_CPU_NAME": "generic"}
    out = subprocess.run(
        [sys.executable, "-c", code], env=env, capture_output=True, text=True, check=True
    )
    assert out.stdout.strip() == "generic"
    env.pop("NUMBA_CPU_NAME")
    host = subprocess.run(
        [sys.executable, "-c", code], env=env, capture_output=True, text=True, check=True
    )
    assert host.stdout.strip() not in ("", "generic")


def test_environment_id_changes_with_any_field() -> None:
    env = provenance.environment()
    ident = provenance.environment_id(env)
    assert len(ident) == 12 and ident == provenance.environment_id(dict(reversed(env.items())))
    for key in env:
        assert provenance.environment_id({**env, key: env[key] + "x"}) != ident


def test_segments_split_where_the_environment_changes() -> None:
    a = {**provenance.environment(), "cpu": "CPU A"}
    b = {**provenance.environment(), "cpu": "CPU B"}
    records = [
        {"iteration": 1},  # stored before environments were recorded
        {"iteration": 2, "environment": a},
        {"iteration": 4, "environment": b},  # out of order: grouped by iteration
        {"iteration": 3, "environment": a},
        {"iteration": 5, "environment": b},
    ]
    segments = provenance.environment_segments(records)
    assert [(s["first_iteration"], s["last_iteration"]) for s in segments] == [
        (1, 1),
        (2, 3),
        (4, 5),
    ]
    assert segments[0]["environment_id"] is None and segments[0]["environment"] is None
    assert segments[1]["environment"] == a and segments[2]["environment"] == b
    assert segments[1]["environment_id"] != segments[2]["environment_id"]
    json.dumps(segments)  # what summary.json and the API write
    assert provenance.environment_segments([]) == []
