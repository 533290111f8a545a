"""The paper's experiments as data, a resumable runner, a results store and a report.

- :mod:`rlci.experiments.spec`: the experiment/job interface (frozen specs, jobs, results).
- :mod:`rlci.experiments.registry`: the immutable registry ``EXPERIMENTS``.
- :mod:`rlci.experiments.executors`: serial, process-pool and Dask executors.
- :mod:`rlci.experiments.store`: the SQLite results store (``results.sqlite``).
- :mod:`rlci.experiments.runner`: ``run_experiment`` (resumable, failure-tolerant).
- :mod:`rlci.experiments.report`: ``write_report`` (reads only the store).

Example
-------
>>> from rlci.experiments import get_experiment, run_experiment, write_report
>>> experiment = get_experiment("reference").variant(quick=True)
>>> outcome = run_experiment(experiment, "out", executor="serial", quiet=True)  # doctest: +SKIP
>>> write_report("out")  # doctest: +SKIP
"""

from rlci.experiments.registry import EXPERIMENTS, get_experiment, reproduced_experiments
from rlci.experiments.spec import (
    Estimate,
    Experiment,
    ExperimentData,
    Job,
    JobResult,
    Section,
    Setting,
    SettingData,
    Trajectory,
)

__all__ = [
    "EXPERIMENTS",
    "Estimate",
    "Experiment",
    "ExperimentData",
    "Job",
    "JobResult",
    "Section",
    "Setting",
    "SettingData",
    "Trajectory",
    "get_experiment",
    "reproduced_experiments",
]
