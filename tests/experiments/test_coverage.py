"""Tests of the coverage experiment: processes, methods, jobs, analysis and report."""

from __future__ import annotations

import dataclasses
import json
import math

import numpy as np
import pytest

from rlci._rng import child_seed
from rlci.experiments import Job, get_experiment
from rlci.experiments.coverage import (
    COVERAGE,
    METHODS,
    PROCESS_NAMES,
    PROCESSES,
    RECOMMENDED,
    WINDOW_LENGTHS,
    cell_results,
    check_coverage_setting,
    drift_target,
    goal_met,
    run_coverage_job,
    sarsa_traces,
    setting_seed,
)
from rlci.experiments.coverage.processes import drift_mean

# The study's discrete processes give constant windows, whose zero-width intervals it
# counts as misses; the public interval functions warn about them.
pytestmark = pytest.mark.filterwarnings("ignore:samples.*constant:RuntimeWarning")


def _job(process: str, n: int, runs: tuple[int, ...], **changes: object) -> Job:
    setting = next(
        s for s in COVERAGE.settings if s.param("process") == process and s.param("n") == n
    )
    if changes:
        setting = setting.replace(**changes)  # type: ignore[arg-type]
    return Job(setting, runs, 1, COVERAGE.seed, run_coverage_job)


# --------------------------------------------------------------------------- processes


@pytest.mark.parametrize("phi", [0.3, 0.7, 0.9])
def test_ar1_has_its_autocorrelation_mean_zero_and_skew(phi: float) -> None:
    draw = PROCESSES[f"ar1_{phi}"](np.random.default_rng(1), 400, 500)
    x = draw.samples
    assert x.shape == (400, 500) and np.all(draw.target == 0.0)
    lag1 = np.mean(x[:, 1:] * x[:, :-1]) / np.mean(x**2)
    assert lag1 == pytest.approx(phi, abs=0.02)
    assert np.var(x) == pytest.approx(1.0 / (1.0 - phi**2), rel=0.08)  # stationary start
    assert abs(np.mean(x)) < 4.0 * math.sqrt(1 / (1 - phi) ** 2 / x.size)
    assert np.mean((x - x.mean()) ** 3) > 0.0  # skewed right like its innovations


def test_drift_target_is_the_window_average_of_the_mean() -> None:
    for n in (1, 50, 1000):
        assert drift_target(n) == pytest.approx(float(drift_mean(n).mean()), rel=1e-12)
    draw = PROCESSES["drift"](np.random.default_rng(2), 4000, 100)
    # Replication average of each step's value follows mu_t; the window mean the target.
    assert np.abs(draw.samples.mean(axis=0) - drift_mean(100)).max() < 0.1
    assert draw.samples.mean() == pytest.approx(drift_target(100), abs=0.03)


def test_switching_mean_has_the_stated_autocovariance_and_target() -> None:
    from rlci.experiments.coverage.processes import SWITCH_NOISE, SWITCH_PROBABILITY

    draw = PROCESSES["switching"](np.random.default_rng(5), 2000, 200)
    x = draw.samples
    assert np.all(draw.target == 0.0)
    # Cov(X_t, X_{t+j}) = (1 - 2q)^j for j >= 1 and 1 + s^2 at j = 0.
    gamma = [np.mean(x[:, j:] * x[:, : 200 - j]) for j in (0, 1, 5)]
    assert gamma[0] == pytest.approx(1.0 + SWITCH_NOISE**2, rel=0.02)
    for value, j in zip(gamma[1:], (1, 5), strict=True):
        assert value == pytest.approx((1.0 - 2.0 * SWITCH_PROBABILITY) ** j, abs=0.03)
    assert np.abs(x.mean(axis=0)).max() < 0.2  # stationary start: E[X_t] = 0 at every t


