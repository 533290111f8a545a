"""``rlci export`` and ``rlci compare``, in-process through rlci.cli.main."""

from __future__ import annotations

import json
import math
import re
import sys

import pytest

from rlci.cli import main
from rlci.experiments import SerialExecutor, get_experiment, run_experiment

SMALL = get_experiment("reference").with_overrides({"episodes": 10, "runs_per_job": 2}, runs=4)
A, B = "reference/walk/barrier=3", "reference/walk/barrier=5"


@pytest.fixture(scope="module")
def store(tmp_path_factory):
    out = tmp_path_factory.mktemp("cli_results")
    run_experiment(SMALL, out, executor=SerialExecutor(), quiet=True)
    return out


def _error_line(capsys) -> str:
    err = capsys.readouterr().err
    assert err.count("\n") == 1, err
    return err


def test_export_writes_csv_and_prints_its_path(store, tmp_path, capsys):
    pd = pytest.importorskip("pandas")
    target = tmp_path / "all.csv"
    assert main(["export", "--out", str(store), "--file", str(target)]) == 0
    assert capsys.readouterr().out.strip() == str(target)
    frame = pd.read_csv(target)
    assert len(frame) == 2 * 4 * 10 * 2  # settings x runs x episodes x (steps, return)


def test_export_parquet(store, tmp_path, capsys):
    pd = pytest.importorskip("pandas")
    pytest.importorskip("pyarrow")
    assert main(["export", "--out", str(store), "--format", "parquet"]) == 0
    path = capsys.readouterr().out.strip()
    assert path.endswith("results.parquet")
    assert len(pd.read_parquet(path)) == 160


@pytest.mark.parametrize(
    ("missing", "args", "message"),
    [
        ("pandas", [], r"need pandas: pip install 'rlci\[pandas\]'"),
        ("pyarrow", ["--format", "parquet"], r"parquet export needs pyarrow"),
    ],
)
def test_a_missing_dependency_is_one_line_and_exit_2(
    store, capsys, monkeypatch, missing, args, message
):
    monkeypatch.setitem(sys.modules, missing, None)  # import raises ImportError
    assert main(["export", "--out", str(store), *args]) == 2
    assert re.search(message, _error_line(capsys))


def test_compare_prints_the_table(store, capsys):
    assert main(["compare", "--out", str(store), A, B, "--metric", "steps"]) == 0
    out = capsys.readouterr().out
    assert out.startswith("reference: steps, mean over each run's episodes")
    for label in ("mean (bootstrap)", "IQM (bootstrap)", "mean (Student-t)", "P(A beats B) = "):
        assert label in out


def test_compare_json_is_the_comparison(store, capsys):
    from rlci.experiments.compare import compare_settings

    args = ["compare", "--out", str(store), "walk", B, "--json", "--seed", "4"]
    assert main([*args, "--reduce", "last", "--resamples", "500", "--lower-is-better"]) == 0
    data = json.loads(capsys.readouterr().out)
    expected = compare_settings(
        store, "walk", B, reduce="last", n_resamples=500, seed=4, lower_is_better=True
    )
    assert data == json.loads(json.dumps(expected.to_json()))


@pytest.mark.parametrize(
    ("args", "message"),
    [
        (["nothing", B], r"no setting or group 'nothing' in the store"),
        ([A, B, "--metric", "speed"], r"metric must be one of"),
        ([A, B, "--resamples", "10"], r"n_resamples must be an integer in \[27, inf\)"),
        ([A, B, "--reduce", "max"], r"argument --reduce: invalid choice: 'max'"),
        ([A], r"the following arguments are required: B"),
    ],
)
def test_compare_bad_input_is_one_line_and_exit_2(store, capsys, args, message):
    assert main(["compare", "--out", str(store), *args]) == 2
    assert re.search(message, _error_line(capsys))


@pytest.mark.parametrize("command", [["export"], ["compare", A, B]])
def test_no_database_is_one_line_and_exit_2(tmp_path, capsys, command):
    assert main([command[0], "--out", str(tmp_path / "none"), *command[1:]]) == 2
    assert "no results database at" in _error_line(capsys)


@pytest.mark.parametrize("suffix", ["", "-wal", "-shm", "-journal"])
def test_export_never_writes_over_the_store_or_its_log(store, capsys, suffix):
    pytest.importorskip("pandas")
    database = store / "results.sqlite"
    before = database.read_bytes()
    target = store / f"results.sqlite{suffix}"
    existed = target.exists()
    assert main(["export", "--out", str(store), "--file", str(target)]) == 2
    assert "refusing to write" in _error_line(capsys)
    assert database.read_bytes() == before and target.exists() == existed


def test_export_refuses_another_sqlite_database(store, tmp_path, capsys):
    import sqlite3

    pytest.importorskip("pandas")
    other = tmp_path / "mine.db"
    sqlite3.connect(other).execute("CREATE TABLE t (x)").connection.commit()
    before = other.read_bytes()
    assert main(["export", "--out", str(store), "--file", str(other)]) == 2
    assert "is an SQLite database" in _error_line(capsys)
    assert other.read_bytes() == before


def _strict(text: str):
    def refuse(token: str):
        raise AssertionError(f"non-standard JSON token {token}")

    return json.loads(text, parse_constant=refuse)


def test_json_output_is_strict_with_null_for_non_finite_numbers(store, capsys, monkeypatch):
    from rlci.experiments import compare

    class Fake:
        def to_json(self):
            return {"low": -math.inf, "high": math.inf, "mean": math.nan, "n": 3, "x": [1.5]}

    monkeypatch.setattr(compare, "compare_all", lambda *args, **kwargs: [Fake()])
    assert main(["compare", A, B, "--out", str(store), "--json"]) == 0
    assert _strict(capsys.readouterr().out) == {
        "low": None,
        "high": None,
        "mean": None,
        "n": 3,
        "x": [1.5],
    }
    assert main(["report", "--out", str(store)]) == 0
    _strict((store / "summary.json").read_text())


def test_exports_and_reports_get_one_mode(store, tmp_path, capsys):
    import os

    pytest.importorskip("pandas")
    previous = os.umask(0o022)
    try:
        assert main(["export", "--out", str(store), "--file", str(tmp_path / "x.csv")]) == 0
        assert main(["report", "--out", str(store)]) == 0
    finally:
        os.umask(previous)
    modes = {p.stat().st_mode & 0o777 for p in (tmp_path / "x.csv", store / "report.md")}
    assert modes == {0o644}
