"""The embedded dispatcher: the jobs table as the queue, a process pool as the workers.

A thread in the API process claims nothing itself: it finds claimable rows and hands their ids
to a :class:`concurrent.futures.ProcessPoolExecutor` (spawn context: no fork after threads)
whose processes call the same :func:`app.jobs.execute.run_iteration` as the Celery worker.
A finished iteration that says CONTINUE is handed out again. No Redis, no PostgreSQL, no
Celery eager mode (service-notes.md section 3).

A pool process that dies (killed, out of memory) breaks the whole pool: the dispatcher starts
a new one, and the job it was running is claimed again when its lease expires, from its last
stored iteration, as a Celery worker's would be. A pool process whose API process died exits.
"""

from __future__ import annotations

import functools
import logging
import multiprocessing
import os
import threading
import time
from concurrent.futures import (
    BrokenExecutor,
    Executor,
    Future,
    ProcessPoolExecutor,
    ThreadPoolExecutor,
)
from typing import Literal

from sqlalchemy import Engine
from sqlalchemy.orm import Session, sessionmaker

from app.db.engine import make_engine, make_session_factory
from app.jobs.execute import (
    DEFAULT_LIMITS,
    JobLimits,
    Outcome,
    claimable_ids,
    new_worker_id,
    run_iteration,
)
from app.jobs.runner import make_runner

log = logging.getLogger("profcon.local")

_CHILD_ENGINES: dict[str, tuple[Engine, sessionmaker[Session]]] = {}


def run_in_child(
    database_url: str,
    runner_name: str,
    *,
    fake_step_seconds: float,
    threads: int,
    lease_seconds: float,
    max_attempts: int,
    job_id: str,
) -> str:
    """Run one iteration of ``job_id`` in a pool process (engine cached per process)."""
    if database_url not in _CHILD_ENGINES:
        engine = make_engine(database_url)
        _CHILD_ENGINES[database_url] = (engine, make_session_factory(engine))
    factory = _CHILD_ENGINES[database_url][1]
    runner = make_runner(runner_name, fake_step_seconds=fake_step_seconds, threads=threads)
    limits = JobLimits(lease_seconds=lease_seconds, max_attempts=max_attempts)
    result = run_iteration(factory, runner, job_id, worker_id=new_worker_id(), limits=limits)
    return str(result.outcome)


PARENT_POLL_SECONDS = 2.0
"""How often a pool process checks that the API process that started it is alive. [s]"""


def _exit_with_parent(parent_pid: int) -> None:
    """Pool initializer: end this process when ``parent_pid`` is gone (SIGKILLed API).

    A killed parent leaves its pool processes to init, each holding its memory (some 270 MB
    with the kernels loaded) and perhaps a job's lease; the lease then expires as after any
    crash, and the job resumes in the next API process.
    """

    def watch() -> None:
        while os.getppid() == parent_pid:
            time.sleep(PARENT_POLL_SECONDS)
        os._exit(0)

    threading.Thread(target=watch, name="profcon-parent-watch", daemon=True).start()


def _warm_child(seconds: float) -> None:
    """Occupy a fresh pool process briefly so that each warm-up lands in its own process."""
    time.sleep(seconds)


