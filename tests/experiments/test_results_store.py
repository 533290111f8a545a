"""The SQLite store: WAL, configuration first, one transaction per job, SIGKILL-safe."""

from __future__ import annotations

import json
import os
import shutil
import signal
import sqlite3
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

from rlci.experiments import JobResult
from rlci.experiments.reference import REFERENCE
from rlci.experiments.runner import run_experiment
from rlci.experiments.store import JobRecord, ResultsStore

KILL_ARGS = [
    "reference",
    "--quick",
    "--runs",
    "12",
    "--workers",
    "1",
    "--quiet",
    "--set",
    "delay=0.25",
]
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
    return subprocess.Popen(
        [sys.executable, "-m", "rlci", "run", *args, "--out", str(out)],
        stdout=subprocess.DEVNULL,
        stderr=subprocess.PIPE,
        env=env,
    )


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
    experiment = REFERENCE.variant(quick=True).with_overrides({"delay": 0.25}, runs=12)
    assert run_experiment(experiment, uninterrupted, quiet=True).ok
    assert dump(killed) == dump(uninterrupted)
    db = sqlite3.connect(killed / "results.sqlite")
    sessions = db.execute(
        "SELECT finished_at IS NULL, n_done, state FROM sessions ORDER BY session_id"
    ).fetchall()
    db.close()
    # The next run closes the killed session as interrupted, with what it had stored.
    assert sessions == [(0, done_when_killed, "interrupted"), (0, 8 - done_when_killed, "finished")]


def test_the_database_is_wal_and_the_config_is_recorded_before_the_first_job(tmp_path):
    experiment = REFERENCE.variant(quick=True)
    run_experiment(experiment, tmp_path, quiet=True, argv=["rlci", "run", "reference"])
    db = sqlite3.connect(tmp_path / "results.sqlite")
    assert db.execute("PRAGMA journal_mode").fetchone() == ("wal",)
    ((config_id, created),) = db.execute("SELECT config_id, created_at FROM configs").fetchall()
    assert config_id == experiment.config_id()
    first_job = db.execute("SELECT MIN(started_at) FROM jobs").fetchone()[0]
    assert created <= first_job
    argv, executor = db.execute("SELECT argv, executor FROM sessions").fetchone()
    assert (argv, executor) == ('["rlci", "run", "reference"]', "serial")
    db.close()


def test_a_job_is_written_in_one_transaction(tmp_path):
    job = REFERENCE.variant(quick=True).jobs()[0]
    bad = JobResult({"run": np.array([0, 0]), "x": np.array([1.0, object()])})
    record = JobRecord(
        job.key,
        job.experiment,
        job.setting,
        job.runs,
        job.seed,
        job.episodes,
        "done",
        0.0,
        0.0,
        "test",
        None,
        bad,
    )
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


def test_a_float_column_comes_back_as_float64_even_with_a_null(tmp_path):
    job = REFERENCE.variant(quick=True).jobs()[0]
    result = JobResult.from_arrays({"run": [0, 0, 0], "x": [1.0, 2.0, 3.5]})
    record = JobRecord(
        job.key,
        job.experiment,
        job.setting,
        job.runs,
        job.seed,
        job.episodes,
        "done",
        0.0,
        0.0,
        "test",
        None,
        result,
    )
    with ResultsStore.open(tmp_path) as store:
        store.write_job(record)
        ((job_id,),) = store._db.execute("SELECT job_id FROM jobs").fetchall()
        # A store written before NaN was refused holds NULL where a NaN was.
        store._db.execute("UPDATE records SET value = NULL WHERE name = 'x' AND row = 1")
        columns = store.job_records(job_id)
    assert columns["x"].dtype == np.float64
    np.testing.assert_array_equal(columns["x"], [1.0, np.nan, 3.5])
    assert columns["run"].dtype.kind == "i"


def test_the_report_warns_when_a_setting_mixes_rlci_versions(tmp_path):
    from rlci.experiments.report import write_report

    run_experiment(REFERENCE.variant(quick=True), tmp_path, quiet=True)
    db = sqlite3.connect(tmp_path / "results.sqlite")
    db.execute(
        "UPDATE jobs SET rlci_version = '0.0.1' WHERE job_id = (SELECT MIN(job_id) FROM jobs)"
    )
    db.commit()
    db.close()
    with ResultsStore.open_existing(tmp_path) as store:
        data = store.load("reference")
    assert data is not None
    assert list(data.mixed_versions) == ["reference/walk/barrier=3"]
    text = write_report(tmp_path).path.read_text()
    assert "jobs of one setting were computed by different rlci versions" in text
    assert "0.0.1" in text


def test_wall_seconds_counts_overlapping_sessions_once(tmp_path):
    with ResultsStore.open(tmp_path) as store:
        db = store._db
        db.execute("INSERT INTO configs VALUES ('c', 'e', '{}', 'v', 'p', 'n', 0)")
        for started, finished in ((0.0, 10.0), (5.0, 12.0), (20.0, 21.0)):
            db.execute(
                "INSERT INTO sessions (config_id, experiment, executor, argv, host, "
                "started_at, finished_at) VALUES ('c', 'e', 's', '[]', 'h', ?, ?)",
                (started, finished),
            )
        assert store.wall_seconds() == pytest.approx(13.0)


