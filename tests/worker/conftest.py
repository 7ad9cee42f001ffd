"""Real-component fixtures of the queue and fault tests (tests marked ``services``).

- :class:`Services`: a PostgreSQL schema of the test, a Celery queue name of the test, the
  ``profcon worker`` / ``profcon serve`` subprocesses it starts (all removed afterwards);
- :class:`OwnRedis`: a ``redis-server`` of the test on a free port (no persistence, a temporary
  directory), which a test may shut down and start again without touching the shared Redis;
- helpers that read a job's row and history, and the reference history of an uninterrupted
  in-process run of the same SPEC (the FAKE runner is deterministic).
"""

from __future__ import annotations

import os
import shutil
import subprocess
import sys
import time
import uuid
from collections.abc import Iterator
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import pytest
from sqlalchemy import select

from app.api.main import create_app
from app.db.engine import make_engine, make_session_factory
from app.db.migrate import upgrade
from app.db.models import IterationRecord, Owner, Simulation
from app.jobs.dispatch import CeleryDispatcher
from app.jobs.execute import Outcome, run_iteration
from app.jobs.fake import FakeRunner
from app.services.keys import create_key
from app.settings import Settings
from app.spec import parse_spec
from tests.app.conftest import TestClient, drop_pg_schema, new_pg_schema
from tests.conftest import _services_required, free_port

PROFCON = str(Path(sys.executable).with_name("profcon"))
LEASE_S = 2.0
STEP_S = 0.4


def _stop(process: subprocess.Popen[bytes]) -> None:
    if process.poll() is None:
        process.terminate()
        try:
            process.wait(timeout=10)
        except subprocess.TimeoutExpired:
            process.kill()
            process.wait()


@dataclass
class Services:
    """PostgreSQL schema + Celery queue of one test, and the processes it started."""

    url: str
    broker: str
    queue: str
    tmp: Path
    processes: list[subprocess.Popen[bytes]] = field(default_factory=list)
    engines: list[Any] = field(default_factory=list)

    def env(self, **extra: str) -> dict[str, str]:
        env = {k: v for k, v in os.environ.items() if not k.startswith("PROFCON_")}
        env.update(
            PROFCON_DATABASE_URL=self.url,
            PROFCON_BROKER_URL=self.broker,
            PROFCON_CELERY_QUEUE=self.queue,
            PROFCON_RUNNER="fake",
            PROFCON_FAKE_STEP_SECONDS=str(STEP_S),
            PROFCON_LEASE_SECONDS=str(LEASE_S),
            PROFCON_REAPER_INTERVAL_SECONDS="0.5",
            PROFCON_DATA_DIR=str(self.tmp),
            **extra,
        )
        return env

    def settings(self) -> Settings:
        return Settings(
            data_dir=self.tmp,
            database_url=self.url,
            broker_url=self.broker,
            celery_queue=self.queue,
            runner="fake",
        )

    def _start(self, command: list[str], log_name: str) -> subprocess.Popen[bytes]:
        with open(self.tmp / log_name, "ab") as log:  # the child keeps its own copy
            process = subprocess.Popen(
                command, env=self.env(), stdout=log, stderr=subprocess.STDOUT
            )
        self.processes.append(process)
        return process

    def start_worker(self, name: str) -> subprocess.Popen[bytes]:
        """``profcon worker --pool solo``: the worker process is the one running the task."""
        return self._start([PROFCON, "worker", "--pool", "solo"], f"{name}.log")

    def start_api(self, port: int, name: str = "api") -> subprocess.Popen[bytes]:
        """``profcon serve`` (uvicorn) on ``port``; returns once /readyz answers 200."""
        import httpx

        process = self._start([PROFCON, "serve", "--port", str(port)], f"{name}.log")
        deadline = time.monotonic() + 30
        while time.monotonic() < deadline:
            if process.poll() is not None:
                pytest.fail(f"profcon serve exited with {process.returncode}; see {name}.log")
            try:
                if httpx.get(f"http://127.0.0.1:{port}/readyz", timeout=1).status_code == 200:
                    return process
            except httpx.HTTPError:
                pass
            time.sleep(0.1)
        pytest.fail(f"profcon serve on port {port} did not become ready")

    def log(self, name: str) -> str:
        return (self.tmp / f"{name}.log").read_text(errors="replace")

    def factory(self) -> Any:
        if not self.engines:
            self.engines.append(make_engine(self.url))
        return make_session_factory(self.engines[0])


def _services(postgres_url: str, broker: str, tmp: Path) -> Iterator[Services]:
    schema, url = new_pg_schema(postgres_url)
    queue = f"profcon-test-{uuid.uuid4().hex[:10]}"
    found = Services(url, broker, queue, tmp)
    try:
        upgrade(url)
        yield found
    finally:
        for process in found.processes:
            _stop(process)
        for engine in found.engines:
            engine.dispose()
        import redis

        try:
            client = redis.Redis.from_url(broker, socket_connect_timeout=2)
            client.delete(queue)
            client.close()
        except redis.RedisError:  # a test's own Redis may be down already
            pass
        drop_pg_schema(postgres_url, schema)


@pytest.fixture
def services(postgres_url: str, redis_url: str, tmp_path: Path) -> Iterator[Services]:
    """PostgreSQL + the shared Redis, with a schema and a queue of this test."""
    yield from _services(postgres_url, redis_url, tmp_path)