def test_arma11_has_its_autocorrelation_and_mean_zero() -> None:
    draw = PROCESSES["arma11"](np.random.default_rng(6), 2000, 300)
    x = draw.samples
    phi, theta = 0.9, -0.5
    rho1 = (1 + phi * theta) * (phi + theta) / (1 + 2 * phi * theta + theta**2)
    lag = [np.mean(x[:, j:] * x[:, : 300 - j]) / np.mean(x**2) for j in (1, 2)]
    assert lag[0] == pytest.approx(rho1, abs=0.02)
    assert lag[1] == pytest.approx(phi * rho1, abs=0.02)
    assert np.all(draw.target == 0.0) and abs(x.mean()) < 0.05


def test_processes_draw_only_from_their_generator() -> None:
    for process in PROCESSES.values():
        a = process(np.random.default_rng(3), 2, 50).samples
        b = process(np.random.default_rng(3), 2, 50).samples
        np.testing.assert_array_equal(a, b)


def test_sarsa_traces_do_not_depend_on_batching() -> None:
    both = sarsa_traces(11, [0, 1, 2], 30, burn_in=20)
    alone = sarsa_traces(11, [2], 30, burn_in=20)
    assert both.shape == (3, 30)
    np.testing.assert_array_equal(both[2], alone[0])
    assert np.all(np.isfinite(both)) and not np.array_equal(both[0], both[1])


# --------------------------------------------------------------------------- methods


def test_child_seed_equals_spawn_without_mutating() -> None:
    seed = np.random.SeedSequence(5, spawn_key=(3,))
    mine = child_seed(seed, 4)
    assert mine.spawn_key == seed.spawn(5)[4].spawn_key
    fresh = np.random.SeedSequence(5, spawn_key=(3,))
    assert child_seed(fresh, 4).generate_state(2).tolist() == mine.generate_state(2).tolist()
    assert fresh.n_children_spawned == 0


def test_every_method_gives_ordered_finite_endpoints_per_window() -> None:
    x = PROCESSES["ar1_0.7"](np.random.default_rng(4), 3, 60).samples
    seeds = [np.random.SeedSequence(9, spawn_key=(r,)) for r in range(3)]
    for name, method in METHODS.items():
        low, high = method(x, seeds, 0.05, 200)
        assert low.shape == high.shape == (3,), name
        assert np.all(low < x.mean(axis=-1)) and np.all(x.mean(axis=-1) < high), name
        # A window's interval depends only on that window and its own seed.
        low1, high1 = method(x[1:2], seeds[1:2], 0.05, 200)
        assert low1[0] == low[1] and high1[0] == high[1], name
    assert RECOMMENDED in METHODS


# --------------------------------------------------------------------------- jobs


def test_job_is_reproducible_and_independent_of_batching() -> None:
    full = run_coverage_job(_job("ar1_0.7", 50, (0, 1, 2, 3), n_resamples=100))
    again = run_coverage_job(_job("ar1_0.7", 50, (0, 1, 2, 3), n_resamples=100))
    part = run_coverage_job(_job("ar1_0.7", 50, (2, 3), n_resamples=100))
    assert full.n_rows == 4
    for name, column in full.records.items():
        np.testing.assert_array_equal(column, again.records[name])
        np.testing.assert_array_equal(column[2:], part.records[name])
    assert set(full.records) == {"run", "center", "target"} | {
        f"{side}_{m}" for m in METHODS for side in ("low", "high")
    }


def test_cells_are_seeded_independently() -> None:
    a = run_coverage_job(_job("ar1_0.7", 50, (0,), n_resamples=100)).records["center"]
    b = run_coverage_job(_job("ar1_0.9", 50, (0,), n_resamples=100)).records["center"]
    assert a[0] != b[0]
    assert setting_seed(1, "coverage/x/n=1") != setting_seed(1, "coverage/x/n=2")


