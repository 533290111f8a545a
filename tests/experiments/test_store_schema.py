"""A store is a schema: one loader checks every job row against its key, columns are the
union over jobs, and one broken section does not lose the report (issue 21, 3 and 11)."""

from __future__ import annotations

import sqlite3

import numpy as np
import pytest

from rlci.cli import main
from rlci.experiments import SerialExecutor, get_experiment, run_experiment
from rlci.experiments.store import DamagedStore, ResultsStore

SMALL = get_experiment("reference").with_overrides({"episodes": 5, "runs_per_job": 2}, runs=4)
SETTING = "reference/walk/barrier=3"


@pytest.fixture
def store(tmp_path):
    run_experiment(SMALL, tmp_path, executor=SerialExecutor(), quiet=True)
    return tmp_path


def _jobs_of_setting(out) -> list[int]:
    db = sqlite3.connect(out / "results.sqlite")
    ids = [
        row[0]
        for row in db.execute(
            "SELECT job_id FROM jobs WHERE setting_id = ? ORDER BY runs", (SETTING,)
        )
    ]
    db.close()
    return ids


def _add_column(out, job_id: int, name: str, version: str) -> None:
    """Give one job a records column the others lack, as a newer rlci would."""
    db = sqlite3.connect(out / "results.sqlite")
    n = db.execute(
        "SELECT COUNT(*) FROM records WHERE job_id = ? AND name = 'steps'", (job_id,)
    ).fetchone()[0]
    db.executemany(
        "INSERT INTO records VALUES (?, ?, ?, ?)", [(job_id, name, i, i % 2) for i in range(n)]
    )
    packed = np.arange(n, dtype="<i8") % 2
    db.execute(
        "INSERT INTO record_columns VALUES (?, ?, 'int64', ?)", (job_id, name, packed.tobytes())
    )
    db.execute("UPDATE jobs SET rlci_version = ? WHERE job_id = ?", (version, job_id))
    db.commit()
    db.close()


@pytest.mark.parametrize("which", [0, 1], ids=["first-job-has-it", "second-job-has-it"])
def test_columns_are_the_union_over_jobs_of_two_versions(store, which, capsys):
    first, second = _jobs_of_setting(store)
    _add_column(store, (first, second)[which], "restarts", "9.9.9")
    with ResultsStore.open_existing(store) as reader:
        data = reader.load("reference")
    assert data is not None
    (setting,) = [s for s in data.settings if s.setting.id == SETTING]
    restarts = setting.records["restarts"]
    n = len(setting.records["steps"])
    assert restarts.shape == (n,) and np.isnan(restarts).sum() == n // 2
    assert data.mixed_versions  # the report warns about the two versions
    assert main(["report", "--out", str(store)]) == 0
    assert main(["compare", SETTING, "reference/walk/barrier=5", "--out", str(store)]) == 0
    pd = pytest.importorskip("pandas")
    assert main(["export", "--out", str(store)]) == 0
    frame = pd.read_csv(store / "results.csv")
    rows = frame[(frame.setting_id == SETTING) & (frame.metric == "restarts")]
    assert len(rows) == n and rows.value.isna().sum() == n // 2


@pytest.mark.parametrize(
    ("column", "value", "reason"),
    [
        ("runs", "[0, ", "runs is not a JSON list"),
        ("runs", '"zero"', "runs is not a JSON list"),
        ("diverged", "{}", "diverged is not a JSON list"),
        ("diverged", "[7]", r"diverged runs \[7\] are not among its runs"),
        ("setting", "[]", "its setting is malformed"),
        ("setting_id", "reference/walk/barrier=5", "its setting_id"),
        ("seed", 99, "its key does not match"),
    ],
)
def test_a_tampered_job_row_is_one_damaged_store_line(store, capsys, column, value, reason):
    db = sqlite3.connect(store / "results.sqlite")
    job_id = _jobs_of_setting(store)[0]
    db.execute(f"UPDATE jobs SET {column} = ? WHERE job_id = ?", (value, job_id))
    db.commit()
    db.close()
    with ResultsStore.open_existing(store) as reader, pytest.raises(DamagedStore, match=reason):
        reader.load("reference")
    capsys.readouterr()
    for command in (["report"], ["compare", SETTING, "reference/walk/barrier=5"]):
        assert main([*command, "--out", str(store)]) == 2
        err = capsys.readouterr().err
        assert err.count("\n") == 1 and "is not valid" in err and "edited by hand" in err


def test_a_tampered_trajectory_is_one_damaged_store_line(store):
    db = sqlite3.connect(store / "results.sqlite")
    job_id = _jobs_of_setting(store)[0]
    n = db.execute("SELECT COUNT(*) FROM trajectories WHERE job_id = ?", (job_id,)).fetchone()
    db.execute("INSERT INTO trajectories VALUES (?, 0, 0, 'goal', ?)", (job_id, "[[0.1, oops]]"))
    db.commit()
    db.close()
    assert n is not None
    with ResultsStore.open_existing(store) as reader, pytest.raises(DamagedStore, match="traj"):
        reader.load("reference")


def test_one_broken_section_leaves_the_rest_of_the_report(store, monkeypatch):
    from rlci.experiments import report
    from rlci.experiments._store_reading import StoreReader

    def broken(self, name, *args, **kwargs):
        raise KeyError("restarts")

    monkeypatch.setattr(StoreReader, "load", broken)
    result = report.write_report(store)
    assert result.errors and "KeyError" in result.errors[0]
    text = (store / "report.md").read_text()
    assert "analysis failed" in text and "# rlci reproduction report" in text


def test_a_store_on_read_only_media_is_read_immutable(store, tmp_path_factory, monkeypatch, capsys):
    from rlci.experiments import store as store_module

    assert not (store / "results.sqlite-wal").exists()  # checkpointed when the run closed
    monkeypatch.setattr(store_module, "_read_only", lambda path: True)
    before = sorted(p.name for p in store.iterdir())
    with ResultsStore.open_existing(store) as reader:
        assert reader.load("reference") is not None
        assert reader._db.execute("PRAGMA journal_mode").fetchone()[0] != "wal"
    assert main(["compare", SETTING, "reference/walk/barrier=5", "--out", str(store)]) == 0
    pytest.importorskip("pandas")
    elsewhere = tmp_path_factory.mktemp("export") / "all.csv"
    assert main(["export", "--out", str(store), "--file", str(elsewhere)]) == 0
    assert sorted(p.name for p in store.iterdir()) == before  # no -shm, no -wal made


def test_a_read_only_store_with_a_pending_log_is_refused_by_name(store, monkeypatch, capsys):
    from rlci.experiments import store as store_module

    (store / "results.sqlite-wal").write_bytes(b"\x37\x7f\x06\x82" + bytes(28))
    monkeypatch.setattr(store_module, "_read_only", lambda path: True)
    assert main(["compare", SETTING, "reference/walk/barrier=5", "--out", str(store)]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "is read-only and its write-ahead log" in err
