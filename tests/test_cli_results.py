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


def test_bare_rlci_prints_its_usage_and_a_hint(capsys):
    assert main([]) == 2
    err = capsys.readouterr().err
    assert err.startswith("usage: rlci ") and "COMMAND" in err
    assert err.splitlines()[-1] == "rlci: error: no command given; 'rlci --help' lists them"
    assert main(["compare", A]) == 2
    assert capsys.readouterr().err.startswith("rlci: error: compare: the following arguments")


def test_a_closed_stdout_pipe_ends_quietly(store):
    import subprocess

    process = subprocess.Popen(
        [sys.executable, "-m", "rlci", "compare", A, B, "--out", str(store), "--json"],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
    )
    assert process.stdout is not None and process.stderr is not None
    process.stdout.close()  # the reader is gone before rlci writes, as `| head` after a line
    err = process.stderr.read().decode()
    assert process.wait(timeout=120) == 141
    assert "Broken pipe" not in err and "Traceback" not in err and "error" not in err


def test_run_report_and_export_speak_json(tmp_path, capsys):
    out = tmp_path / "out"
    args = ["reference", "--quick", "--runs", "2", "--set", "episodes=3", "--quiet"]
    assert main(["run", *args, "--out", str(out), "--json", "--workers", "1"]) == 0
    ran = json.loads(capsys.readouterr().out)
    assert ran["experiment"] == "reference" and ran["jobs"] == ran["run"] == 2
    assert ran["failures"] == [] and len(ran["config"]) == 8
    assert main(["report", "--out", str(out), "--json"]) == 0
    report = json.loads(capsys.readouterr().out)
    (section,) = report["sections"]
    assert (section["experiment"], section["config"]) == ("reference", ran["config"])
    assert report["errors"] == [] and report["report"] == str(out / "report.md")
    pytest.importorskip("pandas")
    assert main(["export", "--out", str(out), "--format", "json"]) == 0
    rows = json.loads((out / "results.json").read_text())
    assert len(rows) == 2 * 2 * 3 * 2 and {row["config"] for row in rows} == {ran["config"]}


def test_two_configurations_are_reported_and_compared_each_by_name(tmp_path, capsys):
    first = SMALL.with_overrides({"episodes": 4}, runs=2)
    second = SMALL.with_overrides({"episodes": 6}, runs=2)
    for experiment in (first, second):
        run_experiment(experiment, tmp_path, executor=SerialExecutor(), quiet=True)
    one, two = first.config_id()[:8], second.config_id()[:8]
    assert main(["report", "--out", str(tmp_path)]) == 0
    capsys.readouterr()
    text = (tmp_path / "report.md").read_text()
    for config, episodes in ((one, 4), (two, 6)):
        assert f"(config {config})" in text
        assert f"*config {config}: full variant, 2 settings x 2 runs x {episodes} episodes" in text
    assert main(["report", "--out", str(tmp_path), "--config", two, "--json"]) == 0
    assert [s["config"] for s in json.loads(capsys.readouterr().out)["sections"]] == [two]
    for command in (["report"], ["export"], ["compare", A, B]):
        assert main([*command, "--out", str(tmp_path), "--config", "ffff"]) == 2
        assert "config must name" in _error_line(capsys)
    assert main(["compare", A, B, "--out", str(tmp_path), "--json"]) == 0
    both = json.loads(capsys.readouterr().out)
    assert [c["a"]["config"] for c in both] == [one, two]
    args = ["compare", A, A, "--out", str(tmp_path), "--config", one, "--config-b", two]
    assert main([*args, "--metric", "steps"]) == 0
    table = capsys.readouterr().out
    assert re.search(rf"config\s+{one}\s+{two}", table)
    assert main(["compare", A, B, "--out", str(tmp_path), "--experiment", "classic"]) == 2
    assert "experiment must be one of ['reference']" in _error_line(capsys)
    assert main(["compare", A, A, "--out", str(tmp_path), "--config-b", two]) == 2
    assert "is in several configurations" in _error_line(capsys)
    target = tmp_path / "ab.png"
    assert main(["compare", A, B, "--out", str(tmp_path), "--plot", str(target)]) == 2
    assert f"2 configurations ({one}, {two}): choose one with --config" in _error_line(capsys)
    assert not target.exists()
    pytest.importorskip("matplotlib")
    assert (
        main(["compare", A, B, "--out", str(tmp_path), "--config", two, "--plot", str(target)]) == 0
    )
    assert target.stat().st_size > 10_000


def test_a_name_in_several_experiments_is_resolved_or_named():
    from rlci.experiments._compare_resolve import Resolved, experiment_of
    from rlci.experiments.types import ExperimentData

    def found(*names: str) -> list[Resolved]:
        return [Resolved(ExperimentData(name, {}, (), 0.0), ()) for name in names]

    assert experiment_of("bootstrap_ucb", "epsilon_greedy", found("tracking", "exploration"),
                         found("exploration")) == "exploration"  # fmt: skip
    with pytest.raises(ValueError, match=r"several experiments \(exploration, tracking\); choose"):
        experiment_of("b", "b", found("exploration", "tracking"), found("exploration", "tracking"))
    with pytest.raises(ValueError, match=r"'a' is in tracking, 'b' in exploration"):
        experiment_of("a", "b", found("tracking"), found("exploration"))
