"""The mend to Snakemake's scheduler (aptrack.scheduling): one re-evaluation pending at a time."""

from __future__ import annotations

import threading
import time
from types import SimpleNamespace

from snakemake.scheduling import job_scheduler

from aptrack import scheduling


def test_the_scheduler_keeps_one_reevaluation_pending():
    # The method this replaces still exists in the pinned Snakemake, and is replaced.
    assert scheduling.one_reevaluation_timer()
    assert job_scheduler.JobScheduler._schedule_reevalutation is scheduling.schedule_reevaluation
    fake = SimpleNamespace(_open_jobs=threading.Semaphore(0))
    for _ in range(10):  # ten passes that each leave jobs waiting
        scheduling.schedule_reevaluation(fake, 0.05)
    time.sleep(0.3)
    # One pass follows, not ten (Snakemake's own method arms a timer per call).
    assert fake._open_jobs.acquire(blocking=False)
    assert not fake._open_jobs.acquire(blocking=False)
    scheduling.schedule_reevaluation(fake, 0.01)  # once it has fired, the next call arms anew
    time.sleep(0.1)
    assert fake._open_jobs.acquire(blocking=False)
