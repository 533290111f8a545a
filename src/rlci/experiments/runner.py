"""The runner: expand an experiment into jobs, skip those already stored, run the rest.

``run_experiment`` records the full configuration in the store before the first job,
submits every job that is not yet done to an executor, and writes each job in one
transaction as soon as it completes. A job that raises is stored as ``failed`` with its
traceback, a job with diverged runs as ``diverged``; the other jobs go on, the outcome
names every failure (``RunOutcome.ok`` is False) and, with ``check=True``,
:class:`JobsFailed` is raised at the end. Running the same command again resumes: done
jobs are skipped, failed ones retried. Jobs are claimed one at a time, so concurrent
runs on one folder split the work.
"""

from __future__ import annotations

import os
import time
from collections.abc import Sequence
from dataclasses import dataclass

from rlci.experiments._dispatch import (
    Dispatch,
    JobFailure,
    Tally,
    stored_divergence,
)
from rlci.experiments._progress import HEARTBEAT_SECONDS, RunProgress
from rlci.experiments.executors import Executor, SerialExecutor
from rlci.experiments.experiment import Experiment
from rlci.experiments.jobs import Job
from rlci.experiments.store import Heartbeat, ResultsStore


@dataclass(frozen=True)
class RunOutcome:
    """The result of :func:`run_experiment`.

    ``failures`` names the jobs that failed or diverged in this call and the jobs an
    earlier call stored as diverged (skipped: diverged jobs are deterministic), so a
    rerun of a diverged experiment is not ``ok`` either and exits as the first run did.
    """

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


class JobsFailed(RuntimeError):
    """Some jobs failed or diverged; ``outcomes`` holds every experiment's outcome.

    Raised by :func:`run_experiment` and :func:`run_experiments` with ``check=True``,
    after every other job has run and been stored, so a script cannot mistake a run
    whose jobs all failed (for instance in workers that could not import its
    ``__main__``) for a finished one.
    """

    def __init__(self, outcomes: Sequence[RunOutcome]) -> None:
        self.outcomes = tuple(outcomes)
        failures = [f for o in self.outcomes for f in o.failures]
        shown = "; ".join(f"{f.job_id} {f.status}: {f.message}" for f in failures[:3])
        more = f" (and {len(failures) - 3} more)" if len(failures) > 3 else ""
        super().__init__(f"{len(failures)} job(s) failed or diverged: {shown}{more}")