class OwnRedis:
    """A ``redis-server`` of one test: free port, no persistence, temporary directory."""

    def __init__(self, tmp: Path) -> None:
        self.port = free_port()
        self.url = f"redis://127.0.0.1:{self.port}/0"
        self.dir = tmp / "redis"
        self.dir.mkdir(parents=True, exist_ok=True)
        self.process: subprocess.Popen[bytes] | None = None

    def start(self) -> None:
        """Start the server on its port and wait until it answers PING."""
        import redis

        command = ["redis-server", "--port", str(self.port), "--bind", "127.0.0.1"]
        command += ["--save", "", "--appendonly", "no", "--dir", str(self.dir)]
        command += ["--logfile", str(self.dir / "redis.log")]
        self.process = subprocess.Popen(command)
        deadline = time.monotonic() + 10
        while time.monotonic() < deadline:
            try:
                client = redis.Redis(port=self.port, socket_connect_timeout=0.5)
                client.ping()
                client.close()
                return
            except redis.RedisError:
                time.sleep(0.05)
        pytest.fail(f"redis-server did not start on port {self.port}")

    def shutdown(self) -> None:
        """``SHUTDOWN NOSAVE``: every queued and unacknowledged message is gone."""
        import redis

        assert self.process is not None
        client = redis.Redis(port=self.port)
        try:
            client.shutdown(nosave=True)
        except redis.ConnectionError:  # the server closes the connection as it exits
            pass
        finally:
            client.close()
        self.process.wait(timeout=10)

    def stop(self) -> None:
        """Stop the server if it runs (teardown)."""
        if self.process is not None:
            _stop(self.process)


@pytest.fixture
def own_redis(tmp_path: Path) -> Iterator[OwnRedis]:
    """A Redis server of this test (skipped, or failed under PROFCON_REQUIRE_SERVICES=1,
    when the ``redis-server`` binary is not installed)."""
    if shutil.which("redis-server") is None:
        message = "redis-server is not installed"
        if _services_required():
            pytest.fail(message + " and PROFCON_REQUIRE_SERVICES is set", pytrace=False)
        pytest.skip(message)
    server = OwnRedis(tmp_path)
    server.start()
    try:
        yield server
    finally:
        server.stop()


@pytest.fixture
def services_own_redis(
    postgres_url: str, own_redis: OwnRedis, tmp_path: Path
) -> Iterator[Services]:
    """PostgreSQL + this test's own Redis as the broker."""
    yield from _services(postgres_url, own_redis.url, tmp_path)


def wait_for(predicate: Any, timeout: float, what: str) -> Any:
    """Poll ``predicate`` every 0.1 s until it is truthy; fail after ``timeout`` [s]."""
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        value = predicate()
        if value:
            return value
        time.sleep(0.1)
    pytest.fail(f"timed out after {timeout} s waiting for {what}")


def job_row(factory: Any, job_id: str) -> Simulation:
    """The job's row, read now."""
    with factory() as session:
        job = session.get(Simulation, job_id)
        assert job is not None
        return job


def mid_iteration(factory: Any, job_id: str, at_least: int) -> bool:
    """Whether ``at_least`` iterations are committed and a worker holds the lease (works)."""
    job = job_row(factory, job_id)
    return job.iteration >= at_least and job.lease_owner is not None


def history_of(factory: Any, job_id: str) -> list[tuple[int, float, Any]]:
    """(iteration, mileage_km, record) of every history row, in order."""
    with factory() as session:
        rows = session.execute(
            select(IterationRecord.iteration, IterationRecord.mileage_km, IterationRecord.record)
            .where(IterationRecord.simulation_id == job_id)
            .order_by(IterationRecord.iteration)
        )
        return [(i, m, r) for i, m, r in rows]


def reference_history(factory: Any, spec: dict[str, Any]) -> list[tuple[int, float, Any]]:
    """The same SPEC run in-process without interruption (the deterministic FAKE runner)."""
    document = parse_spec(spec).model_dump(mode="json")
    with factory.begin() as session:
        session.add(Owner(id="own_ref", name="reference"))
        session.flush()
        session.add(Simulation(id="sim_ref", owner_id="own_ref", spec=document, status="queued"))
    while run_iteration(factory, FakeRunner(), "sim_ref").outcome is not Outcome.DONE:
        pass
    return history_of(factory, "sim_ref")


def submit(services: Services, spec: dict[str, Any]) -> str:
    """POST ``spec`` through an in-process API in Celery mode; return the job id."""
    factory = services.factory()
    key = create_key(factory, "alice")
    app = create_app(services.settings())
    assert isinstance(app.state.dispatcher, CeleryDispatcher)
    with TestClient(app) as client:
        ready = client.get("/readyz").json()
        assert ready["mode"] == "celery" and ready["checks"]["broker"] == "ok", ready
        response = client.post(
            "/api/v1/simulations", json=spec, headers={"Authorization": f"Bearer {key}"}
        )
        assert response.status_code == 202, response.text
        job_id: str = response.json()["id"]
    return job_id


def task_outcomes(log: str) -> list[str]:
    """The return values of the ``profcon.simulate`` tasks a worker log reports, in order."""
    outcomes = []
    for line in log.splitlines():
        if "Task profcon.simulate[" in line and " succeeded in " in line:
            outcomes.append(line.rsplit(":", 1)[1].strip().strip("'"))
    return outcomes