@pytest.mark.parametrize(
    ("changes", "match"),
    [
        ({"process": "garch"}, "process must be one of"),
        ({"n": 5}, "n must be an integer >= 10"),
        ({"alpha": 0.7}, "alpha must be a float"),
        ({"n_resamples": 10}, "n_resamples"),
    ],
)
def test_check_setting_rejects_bad_values(changes: dict[str, object], match: str) -> None:
    setting = COVERAGE.settings[0].replace(**changes)  # type: ignore[arg-type]
    with pytest.raises(ValueError, match=match):
        check_coverage_setting(setting)


def test_experiment_is_registered_and_every_setting_builds() -> None:
    assert get_experiment("coverage") is COVERAGE
    ids = [s.id for s in COVERAGE.settings]
    assert len(ids) == len(PROCESS_NAMES) * len(WINDOW_LENGTHS) == len(set(ids))
    assert "coverage/ar1_0.7/n=100" in ids
    for setting in COVERAGE.settings:
        check_coverage_setting(setting)
    quick = COVERAGE.variant(quick=True)
    assert quick.settings == COVERAGE.settings and quick.runs < COVERAGE.runs
    assert COVERAGE.runs >= 1000
    with pytest.raises(dataclasses.FrozenInstanceError):
        COVERAGE.runs = 3  # type: ignore[misc]


# --------------------------------------------------------------------------- analysis


def _records(low: list[float], high: list[float], target: list[float]) -> dict[str, np.ndarray]:
    records = {"center": np.zeros(len(low)), "target": np.asarray(target)}
    for m in METHODS:
        records[f"low_{m}"], records[f"high_{m}"] = np.asarray(low), np.asarray(high)
    return records


def test_cell_results_count_coverage_and_tails_by_hand() -> None:
    records = _records(low=[-1, -1, 0.5, -3, -1], high=[1, 1, 2, -2, 1], target=[0, 1, 0, 0, 2])
    cell = cell_results("ar1_0.3", 50, records, alpha=0.05)[0]
    # covered: rows 0, 1 (closed interval); below target: rows 3, 4; above target: row 2
    assert (cell.coverage, cell.miss_low, cell.miss_high) == (0.4, 0.2, 0.4)
    assert cell.coverage_se == pytest.approx(math.sqrt(0.4 * 0.6 / 5))
    assert cell.width == 2.0  # median of 2, 2, 1.5, 1, 2
    assert cell.target_se == 0.0
    assert cell.oracle_width == pytest.approx(2 * 1.96 * np.std([0, 1, 0, 0, 2], ddof=1), rel=1e-4)


def test_the_oracle_width_follows_the_level_of_the_cell() -> None:
    records = _records(low=[-1, -1, 0.5, -3, -1], high=[1, 1, 2, -2, 1], target=[0, 1, 0, 0, 2])
    spread = np.std([0, 1, 0, 0, 2], ddof=1)
    for alpha, z in ((0.05, 1.959963984540054), (0.1, 1.6448536269514722), (0.01, 2.5758293035489)):
        cell = cell_results("ar1_0.3", 50, records, alpha=alpha)[0]
        assert cell.oracle_width == pytest.approx(2 * z * spread, rel=1e-12)


def test_sarsa_target_is_leave_one_out_mean() -> None:
    records = _records(low=[0.0] * 4, high=[2.5] * 4, target=[0.0] * 4)
    records["center"] = np.array([1.0, 2.0, 3.0, 10.0])
    cell = cell_results("sarsa", 50, records, alpha=0.05)[0]
    # LOO targets 5, 14/3, 4.33, 2: only the last lies in [0, 2.5]
    assert cell.coverage == 0.25 and cell.miss_high == 0.75
    assert cell.target_se == pytest.approx(np.std([1, 2, 3, 10], ddof=1) / math.sqrt(3))


def test_goal_names_failing_cells() -> None:
    cells = cell_results(
        "ar1_0.7", 400, _records([-1.0] * 10, [1.0] * 10, [0.0] * 9 + [5.0]), alpha=0.05
    )
    met, failures = goal_met(cells, RECOMMENDED)
    assert not met and failures == ["ar1_0.7 n=400: 90.0%"]


