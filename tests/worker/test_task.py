"""The worker task in-process, on Celery's in-memory broker: the continuation's message."""

from __future__ import annotations

import itertools
from collections.abc import Iterator
from dataclasses import dataclass, field
from typing import Any

import pytest
from celery import Celery
from sqlalchemy.exc import OperationalError
from sqlalchemy.exc import TimeoutError as PoolTimeoutError

from app.db.engine import make_engine, make_session_factory
from app.db.migrate import upgrade
from app.db.models import Owner, Simulation
from app.jobs.dispatch import SIMULATE_TASK
from app.spec import parse_spec
from tests.app.conftest import make_settings, quick_spec
from worker import tasks

_JOB_IDS = itertools.count(1)


@dataclass
class Worker:
    """One Celery app with the task registered (once: Celery's tasks are shared by name)."""

    app: Celery
    url: str
    sent: list[tuple[str, list[Any]]] = field(default_factory=list)

    def new_job(self) -> str:
        job_id = f"sim_{next(_JOB_IDS)}"
        engine = make_engine(self.url)
        with make_session_factory(engine).begin() as session:
            if session.get(Owner, "own_1") is None:
                session.add(Owner(id="own_1", name="alice"))
                session.flush()
            document = parse_spec(quick_spec()).model_dump(mode="json")
            session.add(Simulation(id=job_id, owner_id="own_1", spec=document, status="queued"))
        engine.dispose()
        return job_id

    def run(self, job_id: str, after_iteration: int) -> str:
        result: str = self.app.tasks[SIMULATE_TASK].apply(args=[job_id, after_iteration]).get()
        return result


@pytest.fixture(scope="module")
def module_worker(tmp_path_factory: pytest.TempPathFactory) -> Worker:
    tmp_path = tmp_path_factory.mktemp("worker")
    url = f"sqlite:///{tmp_path / 'profcon.sqlite'}"
    upgrade(url)
    app = Celery("profcon-test-task", broker="memory://")
    tasks.register(app, make_settings(url, tmp_path))
    return Worker(app, url)


@pytest.fixture
def worker(module_worker: Worker, monkeypatch: pytest.MonkeyPatch) -> Iterator[Worker]:
    sent = module_worker.sent
    monkeypatch.setattr(
        module_worker.app, "send_task", lambda name, args, **_: sent.append((name, list(args)))
    )
    monkeypatch.setattr(tasks, "CONTINUATION_READ_DELAYS_S", (0.0, 0.0))
    yield module_worker
    sent.clear()


def _down(*_args: Any) -> None:
    raise OperationalError("SELECT", {}, ConnectionRefusedError("the database is down"))


def _pool_exhausted(*_args: Any) -> None:
    raise PoolTimeoutError("QueuePool limit of size 5 overflow 10 reached")


def test_the_continuation_carries_the_iterations_done(worker: Worker) -> None:
    job = worker.new_job()
    assert worker.run(job, 0) == "continue"
    assert worker.sent == [(SIMULATE_TASK, [job, 1])]


def test_a_database_down_for_one_read_still_sends_the_continuation(
    worker: Worker, monkeypatch: pytest.MonkeyPatch
) -> None:
    # the read after the commit used to raise out of the task: the job then waited for the
    # reaper's next pass, and the worker logged a traceback for a committed iteration
    calls = {"n": 0}
    read = tasks.iterations_done

    def flaky(*args: Any) -> int | None:
        calls["n"] += 1
        if calls["n"] == 1:
            _down()
        return read(*args)

    monkeypatch.setattr(tasks, "iterations_done", flaky)
    job = worker.new_job()
    assert worker.run(job, 0) == "continue"
    assert calls["n"] == 2
    assert worker.sent == [(SIMULATE_TASK, [job, 1])]


@pytest.mark.parametrize("failure", [_down, _pool_exhausted], ids=["refused", "pool"])
def test_a_database_that_stays_down_leaves_the_job_to_the_reaper(
    worker: Worker,
    monkeypatch: pytest.MonkeyPatch,
    caplog: pytest.LogCaptureFixture,
    failure: Any,
) -> None:
    # any error the API answers 503 to (app.db.engine.database_unavailable), not only
    # OperationalError: a pool with no connection free is one (a review)
    monkeypatch.setattr(tasks, "iterations_done", failure)
    job = worker.new_job()
    assert worker.run(job, 0) == "continue"  # the iteration is committed: no error, no retry
    assert worker.sent == []
    assert "a reaper will dispatch it again" in caplog.text
