"""The runner on every executor: identical results, failures recorded, resume."""

from __future__ import annotations

import os
import sqlite3

import numpy as np
import pytest

from rlci.experiments.executors import (
    DaskExecutor,
    ProcessExecutor,
    SchedulerUnreachable,
    SerialExecutor,
    make_executor,
)
from rlci.experiments.reference import REFERENCE
from rlci.experiments.runner import JobsFailed, run_experiment

SMALL = REFERENCE.with_overrides({"episodes": 30, "runs_per_job": 2}, runs=6)
"""2 settings x 3 jobs of 2 runs x 30 episodes: well under a second of work."""


def test_serial_process_and_dask_runs_are_bitwise_identical(tmp_path, dump):
    distributed = pytest.importorskip("distributed")
    serial = run_experiment(SMALL, tmp_path / "serial", executor=SerialExecutor(), quiet=True)
    pool = ProcessExecutor(2)
    try:
        process = run_experiment(SMALL, tmp_path / "process", executor=pool, quiet=True)
    finally:
        pool.shutdown()
    with distributed.LocalCluster(
        host="127.0.0.1", n_workers=1, threads_per_worker=2, processes=True, dashboard_address=None
    ) as cluster:
        dask = DaskExecutor(cluster.scheduler_address)
        try:
            assert dask.n_workers == 2
            on_dask = run_experiment(SMALL, tmp_path / "dask", executor=dask, quiet=True)
        finally:
            dask.shutdown()
    for outcome in (serial, process, on_dask):
        assert outcome.ok and outcome.n_done == 6
    reference = dump(tmp_path / "serial")
    assert len(reference["records"]) == 2 * 6 * 30 * 4  # settings x runs x episodes x columns
    assert dump(tmp_path / "process") == reference
    assert dump(tmp_path / "dask") == reference


def test_a_failing_job_is_recorded_and_does_not_stop_the_others(tmp_path):
    experiment = SMALL.with_overrides({"fail_run": 3})
    outcome = run_experiment(experiment, tmp_path, quiet=True, check=False)
    assert not outcome.ok
    assert outcome.n_done == 4
    assert [(f.job_id, f.status) for f in outcome.failures] == [
        ("reference/walk/barrier=3/runs=2-3", "failed"),
        ("reference/walk/barrier=5/runs=2-3", "failed"),
    ]
    assert outcome.failures[0].message == "RuntimeError: reference job asked to fail on run 3"
    db = sqlite3.connect(tmp_path / "results.sqlite")
    rows = db.execute("SELECT status, traceback FROM jobs ORDER BY job_id").fetchall()
    assert [status for status, _ in rows].count("failed") == 2
    assert all(
        "Traceback" in tb and "run_reference_job" in tb for status, tb in rows if status == "failed"
    )
    assert db.execute(
        "SELECT COUNT(*) FROM records r JOIN jobs j USING (job_id) WHERE j.status = 'failed'"
    ).fetchone() == (0,)
    db.close()


def test_failing_jobs_raise_with_check_after_every_other_job_is_stored(tmp_path):
    # With check=True a script that only calls run_experiment cannot miss failed jobs.
    with pytest.raises(JobsFailed, match=r"2 job\(s\) failed or diverged: reference/walk/") as err:
        run_experiment(SMALL.with_overrides({"fail_run": 3}), tmp_path, quiet=True, check=True)
    (outcome,) = err.value.outcomes
    assert outcome.n_done == 4 and len(outcome.failures) == 2
    db = sqlite3.connect(tmp_path / "results.sqlite")
    assert db.execute("SELECT COUNT(*) FROM jobs").fetchone() == (6,)
    db.close()


def test_failed_jobs_are_retried_and_done_jobs_skipped(tmp_path):
    run_experiment(SMALL.with_overrides({"fail_run": 0}), tmp_path, quiet=True, check=False)
    first = run_experiment(SMALL, tmp_path, quiet=True)
    assert (first.n_skipped, first.n_done) == (0, 6)  # fail_run changes the key: new jobs
    again = run_experiment(SMALL, tmp_path, quiet=True)
    assert (again.n_skipped, again.n_done, again.ok) == (6, 0, True)


