"""Run one iteration of a job: claim with a lease, step the runner, commit, release.

The database row is the source of truth. A worker takes a job with one atomic conditional
UPDATE (``status`` queued or running *and* no live lease), renews the lease with a heartbeat
while the runner works, and writes the new state, the history row, the snapshot and the
progress in one transaction fenced on its lease, so:

- a duplicate delivery finds no claimable row (or a later iteration) and does nothing;
- a killed worker loses only the iteration in flight: its lease expires and any worker resumes
  from the last committed state (the checkpoint), giving the same history;
- a worker whose lease was taken over cannot write (its fenced UPDATE matches no row).

Pattern: service-notes.md section 2.3 (job-row pattern); Celery "Tasks: idempotence" docs.
"""

from __future__ import annotations

import datetime as dt
import json
import logging
import os
import socket
import threading
import time
import uuid
import zlib
from collections.abc import Sequence
from dataclasses import dataclass
from enum import StrEnum
from typing import Any

from sqlalchemy import and_, func, or_, select, update
from sqlalchemy.orm import Session, sessionmaker

from app.db.models import IterationRecord, Simulation, Snapshot, utcnow
from app.jobs.runner import Runner, RunnerError, State

log = logging.getLogger("profcon.jobs")

ACTIVE = ("queued", "running")
TERMINAL = ("succeeded", "failed", "cancelled")


class Outcome(StrEnum):
    """What one call of :func:`run_iteration` did."""

    CONTINUE = "continue"  # an iteration was committed; more remain
    DONE = "done"  # the job reached a terminal status
    SKIPPED = "skipped"  # nothing to do: not claimable (duplicate delivery, live lease, terminal)
    LOST = "lost"  # the lease was taken over meanwhile; nothing written


@dataclass(frozen=True)
class IterationResult:
    """What one call of :func:`run_iteration` did, and the iterations it left committed.

    ``committed``: the job's iteration count as this call's commit wrote it (the one a
    continuation carries); None when the call committed no iteration (SKIPPED, LOST, or a job
    cancelled before its step or failed in it). Known at the commit, so the worker does not
    read it back, a read that could fail after the iteration had committed.
    """

    outcome: Outcome
    committed: int | None = None


@dataclass(frozen=True)
class JobLimits:
    """Lease length [s] and the attempt cap of one iteration."""

    lease_seconds: float = 60.0
    max_attempts: int = 3


DEFAULT_LIMITS = JobLimits()


def new_worker_id() -> str:
    """Return an id naming this process uniquely (host, pid, random suffix)."""
    return f"{socket.gethostname()}:{os.getpid()}:{uuid.uuid4().hex[:6]}"


def pack_state(state: State) -> bytes:
    """Serialise a runner state (JSON, zlib); floats round-trip exactly."""
    return zlib.compress(json.dumps(state, allow_nan=False, separators=(",", ":")).encode())


def unpack_state(blob: bytes) -> State:
    """Inverse of :func:`pack_state`."""
    state: State = json.loads(zlib.decompress(blob))
    return state


def pack_snapshot(snapshot: dict[str, Any]) -> bytes:
    """Serialise a snapshot (JSON, zlib)."""
    return pack_state(snapshot)


def _claimable(now: dt.datetime) -> Any:
    return and_(
        Simulation.status.in_(ACTIVE),
        or_(Simulation.lease_expires_at.is_(None), Simulation.lease_expires_at < now),
    )


def claim(
    factory: sessionmaker[Session],
    job_id: str,
    worker_id: str,
    limits: JobLimits,
    *,
    after_iteration: int | None = None,
) -> bool:
    """Take the lease on ``job_id`` if nobody holds a live one; True when taken.

    ``after_iteration``: take it only if the job has done exactly that many iterations (the
    message was sent for the iteration after them); None takes it whatever it has done.
    """
    now = utcnow()
    condition = _claimable(now)
    if after_iteration is not None:
        condition = and_(condition, Simulation.iteration == after_iteration)
    with factory.begin() as session:
        result = session.execute(
            update(Simulation)
            .where(Simulation.id == job_id, condition)
            .values(
                status="running",
                lease_owner=worker_id,
                lease_expires_at=now + dt.timedelta(seconds=limits.lease_seconds),
                heartbeat_at=now,
                attempt=Simulation.attempt + 1,
                started_at=func.coalesce(Simulation.started_at, now),
                updated_at=now,
            )
            .execution_options(synchronize_session=False)
        )
        return bool(getattr(result, "rowcount", 0) == 1)


