"""The types an analysis reads and returns, shared by every experiment and the report.

The analysis of an experiment is ``analyse(data: ExperimentData, out_dir: Path) ->
Section``: it reads only what the store gives it (:class:`ExperimentData`: the recorded
configuration, the settings and their records), may write PNG figures into ``out_dir``,
and returns a :class:`Section`: the summary numbers for ``summary.json`` (flat stable
keys to :class:`Estimate`), the figure file names, the report's markdown body and a
:data:`Verdict` computed from the numbers by the rule stated in ``verdict_rule``. The
section's title and the paper's claim come from the :class:`~rlci.experiments.Experiment`.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Literal, Protocol, TypeAlias

import numpy as np

from rlci.experiments.jobs import Trajectory
from rlci.experiments.setting import Setting

Verdict: TypeAlias = Literal["reproduced", "partly", "not reproduced", "inconclusive"]
"""The report's plain verdict on a claim of the paper."""


def _clean(x: float) -> float | None:
    """A finite float, or None for JSON null."""
    return float(x) if math.isfinite(x) else None


@dataclass(frozen=True)
class Bootstrapped:
    """The runs behind an :class:`Estimate` by the stratified bootstrap (:mod:`rlci.stats`).

    ``mean_low``/``mean_high``: the percentile interval of the mean over runs (for a
    fraction, of the fraction); ``iqm`` with ``iqm_low``/``iqm_high``: the interquartile
    mean and its interval (for means of per-run values only). Agarwal et al. (2021).
    """

    mean_low: float
    mean_high: float
    iqm: float | None = None
    iqm_low: float | None = None
    iqm_high: float | None = None

    def to_json(self) -> dict[str, dict[str, float | None]]:
        """``{"bootstrap": {"low", "high"}}``, and ``"iqm": {"value", "low", "high"}``."""
        out = {"bootstrap": {"low": _clean(self.mean_low), "high": _clean(self.mean_high)}}
        if self.iqm is not None and self.iqm_low is not None and self.iqm_high is not None:
            out["iqm"] = {
                "value": _clean(self.iqm),
                "low": _clean(self.iqm_low),
                "high": _clean(self.iqm_high),
            }
        return out


@dataclass(frozen=True)
class Estimate:
    """A headline number for ``summary.json``: value, its 95% interval and its count.

    ``n`` is the number of independent runs (or replications) behind the value; ``se``
    an optional standard error (e.g. the Monte Carlo error of a coverage estimate);
    ``bootstrap`` the same runs' stratified-bootstrap numbers, where the estimate was
    computed from per-run values (two runs or more).
    """

    value: float
    low: float
    high: float
    n: int
    se: float | None = None
    bootstrap: Bootstrapped | None = None

    def to_json(self) -> dict[str, Any]:
        """JSON-ready dict; non-finite numbers become null; ``se`` and the bootstrap's
        ``bootstrap`` and ``iqm`` objects only when given."""
        out: dict[str, Any] = {
            "value": _clean(self.value),
            "low": _clean(self.low),
            "high": _clean(self.high),
            "n": int(self.n),
        }
        if self.se is not None:
            out["se"] = _clean(self.se)
        if self.bootstrap is not None:
            out.update(self.bootstrap.to_json())
        return out


