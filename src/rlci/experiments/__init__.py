"""The paper's experiments as data, a resumable runner, a results store and a report.

Layout (one folder per experiment, as bsuite does; everything else is shared):

- :mod:`~rlci.experiments.setting`: :class:`Setting`, one point of a sweep (plain frozen
  data with a stable id such as ``exploration/bootstrap_ucb/window=100``);
- :mod:`~rlci.experiments.experiment`: the sweep model, :class:`Experiment` and
  :class:`Scale` (runs, episodes, runs per job; one for the full experiment, one for
  ``--quick``), with :meth:`Experiment.variant` and :meth:`Experiment.with_overrides`,
  and :class:`SweepModule`, what a package's ``sweep`` module states for
  :meth:`Experiment.from_sweep`;
- :mod:`~rlci.experiments.jobs`: the job transport, :class:`Job` (what a worker gets)
  and :class:`JobResult` / :class:`Trajectory` (what it sends back);
- :mod:`~rlci.experiments.types`: what an analysis reads and returns,
  :class:`ExperimentData`, :class:`SettingData`, :class:`Estimate`, :class:`Section`;
- :mod:`~rlci.experiments.registry`: the immutable registry ``EXPERIMENTS``;
- :mod:`~rlci.experiments.executors`, :mod:`~rlci.experiments.runner`,
  :mod:`~rlci.experiments.store`, :mod:`~rlci.experiments.report`,
  :mod:`~rlci.experiments.commands`: serial/process/Dask executors, ``run_experiment``
  (resumable, failure-tolerant), the SQLite results store, ``write_report`` (reads only
  the store) and what the CLI commands do; :mod:`~rlci.experiments.errors`: what an
  executor raises when a scheduler or cluster fails (:class:`ClusterError`);
- :mod:`~rlci.experiments.results` and :mod:`~rlci.experiments.compare`: the store as a
  tidy pandas DataFrame (:func:`load_results`, :func:`load_configs`,
  :func:`export_results`; pandas is an optional extra) and two settings side by side
  across runs (:func:`compare_settings`, :func:`compare_all`;
  :mod:`~rlci.experiments.compare_figure` draws a comparison, ``rlci compare --plot``);
- ``_rl.py`` (settings to Sarsa(lambda) agents, one job = one batched ``train``),
  ``_rl_experiment.py`` (an experiment of such settings), ``_estimates.py`` (across-run
  t and Wilson intervals), ``_plotting.py`` (figure style);
- one package per experiment: ``exploration/``, ``lambda_tuning/`` (registered as
  ``lambda``), ``tracking/``, ``coverage/``, ``classic/``, ``reference/``.

Adding an experiment ``NAME``: create the package ``rlci/experiments/NAME/`` with

- ``sweep.py``: plain data only: ``NAME``, ``TITLE``, ``CLAIM`` (the paper's claim in
  one sentence; stated here and nowhere else), ``SEED``, ``FULL`` and ``QUICK``
  (:class:`Scale`), ``SETTINGS`` (a tuple of :class:`Setting` built with
  ``Setting.make(NAME, group, params, sweep_keys=...)``) and, if some settings cannot
  run, a ``check_setting(setting)`` that raises ValueError naming the parameter;
- ``job.py``: the job function ``run_NAME_job(job: Job) -> JobResult``, module-level,
  pure and seeded only by ``job.run_seed_sequences()`` (RL experiments call
  ``rlci.experiments._rl.train_job``);
- ``analysis.py``: ``analyse_NAME(data: ExperimentData, out_dir) -> Section``, which
  reads only ``data``, computes the summary numbers (stable keys ``NAME.<...>``) and
  the verdict by a rule stated in the section;
- ``figures.py``: the PNGs the analysis draws (``_plotting.save`` into ``out_dir``);
- ``__init__.py``: ``NAME_UPPER = Experiment.from_sweep(sweep, job_fn=run_NAME_job,
  analyse=analyse_NAME, check_setting=..., cost=...)``, which reads the sweep's data
  from the module; an experiment of Sarsa(lambda) settings (built by ``_rl.py``) is
  ``rl_experiment(sweep, run_NAME_job, analyse_NAME)`` instead, which checks and costs
  its settings as agents;

then import ``NAME_UPPER`` in :mod:`~rlci.experiments.registry` and add it to the tuple
there (its position is the report's order). The registry tests build every setting of
every registered experiment, full and quick, and list every name in report order
(``REPORT_ORDER`` of ``tests/experiments/test_experiment_registry.py``).

Example
-------
>>> from rlci.experiments import get_experiment, make_executor, run_experiment, write_report
>>> experiment = get_experiment("exploration").variant(quick=True)
>>> experiment = experiment.with_overrides({"epsilon": 0.05}, runs=4)
>>> executor = make_executor(workers=2)  # or scheduler="tcp://127.0.0.1:PORT"
>>> try:  # check outcome.ok, or pass check=True to raise JobsFailed
...     outcome = run_experiment(experiment, "results", executor=executor)  # doctest: +SKIP
... finally:
...     executor.shutdown()
>>> report = write_report("results")  # doctest: +SKIP
"""

from rlci.experiments.compare import Comparison, compare_all, compare_settings, format_comparison
from rlci.experiments.errors import ClusterError, SchedulerUnreachable, WorkersLost
from rlci.experiments.executors import DaskExecutor, ProcessExecutor, SerialExecutor, make_executor
from rlci.experiments.experiment import Experiment, Scale, SweepModule
from rlci.experiments.jobs import Job, JobResult, Trajectory
from rlci.experiments.registry import EXPERIMENTS, get_experiment, reproduced_experiments
from rlci.experiments.report import Report, write_report
from rlci.experiments.results import (
    MissingDependency,
    export_results,
    load_configs,
    load_results,
)
from rlci.experiments.runner import JobsFailed, RunOutcome, run_experiment, run_experiments
from rlci.experiments.setting import Setting
from rlci.experiments.types import Estimate, ExperimentData, Section, SettingData

__all__ = [
    "EXPERIMENTS",
    "ClusterError",
    "Comparison",
    "DaskExecutor",
    "Estimate",
    "Experiment",
    "ExperimentData",
    "Job",
    "JobResult",
    "JobsFailed",
    "MissingDependency",
    "ProcessExecutor",
    "Report",
    "RunOutcome",
    "Scale",
    "SchedulerUnreachable",
    "Section",
    "SerialExecutor",
    "Setting",
    "SettingData",
    "SweepModule",
    "Trajectory",
    "WorkersLost",
    "compare_all",
    "compare_settings",
    "export_results",
    "format_comparison",
    "get_experiment",
    "load_configs",
    "load_results",
    "make_executor",
    "reproduced_experiments",
    "run_experiment",
    "run_experiments",
    "write_report",
]
