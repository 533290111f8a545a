"""The SQLite store: WAL, configuration first, one transaction per job, SIGKILL-safe."""

from __future__ import annotations

import os
import signal
import sqlite3
import subprocess
import sys
import time

import numpy as np
import pytest

from rlci.experiments.reference import REFERENCE
from rlci.experiments.runner import run_experiment
from rlci.experiments.spec import JobResult
from rlci.experiments.store import JobRecord, ResultsStore

KILL_ARGS = ["reference", "--quick", "--runs", "12", "--workers", "1", "--quiet",
             "--set", "delay=0.25"]
"""8 jobs of 0.25 s each, run in one process: long enough to be killed in the middle."""


def _done_jobs(path) -> int:
    if not path.exists():
        return 0
    db = sqlite3.connect(path)
    try:
        return db.execute("SELECT COUNT(*) FROM jobs WHERE status = 'done'").fetchone()[0]
    except sqlite3.OperationalError:  # schema not created yet
        return 0
    finally:
        db.close()


def _rlci(out, *args: str) -> subprocess.Popen[bytes]:
    env = {**os.environ, "PYTHONWARNINGS": "ignore"}
    return subprocess.Popen([sys.executable, "-m", "rlci", "run", *args, "--out", str(out)],
                            stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, env=env)


@pytest.mark.slow
def test_a_sigkilled_run_resumes_to_exactly_the_uninterrupted_rows(tmp_path, dump):
    killed = tmp_path / "killed"
    process = _rlci(killed, *KILL_ARGS)
    deadline = time.monotonic() + 60
    while _done_jobs(killed / "results.sqlite") < 2 and time.monotonic() < deadline:
        time.sleep(0.02)
    process.send_signal(signal.SIGKILL)
    process.wait(timeout=30)
    assert process.returncode == -signal.SIGKILL
    done_when_killed = _done_jobs(killed / "results.sqlite")
    assert 2 <= done_when_killed < 8
    resumed = _rlci(killed, *KILL_ARGS)
    _, stderr = resumed.communicate(timeout=120)
    assert resumed.returncode == 0, stderr.decode()
    uninterrupted = tmp_path / "uninterrupted"
    experiment = REFERENCE.variant(quick=True).with_overrides({"delay": "0.25"}, runs=12)
    assert run_experiment(experiment, uninterrupted, quiet=True).ok
    assert dump(killed) == dump(uninterrupted)
    db = sqlite3.connect(killed / "results.sqlite")
    sessions = db.execute("SELECT finished_at IS NULL, n_done FROM sessions "
                          "ORDER BY session_id").fetchall()
    db.close()
    assert sessions == [(1, 0), (0, 8 - done_when_killed)]


def test_the_database_is_wal_and_the_config_is_recorded_before_the_first_job(tmp_path):
    experiment = REFERENCE.variant(quick=True)
    run_experiment(experiment, tmp_path, quiet=True, argv=["rlci", "run", "reference"])
    db = sqlite3.connect(tmp_path / "results.sqlite")
    assert db.execute("PRAGMA journal_mode").fetchone() == ("wal",)
    (config_id, created), = db.execute("SELECT config_id, created_at FROM configs").fetchall()
    assert config_id == experiment.config_id()
    first_job = db.execute("SELECT MIN(started_at) FROM jobs").fetchone()[0]
    assert created <= first_job
    argv, executor = db.execute("SELECT argv, executor FROM sessions").fetchone()
    assert (argv, executor) == ('["rlci", "run", "reference"]', "serial")
    db.close()


def test_a_job_is_written_in_one_transaction(tmp_path):
    job = REFERENCE.variant(quick=True).jobs()[0]
    bad = JobResult({"run": np.array([0, 0]), "x": np.array([1.0, object()])})
    record = JobRecord(job.key, job.experiment, job.setting, job.runs, job.seed, job.episodes,
                       "done", 0.0, 0.0, "test", None, bad)
    with ResultsStore.open(tmp_path) as store:
        with pytest.raises(sqlite3.Error):
            store.write_job(record)
        assert store.job_rows() == []  # nothing half-written
        assert store.done_keys([job.key]) == set()


def test_loading_uses_the_latest_configuration_only(tmp_path):
    quick = REFERENCE.variant(quick=True)
    run_experiment(quick.with_overrides(runs=4), tmp_path, quiet=True)
    run_experiment(quick, tmp_path, quiet=True)
    with ResultsStore.open_existing(tmp_path) as store:
        data = store.load("reference")
    assert data is not None
    assert [s.n_runs for s in data.settings] == [quick.runs, quick.runs]
    steps = data.settings[0].per_run("steps", quick.episodes)
    assert steps.shape == (quick.runs, quick.episodes)
    assert data.failed_jobs == () and data.missing_jobs == ()


def test_open_existing_names_the_missing_database(tmp_path):
    with pytest.raises(FileNotFoundError, match="no results database at"):
        ResultsStore.open_existing(tmp_path / "nothing")