def run_experiments(
    experiments: Sequence[Experiment],
    out_dir: str | os.PathLike[str],
    *,
    executor: Executor | None = None,
    quiet: bool = False,
    argv: Sequence[str] = (),
    check: bool = False,
    heartbeat_seconds: float = HEARTBEAT_SECONDS,
) -> list[RunOutcome]:
    """Run every job of every experiment not yet done in ``out_dir/results.sqlite``.

    Pending jobs of all experiments go to the executor most expensive first
    (longest-processing-time-first keeps the cores busy to the end), a few more than it
    has workers at a time; each job is claimed in the store just before it is
    submitted, so two runs on the same folder split the jobs between them instead of
    both running all of them, and each result is written in one transaction as soon as
    it arrives. Jobs another live run holds are waited for, saying on stderr which run
    and until when (a run's heartbeat thread keeps its claims alive; a claim whose
    heartbeat is older than the lease is taken over, whatever its pid says). A worker
    pool that breaks (a worker killed) is rebuilt and its jobs rerun.

    Parameters
    ----------
    experiments : sequence of Experiment
        The (variants of the) experiments to run, overrides already applied.
    out_dir : path
        Output folder; the database is created there if needed.
    executor : Executor, optional
        Where jobs run (default: serially in this process). The caller owns it.
    quiet : bool
        No progress output. Otherwise, on stderr: a progress bar with an ETA when stderr is
        a terminal; off a terminal (a log file, a pipe) a line when the run starts, one per
        finished experiment and a heartbeat line (jobs done, time elapsed, time left)
        every ``heartbeat_seconds``.
    argv : sequence of str
        The command line, recorded with each experiment's session.
    check : bool
        Raise :class:`JobsFailed` (after storing everything) if a job failed or
        diverged. By default the failures are in the returned outcomes: check
        ``outcome.ok`` (the README's example does), as ``rlci run`` does to exit 1.
    heartbeat_seconds : float
        Seconds between two heartbeat lines off a terminal (default 30).

    Returns
    -------
    list of RunOutcome
        Per experiment: counts, wall seconds until its last job, failed or diverged jobs.
    """
    executor = executor or SerialExecutor()
    clock = time.perf_counter()
    with ResultsStore.open(out_dir) as store:
        tallies, work = _plan(store, experiments, executor.name, argv)
        progress = RunProgress(
            len(work),
            sum(t.experiment.job_weight(j) for j, t in work),
            ", ".join(t.experiment.name for t in tallies),
            n_stored=sum(t.n_skipped for t in tallies),
            quiet=quiet,
            heartbeat_seconds=heartbeat_seconds,
        )
        run = Dispatch(store, executor, clock, progress)
        for tally in tallies:
            if tally.pending == 0:
                run.finish(tally)
        interrupted = True
        try:
            with Heartbeat(store.path, [tally.session_id for tally in tallies]):
                run.execute(work, tallies)
            interrupted = False
        except BaseException:
            executor.abort()  # stop the workers now rather than after their jobs
            raise
        finally:
            progress.close()
            for tally in tallies:
                if not tally.finished:
                    run.finish(tally, interrupted=interrupted)
    outcomes = [
        RunOutcome(
            t.experiment.name,
            t.config_id,
            t.n_jobs,
            t.n_skipped,
            t.n_done,
            (*t.stored_failures, *t.failures),
            t.seconds,
        )
        for t in tallies
    ]
    if check and any(not outcome.ok for outcome in outcomes):
        raise JobsFailed(outcomes)
    return outcomes


def _plan(
    store: ResultsStore, experiments: Sequence[Experiment], executor: str, argv: Sequence[str]
) -> tuple[list[Tally], list[tuple[Job, Tally]]]:
    """Record each configuration, open its session; the pending jobs, costliest first."""
    tallies: list[Tally] = []
    work: list[tuple[Job, Tally]] = []
    for experiment in experiments:
        jobs = experiment.jobs()
        config_id, session_id = store.record_config(experiment, executor=executor, argv=argv)
        done = store.done_keys([job.key for job in jobs])
        pending = [job for job in jobs if job.key not in done]
        tally = Tally(
            experiment, config_id, session_id, len(jobs), len(jobs) - len(pending), len(pending)
        )
        diverged = store.diverged_jobs([job.key for job in jobs])
        tally.stored_failures = [
            stored_divergence(job, diverged[job.key]) for job in jobs if job.key in diverged
        ]
        tallies.append(tally)
        work += [(job, tally) for job in pending]
    work.sort(key=lambda item: -item[1].experiment.job_weight(item[0]))
    return tallies, work


def run_experiment(
    experiment: Experiment,
    out_dir: str | os.PathLike[str],
    *,
    executor: Executor | None = None,
    quiet: bool = False,
    argv: Sequence[str] = (),
    check: bool = False,
    heartbeat_seconds: float = HEARTBEAT_SECONDS,
) -> RunOutcome:
    """Run every job of ``experiment`` not yet done (see :func:`run_experiments`).

    With ``check=True`` raises :class:`JobsFailed` if a job failed or diverged; otherwise
    ``outcome.ok`` is False and ``outcome.failures`` names them.
    """
    outcomes = run_experiments(
        [experiment],
        out_dir,
        executor=executor,
        quiet=quiet,
        argv=argv,
        check=check,
        heartbeat_seconds=heartbeat_seconds,
    )
    return outcomes[0]