def test_diverged_runs_are_a_failure_with_their_records_kept(tmp_path):
    outcome = run_experiment(
        SMALL.with_overrides({"diverge_run": 5}), tmp_path, quiet=True, check=False
    )
    assert [(f.job_id, f.status) for f in outcome.failures] == [
        ("reference/walk/barrier=3/runs=4-5", "diverged"),
        ("reference/walk/barrier=5/runs=4-5", "diverged"),
    ]
    assert "runs [5] diverged" in outcome.failures[0].message
    db = sqlite3.connect(tmp_path / "results.sqlite")
    counts = db.execute(
        "SELECT j.diverged, COUNT(*) FROM records r JOIN jobs j USING (job_id)"
        " WHERE j.status = 'diverged' GROUP BY j.job_id"
    ).fetchall()
    db.close()
    assert counts == [("[5]", 2 * 30 * 4)] * 2
    # Diverged jobs are deterministic: a rerun does not repeat them.
    again = run_experiment(
        SMALL.with_overrides({"diverge_run": 5}), tmp_path, quiet=True, check=False
    )
    assert again.n_skipped == 6


def test_make_executor_follows_the_flags():
    assert isinstance(make_executor(workers=1), SerialExecutor)
    pool = make_executor(workers=2)
    try:
        assert isinstance(pool, ProcessExecutor) and pool.n_workers == 2
    finally:
        pool.shutdown()
    with pytest.raises(ValueError, match="workers must be a positive integer; got 0"):
        make_executor(workers=0)
    with pytest.raises(ValueError, match="not both"):
        make_executor(workers=2, scheduler="tcp://127.0.0.1:1")


def test_an_unreachable_scheduler_is_one_clear_error():
    pytest.importorskip("distributed")
    with pytest.raises(
        SchedulerUnreachable,
        match=r"cannot reach the Dask scheduler at "
        r"'tcp://127.0.0.1:9' within 0.5 s",
    ):
        DaskExecutor("tcp://127.0.0.1:9", timeout=0.5)


def test_pool_workers_run_one_blas_thread_and_the_environment_is_restored(monkeypatch):
    monkeypatch.delenv("OPENBLAS_NUM_THREADS", raising=False)
    monkeypatch.setenv("OMP_NUM_THREADS", "3")  # a user's own setting is respected
    pool = ProcessExecutor(1)
    try:
        openblas = pool.submit(os.getenv, "OPENBLAS_NUM_THREADS").result()
        omp = pool.submit(os.getenv, "OMP_NUM_THREADS").result()
    finally:
        pool.shutdown()
    assert (openblas, omp) == ("1", "3")
    assert "OPENBLAS_NUM_THREADS" not in os.environ
    assert os.environ["OMP_NUM_THREADS"] == "3"


def test_diverged_runs_are_left_out_of_every_number_and_counted_in_the_report(tmp_path):
    from rlci.experiments.report import write_report
    from rlci.experiments.store import ResultsStore

    diverging = SMALL.with_overrides({"diverge_run": 5})
    run_experiment(diverging, tmp_path, quiet=True, check=False)
    with ResultsStore.open_existing(tmp_path) as store:
        data = store.load("reference")
    assert data is not None
    for setting_data in data.settings:
        assert setting_data.diverged == (5,)
        assert setting_data.n_runs == 5  # 6 runs, 1 diverged
        steps = setting_data.per_run("steps", data.episodes)
        assert steps.shape == (5, 30)
        rows = setting_data.column("run") != 5
        np.testing.assert_array_equal(steps.ravel(), setting_data.column("steps")[rows])
    assert (data.diverged_runs, data.total_runs) == (2, 12)
    report = write_report(tmp_path)
    assert all(e.n == 5 for e in report.sections[0].summary.values())
    assert "diverged runs excluded (2 of 12)" in report.path.read_text()


def test_every_executor_can_be_aborted():
    SerialExecutor().abort()
    pool = ProcessExecutor(1)
    pool.abort()
    with pytest.raises(RuntimeError):  # the aborted pool accepts no new work
        pool.submit(abs, -1)
