"""compare_settings on a seeded store, against numbers computed from the store directly."""

from __future__ import annotations

import itertools
import json
import math
import sqlite3

import numpy as np
import pytest
import scipy.stats

from rlci.experiments import SerialExecutor, get_experiment, run_experiment
from rlci.experiments.compare import compare_settings, format_comparison

SMALL = get_experiment("reference").with_overrides(
    {"episodes": 15, "runs_per_job": 3, "diverge_run": 4}, runs=9
)
"""2 settings (barrier 3 and 5) x 9 runs x 15 episodes; run 4 diverges and is left out."""

A, B = "reference/walk/barrier=3", "reference/walk/barrier=5"


@pytest.fixture(scope="module")
def store(tmp_path_factory):
    out = tmp_path_factory.mktemp("compare")
    run_experiment(SMALL, out, executor=SerialExecutor(), quiet=True)
    return out


def _scores(out, setting_id, metric, reduce):
    """Per-run scores by SQL: runs in order, episodes in order, run 4 (diverged) dropped."""
    db = sqlite3.connect(out / "results.sqlite")
    rows = db.execute(
        "SELECT run.value, ep.value, r.value FROM records r JOIN jobs j USING (job_id) "
        "JOIN records run ON run.job_id = r.job_id AND run.row = r.row AND run.name = 'run' "
        "JOIN records ep ON ep.job_id = r.job_id AND ep.row = r.row AND ep.name = 'episode' "
        "WHERE j.setting_id = ? AND r.name = ? ORDER BY run.value, ep.value",
        (setting_id, metric),
    ).fetchall()
    db.close()
    scores = []
    for run, group in itertools.groupby(rows, key=lambda row: row[0]):
        values = [float(v) for _, _, v in group]
        if run != 4:
            pick = {"mean": np.mean, "sum": np.sum, "last": lambda v: v[-1]}[reduce]
            scores.append(float(pick(values)))
    return np.array(scores)


def _pairwise(x, y):
    return np.mean([1.0 if a > b else 0.5 if a == b else 0.0 for a in x for b in y])


@pytest.mark.parametrize("reduce", ["mean", "sum", "last"])
def test_numbers_match_an_independent_computation(store, reduce):
    c = compare_settings(store, A, B, metric="steps", reduce=reduce, seed=3)
    x, y = _scores(store, A, "steps", reduce), _scores(store, B, "steps", reduce)
    assert x.size == y.size == 8
    np.testing.assert_array_equal(c.a.scores, x)
    np.testing.assert_array_equal(c.b.scores, y)
    for side, scores in ((c.a, x), (c.b, y)):
        assert float(side.mean.estimate) == pytest.approx(scores.mean(), rel=1e-12)
        assert float(side.iqm.estimate) == pytest.approx(
            scipy.stats.trim_mean(scores, 0.25), rel=1e-12
        )
        half = scipy.stats.t.ppf(0.975, 7) * scores.std(ddof=1) / math.sqrt(8)
        assert side.t_mean.low == pytest.approx(scores.mean() - half, rel=1e-12)
        assert side.t_mean.high == pytest.approx(scores.mean() + half, rel=1e-12)
        for interval in (side.mean, side.iqm):
            assert float(interval.low) <= float(interval.estimate) <= float(interval.high)
    assert float(c.a_beats_b.estimate) == pytest.approx(_pairwise(x, y), abs=1e-12)
    assert float(c.a_beats_b.low) <= float(c.a_beats_b.estimate) <= float(c.a_beats_b.high)


def test_lower_is_better_flips_who_beats_whom(store):
    higher = compare_settings(store, A, B, metric="steps")
    lower = compare_settings(store, A, B, metric="steps", lower_is_better=True)
    x, y = higher.a.scores, higher.b.scores
    assert float(lower.a_beats_b.estimate) == pytest.approx(_pairwise(-x, -y), abs=1e-12)
    assert float(lower.a_beats_b.estimate) == pytest.approx(
        1.0 - float(higher.a_beats_b.estimate), abs=1e-12
    )


