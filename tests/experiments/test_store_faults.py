"""Nothing is trusted, doubled or lost: damaged and foreign stores, concurrent runs,
values beyond the store's range, killed workers and sessions, and the report's files."""

from __future__ import annotations

import hashlib
import json
import os
import re
import signal
import sqlite3
import subprocess
import sys
import threading
import time

import numpy as np
import pytest

from rlci.cli import main
from rlci.experiments import Job, JobResult, Setting
from rlci.experiments.executors import ProcessExecutor, SerialExecutor
from rlci.experiments.reference import REFERENCE, run_reference_job
from rlci.experiments.runner import run_experiment
from rlci.experiments.store import ResultsStore

QUICK = ["reference", "--quick", "--workers", "1", "--quiet"]


def _digest(path) -> str:
    return hashlib.sha256(path.read_bytes()).hexdigest()


def _tables(path) -> set[str]:
    db = sqlite3.connect(path)
    try:
        return {row[0] for row in db.execute("SELECT name FROM sqlite_master WHERE type='table'")}
    finally:
        db.close()


# --------------------------------------------------------------------------- damaged stores


def test_a_corrupted_store_is_not_trusted_for_resume(tmp_path, capsys):
    assert main(["run", *QUICK, "--out", str(tmp_path)]) == 0
    path = tmp_path / "results.sqlite"
    size = path.stat().st_size
    with path.open("r+b") as handle:  # the reproducer: 20,000 random bytes at a third
        handle.seek(size // 3)
        handle.write(np.random.default_rng(0).bytes(20_000))
    capsys.readouterr()
    assert main(["run", *QUICK, "--out", str(tmp_path)]) == 2
    captured = capsys.readouterr()
    assert "already done" not in captured.out
    assert captured.err.count("\n") == 1
    assert re.search(r"damaged|malformed", captured.err)


def test_a_foreign_sqlite_file_is_refused_before_anything_is_written(tmp_path, capsys):
    path = tmp_path / "results.sqlite"
    db = sqlite3.connect(path)
    db.execute("CREATE TABLE jobs (id INTEGER, name TEXT)")
    db.execute("INSERT INTO jobs VALUES (1, 'theirs')")
    db.commit()
    db.close()
    before = _digest(path)
    assert main(["run", *QUICK, "--out", str(tmp_path)]) == 2
    assert "not an rlci results store (its tables: jobs)" in capsys.readouterr().err
    assert main(["report", "--out", str(tmp_path)]) == 2
    assert "not an rlci results store" in capsys.readouterr().err
    assert _digest(path) == before and _tables(path) == {"jobs"}


def test_a_tampered_configuration_makes_report_fail_in_one_line(tmp_path, capsys):
    assert main(["run", *QUICK, "--out", str(tmp_path)]) == 0
    db = sqlite3.connect(tmp_path / "results.sqlite")
    config = json.loads(db.execute("SELECT config FROM configs").fetchone()[0])
    del config["jobs"]
    db.execute("UPDATE configs SET config = ?", (json.dumps(config),))
    db.commit()
    db.close()
    capsys.readouterr()
    assert main(["report", "--out", str(tmp_path)]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1
    assert "recorded configuration" in err and "'jobs' is missing" in err


def test_a_version_1_store_is_migrated_and_resumed(tmp_path):
    run_experiment(REFERENCE.variant(quick=True), tmp_path, quiet=True)
    db = sqlite3.connect(tmp_path / "results.sqlite")
    db.execute("DROP TABLE claims")
    for column in ("pid", "state", "heartbeat"):
        db.execute(f"ALTER TABLE sessions DROP COLUMN {column}")
    db.execute("UPDATE meta SET value = '1' WHERE key = 'schema_version'")
    db.commit()
    db.close()
    again = run_experiment(REFERENCE.variant(quick=True), tmp_path, quiet=True)
    assert again.n_skipped == again.n_jobs
    assert "claims" in _tables(tmp_path / "results.sqlite")


# --------------------------------------------------------------------------- the store's range


def test_values_beyond_the_store_range_are_refused_before_any_job_runs(tmp_path, capsys):
    out = tmp_path / "out"
    assert main(["run", *QUICK, "--seed", str(2**63), "--out", str(out)]) == 2
    assert "at most 9223372036854775807" in capsys.readouterr().err
    assert main(["run", *QUICK, "--set", f"episodes={10**23}", "--out", str(out)]) == 2
    assert "episodes must be an integer in [1, 9223372036854775807]" in capsys.readouterr().err
    assert main(["run", *QUICK, "--set", f"fail_run={10**23}", "--out", str(out)]) == 2
    assert "fit in a signed 64-bit integer" in capsys.readouterr().err
    assert not out.exists()
    with pytest.raises(ValueError, match=r"seed must be an integer in \[0, 9223372036854775807\]"):
        REFERENCE.with_overrides(seed=2**63)
    with pytest.raises(ValueError, match=r"signed 64-bit"):
        Setting.make("e", "g", {"n": -(2**64)})
    with pytest.raises(ValueError, match=r"beyond the results store's signed 64-bit"):
        JobResult.from_arrays({"n": np.array([2**64 - 1], dtype=np.uint64)})


# --------------------------------------------------------------------------- concurrent runs


def _rlci_run(out, *args: str) -> subprocess.Popen[str]:
    return subprocess.Popen(
        [
            sys.executable,
            "-m",
            "rlci",
            "run",
            *QUICK,
            "--runs",
            "12",
            "--set",
            "delay=0.4",
            *args,
            "--out",
            str(out),
        ],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
        env={**os.environ, "PYTHONWARNINGS": "ignore"},
    )


@pytest.mark.slow
def test_two_concurrent_runs_on_one_folder_split_the_jobs(tmp_path, dump):
    first, second = _rlci_run(tmp_path), _rlci_run(tmp_path)
    outputs = [process.communicate(timeout=300) for process in (first, second)]
    assert [process.returncode for process in (first, second)] == [0, 0], outputs
    ran = [int(re.search(r"(\d+) run,", out).group(1)) for out, _ in outputs]  # type: ignore[union-attr]
    assert sum(ran) == 8 and min(ran) >= 1  # 8 jobs in all, each run exactly once
    db = sqlite3.connect(tmp_path / "results.sqlite")
    workers = db.execute("SELECT COUNT(DISTINCT worker), COUNT(*) FROM jobs").fetchone()
    claims = db.execute("SELECT COUNT(*) FROM claims").fetchone()
    db.close()
    assert workers == (2, 8) and claims == (0,)
    experiment = REFERENCE.variant(quick=True).with_overrides({"delay": 0.4}, runs=12)
    alone = tmp_path / "alone"
    run_experiment(experiment, alone, quiet=True)
    assert dump(tmp_path) == dump(alone)


def test_a_job_claimed_by_a_live_run_is_left_to_it_and_a_dead_runs_claim_is_taken(tmp_path):
    experiment = REFERENCE.variant(quick=True)
    key = experiment.jobs()[0].key
    with ResultsStore.open(tmp_path) as store:
        _, live = store.record_config(experiment, executor="serial", argv=())
        _, other = store.record_config(experiment, executor="serial", argv=())
        assert store.claim(key, live) == "claimed"
        assert store.claim(key, other) == "taken"  # this process is alive
        store._db.execute("UPDATE sessions SET pid = ? WHERE session_id = ?", (_dead_pid(), live))
        assert store.claim(key, other) == "claimed"


def _plant_foreign_claims(out, experiment, *, age: float) -> tuple[int, subprocess.Popen[bytes]]:
    """Claims on every job by a session of this host whose pid is an unrelated live
    process (a reused pid) and whose heartbeat is ``age`` seconds old."""
    foreign = subprocess.Popen([sys.executable, "-c", "import time; time.sleep(300)"])
    with ResultsStore.open(out) as store:
        _, session = store.record_config(experiment, executor="serial", argv=())
        for job in experiment.jobs():
            assert store.claim(job.key, session) == "claimed"
        store._db.execute(
            "UPDATE sessions SET pid = ?, heartbeat = ? WHERE session_id = ?",
            (foreign.pid, time.time() - age, session),
        )
    return session, foreign


def _run_with_deadline(experiment, out, seconds: float) -> None:
    """run_experiment in a thread; fail (instead of hanging the suite) past ``seconds``."""
    errors: list[BaseException] = []

    def target() -> None:
        try:
            run_experiment(experiment, out, quiet=True)
        except BaseException as err:  # pragma: no cover - reported below
            errors.append(err)

    thread = threading.Thread(target=target, daemon=True)
    thread.start()
    thread.join(seconds)
    assert not thread.is_alive(), f"run_experiment still waiting after {seconds} s"
    assert not errors, errors


def test_a_stale_claim_with_a_live_reused_pid_is_taken_over(tmp_path):
    experiment = REFERENCE.variant(quick=True)
    session, foreign = _plant_foreign_claims(tmp_path, experiment, age=7200.0)
    try:
        with ResultsStore.open(tmp_path) as store:
            _, other = store.record_config(experiment, executor="serial", argv=())
            assert store.claim(experiment.jobs()[0].key, other) == "claimed"
            store.finish_session(other, n_done=0, n_failed=0)
        _run_with_deadline(experiment, tmp_path, 120.0)
    finally:
        foreign.kill()
        foreign.wait()
    db = sqlite3.connect(tmp_path / "results.sqlite")
    done = db.execute("SELECT COUNT(*) FROM jobs WHERE status = 'done'").fetchone()[0]
    state = db.execute("SELECT state FROM sessions WHERE session_id = ?", (session,)).fetchone()
    db.close()
    assert done == len(experiment.jobs()) and state == ("interrupted",)


def test_a_wait_for_another_run_says_for_whom_and_ends_at_its_lease(tmp_path, monkeypatch, capsys):
    from rlci.experiments import _dispatch, _sessions

    monkeypatch.setattr(_sessions, "CLAIM_LEASE_SECONDS", 3.0)
    monkeypatch.setattr(_dispatch, "_WAIT_NOTICE_SECONDS", 0.0)
    experiment = REFERENCE.variant(quick=True)
    session, foreign = _plant_foreign_claims(tmp_path, experiment, age=0.0)
    try:
        _run_with_deadline(experiment, tmp_path, 60.0)
    finally:
        foreign.kill()
        foreign.wait()
    err = capsys.readouterr().err
    assert f"claimed by session {session} (host " in err
    assert f"pid {foreign.pid}, last heartbeat" in err and "taken over if it stays silent" in err


def test_a_running_session_beats_while_its_job_runs(tmp_path):
    from rlci.experiments.store import Heartbeat

    experiment = REFERENCE.variant(quick=True)
    with ResultsStore.open(tmp_path) as store:
        _, session = store.record_config(experiment, executor="serial", argv=())
        store._db.execute("UPDATE sessions SET heartbeat = 0 WHERE session_id = ?", (session,))
        with Heartbeat(store.path, [session], seconds=0.05):
            time.sleep(0.5)
        beat = store._db.execute(
            "SELECT heartbeat FROM sessions WHERE session_id = ?", (session,)
        ).fetchone()[0]
    assert time.time() - beat < 5.0


def _dead_pid() -> int:
    """The pid of a process that has exited."""
    process = subprocess.Popen([sys.executable, "-c", "pass"])
    process.wait()
    return process.pid


def test_an_unfinished_session_of_a_dead_process_is_closed_as_interrupted(tmp_path):
    experiment = REFERENCE.variant(quick=True)
    with ResultsStore.open(tmp_path) as store:
        _, session = store.record_config(experiment, executor="serial", argv=())
        store._db.execute(
            "UPDATE sessions SET pid = ? WHERE session_id = ?", (_dead_pid(), session)
        )
    run_experiment(experiment, tmp_path, quiet=True)
    db = sqlite3.connect(tmp_path / "results.sqlite")
    states = db.execute("SELECT state, finished_at IS NULL FROM sessions ORDER BY session_id")
    assert states.fetchall() == [("interrupted", 0), ("finished", 0)]
    db.close()


# --------------------------------------------------------------------------- killed workers


def test_a_killed_pool_worker_is_replaced_and_the_pending_jobs_run(tmp_path, dump):
    experiment = REFERENCE.variant(quick=True).with_overrides({"delay": 0.5, "runs_per_job": 1})
    pool = ProcessExecutor(2)

    def kill_a_worker() -> None:
        deadline = time.monotonic() + 60
        while time.monotonic() < deadline:
            processes = list(getattr(pool._pool, "_processes", {}).values())
            if len(processes) == 2 and all(p.is_alive() for p in processes):
                time.sleep(0.7)  # let both start a job
                os.kill(processes[0].pid, signal.SIGKILL)
                return
            time.sleep(0.05)

    recovered: list[bool] = []
    recover = pool.recover

    def spy(err: BaseException) -> bool:
        recovered.append(recover(err))
        return recovered[-1]

    pool.recover = spy  # type: ignore[method-assign]
    killer = threading.Thread(target=kill_a_worker)
    killer.start()
    try:
        outcome = run_experiment(experiment, tmp_path / "killed", executor=pool, quiet=True)
    finally:
        killer.join()
        pool.shutdown()
    assert outcome.ok and outcome.n_done == outcome.n_jobs == 12
    assert recovered == [True]  # the kill broke the pool mid-run and it was rebuilt
    run_experiment(experiment, tmp_path / "calm", executor=SerialExecutor(), quiet=True)
    assert dump(tmp_path / "killed") == dump(tmp_path / "calm")


def kill_on_run_zero(job: Job) -> JobResult:
    """A job function whose first run kills its worker every time (module level: pickled)."""
    if 0 in job.runs:
        os.kill(os.getpid(), signal.SIGKILL)
    return run_reference_job(job)


def test_a_job_that_kills_every_worker_it_runs_in_is_failed_alone(tmp_path):
    import dataclasses

    experiment = dataclasses.replace(REFERENCE.variant(quick=True), job_fn=kill_on_run_zero)
    pool = ProcessExecutor(2)
    try:
        outcome = run_experiment(experiment, tmp_path, executor=pool, quiet=True, check=False)
    finally:
        pool.shutdown()
    assert outcome.n_done == outcome.n_jobs - 2  # both settings' runs 0-2 job
    assert {f.job_id.split("/runs=")[1] for f in outcome.failures} == {"0-2"}
    assert all("BrokenProcessPool" in f.message for f in outcome.failures)


# --------------------------------------------------------------------------- workers and sizes


def test_workers_are_capped_at_the_number_of_jobs_with_a_warning(tmp_path, capsys, monkeypatch):
    import rlci.experiments.executors as executors

    asked: list[int | None] = []

    def fake_make_executor(*, workers=None, scheduler=None):
        asked.append(workers)
        return SerialExecutor()

    monkeypatch.setattr(executors, "make_executor", fake_make_executor)
    argv = ["run", "reference", "--quick", "--quiet", "--workers", "1000", "--out", str(tmp_path)]
    assert main(argv) == 0
    err = capsys.readouterr().err
    assert asked == [4]  # 2 settings x 6 runs / 3 per job
    assert "--workers 1000 is more than the" in err and "capped at 4, the number of jobs" in err


@pytest.mark.parametrize(
    ("experiment", "setting", "message"),
    [
        ("exploration", "num_tilings=1000000", r"num_tilings must be at most table_size \(4096\)"),
        ("exploration", "table_size=1000000000", r"would need about 59.6 GiB per run"),
        ("exploration", "window=1000000", r"would need about 122.1 GiB per run"),
        ("lambda", "n_resamples=1000000000", r"would need about 745.1 GiB per run"),
        ("exploration", "tiles_per_dim=10000000", r"tiles_per_dim must be at most 65536"),
    ],
)
def test_settings_too_large_to_run_are_refused(experiment, setting, message, tmp_path, capsys):
    argv = ["run", experiment, "--quick", "--set", setting, "--out", str(tmp_path)]
    assert main(argv) == 2
    assert re.search(message, capsys.readouterr().err)
    assert not tmp_path.joinpath("results.sqlite").exists()


def test_coverage_and_reference_sizes_are_bounded():
    from rlci.experiments.coverage import COVERAGE

    with pytest.raises(ValueError, match=r"n_resamples x n = 1000 x 1000000000"):
        COVERAGE.with_overrides({"n": 10**9})
    with pytest.raises(ValueError, match=r"barrier must be at most 1000"):
        REFERENCE.with_overrides({"barrier": 10**6})


# --------------------------------------------------------------------------- the report's files


def test_the_report_replaces_a_planted_symlink_instead_of_following_it(tmp_path):
    run_experiment(REFERENCE.variant(quick=True), tmp_path, quiet=True)
    target = tmp_path / "elsewhere.txt"
    target.write_text("not yours")
    (tmp_path / "report.md").symlink_to(target)
    (tmp_path / "summary.json").symlink_to(target)
    assert main(["report", "--out", str(tmp_path)]) == 0
    assert target.read_text() == "not yours"
    assert not (tmp_path / "report.md").is_symlink()
    assert (tmp_path / "report.md").read_text().startswith("# rlci reproduction report")


def test_a_failed_write_leaves_the_previous_file_and_no_temporary_one(tmp_path):
    from rlci.experiments._files import write_atomically, write_text_atomically

    path = tmp_path / "report.md"
    write_text_atomically(path, "old report")

    def disk_full(handle) -> None:
        handle.write(b"half a rep")
        raise OSError(28, "No space left on device")

    with pytest.raises(OSError, match="No space left"):
        write_atomically(path, disk_full)
    assert path.read_text() == "old report"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["report.md"]


def test_a_figure_that_cannot_be_written_leaves_the_previous_png(tmp_path, monkeypatch):
    from rlci.experiments import _plotting

    fig, _ = _plotting.figure()
    _plotting.save(fig, tmp_path, "a.png")
    before = _digest(tmp_path / "a.png")
    fig, _ = _plotting.figure()

    def disk_full(*args, **kwargs) -> None:
        raise OSError(28, "No space left on device")

    monkeypatch.setattr(fig, "savefig", disk_full)
    with pytest.raises(OSError):
        _plotting.save(fig, tmp_path, "a.png")
    assert _digest(tmp_path / "a.png") == before
    assert sorted(p.name for p in tmp_path.iterdir()) == ["a.png"]


def test_a_killed_run_whose_pid_is_reused_is_resumed_bit_identically(tmp_path, dump):
    killed = tmp_path / "killed"
    process = _rlci_run(killed)
    database = killed / "results.sqlite"
    deadline = time.monotonic() + 120
    while time.monotonic() < deadline:
        if database.exists():
            db = sqlite3.connect(database)
            try:
                claims = db.execute("SELECT COUNT(*) FROM claims").fetchone()[0]
                done = db.execute("SELECT COUNT(*) FROM jobs").fetchone()[0]
            except sqlite3.OperationalError:
                claims = done = 0
            db.close()
            if claims and done >= 1:
                break
        time.sleep(0.02)
    process.send_signal(signal.SIGKILL)
    process.wait(timeout=30)
    foreign = subprocess.Popen([sys.executable, "-c", "import time; time.sleep(300)"])
    try:  # the killed session's pid now names an unrelated live process; its beat is old
        db = sqlite3.connect(database)
        db.execute("UPDATE sessions SET pid = ?, heartbeat = ?", (foreign.pid, time.time() - 7200))
        assert db.execute("SELECT COUNT(*) FROM claims").fetchone()[0] >= 1
        db.commit()
        db.close()
        resumed = _rlci_run(killed)
        _, err = resumed.communicate(timeout=180)
        assert resumed.returncode == 0, err
    finally:
        foreign.kill()
        foreign.wait()
    experiment = REFERENCE.variant(quick=True).with_overrides({"delay": 0.4}, runs=12)
    alone = tmp_path / "alone"
    run_experiment(experiment, alone, quiet=True)
    assert dump(killed) == dump(alone)
