"""Smoke tests of the foundation: packages import, the CLI answers, services are reachable."""

from __future__ import annotations

import ast
import json
import shutil
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from typer.testing import CliRunner

import profcon_core
from app.cli import cli
from bench import _harness as harness
from bench._harness import Benchmark, Measurement, run_benchmark
from bench._reference_kernels import REFERENCE_NAME, STEPS, reference_workload
from profcon_core import config

REPO = Path(__file__).resolve().parents[1]
runner = CliRunner()


def test_version_matches_package() -> None:
    result = runner.invoke(cli, ["--version"])
    assert result.exit_code == 0
    assert result.output.strip() == f"profcon {profcon_core.__version__}"


def test_help_lists_every_command() -> None:
    result = runner.invoke(cli, ["--help"])
    assert result.exit_code == 0
    for command in ("simulate", "serve", "worker", "db", "keys", "bench", "warmup"):
        assert command in result.output


def test_console_script_is_installed() -> None:
    completed = subprocess.run(
        [str(Path(sys.executable).with_name("profcon")), "--version"],
        capture_output=True,
        text=True,
        check=False,
    )
    assert completed.returncode == 0, completed.stderr
    assert completed.stdout.startswith("profcon ")


def test_unknown_benchmark_is_a_clear_error() -> None:
    result = runner.invoke(cli, ["bench", "no-such-benchmark"])
    assert result.exit_code == 2
    assert "unknown benchmark 'no-such-benchmark'" in result.output


def _fake_benchmark(*, higher_is_better: bool = False) -> Benchmark:
    """Three timed calls giving 3, 1 and 2 (the first call, 99, is the warm-up)."""
    values = iter([99.0, 3.0, 1.0, 2.0])
    return Benchmark(
        name="fake",
        description="a fake benchmark",
        metric="things",
        unit="1",
        setup=lambda: None,
        run=lambda _inputs: Measurement(next(values), {"size": 3}),
        repeats=3,
        higher_is_better=higher_is_better,
    )


def test_benchmark_harness_writes_median_and_spread(tmp_path: Path) -> None:
    result = run_benchmark(_fake_benchmark(), results_dir=tmp_path)
    written = json.loads((tmp_path / "fake.json").read_text())
    assert written == result
    assert (result["value"], result["min"], result["max"], result["repeats"]) == (2.0, 1.0, 3.0, 3)
    assert result["extra"] == {"size": 3}
    for key in ("name", "metric", "unit", "machine"):
        assert key in result