def test_dependence_goal_checks_level_tails_and_width_outside_understood_failures() -> None:
    from rlci.experiments.coverage.analysis import dependence_goal

    # 20 replications, one miss above the target: 95% covered, but a 5% tail.
    one_tail = _records([-1.0] * 20, [1.0] * 20, [0.0] * 19 + [5.0])
    one_tail["center"] = np.linspace(-1.0, 1.0, 20) + one_tail["target"]
    # every replication covered (too often), by intervals 2 / (2 * 1.96 * sd) oracle widths wide
    wide = _records([-1.0] * 20, [1.0] * 20, [0.0] * 20)
    wide["center"] = np.linspace(-0.1, 0.1, 20)
    ratio = 2.0 / (2 * 1.959963984540054 * np.std(wide["center"], ddof=1))
    cells = cell_results("switching", 100, one_tail, alpha=0.05)
    cells += cell_results("arma11", 400, wide, alpha=0.05)
    cells += cell_results("drift", 100, _records([-1.0] * 10, [1.0] * 10, [9.0] * 10), alpha=0.05)
    cells += cell_results("arma11", 50, _records([-1.0] * 10, [1.0] * 10, [9.0] * 10), alpha=0.05)
    met, failures = dependence_goal(cells, RECOMMENDED)
    # drift (understood) and n = 50 (below the goal's range) are not judged
    assert not met
    assert failures == [
        "switching n=100: tails 5.0 / 0.0%",
        f"arma11 n=400: coverage 100.0%, width {ratio:.2f}",
    ]
    assert dependence_goal(cells[2 * len(METHODS) :], RECOMMENDED) == (True, [])


@pytest.mark.slow
def test_quick_pipeline_runs_and_reports(tmp_path) -> None:  # type: ignore[no-untyped-def]
    from rlci.experiments.report import write_report
    from rlci.experiments.runner import run_experiment

    small = COVERAGE.variant(quick=True).with_overrides(
        {"n_resamples": 60, "runs_per_job": 3}, runs=6
    )
    small = dataclasses.replace(
        small, settings=tuple(s for s in small.settings if s.param("n") <= 100)
    )
    outcome = run_experiment(small, tmp_path, quiet=True)
    assert outcome.ok
    write_report(tmp_path)
    summary = json.loads((tmp_path / "summary.json").read_text())
    entry = summary[f"coverage.ar1_0.7.100.{RECOMMENDED}.coverage"]
    assert entry["n"] == 6 and 0.0 <= entry["value"] <= 1.0
    assert "coverage.sarsa.50.mbb_basic.miss_low" in summary
    assert (tmp_path / "coverage.png").stat().st_size > 10_000
    assert "| ar1_0.9 | 50 |" in (tmp_path / "report.md").read_text()


def test_tables_and_figure_show_the_window_lengths_that_were_run(tmp_path) -> None:  # type: ignore[no-untyped-def]
    from rlci.experiments import ExperimentData, SettingData
    from rlci.experiments.coverage import analyse_coverage

    overridden = COVERAGE.with_overrides({"n": 200})
    settings = []
    for setting in overridden.settings:
        records = _records([-1.0] * 4, [1.0] * 4, [0.0, 0.0, 0.0, 2.0])
        records["center"] = np.array([0.1, -0.2, 0.3, 0.0])
        settings.append(SettingData(setting, records, (), 4))
    data = ExperimentData("coverage", overridden.config(), tuple(settings), 1.0)
    section = analyse_coverage(data, tmp_path)
    for process in ("ar1_0.3", "drift", "sarsa"):
        assert section.markdown.count(f"| {process} | 200 |") == 3  # coverage, tails, widths
    assert "coverage.ar1_0.3.200.normal.coverage" in section.summary
    assert section.figures == ("coverage.png",)
