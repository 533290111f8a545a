"""The RL job functions: records in the documented columns, seeded per run."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from rlci.experiments import Experiment, Job
from rlci.experiments.executors import ProcessExecutor
from rlci.experiments.exploration import EXPLORATION
from rlci.experiments.lambda_tuning import LAMBDA
from rlci.experiments.tracking import TRACKING


def _job(
    experiment: Experiment, setting_id: str, runs: tuple[int, ...], episodes: int, **changes
) -> Job:
    setting = next(s for s in experiment.settings if s.id == setting_id)
    if changes:
        setting = setting.replace(**changes)
    return Job(setting, runs, episodes, experiment.seed, experiment.job_fn)


@pytest.mark.parametrize(
    ("experiment", "setting_id", "changes"),
    [
        (EXPLORATION, "exploration/epsilon_greedy/epsilon=0.1", {}),
        (LAMBDA, "lambda/fixed/lam=0.5", {}),
        (LAMBDA, "lambda/bootstrap", {"n_resamples": 50}),
        (TRACKING, "tracking/optimistic/initial_value=10.0", {}),
    ],
)
def test_a_run_gives_the_same_records_alone_or_in_a_batch(experiment, setting_id, changes):
    batch = _job(experiment, setting_id, (3, 4), 2, **changes)
    alone = dataclasses.replace(batch, runs=(4,))
    both, single = batch.fn(batch), alone.fn(alone)
    assert set(both.records) == {"run", "episode", "steps", "return", "outcome", "restarts"}
    assert both.n_rows == 2 * 2
    np.testing.assert_array_equal(both.records["run"], [3, 3, 4, 4])
    np.testing.assert_array_equal(both.records["episode"], [0, 1, 0, 1])
    assert np.all(both.records["steps"] >= 1)
    for name in both.records:
        np.testing.assert_array_equal(both.records[name][2:], single.records[name])
    assert both.diverged == ()


def test_navigation_jobs_keep_the_first_runs_first_and_last_paths():
    job = _job(EXPLORATION, "exploration/epsilon_greedy/epsilon=0.1", (0, 1), 2)
    result = job.fn(job)
    assert [(t.run, t.episode) for t in result.trajectories] == [(0, 0), (0, 1)]
    for path, steps in zip(result.trajectories, result.records["steps"][:2], strict=True):
        assert path.positions.shape == (steps + 1, 2)
        assert path.outcome in {"small", "flashing", "timeout"}
    outcome = result.records["outcome"]
    assert set(outcome) <= {"small", "flashing", "timeout"}


def test_bad_agent_parameters_are_refused_before_any_job_runs():
    with pytest.raises(ValueError, match=r"epsilon must be in \[0\.0, 1\.0\]; got 1.5"):
        EXPLORATION.with_overrides({"epsilon": 1.5})
    with pytest.raises(ValueError, match=r"window must be an integer in \[2, inf\); got 1"):
        EXPLORATION.with_overrides({"window": 1})
    with pytest.raises(ValueError, match=r"lam must be in \[0.0, 1.0\]; got 2.0"):
        LAMBDA.with_overrides({"lam": 2})


def test_a_bootstrap_ucb_job_is_bitwise_identical_in_this_process_and_in_a_worker():
    # The runner tests compare executors on a toy experiment; this one sends a real
    # bootstrap-UCB job (env, tile coder, Sarsa, per-run bootstrap streams) to a spawned
    # worker, whose BLAS runs one thread where this process may run several.
    job = _job(
        EXPLORATION,
        "exploration/bootstrap_ucb/window=50/history=visits",
        (0, 1),
        4,
        n_resamples=100,
    )
    here = job.fn(job)
    pool = ProcessExecutor(1)
    try:
        there = pool.submit(job.fn, job).result()
    finally:
        pool.shutdown()
    assert set(there.records) == set(here.records)
    for name in here.records:
        np.testing.assert_array_equal(there.records[name], here.records[name])
    assert [t.positions.tobytes() for t in there.trajectories] == [
        t.positions.tobytes() for t in here.trajectories
    ]


def test_a_misspelt_lambda_rule_is_refused():
    from rlci.experiments._rl import check_agent_setting

    setting = next(s for s in LAMBDA.settings if s.group == "bootstrap")
    with pytest.raises(
        ValueError,
        match=(
            r"lambda_rule must be one of \['bootstrap', 'control', 'fixed', 'normal'\]; "
            r"got 'bootsrap'"
        ),
    ):
        check_agent_setting(setting.replace(lambda_rule="bootsrap"))
    check_agent_setting(setting)


def test_a_misspelt_policy_is_refused():
    from rlci.experiments._rl import check_agent_setting

    setting = EXPLORATION.settings[0]
    with pytest.raises(ValueError, match=r"policy must be one of .*; got 'softmx'"):
        check_agent_setting(setting.replace(policy="softmx"))


def test_diverged_runs_are_stored_without_nan_and_named():
    # alpha = 1e300 makes the weights overflow in the first episode of every run.
    job = _job(LAMBDA, "lambda/fixed/lam=0.5", (0, 1), 3, alpha=1e300)
    result = job.fn(job)
    assert result.diverged == (0, 1)
    assert np.isfinite(result.records["return"]).all()
    assert set(result.records["outcome"]) == {"diverged"}


def test_converged_runs_need_more_than_half_of_the_last_episodes():
    from rlci.experiments._rl import converged_runs

    hits = np.array(
        [[0, 0, 1, 1, 1], [1, 1, 1, 0, 0], [1, 0, 1, 0, 1], [0, 0, 0, 1, 1]], dtype=bool
    )
    np.testing.assert_array_equal(converged_runs(hits, 3), [True, False, True, True])
    # exactly half is not more than half
    np.testing.assert_array_equal(converged_runs(hits, 4), [True, False, False, False])
    np.testing.assert_array_equal(converged_runs(hits, 50), [True, True, True, False])


def test_only_the_parameters_a_setting_names_reach_the_agent():
    # Defaults live in the agents' constructors; the job layer restates none of them.
    from rlci.experiments._rl import _given

    assert _given({"alpha": 0.5, "lam": 0.9}, alpha="alpha", epsilon="epsilon") == {"alpha": 0.5}
    assert _given({}, alpha="alpha") == {}


def test_every_policy_class_is_a_setting_by_its_name():
    from rlci.agents.policies import POLICY_CLASSES, UCB_CLASSES, NormalUCB
    from rlci.experiments._rl import LAMBDA_BUILDERS, POLICY_BUILDERS, rl_cost

    for cls in POLICY_CLASSES:
        assert type(POLICY_BUILDERS[cls.name]({})) is cls
    for cls in UCB_CLASSES:
        params = {"window": 20, "interval_alpha": 0.1, "restart_min_history": 12}
        policy = POLICY_BUILDERS[f"{cls.name}_restart"](params)
        assert (policy.interval.window, policy.alpha, policy.restart.min_history) == (20, 0.1, 12)
        rule = cls.name.removesuffix("_ucb")
        assert type(LAMBDA_BUILDERS[rule]({})["lam"].interval) is cls
    assert POLICY_BUILDERS["bootstrap_ucb"]({"n_resamples": "ideal"}).n_resamples is None
    assert type(LAMBDA_BUILDERS["control"]({})["lam"].interval) is NormalUCB
    setting = EXPLORATION.settings[0]
    costs = {
        name: rl_cost(setting.replace(policy=name, lambda_rule="fixed"))
        for name in ("epsilon_greedy", "optimistic", "normal_ucb", "bootstrap_ucb_restart")
    }
    assert costs == {
        "epsilon_greedy": 1.0, "optimistic": 4.0, "normal_ucb": 4.0, "bootstrap_ucb_restart": 20.0
    }  # fmt: skip
