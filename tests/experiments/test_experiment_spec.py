"""The experiment/job interface: settings, ids, expansion into jobs, overrides."""

from __future__ import annotations

import dataclasses
import pickle
import types

import numpy as np
import pytest

from rlci._rng import run_seed_sequence
from rlci.experiments import Estimate, Experiment, JobResult, Scale, Setting
from rlci.experiments.jobs import job_key
from rlci.experiments.reference import REFERENCE, run_reference_job


def test_setting_id_names_experiment_group_and_sweep_keys_in_order():
    setting = Setting.make(
        "exploration",
        "bootstrap_ucb",
        {"window": 100, "alpha": 0.05, "epsilon": 0.0},
        sweep_keys=("window", "alpha"),
    )
    assert setting.id == "exploration/bootstrap_ucb/window=100/alpha=0.05"
    assert setting.label == "bootstrap_ucb/window=100/alpha=0.05"
    assert setting.params == (("alpha", 0.05), ("epsilon", 0.0), ("window", 100))
    assert Setting.from_json(setting.to_json()) == setting


def test_setting_rejects_non_scalar_params_and_unknown_sweep_keys():
    with pytest.raises(TypeError, match=r"parameter 'w'.*list"):
        Setting.make("e", "g", {"w": [1, 2]})
    with pytest.raises(ValueError, match=r"parameter 'w' must be finite; got nan"):
        Setting.make("e", "g", {"w": float("nan")})
    with pytest.raises(ValueError, match=r"\['x'\] are not in params"):
        Setting.make("e", "g", {"w": 1}, sweep_keys=("x",))
    with pytest.raises(KeyError, match="has no parameter 'x'"):
        Setting.make("e", "g", {"w": 1}).param("x")


def test_jobs_cover_every_run_of_every_setting_once_in_contiguous_batches():
    experiment = REFERENCE.with_overrides({"runs_per_job": 4}, runs=10)
    jobs = experiment.jobs()
    assert len(jobs) == len(experiment.settings) * 3  # 4 + 4 + 2 runs
    for setting in experiment.settings:
        runs = [r for job in jobs if job.setting == setting for r in job.runs]
        assert runs == list(range(10))
    assert [len(job.runs) for job in jobs[:3]] == [4, 4, 2]
    assert len({job.key for job in jobs}) == len(jobs)


def test_job_key_is_stable_and_changes_with_content():
    job = REFERENCE.jobs()[0]
    # A literal: keys must not change between processes, machines or releases.
    assert job.id == "reference/walk/barrier=3/runs=0-9"
    assert job.key == "reference/walk/barrier=3/runs=0-9@dcf4f2033c95"
    assert job.key == pickle.loads(pickle.dumps(job)).key
    # the key of schema-2 stores (content only), which the migration recomputes
    legacy = job_key(job.setting.to_json(), job.runs, job.episodes, job.seed)
    assert legacy == "reference/walk/barrier=3/runs=0-9@0235eec82ce2"
    # the same runs of another configuration are another job: stored beside this one
    assert REFERENCE.with_overrides(runs=20).jobs()[0].runs == job.runs
    assert REFERENCE.with_overrides(runs=20).jobs()[0].key != job.key
    assert REFERENCE.with_overrides(seed=1).jobs()[0].key != job.key
    assert REFERENCE.with_overrides({"episodes": 7}).jobs()[0].key != job.key
    assert REFERENCE.with_overrides({"delay": 0.5}).jobs()[0].key != job.key


def test_run_seed_sequences_do_not_depend_on_the_batch():
    job = REFERENCE.with_overrides({"runs_per_job": 3}).jobs()[1]
    assert job.runs == (3, 4, 5)
    for run, seq in zip(job.runs, job.run_seed_sequences(), strict=True):
        assert seq.spawn_key == run_seed_sequence(REFERENCE.seed, run).spawn_key


