"""The paper's experiments as data, a resumable runner, a results store and a report.

- :mod:`rlci.experiments.spec`: the experiment/job interface (frozen specs, jobs, results).
- :mod:`rlci.experiments.registry`: the immutable registry ``EXPERIMENTS``.
- :mod:`rlci.experiments.executors`: serial, process-pool and Dask executors.
- :mod:`rlci.experiments.store`: the SQLite results store (``results.sqlite``).
- :mod:`rlci.experiments.runner`: ``run_experiment`` (resumable, failure-tolerant).
- :mod:`rlci.experiments.report`: ``write_report`` (reads only the store).

Example
-------
>>> from rlci.experiments import get_experiment, make_executor, run_experiment, write_report
>>> experiment = get_experiment("exploration").variant(quick=True)
>>> experiment = experiment.with_overrides({"epsilon": "0.05"}, runs=4)
>>> executor = make_executor(workers=2)  # or scheduler="tcp://HOST:8786"
>>> try:
...     outcome = run_experiment(experiment, "results", executor=executor)  # doctest: +SKIP
... finally:
...     executor.shutdown()
>>> report = write_report("results")  # doctest: +SKIP
"""

from rlci.experiments.executors import (
    DaskExecutor,
    ProcessExecutor,
    SchedulerUnreachable,
    SerialExecutor,
    make_executor,
)
from rlci.experiments.registry import EXPERIMENTS, get_experiment, reproduced_experiments
from rlci.experiments.report import Report, write_report
from rlci.experiments.runner import RunOutcome, run_experiment, run_experiments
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
    "DaskExecutor",
    "Estimate",
    "Experiment",
    "ExperimentData",
    "Job",
    "JobResult",
    "ProcessExecutor",
    "Report",
    "RunOutcome",
    "SchedulerUnreachable",
    "Section",
    "SerialExecutor",
    "Setting",
    "SettingData",
    "Trajectory",
    "get_experiment",
    "make_executor",
    "reproduced_experiments",
    "run_experiment",
    "run_experiments",
    "write_report",
]