def _finish(
    factory: sessionmaker[Session],
    job_id: str,
    worker_id: str,
    *,
    status: str,
    error: dict[str, Any] | None = None,
    reason: str | None = None,
) -> bool:
    now = utcnow()
    with factory.begin() as session:
        result = session.execute(
            update(Simulation)
            .where(Simulation.id == job_id, Simulation.lease_owner == worker_id)
            .values(
                status=status,
                error=error,
                finish_reason=reason,
                finished_at=now,
                updated_at=now,
                lease_owner=None,
                lease_expires_at=None,
            )
            .execution_options(synchronize_session=False)
        )
        return bool(getattr(result, "rowcount", 0) == 1)


class _Heartbeat:
    """Renew the lease every third of its length while an iteration runs (own thread)."""

    def __init__(
        self, factory: sessionmaker[Session], job_id: str, worker_id: str, lease: float
    ) -> None:
        self._args = (factory, job_id, worker_id, lease)
        self._stop = threading.Event()
        self._thread = threading.Thread(target=self._run, name="profcon-heartbeat", daemon=True)

    def _run(self) -> None:
        factory, job_id, worker_id, lease = self._args
        while not self._stop.wait(lease / 3.0):
            now = utcnow()
            try:
                with factory.begin() as session:
                    session.execute(
                        update(Simulation)
                        .where(Simulation.id == job_id, Simulation.lease_owner == worker_id)
                        .values(
                            lease_expires_at=now + dt.timedelta(seconds=lease), heartbeat_at=now
                        )
                        .execution_options(synchronize_session=False)
                    )
            except Exception:  # a missed beat only shortens the lease
                log.exception("heartbeat of job %s failed", job_id)

    def __enter__(self) -> _Heartbeat:
        self._thread.start()
        return self

    def __exit__(self, *_exc: object) -> None:
        self._stop.set()
        self._thread.join()


def _progress(state: State, spec: dict[str, Any], run_seconds: float) -> tuple[float, float | None]:
    stop = spec.get("stop", {})
    by_km = float(state.get("mileage_km", 0.0)) / float(stop.get("max_mileage_km", 5e5))
    by_it = float(state.get("iteration", 0)) / float(stop.get("max_iterations", 2000))
    # the life-cycle runner estimates the share of the life used (flange margins, mileage)
    by_life = float(state.get("progress_fraction", 0.0))
    fraction = min(1.0, max(by_km, by_it, by_life, 0.0))
    eta = run_seconds * (1.0 - fraction) / fraction if fraction > 0.0 else None
    return fraction, eta


