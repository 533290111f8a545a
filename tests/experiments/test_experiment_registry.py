"""The registry is immutable and every setting of every experiment builds."""

from __future__ import annotations

import dataclasses
import json
import pickle

import pytest

from rlci.experiments import EXPERIMENTS, Experiment, get_experiment, reproduced_experiments
from rlci.experiments._rl import check_agent_setting, rl_cost


def test_the_registry_cannot_be_changed():
    with pytest.raises(TypeError):
        EXPERIMENTS["mine"] = EXPERIMENTS["reference"]  # type: ignore[index]
    with pytest.raises(TypeError):
        del EXPERIMENTS["reference"]  # type: ignore[attr-defined]
    experiment = EXPERIMENTS["reference"]
    with pytest.raises(dataclasses.FrozenInstanceError):
        experiment.runs = 1  # type: ignore[misc]
    with pytest.raises(dataclasses.FrozenInstanceError):
        experiment.settings[0].group = "other"  # type: ignore[misc]
    assert isinstance(experiment.settings, tuple)
    assert isinstance(experiment.settings[0].params, tuple)


def test_unknown_names_are_refused_with_the_known_ones():
    with pytest.raises(ValueError, match=r"unknown experiment 'nope'; known: .*reference"):
        get_experiment("nope")


@pytest.mark.parametrize("name", list(EXPERIMENTS))
@pytest.mark.parametrize("quick", [False, True])
def test_every_setting_of_every_experiment_builds(name, quick):
    experiment = get_experiment(name).variant(quick=quick)
    assert isinstance(experiment, Experiment)
    assert experiment.quick == quick
    jobs = experiment.jobs()
    assert len({job.key for job in jobs}) == len(jobs)
    for setting in experiment.settings:
        assert setting.id.startswith(f"{name}/")
        experiment.check_setting(setting)
        runs = sorted(r for job in jobs if job.setting == setting for r in job.runs)
        assert runs == list(range(experiment.runs))
    json.dumps(experiment.config())
    pickle.loads(pickle.dumps(jobs[0]))  # jobs travel to processes and Dask workers


REPORT_ORDER = ("exploration", "lambda", "tracking", "coverage", "classic", "reference")
"""Every experiment the registry must hold, in the report's order."""


def test_every_experiment_is_registered_in_report_order():
    assert tuple(EXPERIMENTS) == REPORT_ORDER
    reproduced = tuple(e.name for e in reproduced_experiments())
    assert reproduced == ("exploration", "lambda", "tracking", "coverage", "classic")


@pytest.mark.parametrize("name", ["exploration", "lambda", "tracking"])
def test_the_paper_experiments_run_the_papers_30_runs(name):
    assert EXPERIMENTS[name].runs == 30


@pytest.mark.parametrize("name", ["exploration", "lambda", "tracking", "classic"])
def test_the_rl_experiments_check_and_cost_their_settings_as_agents(name):
    experiment = EXPERIMENTS[name]
    assert experiment.check_setting is check_agent_setting
    assert experiment.cost is rl_cost