def test_same_seed_same_numbers(store):
    first = compare_settings(store, A, B, seed=11).to_json()
    assert compare_settings(store, A, B, seed=11).to_json() == first
    assert compare_settings(store, A, B, seed=12).to_json() != first


def test_a_group_stands_for_its_best_setting(store):
    means = {s: _scores(store, s, "return", "mean").mean() for s in (A, B)}
    best = max(means, key=means.get)
    c = compare_settings(store, "walk", "reference/walk/barrier=5")
    assert (c.a.query, c.a.setting_id) == ("walk", best)
    worst = min(means, key=means.get)
    c = compare_settings(store, "reference/walk", B, lower_is_better=True)
    assert c.a.setting_id == worst


def test_labels_resolve_and_the_default_metric_is_return(store):
    c = compare_settings(store, "walk/barrier=3", "walk/barrier=5")
    assert (c.a.setting_id, c.b.setting_id, c.metric) == (A, B, "return")


def test_json_and_table(store):
    c = compare_settings(store, A, B, metric="steps")
    data = c.to_json()
    assert data["a"]["setting_id"] == A and data["b"]["n_runs"] == 8
    assert set(data["a"]) == {"config", "query", "setting_id", "n_runs", "mean", "iqm", "t_mean"}
    assert data["a"]["config"] == data["b"]["config"] == SMALL.config_id()[:8]
    assert data["probability_a_beats_b"]["value"] == float(c.a_beats_b.estimate)
    text = format_comparison(c)
    assert "mean (bootstrap)" in text and "IQM (bootstrap)" in text
    assert "mean (Student-t)" in text and "P(A beats B) = " in text


@pytest.mark.parametrize(
    ("kwargs", "error", "match"),
    [
        ({"a": "nothing"}, ValueError, r"no setting or group 'nothing' in the store; groups: walk"),
        (
            {"metric": "speed"},
            ValueError,
            r"metric must be one of \['return', 'steps'\] for 'reference/walk/barrier=3'",
        ),
        ({"reduce": "median"}, ValueError, r"reduce must be one of \('mean', 'sum', 'last'\)"),
        ({"alpha": 0.0}, ValueError, r"alpha must be in"),
        ({"n_resamples": 5}, ValueError, r"n_resamples must be an integer in \[27, inf\)"),
        ({"seed": -1}, ValueError, r"seed must be an integer in \[0, inf\)"),
        ({"lower_is_better": "yes"}, TypeError, r"lower_is_better must be True or False"),
    ],
)
def test_bad_input(store, kwargs, error, match):
    arguments = {"a": A, "b": B} | kwargs
    with pytest.raises(error, match=match):
        compare_settings(store, **arguments)


def test_no_database(tmp_path):
    with pytest.raises(FileNotFoundError, match="no results database"):
        compare_settings(tmp_path, A, B)


def test_the_report_gives_the_same_bootstrap_numbers_beside_its_t_intervals(store):
    from rlci.experiments import write_report

    report = write_report(store)
    text = report.path.read_text()
    assert (
        "| number | value [t or Wilson 95%] | value [bootstrap 95%] | IQM [bootstrap 95%]" in text
    )
    summary = json.loads(report.summary_path.read_text())
    c = compare_settings(store, A, B, metric="steps", reduce="mean", seed=0)
    for side, barrier in ((c.a, 3), (c.b, 5)):
        estimate = summary[f"reference.barrier_{barrier}.mean_steps"]
        assert estimate["value"] == pytest.approx(float(side.mean.estimate), rel=1e-12)
        assert (estimate["low"], estimate["high"]) == pytest.approx(
            (side.t_mean.low, side.t_mean.high), rel=1e-12
        )
        assert (estimate["bootstrap"]["low"], estimate["bootstrap"]["high"]) == pytest.approx(
            (float(side.mean.low), float(side.mean.high)), rel=1e-12
        )
        assert estimate["iqm"] == pytest.approx(
            {
                "value": float(side.iqm.estimate),
                "low": float(side.iqm.low),
                "high": float(side.iqm.high),
            },
            rel=1e-12,
        )