@dataclass(frozen=True)
class SettingData:
    """The stored results of one setting: its records (all runs concatenated) and more.

    ``n_runs`` counts the runs kept for the analysis (diverged runs excluded);
    ``diverged`` names the diverged runs, whose records are stored but left out of
    :meth:`per_run`; ``compute_seconds`` is the sum of the wall times of the setting's
    jobs, each measured on its worker around the job function (so it includes making the
    env and the agent).
    """

    setting: Setting
    records: Mapping[str, np.ndarray]
    trajectories: tuple[Trajectory, ...]
    n_runs: int
    diverged: tuple[int, ...] = ()
    compute_seconds: float = 0.0

    def column(self, name: str) -> np.ndarray:
        """One records column (KeyError naming the setting if absent)."""
        if name not in self.records:
            raise KeyError(f"setting {self.setting.id!r} has no records column {name!r}")
        return self.records[name]

    def per_run(self, name: str, episodes: int) -> np.ndarray:
        """A per-episode column as an (n_runs, episodes) array, rows in run order.

        Requires the ``run`` and ``episode`` columns (RL experiments). Diverged runs are
        left out: their episodes after the divergence hold placeholders (0 steps, 0
        return), which would drag every mean towards 0; the report says how many runs
        were excluded.
        """
        run, episode, values = self.column("run"), self.column("episode"), self.column(name)
        if self.diverged:
            kept = ~np.isin(run, np.asarray(self.diverged, dtype=run.dtype))
            run, episode, values = run[kept], episode[kept], values[kept]
        runs = np.unique(run)
        table = np.zeros((runs.size, episodes), dtype=values.dtype)
        table[np.searchsorted(runs, run), episode] = values
        return table


@dataclass(frozen=True)
class ExperimentData:
    """Everything the store knows about one recorded configuration of an experiment.

    ``config`` is the configuration recorded before the first job (see
    :meth:`Experiment.config`); ``settings`` holds only settings with finished jobs;
    ``elapsed_seconds`` is the wall time of the run sessions of this configuration
    (from the start of the command to its last job) and ``compute_seconds`` the sum of
    its jobs' own times (on any number of workers);
    ``failed_jobs`` names the jobs that failed or diverged; ``mixed_versions`` maps the
    id of each setting whose jobs were computed by different rlci versions to those
    versions (a job's key does not include the version, so a resume after an upgrade
    mixes them).
    """

    experiment: str
    config: Mapping[str, Any]
    settings: tuple[SettingData, ...]
    elapsed_seconds: float
    failed_jobs: tuple[str, ...] = ()
    missing_jobs: tuple[str, ...] = ()
    compute_seconds: float = 0.0
    mixed_versions: Mapping[str, tuple[str, ...]] = field(default_factory=dict)
    diverged_jobs: tuple[str, ...] = ()
    """The jobs of ``failed_jobs`` that diverged (deterministic: a rerun skips them)."""
    config_id: str = ""
    """The id of the configuration (:meth:`Experiment.config_id`)."""

    @property
    def diverged_runs(self) -> int:
        """How many runs diverged (and are excluded from every headline number)."""
        return sum(len(data.diverged) for data in self.settings)

    @property
    def total_runs(self) -> int:
        """Runs of the finished jobs, diverged ones included."""
        return sum(data.n_runs for data in self.settings) + self.diverged_runs

    @property
    def episodes(self) -> int:
        """Episodes per run of the recorded configuration."""
        return int(self.config["episodes"])

    def groups(self) -> dict[str, list[SettingData]]:
        """Settings by group, in the experiment's order."""
        out: dict[str, list[SettingData]] = {}
        for data in self.settings:
            out.setdefault(data.setting.group, []).append(data)
        return out


@dataclass(frozen=True)
class Section:
    """An experiment's part of the report (see the module docstring).

    ``measured`` is our figure for the paper's claim in one line (it goes in the report's
    overview table beside the claim); ``verdict`` follows from the numbers by
    ``verdict_rule`` (printed beside it); ``markdown`` is the section body (tables,
    definitions); ``figures`` the PNG file names written into the output folder;
    ``summary`` the stable ``summary.json`` keys and their estimates.
    """

    experiment: str
    verdict: Verdict
    verdict_rule: str
    measured: str
    markdown: str
    figures: tuple[str, ...] = ()
    summary: Mapping[str, Estimate] = field(default_factory=dict)


class Analysis(Protocol):
    """``analyse(data, out_dir) -> Section``: reads only ``data``, writes PNGs to ``out_dir``."""

    def __call__(self, data: ExperimentData, out_dir: Path) -> Section: ...