class LocalDispatcher:
    """Feed claimable jobs to a local pool of processes (or threads, for tests).

    Parameters
    ----------
    database_url : str
        The service database.
    runner_name : str
        ``"lifecycle"`` or ``"fake"``.
    workers : int
        Pool size.
    limits : JobLimits
        Lease length and attempt cap.
    poll_seconds : float
        Idle poll period; :meth:`notify` wakes the dispatcher at once. [s]
    executor : {'process', 'thread'}
        Process pool (default) or thread pool (in-process tests).
    fake_step_seconds : float
        Sleep per iteration of the fake runner. [s]
    threads : int
        Mission cases one iteration runs at once (``Settings.job_threads``).
    """

    def __init__(
        self,
        database_url: str,
        runner_name: str,
        *,
        workers: int = 1,
        limits: JobLimits = DEFAULT_LIMITS,
        poll_seconds: float = 0.5,
        executor: Literal["process", "thread"] = "process",
        fake_step_seconds: float = 0.0,
        threads: int = 1,
    ) -> None:
        self.database_url = database_url
        self.runner_name = runner_name
        self.workers = workers
        self.limits = limits
        self.poll_seconds = poll_seconds
        self.executor_kind = executor
        self.fake_step_seconds = fake_step_seconds
        self.threads = threads
        self._wake = threading.Event()
        self._stop = threading.Event()
        self._thread: threading.Thread | None = None
        self._pool: Executor | None = None
        self._engine = make_engine(database_url)
        self._factory = make_session_factory(self._engine)
        self._in_flight: dict[str, Future[str]] = {}
        self._broken = threading.Event()  # a pool process died: the pool takes no more work

    def start(self) -> None:
        """Start the pool and the dispatching thread."""
        self._pool = self._new_pool()
        self._thread = threading.Thread(target=self._loop, name="profcon-dispatcher", daemon=True)
        self._thread.start()
        log.info("local dispatcher started: %d %s worker(s)", self.workers, self.executor_kind)

    def _new_pool(self) -> Executor:
        if self.executor_kind == "thread":
            return ThreadPoolExecutor(max_workers=self.workers)
        context = multiprocessing.get_context("spawn")
        pool = ProcessPoolExecutor(
            max_workers=self.workers,
            mp_context=context,
            initializer=_exit_with_parent,
            initargs=(os.getpid(),),
        )
        # start every process now (spawning costs ~1 s each), not on the first jobs
        for _ in range(self.workers):
            pool.submit(_warm_child, 0.2)
        return pool

    def _replace_broken_pool(self) -> None:
        """Start a new pool in place of one a dead process broke (its futures have failed)."""
        log.error("a pool process died: starting a new pool; its job resumes after its lease")
        broken, self._pool = self._pool, self._new_pool()
        self._broken.clear()
        if broken is not None:
            broken.shutdown(wait=False, cancel_futures=True)

    def alive(self) -> bool:
        """Whether the dispatching thread runs (``/readyz`` reports it)."""
        return self._thread is not None and self._thread.is_alive()

    def notify(self, job_ids: list[str]) -> None:
        """Wake the dispatcher: new jobs were committed."""
        self._wake.set()

    def stop(self) -> None:
        """Stop dispatching; iterations in flight finish (their leases cover a crash)."""
        self._stop.set()
        self._wake.set()
        if self._thread is not None:
            self._thread.join(timeout=30)
        if self._pool is not None:
            self._pool.shutdown(wait=True, cancel_futures=True)
        self._engine.dispose()

    def _done(self, job_id: str, pool: Executor | None, future: Future[str]) -> None:
        try:
            outcome = future.result()
        except BrokenExecutor:  # the process died: the lease expires, the job is claimed again
            log.error("the pool process running job %s died", job_id)
            if pool is self._pool:  # not a late word from a pool replaced already
                self._broken.set()
            outcome = "lost"
        except Exception:  # the lease expires and the job is claimed again (attempt cap)
            log.exception("iteration of job %s raised", job_id)
            outcome = "error"
        log.debug("job %s: %s", job_id, outcome)
        if self._in_flight.get(job_id) is future:  # not the job's next future, resubmitted
            del self._in_flight[job_id]
        self._wake.set()

    def _submit(self, job_id: str) -> None:
        assert self._pool is not None
        if self.executor_kind == "process":
            future = self._pool.submit(
                run_in_child,
                self.database_url,
                self.runner_name,
                fake_step_seconds=self.fake_step_seconds,
                threads=self.threads,
                lease_seconds=self.limits.lease_seconds,
                max_attempts=self.limits.max_attempts,
                job_id=job_id,
            )
        else:
            runner = make_runner(
                self.runner_name, fake_step_seconds=self.fake_step_seconds, threads=self.threads
            )

            def one_iteration() -> str:
                return str(run_iteration(self._factory, runner, job_id, limits=self.limits).outcome)

            future = self._pool.submit(one_iteration)
        self._in_flight[job_id] = future
        future.add_done_callback(functools.partial(self._done, job_id, self._pool))

    def _loop(self) -> None:
        while not self._stop.is_set():
            self._wake.clear()
            try:
                self._dispatch()
            except Exception:  # never let the thread die: nothing would run until a restart
                log.exception("local dispatcher: dispatching failed; trying again")
            self._wake.wait(self.poll_seconds)
        time.sleep(0)  # let callbacks run before shutdown

    def _dispatch(self) -> None:
        if self._broken.is_set():
            self._replace_broken_pool()
        free = self.workers - len(self._in_flight)
        if free <= 0:
            return
        try:
            ids = claimable_ids(self._factory, free, exclude=list(self._in_flight))
        except Exception:
            log.exception("local dispatcher could not read the jobs table")
            return
        for job_id in ids:
            try:
                self._submit(job_id)
            except BrokenExecutor:  # broke since the last look: a new pool, then next round
                self._broken.set()
                return


__all__ = ["LocalDispatcher", "Outcome", "run_in_child"]
