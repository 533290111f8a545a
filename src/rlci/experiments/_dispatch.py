"""How the runner dispatches jobs: claims, submissions, results, a pool that breaks.

The private half of :mod:`rlci.experiments.runner`: what a worker sends back for a job
(:class:`JobOutcome`), how a job's outcome becomes the store's row, and :class:`Dispatch`,
which keeps a few more jobs than workers in flight, claims each in the store just
before submitting it, waits for the jobs another run holds and reruns the jobs of a
broken worker pool.
"""

from __future__ import annotations

import time
import traceback
from collections import deque
from dataclasses import dataclass, field

from rlci.experiments._progress import RunProgress
from rlci.experiments.executors import Executor, FutureLike
from rlci.experiments.experiment import Experiment
from rlci.experiments.jobs import Job, JobResult
from rlci.experiments.store import JobRecord, ResultsStore, worker_name


@dataclass(frozen=True)
class JobOutcome:
    """What a worker sends back for one job: the result or the traceback, and timing."""

    key: str
    result: JobResult | None
    traceback: str | None
    started_at: float
    seconds: float
    worker: str


def execute_job(job: Job) -> JobOutcome:
    """Run ``job.fn(job)`` and catch any exception as a traceback (runs in the worker)."""
    started_at = time.time()
    clock = time.perf_counter()
    try:
        result: JobResult | None = job.fn(job)
        error = None
    except Exception:
        result, error = None, traceback.format_exc()
    return JobOutcome(
        job.key, result, error, started_at, time.perf_counter() - clock, worker_name()
    )


@dataclass(frozen=True)
class JobFailure:
    """A failed or diverged job: its id, status and the last line of its traceback."""

    job_id: str
    status: str
    message: str


def _record(job: Job, outcome: JobOutcome) -> JobRecord:
    """The store's row for a finished job."""
    result = outcome.result
    if result is None:
        status = "failed"
    elif result.diverged:
        status = "diverged"
    else:
        status = "done"
    return JobRecord(
        key=job.key,
        experiment=job.experiment,
        setting=job.setting,
        runs=job.runs,
        seed=job.seed,
        episodes=job.episodes,
        status=status,
        started_at=outcome.started_at,
        seconds=outcome.seconds,
        worker=outcome.worker,
        traceback=outcome.traceback,
        result=result,
        config_id=job.config,
    )


def _lost(job: Job, err: BaseException) -> JobOutcome:
    """An outcome for a job whose worker failed outside the job (e.g. a killed process)."""
    text = "".join(traceback.format_exception(err))
    return JobOutcome(job.key, None, text, time.time(), 0.0, "unknown")


def stored_divergence(job: Job, runs: list[int]) -> JobFailure:
    """The failure of a job an earlier run stored as diverged (not rerun: deterministic)."""
    return JobFailure(
        job.id,
        "diverged",
        f"runs {runs} diverged (non-finite weights; stored by an earlier run, and a rerun "
        "computes the same: change the setting or the seed)",
    )


def _failure(job: Job, record: JobRecord) -> JobFailure:
    """A :class:`JobFailure` from a stored failed or diverged job."""
    if record.status == "diverged" and record.result is not None:
        message = f"runs {list(record.result.diverged)} diverged (non-finite weights)"
    else:
        lines = (record.traceback or "").strip().splitlines()
        message = lines[-1] if lines else "unknown error"
    return JobFailure(job.id, record.status, message)


@dataclass
class Tally:
    """Per-experiment bookkeeping of one call of ``run_experiments``."""

    experiment: Experiment
    config_id: str
    session_id: int
    n_jobs: int
    n_skipped: int
    pending: int
    n_done: int = 0
    failures: list[JobFailure] = field(default_factory=list)
    seconds: float = 0.0
    finished: bool = False
    stored_failures: list[JobFailure] = field(default_factory=list)
    """Jobs skipped because an earlier run stored them as diverged: deterministic, so a
    rerun reports them again (and fails again) rather than calling the experiment done."""


_WAIT_SECONDS = 0.5
"""How often a run that has nothing left of its own checks on jobs another run claimed."""

_WAIT_NOTICE_SECONDS = 60.0
"""How often a waiting run says (on stderr) which sessions it waits for."""