def test_job_results_do_not_depend_on_runs_per_job():
    small = REFERENCE.with_overrides({"runs_per_job": 2, "episodes": 20}, runs=4)
    large = REFERENCE.with_overrides({"runs_per_job": 4, "episodes": 20}, runs=4)
    setting_jobs = [j for j in small.jobs() if j.setting == small.settings[0]]
    pieces = [run_reference_job(j).records["steps"] for j in setting_jobs]
    whole = run_reference_job(large.jobs()[0]).records["steps"]
    np.testing.assert_array_equal(np.concatenate(pieces), whole)


def test_overrides_take_the_parameter_type_and_name_bad_input():
    changed = REFERENCE.with_overrides({"barrier": 4, "delay": 1})
    assert [s.param("barrier") for s in changed.settings] == [4]  # merged: both became 4
    assert changed.settings[0].param("delay") == 1.0
    assert isinstance(changed.settings[0].param("delay"), float)  # an int widens to float
    with pytest.raises(ValueError, match=r"unknown parameter 'nope' for experiment 'reference'"):
        REFERENCE.with_overrides({"nope": 1})
    with pytest.raises(TypeError, match=r"barrier must be an integer; got str 'x'"):
        REFERENCE.with_overrides({"barrier": "x"})
    with pytest.raises(TypeError, match=r"barrier must be an integer; got float 4.0"):
        REFERENCE.with_overrides({"barrier": 4.0})
    with pytest.raises(TypeError, match=r"delay must be a real number; got str '0.5'"):
        REFERENCE.with_overrides({"delay": "0.5"})
    with pytest.raises(ValueError, match=r"delay must be a finite real number; got inf"):
        REFERENCE.with_overrides({"delay": float("inf")})
    with pytest.raises(ValueError, match=r"barrier must be an integer >= 1; got 0"):
        REFERENCE.with_overrides({"barrier": 0})
    with pytest.raises(ValueError, match=r"episodes must be an integer in \[1, 92233\d+\]; got 0"):
        REFERENCE.with_overrides({"episodes": 0})


def test_experiment_validates_its_fields():
    with pytest.raises(ValueError, match=r"runs must be an integer in \[1, 92233\d+\]; got 0"):
        Scale(runs=0, episodes=1, runs_per_job=1)
    with pytest.raises(ValueError, match=r"seed must be an integer in \[0, 92233\d+\]; got -1"):
        dataclasses.replace(REFERENCE, seed=-1)
    with pytest.raises(ValueError, match="duplicate setting ids"):
        dataclasses.replace(REFERENCE, settings=REFERENCE.settings * 2)
    with pytest.raises(ValueError, match="do not belong to experiment 'other'"):
        dataclasses.replace(REFERENCE, name="other")
    with pytest.raises(ValueError, match="at least one setting"):
        scale = Scale(1, 1, 1)
        Experiment("x", "t", "c", (), scale, scale, 0, run_reference_job, REFERENCE.analyse)


def test_from_sweep_takes_every_sweep_field_from_the_module():
    sweep = types.SimpleNamespace(
        NAME="walk",
        TITLE="A title",
        CLAIM="A claim.",
        SEED=7,
        FULL=Scale(4, 3, 2),
        QUICK=Scale(2, 1, 1),
        SETTINGS=(Setting.make("walk", "b", {"barrier": 3}, sweep_keys=("barrier",)),),
    )
    experiment = Experiment.from_sweep(
        sweep, job_fn=run_reference_job, analyse=REFERENCE.analyse, min_runs=2, notes="n"
    )
    assert (experiment.name, experiment.title, experiment.claim) == ("walk", "A title", "A claim.")
    assert (experiment.seed, experiment.settings) == (7, sweep.SETTINGS)
    assert (experiment.full, experiment.quick_scale) == (sweep.FULL, sweep.QUICK)
    assert (experiment.min_runs, experiment.notes, experiment.quick) == (2, "n", False)
    assert experiment.job_fn is run_reference_job and experiment.analyse is REFERENCE.analyse
    with pytest.raises(TypeError, match="unexpected keyword argument 'note'"):
        Experiment.from_sweep(sweep, job_fn=run_reference_job, analyse=REFERENCE.analyse, note="")


