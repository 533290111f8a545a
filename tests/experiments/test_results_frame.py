"""Results as data: load_results and export_results against the store they read."""

from __future__ import annotations

import sqlite3
import sys

import numpy as np
import pytest

from rlci.experiments import SerialExecutor, get_experiment, run_experiment
from rlci.experiments.results import MissingDependency, export_results, load_results

pd = pytest.importorskip("pandas")

SMALL = get_experiment("reference").with_overrides(
    {"episodes": 12, "runs_per_job": 2, "diverge_run": 3}, runs=4
)
"""2 settings x 2 jobs of 2 runs x 12 episodes; run 3 diverges (its job is kept)."""


@pytest.fixture(scope="module")
def store(tmp_path_factory):
    out = tmp_path_factory.mktemp("results")
    run_experiment(SMALL, out, executor=SerialExecutor(), quiet=True)
    return out


def _store_count(out, where=""):
    db = sqlite3.connect(out / "results.sqlite")
    try:
        return db.execute(
            "SELECT COUNT(*) FROM records r JOIN jobs j USING (job_id) "
            "WHERE r.name NOT IN ('run', 'episode') " + where
        ).fetchone()[0]
    finally:
        db.close()


def test_one_row_per_stored_value(store):
    frame = load_results(store)
    assert len(frame) == _store_count(store)
    assert len(frame) == 2 * 4 * 12 * 2  # settings x runs x episodes x (steps, return)
    for metric in ("steps", "return"):
        assert (frame["metric"] == metric).sum() == _store_count(store, f"AND r.name = '{metric}'")


def test_columns_and_values_match_the_records(store):
    frame = load_results(store)
    assert list(frame.columns[:4]) == ["config", "experiment", "setting_id", "group"]
    assert list(frame.columns[-5:]) == ["run", "episode", "diverged", "metric", "value"]
    assert list(frame.columns[4:-5]) == list(SMALL.settings[0].as_dict())  # parameters
    assert set(frame["config"]) == {SMALL.config_id()[:8]}
    assert frame["value"].dtype == np.float64
    assert frame["barrier"].dtype == np.int64 and frame["delay"].dtype == np.float64
    assert str(frame["run"].dtype) == "Int64"
    db = sqlite3.connect(store / "results.sqlite")
    rows = db.execute(
        "SELECT j.setting_id, run.value, ep.value, r.name, r.value FROM records r "
        "JOIN jobs j USING (job_id) "
        "JOIN records run ON run.job_id = r.job_id AND run.row = r.row AND run.name = 'run' "
        "JOIN records ep ON ep.job_id = r.job_id AND ep.row = r.row AND ep.name = 'episode' "
        "WHERE r.name NOT IN ('run', 'episode')"
    ).fetchall()
    db.close()
    expected = sorted((s, int(run), int(ep), name, float(v)) for s, run, ep, name, v in rows)
    got = sorted(
        zip(
            frame["setting_id"],
            frame["run"].astype(int),
            frame["episode"].astype(int),
            frame["metric"],
            frame["value"],
            strict=True,
        )
    )
    assert got == expected


def test_diverged_runs_are_flagged_not_dropped(store):
    frame = load_results(store)
    assert set(frame.loc[frame["diverged"], "run"]) == {3}
    assert not frame.loc[frame["run"] != 3, "diverged"].any()


def test_rows_are_in_store_order_with_a_row_s_metrics_together(store):
    frame = load_results(store)
    first = frame[frame["setting_id"] == frame["setting_id"].iloc[0]]
    assert list(first["episode"].iloc[:4]) == [0, 0, 1, 1]
    assert list(first["run"].iloc[:4]) == [0, 0, 0, 0]


def test_experiments_filter_and_unknown_experiment(store):
    assert len(load_results(store, experiments=["reference"])) == _store_count(store)
    assert len(load_results(store, experiments="reference")) == _store_count(store)
    with pytest.raises(ValueError, match=r"experiment 'tracking' has no results in"):
        load_results(store, experiments=["tracking"])


def test_no_database_is_a_clear_error(tmp_path):
    with pytest.raises(FileNotFoundError, match=r"no results database at"):
        load_results(tmp_path)


@pytest.mark.parametrize("kind", ["csv", "parquet", "json"])
def test_export_round_trips(store, tmp_path, kind):
    if kind == "parquet":
        pytest.importorskip("pyarrow")
    path = export_results(store, tmp_path / f"out.{kind}", format=kind)
    readers = {"csv": pd.read_csv, "parquet": pd.read_parquet, "json": pd.read_json}
    back = readers[kind](path)
    frame = load_results(store)
    assert len(back) == len(frame)
    assert list(back.columns) == list(frame.columns)
    np.testing.assert_array_equal(back["value"].to_numpy(), frame["value"].to_numpy())
    assert [p.name for p in tmp_path.iterdir()] == [f"out.{kind}"]  # no temporary left


def test_export_defaults_to_the_output_folder(store):
    path = export_results(store)
    assert path == store / "results.csv"
    assert path.is_file()


def test_export_format_is_checked(store):
    with pytest.raises(ValueError, match=r"format must be one of \('csv', 'parquet', 'json'\)"):
        export_results(store, format="xlsx")