class Dispatch:
    """One call of ``run_experiments``: claims, submissions and results."""

    def __init__(
        self, store: ResultsStore, executor: Executor, clock: float, progress: RunProgress
    ) -> None:
        self.store = store
        self.executor = executor
        self.clock = clock
        self.progress = progress
        self.capacity = max(1, executor.n_workers) + 1
        # Jobs that were in flight when the pool broke, rerun one at a time so that the
        # next break names its job: a job that breaks the pool alone is recorded as
        # failed instead of rebuilding the pool forever.
        self.suspects: deque[tuple[Job, Tally]] = deque()
        self.isolated: str | None = None
        self.noticed = -float("inf")

    def execute(self, work: list[tuple[Job, Tally]], tallies: list[Tally]) -> None:
        """Run ``work`` to the end: submit claimed jobs, store results, wait for others."""
        queue = deque(work)
        elsewhere: list[tuple[Job, Tally]] = []
        in_flight: dict[FutureLike, tuple[Job, Tally]] = {}
        while queue or in_flight or elsewhere or self.suspects:
            self._fill(queue, in_flight, elsewhere)
            if not in_flight:
                if queue or self.suspects:
                    continue
                queue.extend(self._released(elsewhere))
                if not queue and elsewhere:
                    self._notice(elsewhere)
                    time.sleep(_WAIT_SECONDS)
                continue
            future = next(iter(self.executor.as_completed(list(in_flight))))
            job, tally = in_flight.pop(future)
            try:
                outcome: JobOutcome = future.result()
            except Exception as err:  # the worker, not the job, failed
                if self._recover(err, job, tally, in_flight):
                    continue
                outcome = _lost(job, err)
            self._store(job, tally, outcome)
            failed = sum(len(t.failures) for t in tallies)
            self.progress.job_done(tally.experiment.job_weight(job), failed)

    def _fill(
        self,
        queue: deque[tuple[Job, Tally]],
        in_flight: dict[FutureLike, tuple[Job, Tally]],
        elsewhere: list[tuple[Job, Tally]],
    ) -> None:
        """Claim and submit jobs until ``capacity`` are in flight (or none are left)."""
        if self.suspects:
            if not in_flight:
                job, tally = self.suspects.popleft()
                self.isolated = job.key
                in_flight[self.executor.submit(execute_job, job)] = (job, tally)
            return
        self.isolated = None
        while queue and len(in_flight) < self.capacity:
            job, tally = queue.popleft()
            claim = self.store.claim(job.key, tally.session_id)
            if claim == "claimed":
                try:
                    future = self.executor.submit(execute_job, job)
                except Exception as err:  # the pool broke since the last result came back
                    if not self._recover(err, job, tally, in_flight):
                        raise
                    return
                in_flight[future] = (job, tally)
            elif claim == "taken":
                elsewhere.append((job, tally))
            else:  # another run stored it since this one started
                self._skipped(job, tally)

    def _released(self, elsewhere: list[tuple[Job, Tally]]) -> list[tuple[Job, Tally]]:
        """Jobs another run held that are now stored (counted) or free again (returned)."""
        free = []
        done = self.store.done_keys([job.key for job, _ in elsewhere])
        for item in list(elsewhere):
            job, tally = item
            if job.key in done:
                elsewhere.remove(item)
                self._skipped(job, tally)
            elif self.store.claim(job.key, tally.session_id) == "claimed":
                elsewhere.remove(item)
                free.append(item)
        return free

    def _notice(self, elsewhere: list[tuple[Job, Tally]]) -> None:
        """Say what the run waits for: which sessions, where, and until when at most.

        The wait is bounded: a holder that stops beating is taken over when its
        heartbeat is older than the lease (:data:`~rlci.experiments.store.CLAIM_LEASE_SECONDS`).
        """
        clock = time.monotonic()
        if clock - self.noticed < _WAIT_NOTICE_SECONDS:
            return
        self.noticed = clock
        now = time.time()
        holders = self.store.holders([job.key for job, _ in elsewhere])
        shown = "; ".join(holder.describe(now) for holder in holders) or "claims being released"
        self.progress.write(f"rlci: waiting for {len(elsewhere)} job(s) another run holds: {shown}")

    def _recover(
        self,
        err: Exception,
        job: Job,
        tally: Tally,
        in_flight: dict[FutureLike, tuple[Job, Tally]],
    ) -> bool:
        """After a broken pool: rebuild it and rerun its jobs (True), or give up (False)."""
        recover = getattr(self.executor, "recover", None)
        if recover is None or not recover(err):
            return False
        if self.isolated == job.key and not in_flight:  # it broke the pool on its own
            self.isolated = None
            self._store(job, tally, _lost(job, err))
            return True
        self.suspects.extend([(job, tally), *in_flight.values()])
        in_flight.clear()
        return True

    def _skipped(self, job: Job, tally: Tally) -> None:
        """A job stored by another run while this one waited."""
        tally.n_skipped += 1
        self.progress.job_skipped(tally.experiment.job_weight(job))
        self._count(tally)

    def _store(self, job: Job, tally: Tally, outcome: JobOutcome) -> None:
        """Write a finished job and count it."""
        record = _record(job, outcome)
        self.store.write_job(record, session_id=tally.session_id)
        if record.status == "done":
            tally.n_done += 1
        else:
            tally.failures.append(_failure(job, record))
        self._count(tally)

    def _count(self, tally: Tally) -> None:
        """One job of ``tally`` less to wait for; close its session after the last."""
        tally.pending -= 1
        if tally.pending == 0:
            self.finish(tally)

    def finish(self, tally: Tally, *, interrupted: bool = False) -> None:
        """Close an experiment's session."""
        self.store.finish_session(
            tally.session_id,
            n_done=tally.n_done,
            n_failed=len(tally.failures),
            interrupted=interrupted,
        )
        tally.seconds = time.perf_counter() - self.clock
        tally.finished = True
        if not interrupted:
            self.progress.experiment_done(
                tally.experiment.name,
                tally.n_jobs,
                tally.n_skipped,
                len(tally.failures) + len(tally.stored_failures),
                tally.seconds,
            )
