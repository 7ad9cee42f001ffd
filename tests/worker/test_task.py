"""The worker task in-process, on Celery's in-memory broker: the continuation's message."""

from __future__ import annotations

import itertools
from collections.abc import Iterator
from dataclasses import dataclass, field
from typing import Any

import pytest
from celery import Celery
from sqlalchemy.exc import OperationalError
from sqlalchemy.orm import Session, sessionmaker

from app.db.engine import make_engine, make_session_factory
from app.db.migrate import upgrade
from app.db.models import Owner, Simulation
from app.jobs import execute
from app.jobs.dispatch import SIMULATE_TASK
from app.jobs.execute import IterationResult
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
    yield module_worker
    sent.clear()


def _down(*_args: Any) -> None:
    raise OperationalError("SELECT", {}, ConnectionRefusedError("the database is down"))


def test_the_continuation_carries_the_iterations_done(worker: Worker) -> None:
    job = worker.new_job()
    assert worker.run(job, 0) == "continue"
    assert worker.sent == [(SIMULATE_TASK, [job, 1])]


class DownAfterCommit:
    """A session factory whose database goes down once the iteration has committed."""

    def __init__(self, factory: sessionmaker[Session]) -> None:
        self.factory = factory
        self.down = False

    def __call__(self) -> Session:
        if self.down:
            _down()
        return self.factory()

    def begin(self) -> Any:
        if self.down:
            _down()
        return self.factory.begin()


def test_the_continuation_needs_no_database_after_the_commit(
    worker: Worker, monkeypatch: pytest.MonkeyPatch
) -> None:
    # the count was read back after the commit, a read that could fail with the iteration
    # committed: the job then waited for the reaper (session 20); the commit gives it now
    guarded = DownAfterCommit(tasks._factory(worker.url))
    commit = execute._commit

    def commit_then_down(*args: Any, **kwargs: Any) -> IterationResult:
        result = commit(*args, **kwargs)
        guarded.down = True
        return result

    monkeypatch.setattr(tasks, "_factory", lambda _url: guarded)
    monkeypatch.setattr(execute, "_commit", commit_then_down)
    job = worker.new_job()
    assert worker.run(job, 0) == "continue"
    assert guarded.down
    assert worker.sent == [(SIMULATE_TASK, [job, 1])]
