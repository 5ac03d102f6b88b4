# One re-evaluation timer for Snakemake's scheduler (snakemake 9.27.1, pinned in pyproject.toml).
# With a job rate limiter (always on: the default is 100/1s), every scheduling pass starts a
# threading.Timer that wakes the scheduler again one timespan later, and each finished job starts
# one more such chain (JobScheduler._schedule_reevalutation; snakemake/snakemake PR #3744, open).
# The chains multiply with the jobs done: after 382 jobs of a resumed full run the scheduler woke
# tens of times a second and re-read every ready job's input sizes, 58 % of a core beside two
# crushes. And the timers are not daemon threads, so Snakemake's exit waits for the last one.
# Here the scheduler keeps at most one pending timer, as a daemon: the limiter's state is global,
# so one wake-up after the timespan schedules whatever it allows (docs/workflow.md).
import threading as _threading

try:
    from snakemake.scheduling import job_scheduler as _job_scheduler
except ImportError:  # another Snakemake layout: leave it as it is
    _job_scheduler = None


def _one_reevaluation_timer(self, delay):
    """Start the re-evaluation timer unless one is pending; a daemon, so exit never waits on it."""
    pending = getattr(self, "_bcm_reevaluation_timer", None)
    if pending is not None and pending.is_alive():
        return
    timer = _threading.Timer(delay, self._open_jobs.release)
    timer.daemon = True
    self._bcm_reevaluation_timer = timer
    timer.start()


if _job_scheduler is not None and hasattr(
    _job_scheduler.JobScheduler, "_schedule_reevalutation"
):
    _job_scheduler.JobScheduler._schedule_reevalutation = _one_reevaluation_timer