def test_benchmark_harness_reports_the_value_in_reference_units(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    # the reference workload is timed before the first and after every timed call; each
    # call's time divides by the mean of the two references around it (a throughput
    # multiplies), and the figure is the median of those: calls 3, 1, 2 between references
    # 0.2, 0.4, 0.1, 0.3 give 3 / 0.3, 1 / 0.25, 2 / 0.2 = 10, 4, 10
    references = iter(())
    monkeypatch.setattr(harness, "_time_reference", lambda: next(references))
    for higher_is_better, expected in ((False, [10.0, 4.0, 10.0]), (True, [0.9, 0.25, 0.4])):
        references = iter([0.2, 0.4, 0.1, 0.3])
        benchmark = _fake_benchmark(higher_is_better=higher_is_better)
        reference = run_benchmark(benchmark, results_dir=tmp_path)["reference"]
        assert reference["seconds"] == [0.2, 0.4, 0.1, 0.3]
        assert reference["median_s"] == pytest.approx(0.25)
        assert reference["values_in_reference_units"] == pytest.approx(expected)
        assert reference["value_in_reference_units"] == pytest.approx(sorted(expected)[1])
        assert reference["workload"] == REFERENCE_NAME


def test_a_count_benchmark_has_no_warm_up_and_no_reference(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    # an instruction count does not move with the machine's speed: every call is a measured
    # call, and no reference is timed
    def no_reference() -> float:
        raise AssertionError("a count benchmark timed the reference")

    monkeypatch.setattr(harness, "_time_reference", no_reference)
    values = iter([5.0, 7.0])
    benchmark = Benchmark(
        name="count",
        description="a count",
        metric="instructions per step",
        unit="instructions",
        setup=lambda: None,
        run=lambda _inputs: Measurement(next(values)),
        repeats=2,
        timed=False,
    )
    result = run_benchmark(benchmark, results_dir=tmp_path)
    assert result["values"] == [5.0, 7.0] and result["reference"] is None
    assert json.loads((tmp_path / "count.json").read_text())["reference"] is None


def test_the_instruction_driver_reads_back_the_kernel_arguments(tmp_path: Path) -> None:
    from bench._instruction_driver import load_arguments, save_arguments

    arguments = (np.arange(3.0), 0.5, 7, np.zeros((2, 2), dtype=np.bool_), 1e-3)
    path = str(tmp_path / "arguments.npz")
    save_arguments(path, arguments)
    loaded = load_arguments(path)
    assert [type(a) for a in loaded] == [np.ndarray, float, int, np.ndarray, float]
    assert loaded[1:3] == [0.5, 7] and loaded[4] == 1e-3
    np.testing.assert_array_equal(loaded[0], arguments[0])
    assert loaded[3].dtype == np.bool_ and loaded[3].shape == (2, 2)


def test_the_reference_workload_has_not_changed() -> None:
    # bench/_reference_kernels.py must never change (a new one takes a new REFERENCE_NAME):
    # its checksum after 10,000 steps, as computed when it was written (the host and the
    # generic CPU targets agree to 7e-15)
    assert reference_workload(10_000) == pytest.approx(-0.9959800729342547, rel=1e-12)
    assert REFERENCE_NAME == "rk4-duffing-chain-24x600000/1" and STEPS == 600_000


def _decorator_calls(tree: ast.AST) -> list[ast.Call]:
    calls = []
    for node in ast.walk(tree):
        if isinstance(node, ast.FunctionDef):
            calls.extend(d for d in node.decorator_list if isinstance(d, ast.Call))
    return calls


def test_no_kernel_sets_its_own_numba_flags() -> None:
    # STYLE.md §4: every kernel takes its flags from profcon_core.config (cache=True, fastmath
    # policy); a hard-coded njit(...) or fastmath= anywhere in the core is a defect.
    offenders = []
    for path in (REPO / "profcon_core").rglob("*.py"):
        if path.name == "config.py":
            continue
        source = path.read_text(encoding="utf-8")
        tree = ast.parse(source)
        for node in ast.walk(tree):
            if isinstance(node, ast.keyword) and node.arg == "fastmath":
                offenders.append(f"{path}:{node.value.lineno}: fastmath=")
            if isinstance(node, ast.Attribute) and node.attr in ("njit", "jit", "vectorize"):
                offenders.append(f"{path}:{node.lineno}: numba.{node.attr}")
            if isinstance(node, ast.ImportFrom) and node.module == "numba":
                names = {alias.name for alias in node.names}
                if names & {"njit", "jit", "vectorize"}:
                    offenders.append(f"{path}:{node.lineno}: from numba import ...")
    assert not offenders, "use profcon_core.config.kernel instead:\n" + "\n".join(offenders)


def test_every_kernel_module_warms_up() -> None:
    from profcon_core.warmup import warm_up

    timings = warm_up()
    assert all(seconds >= 0.0 for seconds in timings.values())


@pytest.mark.services
def test_postgres_is_reachable(postgres_url: str) -> None:
    import sqlalchemy

    engine = sqlalchemy.create_engine(postgres_url)
    try:
        with engine.connect() as connection:
            assert connection.execute(sqlalchemy.text("select 1")).scalar_one() == 1
    finally:
        engine.dispose()


@pytest.mark.services
def test_redis_is_reachable(redis_url: str) -> None:
    import redis

    client = redis.Redis.from_url(redis_url)
    try:
        assert client.ping() is True
    finally:
        client.close()


def test_every_kernel_lives_where_the_cache_digest_looks() -> None:
    # config.kernel_sources_digest names the numba cache after the _*kernels.py files: a
    # kernel defined anywhere else could be inlined into a caller and go stale unseen
    outside = []
    for path in (REPO / "profcon_core").rglob("*.py"):
        if path.name == "config.py" or path.match("_*kernels.py"):
            continue
        if "@kernel" in path.read_text(encoding="utf-8"):
            outside.append(str(path.relative_to(REPO)))
    assert not outside, f"kernels outside _*kernels.py modules: {outside}"


def test_an_edit_to_any_kernel_module_names_a_new_cache(tmp_path: Path) -> None:
    # numba keys a cached kernel on its own file only (a caller keeps a changed callee's old
    # code); the cache directory is named by a digest of every kernel module instead
    package = tmp_path / "pkg"
    shutil.copytree(REPO / "profcon_core", package, ignore=shutil.ignore_patterns("__pycache__"))
    before = config.kernel_sources_digest(package)
    assert before == config.kernel_sources_digest(REPO / "profcon_core")
    kernels = package / "dynamics" / "_dynamics_kernels.py"
    kernels.write_text(kernels.read_text(encoding="utf-8") + "\n# edited\n", encoding="utf-8")
    assert config.kernel_sources_digest(package) != before
    # an edit elsewhere does not throw the compiled kernels away
    (package / "dynamics" / "_dynamics_kernels.py").write_text(
        (REPO / "profcon_core" / "dynamics" / "_dynamics_kernels.py").read_text("utf-8"), "utf-8"
    )
    (package / "lifecycle" / "loop.py").write_text("# edited\n", encoding="utf-8")
    assert config.kernel_sources_digest(package) == before


def test_numba_caches_the_kernels_under_the_digest() -> None:
    from numba.core import config as numba_config

    from profcon_core.wear import _kernels

    assert config.numba_cache_dir().endswith(f"profcon-{config.kernel_sources_digest()}")
    # every kernel of the core is cached there; numba's own setting is left as it was
    cache_path = _kernels.fastsim_accumulate._cache.cache_path
    assert cache_path.startswith(config.numba_cache_dir())
    assert not str(numba_config.CACHE_DIR).endswith(config.numba_cache_dir())
