"""The sweep model: an :class:`Experiment` is a named sweep of settings as frozen data.

After bsuite's sweeps: a name, a title, the paper's claim, a tuple of
:class:`~rlci.experiments.setting.Setting` objects with stable ids, a :class:`Scale`
(independent runs per setting, episodes per run, runs per job) for the full experiment
and one for its ``--quick`` variant, the root seed, the job function and the analysis.
Nothing in it is filled in later: :meth:`Experiment.variant` and
:meth:`Experiment.with_overrides` return new objects, and the numbers that follow from
the fields (the jobs, the configuration and its digest) are computed on demand.

Expansion. :meth:`Experiment.jobs` cuts the runs ``0 .. runs-1`` of every setting into
contiguous batches of ``runs_per_job``; each batch is one
:class:`~rlci.experiments.jobs.Job`. Jobs start most expensive first
(:attr:`Experiment.cost`), so the cores stay busy to the end of a sweep whose settings
differ a hundredfold in cost.

Overrides (``--set key=value`` on the command line, parsed there to the parameter's
type): ``key`` is ``episodes``, ``runs_per_job`` or the name of a parameter of at least
one setting; the value is checked against that parameter's type and by the
experiment's ``check_setting`` function. A parameter that defines the settings' groups
(no setting's sweep key, yet different between settings: ``policy``, ``lambda_rule``,
the coverage ``process``) is refused, since the setting ids would then name what was
not run; ``runs`` below :attr:`Experiment.min_runs` is refused too.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Callable, Iterator, Mapping
from dataclasses import dataclass
from typing import Any, Protocol

from rlci._validation import check_int
from rlci.experiments._overrides import conform, with_resamples
from rlci.experiments._schema import INT64_MAX
from rlci.experiments.jobs import Job, JobFunction, config_digest
from rlci.experiments.setting import Scalar, Setting
from rlci.experiments.types import Analysis

SCALE_FIELDS = ("episodes", "runs_per_job")
"""Scale fields that an override may change (runs and seed have their own arguments)."""

MAX_JOB_ROWS = 10**7
"""Most records rows (runs x episodes) of one job: a job keeps them in memory as columns,
then writes them to the store in one transaction (about 0.4 GB at five columns)."""

MAX_JOBS = 10**6
"""Most jobs of one experiment (settings x batches of runs): each is a row of the store."""


@dataclass(frozen=True)
class Scale:
    """How much of a sweep runs.

    Parameters
    ----------
    runs : int
        Independent runs per setting (the paper: 30).
    episodes : int
        Episodes per run (for non-episodic experiments, the job's own unit count).
    runs_per_job : int
        How many runs one job (one batched agent) holds.
    """

    runs: int
    episodes: int
    runs_per_job: int

    def __post_init__(self) -> None:
        for name in ("runs", "episodes", "runs_per_job"):
            check_int(getattr(self, name), name, minimum=1, maximum=INT64_MAX)
        rows = min(self.runs, self.runs_per_job) * self.episodes
        if rows > MAX_JOB_ROWS:
            raise ValueError(
                f"episodes x runs per job must be at most {MAX_JOB_ROWS:,} (a job holds one "
                f"records row per run and episode, in memory and then in the store); got "
                f"{self.episodes} x {min(self.runs, self.runs_per_job)}"
            )


class SweepModule(Protocol):
    """What an experiment package's ``sweep`` module states (plain data).

    See :meth:`Experiment.from_sweep`; the fields are those of :class:`Experiment` of
    the same meaning (``QUICK`` is ``quick_scale``).
    """

    NAME: str
    TITLE: str
    CLAIM: str
    SEED: int
    FULL: Scale
    QUICK: Scale
    SETTINGS: tuple[Setting, ...]


def _no_check(setting: Setting) -> None:
    """Accept every setting (the default ``check_setting``)."""


def _unit_cost(setting: Setting) -> float:
    """Every setting costs the same per run and episode (the default ``cost``)."""
    return 1.0


@dataclass(frozen=True)
class Experiment:
    """A named experiment as frozen data (see the module docstring).

    Parameters
    ----------
    name : str
        Registry name, also the first part of every setting id.
    title : str
        Section title in the report.
    claim : str
        The paper's claim in one sentence (quoted beside our figure).
    settings : tuple of Setting
        The sweep, in report order.
    full : Scale
        Runs, episodes and runs per job of the full experiment.
    quick_scale : Scale
        The same for the ``--quick`` variant (same settings, fewer runs or episodes).
    seed : int
        Root seed; run ``r`` uses ``run_seed_sequence(seed, r)``.
    job_fn : callable
        Module-level pure function ``Job -> JobResult``.
    analyse : callable
        ``(ExperimentData, out_dir) -> Section``.
    check_setting : callable
        Raises ValueError for a setting the job function cannot run (used by overrides).
    cost : callable
        Relative cost of one run-episode of a setting (default 1): the runner starts
        the most expensive jobs first and weights the progress bar's ETA by it.
    min_runs : int
        Fewest runs per setting the analysis can use (the coverage study's
        leave-one-out target needs 2); fewer runs are refused.
    in_reproduce : bool
        Whether ``rlci reproduce`` runs it (False for the reference/smoke experiment).
    notes : str
        Documented decisions shown in the report (sweep criterion, definitions).
    quick : bool
        Whether this is the ``--quick`` variant (it runs ``quick_scale``); build it
        with :meth:`variant`.
    """

    name: str
    title: str
    claim: str
    settings: tuple[Setting, ...]
    full: Scale
    quick_scale: Scale
    seed: int
    job_fn: JobFunction
    analyse: Analysis
    check_setting: Callable[[Setting], None] = _no_check
    cost: Callable[[Setting], float] = _unit_cost
    min_runs: int = 1
    in_reproduce: bool = True
    notes: str = ""
    quick: bool = False

    def __post_init__(self) -> None:
        check_int(self.min_runs, "min_runs", minimum=1)
        for scale in (self.full, self.quick_scale):
            if scale.runs < self.min_runs:
                raise ValueError(
                    f"runs must be >= {self.min_runs} for experiment {self.name!r}; "
                    f"got {scale.runs!r}"
                )
        check_int(self.seed, "seed", minimum=0, maximum=INT64_MAX)
        if not self.settings:
            raise ValueError(f"experiment {self.name!r} needs at least one setting")
        for scale in (self.full, self.quick_scale):
            n_jobs = len(self.settings) * -(-scale.runs // scale.runs_per_job)
            if n_jobs > MAX_JOBS:
                raise ValueError(
                    f"experiment {self.name!r} would have {n_jobs:,} jobs ({len(self.settings)} "
                    f"settings x {scale.runs} runs in batches of {scale.runs_per_job}); at most "
                    f"{MAX_JOBS:,} are accepted: lower --runs or raise runs_per_job"
                )
        ids = [s.id for s in self.settings]
        if len(set(ids)) != len(ids):
            raise ValueError(f"experiment {self.name!r} has duplicate setting ids: {ids!r}")
        wrong = [s.id for s in self.settings if s.experiment != self.name]
        if wrong:
            raise ValueError(f"settings {wrong!r} do not belong to experiment {self.name!r}")

    @classmethod
    def from_sweep(
        cls, sweep: SweepModule, *, job_fn: JobFunction, analyse: Analysis, **options: Any
    ) -> Experiment:
        """The experiment of an experiment package: its sweep, its job and its analysis.

        Parameters
        ----------
        sweep : module
            The package's ``sweep`` module: ``NAME``, ``TITLE``, ``CLAIM``, ``SEED``,
            ``FULL``, ``QUICK`` and ``SETTINGS`` (:class:`SweepModule`).
        job_fn : callable
            The package's job function, ``Job -> JobResult``.
        analyse : callable
            The package's analysis, ``(ExperimentData, out_dir) -> Section``.
        **options
            Any of the other fields: ``check_setting``, ``cost``, ``min_runs``,
            ``in_reproduce``, ``notes``.
        """
        return cls(
            name=sweep.NAME,
            title=sweep.TITLE,
            claim=sweep.CLAIM,
            settings=sweep.SETTINGS,
            full=sweep.FULL,
            quick_scale=sweep.QUICK,
            seed=sweep.SEED,
            job_fn=job_fn,
            analyse=analyse,
            **options,
        )

    @property
    def scale(self) -> Scale:
        """The scale this variant runs: :attr:`quick_scale` if :attr:`quick`, else :attr:`full`."""
        return self.quick_scale if self.quick else self.full

    @property
    def runs(self) -> int:
        """Independent runs per setting of this variant."""
        return self.scale.runs

    @property
    def episodes(self) -> int:
        """Episodes per run of this variant."""
        return self.scale.episodes

    @property
    def runs_per_job(self) -> int:
        """Runs per job of this variant."""
        return self.scale.runs_per_job

    def variant(self, *, quick: bool) -> Experiment:
        """The ``--quick`` variant if ``quick``, otherwise this experiment."""
        return dataclasses.replace(self, quick=True) if quick and not self.quick else self

    def jobs(self) -> tuple[Job, ...]:
        """All jobs: every setting times contiguous batches of ``runs_per_job`` runs."""
        return tuple(self._iter_jobs())

    def _iter_jobs(self) -> Iterator[Job]:
        """The jobs of :meth:`jobs`, setting by setting, runs in contiguous batches."""
        runs, per_job, config = self.runs, self.runs_per_job, self.config_id()
        for setting in self.settings:
            for start in range(0, runs, per_job):
                batch = tuple(range(start, min(start + per_job, runs)))
                yield Job(setting, batch, self.episodes, self.seed, self.job_fn, config)

    def job_weight(self, job: Job) -> float:
        """Expected relative cost of a job: ``cost(setting) * runs * episodes``."""
        return float(self.cost(job.setting)) * len(job.runs) * job.episodes

    def overridable(self) -> dict[str, Scalar]:
        """Keys an override accepts, each with its current value (the first setting's).

        The scale fields come first, then every setting parameter in sorted order.
        """
        values: dict[str, Scalar] = {key: getattr(self, key) for key in SCALE_FIELDS}
        for key in sorted({key for setting in self.settings for key, _ in setting.params}):
            values[key] = next(s.param(key) for s in self.settings if s.has(key))
        return values

    def overridable_keys(self) -> tuple[str, ...]:
        """The keys of :meth:`overridable`."""
        return tuple(self.overridable())

    def with_overrides(
        self,
        overrides: Mapping[str, Scalar] | None = None,
        *,
        runs: int | None = None,
        seed: int | None = None,
    ) -> Experiment:
        """A copy with ``runs``/``seed`` replaced and parameter ``overrides`` applied.

        A setting parameter is replaced in every setting that has it; settings that become
        identical are merged (the first kept). Each value must have the type of the
        parameter it replaces (:func:`~rlci.experiments._overrides.conform`; the command
        line parses its text to that type first). Raises ValueError naming the key for an
        unknown key or a value out of range, TypeError for a value of the wrong type, and
        ValueError for a key that defines the settings' groups (a parameter that is no
        setting's sweep key yet differs between settings, such as ``policy`` or
        ``lambda_rule``): overriding it would run one thing under the ids of another.
        ``n_resamples`` (an int or ``"ideal"`` in every experiment) replaces B in every
        setting that has it, except that where ideal-bootstrap settings stand beside
        resampled ones (a group of its own) the ideal ones keep ``"ideal"``: an override
        never gives them a finite B.
        """
        scale = dataclasses.asdict(self.scale)
        if runs is not None:
            scale["runs"] = check_int(runs, "runs", minimum=1, maximum=INT64_MAX)
        seed = self.seed if seed is None else check_int(seed, "seed", minimum=0, maximum=INT64_MAX)
        known = self.overridable()
        settings = list(self.settings)
        for key, given in (overrides or {}).items():
            if key not in known:
                raise ValueError(
                    f"unknown parameter {key!r} for experiment {self.name!r}; "
                    f"known: {', '.join(known)}"
                )
            value = conform(key, given, known[key])
            if key in SCALE_FIELDS:
                scale[key] = value
                continue
            if key == "n_resamples":
                settings = with_resamples(settings, value)
                continue
            if self._defines_groups(key):
                raise ValueError(
                    f"{key!r} defines the settings' groups of experiment {self.name!r} "
                    f"and cannot be overridden; got {key}={value!r}"
                )
            settings = [s.replace(**{key: value}) if s.has(key) else s for s in settings]
        for setting in settings:
            self.check_setting(setting)
        unique: dict[str, Setting] = {}
        for setting in settings:
            unique.setdefault(setting.id, setting)
        settings_tuple = tuple(unique.values())
        new_scale = Scale(**scale)
        if self.quick:
            return dataclasses.replace(
                self, settings=settings_tuple, seed=seed, quick_scale=new_scale
            )
        return dataclasses.replace(self, settings=settings_tuple, seed=seed, full=new_scale)

    def _defines_groups(self, key: str) -> bool:
        """Whether ``key`` is no setting's sweep key but differs between settings."""
        if any(key in setting.sweep_keys for setting in self.settings):
            return False
        values = {setting.param(key) for setting in self.settings if setting.has(key)}
        return len(values) > 1

    def identity(self) -> dict[str, Any]:
        """What makes this configuration itself: :meth:`config` without its job keys."""
        return {
            "experiment": self.name,
            "quick": self.quick,
            "runs": self.runs,
            "episodes": self.episodes,
            "seed": self.seed,
            "runs_per_job": self.runs_per_job,
            "job_fn": f"{self.job_fn.__module__}.{self.job_fn.__qualname__}",
            "settings": [s.to_json() for s in self.settings],
        }

    def config(self) -> dict[str, Any]:
        """The full configuration as JSON-ready data (recorded before the first job)."""
        return {**self.identity(), "jobs": [job.key for job in self.jobs()]}

    def config_id(self) -> str:
        """Digest of :meth:`identity`: one id per distinct configuration (every job's key
        names it, so two configurations never share a job in the store)."""
        return config_digest(self.identity())