def run_iteration(
    factory: sessionmaker[Session],
    runner: Runner,
    job_id: str,
    *,
    worker_id: str | None = None,
    limits: JobLimits = DEFAULT_LIMITS,
    after_iteration: int | None = None,
) -> IterationResult:
    """Claim ``job_id``, run one iteration with ``runner`` and commit it.

    Parameters
    ----------
    factory : sessionmaker
        Session factory of the service database.
    runner : Runner
        The simulation runner (see :mod:`app.jobs.runner`).
    job_id : str
        Id of the simulation.
    worker_id : str, optional
        Lease owner name; a fresh one by default.
    limits : JobLimits
        Lease length and attempt cap.
    after_iteration : int or None
        The iterations the job had done when the message was sent (:func:`claim`): a message
        sent again for a job that has moved on since is a no-op, so a duplicate message cannot
        start a second chain of continuations beside the first. None: any.

    Returns
    -------
    IterationResult
        Its outcome is CONTINUE when more iterations remain (enqueue the continuation, after
        ``committed`` iterations), DONE when the job became terminal, SKIPPED or LOST when this
        delivery had nothing to do.
    """
    worker_id = worker_id or new_worker_id()
    if not claim(factory, job_id, worker_id, limits, after_iteration=after_iteration):
        log.info("job %s not claimable (duplicate delivery or live lease); skipped", job_id)
        return IterationResult(Outcome.SKIPPED)
    with factory() as session:
        job = session.get(Simulation, job_id)
        assert job is not None
        spec, blob, attempt = job.spec, job.state, job.attempt
        cancel, iteration, run_seconds = job.cancel_requested, job.iteration, job.run_seconds
        resume = job.resume_requested and blob is not None
    if cancel:
        _finish(factory, job_id, worker_id, status="cancelled", reason="cancelled")
        return IterationResult(Outcome.DONE)
    if attempt > limits.max_attempts:
        problem = {
            "type": "/problems/attempts-exhausted",
            "title": "Simulation failed",
            "status": 500,
            "detail": f"iteration {iteration + 1} was claimed {attempt} times without "
            f"completing (cap {limits.max_attempts}): workers died or the database failed",
        }
        _finish(factory, job_id, worker_id, status="failed", error=problem)
        return IterationResult(Outcome.DONE)
    started = time.perf_counter()
    try:
        with _Heartbeat(factory, job_id, worker_id, limits.lease_seconds):
            state = unpack_state(blob) if blob is not None else runner.initial_state(spec)
            if resume:  # an extended job: its SPEC has new stop rules
                state = runner.resume(state, spec, _records(factory, job_id))
            reason = runner.finished(state)
            # what the new rules decide on the stored state, told to its last record below
            resumed = (reason, runner.stop_wheel(state)) if resume else None
            record: dict[str, Any] | None = None
            if reason is None:
                state, record = runner.step(state)
                reason = runner.finished(state)
    except RunnerError as error:
        _finish(factory, job_id, worker_id, status="failed", error=error.problem)
        return IterationResult(Outcome.DONE)
    except (ArithmeticError, ValueError, TypeError, KeyError, IndexError) as error:
        problem = {
            "type": "/problems/simulation-error",
            "title": "Simulation failed",
            "status": 500,
            "detail": f"iteration {iteration + 1} failed: {type(error).__name__}: {error}",
        }
        _finish(factory, job_id, worker_id, status="failed", error=problem)
        return IterationResult(Outcome.DONE)
    wall = time.perf_counter() - started
    return _commit(
        factory,
        job_id,
        worker_id,
        spec,
        iteration,
        run_seconds + wall,
        wall,
        state,
        record,
        reason,
        resumed=resumed,
    )


def _commit(
    factory: sessionmaker[Session],
    job_id: str,
    worker_id: str,
    spec: dict[str, Any],
    old_iteration: int,
    run_seconds: float,
    wall: float,
    state: State,
    record: dict[str, Any] | None,
    reason: str | None,
    *,
    resumed: tuple[str | None, str | None] | None = None,
) -> IterationResult:
    """Write the iteration (state, history row, snapshot) if this worker still holds the lease.

    ``resumed``: for the first iteration of an extended job, ``(reason, wheel)`` with what the
    new stop rules decide on the stored state and the wheel whose limit that is (None for a
    cap, or when the run goes on); the last stored record is told the same, so the history
    names a stop, and its wheel, only where the run ended.
    """
    now = utcnow()
    fraction, eta = _progress(state, spec, run_seconds)
    values: dict[str, Any] = {
        "state": pack_state(state),
        "iteration": int(state.get("iteration", old_iteration)),
        "mileage_km": float(state.get("mileage_km", 0.0)),
        "progress_fraction": 1.0 if reason else fraction,
        "eta_seconds": 0.0 if reason else eta,
        "run_seconds": run_seconds,
        "attempt": 0,
        "resume_requested": False,
        "lease_owner": None,
        "lease_expires_at": None,
        "updated_at": now,
    }
    if reason is not None:
        values.update(status="succeeded", finish_reason=reason, finished_at=now)
    with factory.begin() as session:
        result = session.execute(
            update(Simulation)
            .where(
                Simulation.id == job_id,
                Simulation.lease_owner == worker_id,
                Simulation.iteration == old_iteration,
            )
            .values(**values)
            .execution_options(synchronize_session=False)
        )
        if getattr(result, "rowcount", 0) != 1:
            session.rollback()
            log.warning("job %s: lease lost during iteration %d", job_id, old_iteration + 1)
            return IterationResult(Outcome.LOST)
        if resumed is not None:
            last = session.scalar(
                select(IterationRecord).where(
                    IterationRecord.simulation_id == job_id,
                    IterationRecord.iteration == old_iteration,
                )
            )
            if last is not None and "stop_reason" in last.record:
                reason_now, wheel_now = resumed
                last.record = {**last.record, "stop_reason": reason_now, "stop_wheel": wheel_now}
        if record is not None:
            snapshot = record.get("snapshot", {})
            history = {k: v for k, v in record.items() if k != "snapshot"}
            session.add(
                IterationRecord(
                    simulation_id=job_id,
                    iteration=values["iteration"],
                    mileage_km=float(record.get("mileage_km", values["mileage_km"])),
                    wall_seconds=wall,
                    record=history,
                )
            )
            session.add(
                Snapshot(
                    simulation_id=job_id,
                    iteration=values["iteration"],
                    mileage_km=values["mileage_km"],
                    data=pack_snapshot(snapshot),
                )
            )
        if reason is None:
            cancelled = session.execute(
                update(Simulation)
                .where(Simulation.id == job_id, Simulation.cancel_requested.is_(True))
                .values(status="cancelled", finish_reason="cancelled", finished_at=now)
                .execution_options(synchronize_session=False)
            )
            if getattr(cancelled, "rowcount", 0) == 1:
                return IterationResult(Outcome.DONE, values["iteration"])
    outcome = Outcome.DONE if reason is not None else Outcome.CONTINUE
    return IterationResult(outcome, values["iteration"])


