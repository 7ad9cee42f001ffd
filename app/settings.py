"""The service's settings, from ``PROFCON_*`` environment variables (pydantic-settings).

With no configuration ProfCon runs embedded: SQLite in ``PROFCON_DATA_DIR`` and a local job
dispatcher. Setting ``PROFCON_DATABASE_URL`` (PostgreSQL) and ``PROFCON_BROKER_URL`` (Redis)
switches to the distributed mode with Celery workers.
"""

from __future__ import annotations

from functools import lru_cache
from pathlib import Path
from typing import Literal

from pydantic import Field
from pydantic_settings import BaseSettings, SettingsConfigDict


def _default_data_dir() -> Path:
    return Path.home() / ".local" / "share" / "profcon"


class Settings(BaseSettings):
    """Typed service settings; every field is read from ``PROFCON_<FIELD>``."""

    model_config = SettingsConfigDict(env_prefix="PROFCON_", env_ignore_empty=True, extra="ignore")

    data_dir: Path = Field(
        default_factory=_default_data_dir,
        description="Directory for the embedded SQLite database and the local API key (the "
        "numba cache is set with NUMBA_CACHE_DIR).",
    )
    database_url: str | None = Field(
        default=None,
        description="SQLAlchemy URL of the database; unset means SQLite in data_dir.",
    )
    broker_url: str | None = Field(
        default=None,
        description="Celery broker URL (Redis); unset means the embedded local dispatcher.",
    )
    runner: Literal["lifecycle", "fake"] = Field(
        default="lifecycle",
        description="Simulation runner: 'lifecycle' is the real life-cycle loop (issue 6); "
        "'fake' is a FAKE deterministic runner for tests and benchmarks of the service only.",
    )
    fake_step_seconds: float = Field(
        default=0.0,
        ge=0.0,
        description="Sleep per iteration of the FAKE runner (tests of leases and kills) [s].",
    )
    lease_seconds: float = Field(
        default=60.0,
        gt=0.0,
        description="Lease a worker holds on a job while it runs one iteration; renewed by a "
        "heartbeat every third of it; another worker may take the job once it expires [s].",
    )
    max_attempts: int = Field(
        default=3,
        ge=1,
        description="Claims of the same iteration (worker lost, infrastructure error) before "
        "the job is failed.",
    )
    reaper_interval_seconds: float = Field(
        default=10.0,
        gt=0.0,
        description="How often workers and the local dispatcher look for expired leases [s].",
    )
    max_queued_per_owner: int = Field(
        default=50,
        ge=1,
        description="Queued or running jobs one owner may have; beyond it POST answers 429.",
    )
    max_body_bytes: int = Field(
        default=8 * 1024 * 1024,
        ge=1024,
        description="Largest request body accepted; larger ones get 413 [bytes].",
    )
    local_workers: int = Field(
        default=1,
        ge=1,
        description="Processes of the embedded dispatcher's pool (embedded mode only).",
    )
    job_threads: int = Field(
        default=1,
        ge=1,
        le=64,
        description="Mission cases one job's iteration runs at once (threads, in the worker or "
        "embedded pool process that runs it). The results are the same for any value; more "
        "threads shorten one job's iterations (a mission has about 10 cases). Lower the "
        "worker's process concurrency to match: processes x job_threads should not exceed "
        "the cores.",
    )
    api_threads: int = Field(
        default=40,
        ge=1,
        le=200,
        description="Worker threads that run the API's (synchronous) routes.",
    )
    key_cache_seconds: float = Field(
        default=30.0,
        ge=0.0,
        description="How long an API process trusts a verified key without asking the "
        "database [s]; a key revoked elsewhere is refused within this time (0: always ask).",
    )
    celery_queue: str = Field(default="sim-long", description="Celery queue of simulation tasks.")
    visibility_timeout_seconds: int = Field(
        default=6 * 3600,
        ge=60,
        description="Redis visibility timeout; one task runs one iteration, far below it [s].",
    )

    @property
    def effective_database_url(self) -> str:
        """The database URL in force: the configured one, or the embedded SQLite file."""
        if self.database_url:
            url = self.database_url
            if url.startswith("postgres://"):
                url = "postgresql+psycopg://" + url.removeprefix("postgres://")
            elif url.startswith("postgresql://"):
                url = "postgresql+psycopg://" + url.removeprefix("postgresql://")
            return url
        return f"sqlite:///{self.data_dir / 'profcon.sqlite'}"

    @property
    def embedded(self) -> bool:
        """Whether jobs run in the local dispatcher (no broker configured)."""
        return self.broker_url is None

    @property
    def local_key_file(self) -> Path:
        """File holding the API key created on the first embedded start."""
        return self.data_dir / "local_api_key"


@lru_cache
def get_settings() -> Settings:
    """Return the process-wide settings (cached; tests clear the cache to override)."""
    return Settings()
