"""The worker's only task: run one iteration of a job, then enqueue the continuation.

The task takes the job id only and re-reads everything from the database; it is idempotent
(a duplicate delivery claims nothing and returns). Infrastructure errors (database
unreachable) are retried with backoff up to a cap, then the job is failed with a problem
document; simulation errors fail the job at once (no retry). A continuation that cannot be
published (broker down) is left to the reaper: the committed row says the job is runnable.
"""

from __future__ import annotations

from typing import Any

from celery import Celery, signals
from sqlalchemy import Engine
from sqlalchemy.exc import DBAPIError
from sqlalchemy.exc import TimeoutError as PoolTimeoutError
from sqlalchemy.orm import Session, configure_mappers, sessionmaker

from app.db.engine import database_unavailable, make_engine, make_session_factory
from app.jobs.dispatch import SIMULATE_TASK, send_simulate
from app.jobs.execute import (
    JobLimits,
    Outcome,
    fail_job,
    new_worker_id,
    run_iteration,
)
from app.jobs.runner import make_runner
from app.settings import Settings

MAX_RETRIES = 5

_ENGINES: dict[str, tuple[Engine, sessionmaker[Session]]] = {}


def _factory(url: str) -> sessionmaker[Session]:
    # One engine per URL and process. The parent builds it before the pool forks (the
    # database driver is imported once, not in every child's first task) but never connects
    # with it; each child starts with an empty pool of its own (_after_fork).
    if url not in _ENGINES:
        engine = make_engine(url)
        _ENGINES[url] = (engine, make_session_factory(engine))
    return _ENGINES[url][1]


@signals.worker_process_init.connect(weak=False)  # type: ignore[untyped-decorator]
def _after_fork(**_kwargs: Any) -> None:
    """Give a forked pool process its own connections (SQLAlchemy's multiprocessing recipe)."""
    for engine, _ in _ENGINES.values():
        engine.dispose(close=False)  # forget the parent's pool; never close its sockets


def register(app: Celery, settings: Settings) -> None:
    """Register ``profcon.simulate`` on ``app``."""
    runner = make_runner(
        settings.runner,
        fake_step_seconds=settings.fake_step_seconds,
        threads=settings.job_threads,
    )
    limits = JobLimits(lease_seconds=settings.lease_seconds, max_attempts=settings.max_attempts)
    url = settings.effective_database_url
    worker_id = new_worker_id()
    _factory(url)  # driver imported and mappers configured before the fork, not per child
    configure_mappers()

    @app.task(  # type: ignore[untyped-decorator]
        name=SIMULATE_TASK,
        bind=True,
        acks_late=True,
        reject_on_worker_lost=True,
        max_retries=MAX_RETRIES,
        ignore_result=True,
    )
    def simulate(self: Any, job_id: str, after_iteration: int | None = None) -> str:
        """Run one iteration of ``job_id``; enqueue the next when there is one.

        ``after_iteration``: the iterations the job had done when this message was sent; a
        message for a job that has moved on since does nothing (None: any).
        """
        factory = _factory(url)
        try:
            result = run_iteration(
                factory,
                runner,
                job_id,
                worker_id=f"{worker_id}:{self.request.id}",
                limits=limits,
                after_iteration=after_iteration,
            )
        except (DBAPIError, PoolTimeoutError) as error:
            # the database down (as the API's 503 sees it), not a wrong query: retried
            if not database_unavailable(error):
                raise
            if self.request.retries >= MAX_RETRIES:
                cause = getattr(error, "orig", None) or error
                problem = {
                    "type": "/problems/infrastructure-error",
                    "title": "Simulation failed",
                    "status": 500,
                    "detail": f"database error after {MAX_RETRIES} retries: {cause!r}",
                }
                fail_job(factory, job_id, problem)
                return "failed"
            raise self.retry(exc=error, countdown=min(30, 2**self.request.retries)) from error
        if result.outcome is Outcome.CONTINUE:
            # the iteration is committed; if the broker is down the reaper sends this again
            send_simulate(app, job_id, settings.celery_queue, after_iteration=result.committed)
        return str(result.outcome)