def test_quick_variant_keeps_the_structure():
    quick = REFERENCE.variant(quick=True)
    assert quick.quick and not REFERENCE.quick
    assert quick.scale == REFERENCE.quick_scale and REFERENCE.scale == REFERENCE.full
    assert quick.variant(quick=True) is quick
    assert [s.id for s in quick.settings] == [s.id for s in REFERENCE.settings]
    assert quick.runs < REFERENCE.runs and quick.episodes < REFERENCE.episodes
    assert REFERENCE.variant(quick=False) is REFERENCE
    assert quick.config()["quick"] is True and REFERENCE.config()["quick"] is False


def test_overrides_of_the_quick_variant_change_the_quick_scale_only():
    quick = REFERENCE.variant(quick=True).with_overrides({"episodes": 7}, runs=5)
    assert (quick.runs, quick.episodes, quick.quick) == (5, 7, True)
    assert quick.full == REFERENCE.full


def test_job_result_checks_its_columns():
    result = JobResult.from_arrays({"run": [0, 0], "x": [1.5, 2.5], "goal": ["a", "b"]})
    assert result.n_rows == 2
    with pytest.raises(ValueError, match="one length"):
        JobResult.from_arrays({"a": [1, 2], "b": [1]})
    with pytest.raises(ValueError, match="1-D"):
        JobResult.from_arrays({"a": [[1, 2]]})
    with pytest.raises(TypeError, match="unsupported dtype"):
        JobResult.from_arrays({"a": np.array([object()])})


def test_estimate_json_turns_non_finite_numbers_into_null():
    assert Estimate(1.0, float("nan"), 2.0, 1).to_json() == {
        "value": 1.0,
        "low": None,
        "high": 2.0,
        "n": 1,
    }
    assert Estimate(0.9, 0.8, 1.0, 1000, se=0.01).to_json()["se"] == 0.01


def test_records_with_nan_are_refused_naming_the_column():
    with pytest.raises(ValueError, match=r"records column 'return' contains NaN at rows \[1\]"):
        JobResult.from_arrays({"run": [0, 0], "return": [1.0, float("nan")]})
    ok = JobResult.from_arrays({"run": [0, 0], "return": [1.0, float("inf")]})
    assert ok.n_rows == 2


@pytest.mark.parametrize(
    ("experiment", "key", "value"),
    [
        ("exploration", "policy", "greedy"),
        ("lambda", "lambda_rule", "normal"),
        ("tracking", "policy", "optimistic"),
        ("coverage", "process", "drift"),
    ],
)
def test_a_parameter_that_defines_the_groups_cannot_be_overridden(experiment, key, value):
    from rlci.experiments.registry import get_experiment

    with pytest.raises(
        ValueError,
        match=(
            rf"'{key}' defines the settings' groups .* cannot be overridden; "
            rf"got {key}='{value}'"
        ),
    ):
        get_experiment(experiment).with_overrides({key: value})


def test_sweep_keys_and_shared_parameters_stay_overridable():
    from rlci.experiments.registry import get_experiment

    exploration = get_experiment("exploration").with_overrides({"window": 60})
    ids = {s.id for s in exploration.settings}
    assert "exploration/bootstrap_ucb/window=60/history=visits" in ids
    coverage = get_experiment("coverage").with_overrides({"n": 200, "alpha": 0.1})
    assert {s.param("n") for s in coverage.settings} == {200}


def test_coverage_needs_two_runs_for_its_leave_one_out_target():
    from rlci.experiments.registry import get_experiment

    coverage = get_experiment("coverage")
    with pytest.raises(ValueError, match=r"runs must be >= 2 for experiment 'coverage'; got 1"):
        coverage.with_overrides(runs=1)
    with pytest.raises(ValueError, match=r"runs must be >= 2 .*got 1"):
        coverage.variant(quick=True).with_overrides(runs=1)
    assert coverage.with_overrides(runs=2).runs == 2
    assert REFERENCE.with_overrides(runs=1).runs == 1
