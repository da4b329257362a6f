"""A mend to Snakemake's local job scheduler: at most one re-evaluation timer pending.

Snakemake 9's job scheduler, with its default ``--max-jobs-per-timespan 100/1s``, arms a timer
of one timespan at the end of every scheduling pass that leaves jobs waiting for a core, so that
it looks again once the rate limit has let go; the pass that timer triggers arms another. Each
job's start and finish adds such a chain, so after k events the scheduler makes k passes a
second, and each pass stats and hashes every input of every waiting job (about forty code files
each here). On this pipeline's hundred-odd jobs on 2 cores that was thousands of passes and
about a sixth of a run's CPU (upstream: snakemake/snakemake#3744, open). One pending timer
re-evaluates the same: a pass looks at every ready job, whoever triggered it.
"""

from __future__ import annotations

import threading
from typing import Any


def schedule_reevaluation(scheduler: Any, delay: float) -> None:
    """Release the scheduler's semaphore after ``delay`` s, unless a release is already pending.

    Parameters
    ----------
    scheduler
        A ``snakemake.scheduling.job_scheduler.JobScheduler`` (its ``_open_jobs`` semaphore).
    delay
        Seconds until the next scheduling pass.
    """
    pending = getattr(scheduler, "_aptrack_timer", None)
    if pending is not None and pending.is_alive():
        return
    timer = threading.Timer(delay, scheduler._open_jobs.release)
    timer.daemon = True  # a pending pass never holds the process at its exit
    scheduler._aptrack_timer = timer
    timer.start()


def one_reevaluation_timer() -> bool:
    """Install :func:`schedule_reevaluation` in Snakemake's job scheduler.

    Returns whether it is in place: False, and Snakemake left as it is, if its scheduler no
    longer has the method this replaces.
    """
    from snakemake.scheduling import job_scheduler

    cls = job_scheduler.JobScheduler
    if not hasattr(cls, "_schedule_reevalutation"):  # sic: Snakemake's spelling
        return False
    cls._schedule_reevalutation = schedule_reevaluation
    return True
