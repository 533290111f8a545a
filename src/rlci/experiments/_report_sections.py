"""The report's sections: one per configuration of every experiment the report knows.

:func:`analysed_experiment` loads each configuration of one experiment from the store
and calls the experiment's analysis on it; a configuration with no finished job, too few
runs for a verdict, or an analysis that raised still gets a section saying so. The
latest configuration's figures go into the output folder, an earlier one's into
``configs/<config>/``.
"""

from __future__ import annotations

import dataclasses
import traceback
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path

from rlci.experiments._config_diff import describe, differences, short_id
from rlci.experiments.experiment import Experiment
from rlci.experiments.registry import EXPERIMENTS
from rlci.experiments.store import DamagedStore, ResultsStore
from rlci.experiments.types import ExperimentData, Section

MIN_RUNS_FOR_VERDICT = 2
"""A verdict compares numbers across runs: every setting needs two finite runs or more."""


@dataclass(frozen=True)
class Analysed:
    """One configuration's section, its data and how the report names it."""

    section: Section
    data: ExperimentData
    label: str
    """``config 1a2b3c4d: ...`` (:func:`._config_diff.describe`)."""
    several: bool
    """Whether the experiment has other configurations in the store."""
    latest: bool


def known_experiments(experiments: Sequence[Experiment]) -> dict[str, Experiment]:
    """The registered experiments, then the caller's (which replace a registered one of
    the same name)."""
    for experiment in experiments:
        if not isinstance(experiment, Experiment):
            raise TypeError(f"experiments must hold Experiment objects; got {experiment!r}")
    return {**EXPERIMENTS, **{experiment.name: experiment for experiment in experiments}}


def _analyse(experiment: Experiment, data: ExperimentData, out: Path, errors: list[str]) -> Section:
    """The section of one configuration (its analysis' figures written into ``out``)."""
    if not data.settings:
        return _empty_section(experiment, data)
    try:
        return _only_from_numbers(experiment.analyse(data, out), data)
    except DamagedStore:  # the store itself is not trusted: no report from it
        raise
    except Exception as err:  # one broken section must not hide the others
        errors.append(f"{experiment.name}: analysis failed: {type(err).__name__}: {err}")
        return _failed_section(experiment, errors[-1], traceback.format_exc())


def analysed_experiment(
    store: ResultsStore,
    experiment: Experiment,
    out: Path,
    configs: Sequence[str] | None,
    errors: list[str],
) -> list[Analysed]:
    """Every configuration of one experiment (those named in ``configs`` if given).

    A failure to load (not a damaged store) is one failed section, as a failed analysis.
    Lines for ``errors`` are appended to it.
    """
    name = experiment.name
    try:
        datasets = store.load_all(name)
    except DamagedStore:
        raise
    except Exception as err:
        errors.append(f"{name}: analysis failed: {type(err).__name__}: {err}")
        failed = _failed_section(experiment, errors[-1], traceback.format_exc())
        empty = ExperimentData(name, {}, (), 0.0)
        return [Analysed(failed, empty, "configuration not read", False, True)]
    diffs = differences([data.config for data in datasets])
    items = []
    for index, (data, differs) in enumerate(zip(datasets, diffs, strict=True)):
        if configs is not None and not any(data.config_id.startswith(c) for c in configs):
            continue
        latest = index == len(datasets) - 1
        where = out if latest else out / "configs" / short_id(data.config_id)
        where.mkdir(parents=True, exist_ok=True)
        section = _analyse(experiment, data, where, errors)
        if not latest:
            prefix = f"configs/{short_id(data.config_id)}/"
            section = dataclasses.replace(
                section, figures=tuple(prefix + f for f in section.figures)
            )
        label = describe(data.config_id, data.config, differs)
        items.append(Analysed(section, data, label, len(datasets) > 1, latest))
    return items


def section_name(item: Analysed, name: str) -> str:
    """``name``, with the configuration's short id when the experiment has several."""
    if item.several:
        return f"{name} (config {short_id(item.data.config_id)})"
    return name


def _only_from_numbers(section: Section, data: ExperimentData) -> Section:
    """``section`` with its verdict made "inconclusive" if too few runs stand behind it.

    A setting with fewer than :data:`MIN_RUNS_FOR_VERDICT` finite (not diverged) runs
    has no spread, so no interval and no verdict: ``[nan, nan]`` is not "not reproduced".
    The rule printed says why.
    """
    thin = [s.setting.id for s in data.settings if s.n_runs < MIN_RUNS_FOR_VERDICT]
    if not thin or section.verdict == "inconclusive":
        return section
    shown = ", ".join(f"`{name}`" for name in thin[:3]) + (" ..." if len(thin) > 3 else "")
    return dataclasses.replace(
        section,
        verdict="inconclusive",
        verdict_rule=(
            f"no verdict: fewer than {MIN_RUNS_FOR_VERDICT} finite runs behind {shown} "
            f"(the rule would have been: {section.verdict_rule})"
        ),
    )


def _empty_section(experiment: Experiment, data: ExperimentData) -> Section:
    """The section of an experiment with no finished job: what failed, no numbers."""
    failed = ", ".join(data.failed_jobs) or "none"
    return Section(
        experiment=experiment.name,
        verdict="inconclusive",
        verdict_rule="no verdict: no job finished",
        measured="no job finished yet",
        markdown=f"No finished job. Failed or diverged: {failed}.",
    )


def _failed_section(experiment: Experiment, error: str, trace: str) -> Section:
    """The section of an experiment whose analysis raised: the error, no numbers."""
    return Section(
        experiment=experiment.name,
        verdict="inconclusive",
        verdict_rule="no verdict: the analysis failed",
        measured=f"analysis failed ({error.split(': ', 2)[-1]})",
        markdown=f"```\n{trace.rstrip()}\n```",
    )
