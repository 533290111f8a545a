"""An RL experiment: a sweep whose settings configure Sarsa(lambda) agents.

Every such setting is checked by building its policy and lambda rule
(:func:`~rlci.experiments._rl.check_agent_setting`) and costed by its policy and lambda
rule (:func:`~rlci.experiments._rl.rl_cost`); :func:`rl_experiment` states that once for
the exploration, lambda, tracking and classic experiments.
"""

from __future__ import annotations

from typing import Any

from rlci.experiments._rl import check_agent_setting, rl_cost
from rlci.experiments.experiment import Experiment, SweepModule
from rlci.experiments.jobs import JobFunction
from rlci.experiments.types import Analysis


def rl_experiment(
    sweep: SweepModule, job_fn: JobFunction, analyse: Analysis, **options: Any
) -> Experiment:
    """:meth:`Experiment.from_sweep` with the agent check and cost of :mod:`._rl`.

    ``options`` are the other optional fields (``min_runs``, ``in_reproduce``,
    ``notes``).
    """
    return Experiment.from_sweep(
        sweep,
        job_fn=job_fn,
        analyse=analyse,
        check_setting=check_agent_setting,
        cost=rl_cost,
        **options,
    )