V2_STORE = Path(__file__).parent / "data" / "results_v2.sqlite"
"""Written by rlci before schema 3: three configurations of ``reference`` (runs 4 and 2 with
5 episodes, which share their jobs of runs 0-1, and runs 2 with 3 episodes)."""


def _legacy_values(path: Path) -> dict[tuple[str, str, int, str], list[object]]:
    """(config, setting, first run, column) -> values, read from a schema-2 store by SQL."""
    db = sqlite3.connect(path)
    out: dict[tuple[str, str, int, str], list[object]] = {}
    for config_id, text in db.execute("SELECT config_id, config FROM configs"):
        for key in json.loads(text)["jobs"]:
            row = db.execute("SELECT job_id, setting_id, runs FROM jobs WHERE key = ?", (key,))
            job_id, setting_id, runs = row.fetchone()
            for name, value in db.execute(
                "SELECT name, value FROM records WHERE job_id = ? ORDER BY name, row", (job_id,)
            ):
                first = json.loads(runs)[0]
                out.setdefault((config_id, setting_id, first, name), []).append(value)
    db.close()
    return out


def test_a_schema_2_store_is_migrated_in_one_transaction_and_keeps_every_value(tmp_path):
    from rlci.experiments import _migrate

    shutil.copy(V2_STORE, tmp_path / "results.sqlite")
    legacy = _legacy_values(tmp_path / "results.sqlite")
    sizes = {(c, s, r) for c, s, r, _ in legacy}

    def broken(db, job_id):
        raise RuntimeError("disk full")

    with pytest.MonkeyPatch.context() as patch:
        patch.setattr(_migrate, "pack_job_columns", broken)
        with pytest.raises(RuntimeError, match="disk full"):
            ResultsStore.open_existing(tmp_path)
    db = sqlite3.connect(tmp_path / "results.sqlite")
    assert db.execute("SELECT value FROM meta").fetchone() == ("2",)  # rolled back whole
    db.close()
    assert _legacy_values(tmp_path / "results.sqlite") == legacy

    with ResultsStore.open_existing(tmp_path) as store:
        configs = store.configs("reference")
        datasets = store.load_all("reference")
        version = store._db.execute("SELECT value FROM meta").fetchone()
    assert version == ("3",) and len(configs) == len(datasets) == 3
    old_ids = sorted({c for c, _, _ in sizes})
    assert len(old_ids) == 3
    got: dict[tuple[int, str, int, str], list[object]] = {}
    for data in datasets:
        assert data.missing_jobs == () and data.failed_jobs == ()
        for setting in data.settings:
            runs = setting.records["run"]
            for first in sorted(set(runs.tolist()))[:: data.config["runs_per_job"]]:
                rows = (runs >= first) & (runs < first + data.config["runs_per_job"])
                for name, column in setting.records.items():
                    key = (data.episodes * 100 + data.config["runs"], setting.setting.id, first)
                    got[(*key, name)] = column[rows].tolist()
    by_shape = {}
    db = sqlite3.connect(V2_STORE)
    for config_id, text in db.execute("SELECT config_id, config FROM configs"):
        config = json.loads(text)
        by_shape[config_id] = config["episodes"] * 100 + config["runs"]
    db.close()
    assert got == {(by_shape[c], s, r, n): v for (c, s, r, n), v in legacy.items()}
    # the same command of this rlci finds its jobs done: nothing reruns after the upgrade
    quick = REFERENCE.variant(quick=True)
    again = run_experiment(
        quick.with_overrides({"runs_per_job": 2, "episodes": 5}, runs=4), tmp_path, quiet=True
    )
    assert again.n_skipped == again.n_jobs == 4


def test_a_schema_2_store_on_read_only_media_is_read_as_it_is(tmp_path, monkeypatch):
    from rlci.experiments import store as store_module

    shutil.copy(V2_STORE, tmp_path / "results.sqlite")
    legacy = _legacy_values(tmp_path / "results.sqlite")
    monkeypatch.setattr(store_module, "_read_only", lambda path: True)
    with ResultsStore.open_existing(tmp_path) as store:
        datasets = store.load_all("reference")
    assert sorted(d.config_id for d in datasets) == sorted({c for c, _, _, _ in legacy})
    for data in datasets:
        for setting in data.settings:
            for name, column in setting.records.items():
                expected = [
                    v
                    for (c, s, _, n), values in sorted(legacy.items())
                    if (c, s, n) == (data.config_id, setting.setting.id, name)
                    for v in values
                ]
                assert column.tolist() == expected
    db = sqlite3.connect(tmp_path / "results.sqlite")
    assert db.execute("SELECT value FROM meta").fetchone() == ("2",)  # left as it was
    db.close()
