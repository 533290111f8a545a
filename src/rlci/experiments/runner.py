"""The runner: expand an experiment into jobs, skip those already stored, run the rest.

``run_experiment`` records the full configuration in the store before the first job,
submits every job that is not yet done to an executor, and writes each job in one
transaction as soon as it completes. A job that raises (or a worker that dies) is
stored as ``failed`` with its traceback, a job with diverged runs as ``diverged``; the
other jobs go on, and the outcome names every failure. Running the same command again
resumes: done jobs are skipped, failed ones retried.
"""

from __future__ import annotations

import os
import sys
import time
import traceback
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

from rlci.experiments.executors import Executor, FutureLike, SerialExecutor
from rlci.experiments.spec import Experiment, Job, JobResult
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
    return JobOutcome(job.key, result, error, started_at, time.perf_counter() - clock,
                      worker_name())


@dataclass(frozen=True)
class JobFailure:
    """A failed or diverged job: its id, status and the last line of its traceback."""

    job_id: str
    status: str
    message: str


@dataclass(frozen=True)
class RunOutcome:
    """The result of :func:`run_experiment`."""

    experiment: str
    config_id: str
    n_jobs: int
    n_skipped: int
    n_done: int
    failures: tuple[JobFailure, ...]
    seconds: float

    @property
    def ok(self) -> bool:
        """True when every job is done and none failed or diverged."""
        return not self.failures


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
        key=job.key, experiment=job.experiment, setting=job.setting, runs=job.runs,
        seed=job.seed, episodes=job.episodes, status=status, started_at=outcome.started_at,
        seconds=outcome.seconds, worker=outcome.worker, traceback=outcome.traceback,
        result=result,
    )


def _lost(job: Job, err: BaseException) -> JobOutcome:
    """An outcome for a job whose worker failed outside the job (e.g. a killed process)."""
    text = "".join(traceback.format_exception(err))
    return JobOutcome(job.key, None, text, time.time(), 0.0, "unknown")


def _failure(job: Job, record: JobRecord) -> JobFailure:
    """A :class:`JobFailure` from a stored failed or diverged job."""
    if record.status == "diverged" and record.result is not None:
        message = f"runs {list(record.result.diverged)} diverged (non-finite weights)"
    else:
        lines = (record.traceback or "").strip().splitlines()
        message = lines[-1] if lines else "unknown error"
    return JobFailure(job.id, record.status, message)


def _progress(total: int, experiment: str, quiet: bool) -> Any:
    """A tqdm bar over jobs with an ETA; disabled if quiet or stderr is not a terminal."""
    from tqdm.auto import tqdm

    disable = quiet or not sys.stderr.isatty()
    return tqdm(total=total, desc=experiment, unit="job", disable=disable, dynamic_ncols=True,
                file=sys.stderr)


def run_experiment(
    experiment: Experiment,
    out_dir: str | os.PathLike[str],
    *,
    executor: Executor | None = None,
    quiet: bool = False,
    argv: Sequence[str] = (),
) -> RunOutcome:
    """Run every job of ``experiment`` not yet done in ``out_dir/results.sqlite``.

    Parameters
    ----------
    experiment : Experiment
        The (variant of the) experiment to run, overrides already applied.
    out_dir : path
        Output folder; the database is created there if needed.
    executor : Executor, optional
        Where jobs run (default: serially in this process). The caller owns it.
    quiet : bool
        No progress bar (it is also off when stderr is not a terminal).
    argv : sequence of str
        The command line, recorded with the session.

    Returns
    -------
    RunOutcome
        Counts, elapsed seconds and the failed or diverged jobs.
    """
    executor = executor or SerialExecutor()
    clock = time.perf_counter()
    jobs = experiment.jobs()
    with ResultsStore.open(out_dir) as store:
        config_id, session_id = store.record_config(experiment, executor=executor.name,
                                                    argv=argv)
        done = store.done_keys([job.key for job in jobs])
        pending = [job for job in jobs if job.key not in done]
        failures: list[JobFailure] = []
        n_done = 0
        bar = _progress(len(pending), experiment.name, quiet)
        try:
            futures: dict[FutureLike, Job] = {
                executor.submit(execute_job, job): job for job in pending}
            for future in executor.as_completed(list(futures)):
                job = futures[future]
                try:
                    outcome: JobOutcome = future.result()
                except Exception as err:  # the worker, not the job, failed
                    outcome = _lost(job, err)
                record = _record(job, outcome)
                store.write_job(record, session_id=session_id)
                if record.status == "done":
                    n_done += 1
                else:
                    failures.append(_failure(job, record))
                bar.update(1)
                bar.set_postfix(failed=len(failures), refresh=False)
        finally:
            bar.close()
            store.finish_session(session_id, n_done=n_done, n_failed=len(failures))
    return RunOutcome(experiment.name, config_id, len(jobs), len(jobs) - len(pending), n_done,
                      tuple(failures), time.perf_counter() - clock)