def claimable_ids(
    factory: sessionmaker[Session], limit: int, exclude: Sequence[str] = ()
) -> list[str]:
    """Return up to ``limit`` ids of claimable jobs, least recently advanced first."""
    now = utcnow()
    query = select(Simulation.id).where(_claimable(now))
    if exclude:
        query = query.where(Simulation.id.not_in(list(exclude)))
    query = query.order_by(Simulation.updated_at, Simulation.id).limit(limit)
    with factory() as session:
        return list(session.scalars(query))


def expired_lease_ids(factory: sessionmaker[Session]) -> list[str]:
    """Return ids of running jobs whose lease expired (their worker died): re-dispatch them."""
    now = utcnow()
    query = select(Simulation.id).where(
        Simulation.status == "running",
        Simulation.lease_owner.is_not(None),
        Simulation.lease_expires_at < now,
    )
    with factory() as session:
        return list(session.scalars(query))


def stranded_jobs(factory: sessionmaker[Session], idle_seconds: float) -> list[tuple[str, int]]:
    """Return (id, iterations done) of the jobs that may have no message in the broker.

    These are the jobs whose lease expired (the worker died) and the queued or running jobs
    without a lease that have not moved for ``idle_seconds`` (the broker lost the message, or
    the API stopped between its commit and the enqueue): re-dispatch them. A surplus message
    is harmless: the claim makes it a no-op.

    Each is stamped as moved now (``updated_at``) and an expired lease is let go (the claim
    would take it over anyway), so a job waiting its turn in a long queue is sent again once
    per ``idle_seconds``, not at every sweep (every sweep had added one message per waiting
    job; a review counted 8 queued for 2 jobs).
    """
    now = utcnow()
    idle_since = now - dt.timedelta(seconds=idle_seconds)
    expired = and_(Simulation.lease_owner.is_not(None), Simulation.lease_expires_at < now)
    idle = and_(Simulation.lease_owner.is_(None), Simulation.updated_at < idle_since)
    query = select(Simulation.id, Simulation.iteration).where(
        Simulation.status.in_(ACTIVE), or_(expired, idle)
    )
    with factory.begin() as session:
        jobs = [(job_id, int(done)) for job_id, done in session.execute(query)]
        if jobs:
            session.execute(
                update(Simulation)
                .where(Simulation.id.in_([job_id for job_id, _ in jobs]), or_(expired, idle))
                .values(updated_at=now, lease_owner=None, lease_expires_at=None)
                .execution_options(synchronize_session=False)
            )
    return jobs


def _records(factory: sessionmaker[Session], job_id: str) -> list[dict[str, Any]]:
    """Return the job's history records in order (what the runner wrote per iteration)."""
    with factory() as session:
        rows = session.scalars(
            select(IterationRecord.record)
            .where(IterationRecord.simulation_id == job_id)
            .order_by(IterationRecord.iteration)
        )
        return [dict(row) for row in rows]


def fail_job(factory: sessionmaker[Session], job_id: str, problem: dict[str, Any]) -> None:
    """Mark a non-terminal job failed with ``problem`` (retries exhausted)."""
    now = utcnow()
    with factory.begin() as session:
        session.execute(
            update(Simulation)
            .where(Simulation.id == job_id, Simulation.status.in_(ACTIVE))
            .values(
                status="failed",
                error=problem,
                finished_at=now,
                updated_at=now,
                lease_owner=None,
                lease_expires_at=None,
            )
            .execution_options(synchronize_session=False)
        )