def test_missing_pandas_or_pyarrow_is_named(store, monkeypatch):
    monkeypatch.setitem(sys.modules, "pyarrow", None)  # import pyarrow raises ImportError
    with pytest.raises(MissingDependency, match=r"parquet export needs pyarrow"):
        export_results(store, format="parquet")
    monkeypatch.setitem(sys.modules, "pandas", None)
    with pytest.raises(MissingDependency, match=r"need pandas: pip install 'rlci\[pandas\]'"):
        load_results(store)


@pytest.mark.slow
def test_text_records_become_columns_of_their_rows(tmp_path):
    exploration = get_experiment("exploration").variant(quick=True)
    run_experiment(
        exploration.with_overrides({"episodes": 2}, runs=2),
        tmp_path,
        executor=SerialExecutor(),
        quiet=True,
    )
    frame = load_results(tmp_path)
    restart_free = (
        "AND json_extract(j.setting, '$.params.policy') NOT LIKE '%\\_restart' ESCAPE '\\'"
    )
    assert len(frame) == _store_count(
        tmp_path, f"AND r.name != 'outcome' AND NOT (r.name = 'restarts' {restart_free})"
    )
    assert set(frame["metric"]) == {"restarts", "return", "steps"}
    restarts = frame[frame["metric"] == "restarts"]
    assert set(restarts["policy"]) == {p for p in frame["policy"] if p.endswith("_restart")}
    assert "alpha" not in frame and frame["step_size"].dtype == np.float64
    assert frame["num_tilings"].dtype == np.int64
    assert list(frame.columns[-6:]) == ["run", "episode", "outcome", "diverged", "metric", "value"]
    db = sqlite3.connect(tmp_path / "results.sqlite")
    stored = db.execute(
        "SELECT j.setting_id, run.value, ep.value, r.value FROM records r "
        "JOIN jobs j USING (job_id) "
        "JOIN records run ON run.job_id = r.job_id AND run.row = r.row AND run.name = 'run' "
        "JOIN records ep ON ep.job_id = r.job_id AND ep.row = r.row AND ep.name = 'episode' "
        "WHERE r.name = 'outcome'"
    ).fetchall()
    db.close()
    for metric in ("return", "steps"):
        rows = frame[frame["metric"] == metric]
        got = sorted(
            zip(rows["setting_id"], rows["run"], rows["episode"], rows["outcome"], strict=True)
        )
        assert got == sorted((s, int(r), int(e), o) for s, r, e, o in stored)
    assert _store_count(tmp_path, "AND r.name = 'restarts'") > len(restarts)
    pytest.importorskip("pyarrow")  # parameters of several types per column: still one file
    back = pd.read_parquet(export_results(tmp_path, format="parquet"))
    assert len(back) == len(frame)


def _stored_values(out, config_id):
    """(setting_id, run, episode, metric) -> value of one configuration's done jobs, by SQL."""
    db = sqlite3.connect(out / "results.sqlite")
    rows = db.execute(
        "SELECT j.setting_id, run.value, ep.value, r.name, r.value FROM records r "
        "JOIN jobs j USING (job_id) "
        "JOIN records run ON run.job_id = r.job_id AND run.row = r.row AND run.name = 'run' "
        "JOIN records ep ON ep.job_id = r.job_id AND ep.row = r.row AND ep.name = 'episode' "
        "WHERE r.name NOT IN ('run', 'episode') AND j.config_id = ?",
        (config_id,),
    ).fetchall()
    db.close()
    return {(s, int(run), int(ep), name): float(v) for s, run, ep, name, v in rows}


def test_two_configurations_in_one_folder_give_every_row_of_both(tmp_path):
    from rlci.experiments import load_configs

    first = SMALL.with_overrides({"episodes": 6})
    second = SMALL.with_overrides({"episodes": 4, "barrier": 4}, runs=2)
    for experiment in (first, second):
        run_experiment(experiment, tmp_path, executor=SerialExecutor(), quiet=True)
    frame = load_results(tmp_path)
    assert len(frame) == _store_count(tmp_path)  # no row hidden, none twice
    for experiment in (first, second):
        rows = frame[frame["config"] == experiment.config_id()[:8]]
        got = {
            (s, int(r), int(e), m): v
            for s, r, e, m, v in zip(
                rows["setting_id"],
                rows["run"],
                rows["episode"],
                rows["metric"],
                rows["value"],
                strict=True,
            )
        }
        assert got == _stored_values(tmp_path, experiment.config_id())
        assert len(got) == len(rows) > 0
    only = load_results(tmp_path, configs=second.config_id()[:6])
    assert set(only["config"]) == {second.config_id()[:8]} and set(only["barrier"]) == {4}
    configs = load_configs(tmp_path)
    assert list(configs["config"]) == [first.config_id()[:8], second.config_id()[:8]]
    assert list(configs["episodes"]) == [6, 4] and list(configs["runs"]) == [4, 2]
    assert "episodes=4" in configs["differs"].iloc[1] and "barrier=4" in configs["differs"].iloc[1]
    with pytest.raises(ValueError, match=r"config must name configurations"):
        load_results(tmp_path, configs="ffff")
