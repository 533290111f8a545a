"""The report: ``report.md``, PNG figures and ``summary.json``, from the store only.

``write_report(out_dir)`` opens ``out_dir/results.sqlite``, and for every experiment
with a recorded session (in registry order, then the caller's own experiments) loads the
data of each of its configurations (first run first) and calls the experiment's
analysis, which returns a :class:`~rlci.experiments.types.Section`. Nothing is rerun.
An experiment of one's own is analysed when its :class:`~rlci.experiments.Experiment`
is passed (``experiments=[...]``; ``rlci report --experiment FILE.py:NAME``): the store
records its name and settings, not its analysis. Recorded experiments that are neither
registered nor passed are named in :attr:`Report.unknown`.

Each section says which configuration it reports (its id, variant, runs, episodes, seed
and what differs from the experiment's other configurations). The latest
configuration's figures go into ``out_dir`` and its numbers under the keys below; an
earlier configuration's figures go into ``out_dir/configs/<config>/`` and its numbers
under ``configs.<config>`` in ``summary.json``. A verdict from fewer than
:data:`~rlci.experiments._full_run.DECISIVE_RUNS` runs per setting of its configuration
(a quick run's) is shown as "indicative (N runs)", not in bold, beside what the full
study measured.

``summary.json`` is one flat JSON object: each headline number under its stable dotted
key (``exploration.bootstrap_ucb.flashing_goal_fraction``, ...) as
``{"value", "low", "high", "n"}`` (a 95% interval and the number of runs), plus
``<experiment>.config``, ``<experiment>.verdict``, ``<experiment>.indicative`` (fewer
runs than decide a verdict), ``<experiment>.seconds`` (wall time of its sessions, which
overlap other experiments' in ``rlci reproduce``), ``<experiment>.compute_seconds``,
``wall_seconds`` (union of all sessions) and a ``meta`` object.
"""

from __future__ import annotations

import datetime as _dt
import os
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from rlci import __version__
from rlci import _json as strict_json
from rlci.experiments._config_diff import UnknownConfig, short_id
from rlci.experiments._estimates import BOOTSTRAP_RESAMPLES, BOOTSTRAP_SEED
from rlci.experiments._files import write_text_atomically
from rlci.experiments._full_run import is_indicative, verdict_cell, verdict_lines
from rlci.experiments._report_sections import (
    Analysed,
    analysed_experiment,
    known_experiments,
    section_name,
)
from rlci.experiments.experiment import Experiment
from rlci.experiments.registry import EXPERIMENTS
from rlci.experiments.store import ResultsStore, db_path
from rlci.experiments.types import ExperimentData, Section

REPORT_NAME = "report.md"
SUMMARY_NAME = "summary.json"


@dataclass(frozen=True)
class Report:
    """What :func:`write_report` wrote."""

    path: Path
    summary_path: Path
    sections: tuple[Section, ...]
    figures: tuple[str, ...]
    seconds: dict[str, float]
    errors: tuple[str, ...] = ()
    """One line per experiment whose analysis raised (its section says so)."""
    unknown: tuple[str, ...] = ()
    """Experiments recorded in the store that are neither registered nor passed to
    :func:`write_report` (no analysis to call: not in the report)."""
    configs: tuple[str, ...] = ()
    """The configuration (short id) of each of ``sections``."""


def _format_seconds(seconds: float) -> str:
    """``83.2 s`` or ``4 min 12 s``."""
    if seconds < 120:
        return f"{seconds:.1f} s"
    minutes, rest = divmod(round(seconds), 60)
    return f"{minutes} min {rest:02d} s"


def _advice(data: ExperimentData) -> list[str]:
    """What a rerun of the same ``rlci run`` does: retry failed and missing jobs; never
    rerun diverged ones (deterministic), so it does not promise that."""
    failed = len(data.failed_jobs) - len(data.diverged_jobs)
    missing = len(data.missing_jobs)
    lines = []
    if failed or missing:
        lines += [
            f"> Warning: {failed} job(s) failed and {missing} are missing; the numbers use "
            "the finished jobs only. Rerun the same `rlci run` command to resume: it "
            "retries the failed jobs and runs the missing ones.",
            "",
        ]
    if data.diverged_jobs:
        lines += [
            f"> Warning: {len(data.diverged_jobs)} job(s) diverged. Divergence is "
            "deterministic: a rerun skips these jobs and reports them again; change the "
            "setting (e.g. a smaller step size) or the seed for other runs.",
            "",
        ]
    return lines


def _section_markdown(item: Analysed, experiment: Experiment) -> str:
    """One configuration's part of report.md."""
    section, data = item.section, item.data
    notes = [f"*Notes: {experiment.notes}*", ""] if experiment.notes else []
    lines = [
        f"## {section_name(item, experiment.title)}",
        "",
        f"**Paper's claim.** {experiment.claim}",
        "",
        f"**Measured.** {section.measured}",
        "",
        *verdict_lines(section, data),
        f"*{item.label}; {_format_seconds(data.compute_seconds)} of compute "
        f"in its jobs; its sessions took {_format_seconds(data.elapsed_seconds)} of "
        "wall clock (shared with the experiments run alongside in `rlci "
        "reproduce`).*",
        "",
    ]
    lines += _advice(data)
    if data.diverged_runs:
        lines += [
            f"> Warning: diverged runs excluded ({data.diverged_runs} of "
            f"{data.total_runs}); every number and run count uses the other runs.",
            "",
        ]
    if data.mixed_versions:
        mixed = "; ".join(
            f"`{sid}`: {', '.join(versions)}" for sid, versions in data.mixed_versions.items()
        )
        lines += [
            f"> Warning: jobs of one setting were computed by different rlci versions "
            f"({mixed}); rerun into a fresh folder for numbers from one version.",
            "",
        ]
    lines += [f"![{name}]({name})\n" for name in section.figures]
    lines += [section.markdown, "", *_bootstrap_table(section), *notes]
    return "\n".join(lines)


def _interval_cell(value: float | None, low: float | None, high: float | None) -> str:
    """``value [low, high]`` in four significant digits; a dash where there is none."""
    if value is None or low is None or high is None:
        return "-"
    return f"{value:.4g} [{low:.4g}, {high:.4g}]"


def _bootstrap_table(section: Section) -> list[str]:
    """The section's headline numbers again, with the same runs' stratified-bootstrap
    intervals and IQM beside the t/Wilson interval (the numbers ``rlci compare`` gives)."""
    rows = [
        f"| `{key}` | {_interval_cell(e.value, e.low, e.high)} | "
        f"{_interval_cell(e.value, e.bootstrap.mean_low, e.bootstrap.mean_high)} | "
        f"{_interval_cell(e.bootstrap.iqm, e.bootstrap.iqm_low, e.bootstrap.iqm_high)} | "
        f"{e.n} |"
        for key, e in section.summary.items()
        if e.bootstrap is not None
    ]
    if not rows:
        return []
    return [
        "The headline numbers across runs, with the same runs' stratified-bootstrap 95% "
        "intervals (Agarwal et al. 2021; "
        f"{BOOTSTRAP_RESAMPLES} resamples, seed {BOOTSTRAP_SEED}) beside the Student-t "
        "(means) or Wilson (fractions) interval, and the interquartile mean of means of "
        "per-run values. With few runs the bootstrap intervals are too narrow, and for a "
        "fraction of 0 or of all runs they have zero width, where Wilson's do not:",
        "",
        "| number | value [t or Wilson 95%] | value [bootstrap 95%] | IQM [bootstrap 95%] | runs |",
        "|---|---:|---:|---:|---:|",
        *rows,
        "",
    ]


def _overview(items: list[Analysed], wall_seconds: float, known: Mapping[str, Experiment]) -> str:
    """The table at the top: claim, measured, verdict and compute time per configuration.

    The time column is compute (the sum of the experiment's job times): ``rlci
    reproduce`` runs every experiment's jobs in one pool, so per-experiment wall times
    overlap and would not add up; the wall time of all sessions is given once below.
    """
    rows = [
        "| experiment | paper's claim | measured | verdict | compute time |",
        "|---|---|---|---|---:|",
    ]
    for item in items:
        section, data = item.section, item.data
        rows.append(
            f"| {section_name(item, section.experiment)} | "
            f"{known[data.experiment].claim} | {section.measured} | "
            f"{verdict_cell(section, data)} | {_format_seconds(data.compute_seconds)} |"
        )
    compute = sum(item.data.compute_seconds for item in items)
    rows += [
        "",
        f"Compute time is the sum of an experiment's job times on all workers; "
        f"total compute {_format_seconds(compute)}, total wall time of the recorded "
        f"sessions {_format_seconds(wall_seconds)} (experiments run side by side "
        "share it).",
    ]
    return "\n".join(rows)


def _preamble(items: Sequence[Analysed], known: Mapping[str, Experiment], out: Path) -> list[str]:
    """The report's title and what it is: a reproduction of the paper when it analyses one
    of the registered experiments, else a report of one's own experiments."""
    sources = (
        f"Every number comes from `{db_path(out).name}`; every interval is a 95% interval "
        "across independent runs (Student-t for means, Wilson for fractions). Verdicts are "
        "computed from the numbers by the rule printed with them."
    )
    names = sorted({item.data.experiment for item in items})
    if names and all(known[name] is not EXPERIMENTS.get(name) for name in names):
        listed = ", ".join(f"`{name}`" for name in names)
        return [
            "# rlci report",
            "",
            f"Experiments {listed}, analysed with rlci {__version__}. {sources}",
        ]
    return [
        "# rlci reproduction report",
        "",
        "White & White, *Interval Estimation for Reinforcement-Learning Algorithms in "
        f"Continuous-State Domains*, section 6, reproduced with rlci {__version__}. {sources}",
    ]


def _summary(items: list[Analysed], out: Path, wall_seconds: float) -> dict[str, Any]:
    """``summary.json``: the latest configurations' numbers flat, the others under
    ``configs``."""
    summary: dict[str, Any] = {
        "meta": {
            "rlci_version": __version__,
            "database": str(db_path(out)),
            "generated_at": _dt.datetime.now(_dt.UTC).isoformat(timespec="seconds"),
            "interval": "95%; Student-t across runs for means, Wilson for fractions",
        },
    }
    summary["wall_seconds"] = round(wall_seconds, 3)
    earlier: dict[str, Any] = {}
    for item in items:
        section, data = item.section, item.data
        numbers: dict[str, Any] = {
            f"{section.experiment}.config": short_id(data.config_id),
            f"{section.experiment}.verdict": section.verdict,
            f"{section.experiment}.indicative": is_indicative(section, data),
            f"{section.experiment}.seconds": round(data.elapsed_seconds, 3),
            f"{section.experiment}.compute_seconds": round(data.compute_seconds, 3),
            f"{section.experiment}.quick": bool(data.config.get("quick")),
        }
        numbers.update({key: est.to_json() for key, est in section.summary.items()})
        if item.latest:
            summary.update(numbers)
        else:
            earlier[short_id(data.config_id)] = {"description": item.label, **numbers}
    if earlier:
        summary["configs"] = earlier
    return summary


def write_report(
    out_dir: str | os.PathLike[str],
    *,
    experiments: Sequence[Experiment] = (),
    configs: Sequence[str] | None = None,
) -> Report:
    """Write ``report.md``, figures and ``summary.json`` into ``out_dir`` from its store.

    Parameters
    ----------
    out_dir : path
        The folder of ``results.sqlite``; the report is written there.
    experiments : sequence of Experiment
        Experiments of one's own recorded in the store (by :func:`run_experiment`), to
        analyse after the registered ones; one with a registered name replaces it.
    configs : sequence of str, optional
        Only the configurations whose ids start with one of these (default: every one,
        each in a section of its own).

    Raises FileNotFoundError if ``out_dir`` holds no results database, and
    UnknownConfig (a ValueError) if ``configs`` names none of the configurations of the
    experiments it can analyse (and the store holds no others).
    """
    out = Path(out_dir)
    known = known_experiments(experiments)
    items: list[Analysed] = []
    errors: list[str] = []
    with ResultsStore.open_existing(out) as store:
        recorded = store.experiments()
        wall_seconds = store.wall_seconds()
        unknown = tuple(sorted(set(recorded) - set(known)))
        for name in [n for n in known if n in recorded]:
            items += analysed_experiment(store, known[name], out, configs, errors)
    if configs is not None and not items and not unknown:  # else: the config may be theirs
        raise UnknownConfig(
            f"config must name configurations in {str(out)!r}; got {list(configs)!r}"
        )
    summary = _summary(items, out, wall_seconds)
    text = [*_preamble(items, known, out), "", _overview(items, wall_seconds, known), ""]
    text += [_section_markdown(item, known[item.data.experiment]) for item in items]
    report_path = out / REPORT_NAME
    write_text_atomically(report_path, "\n".join(text))
    summary_path = out / SUMMARY_NAME
    write_text_atomically(
        summary_path, strict_json.dumps(summary, indent=2, sort_keys=False) + "\n"
    )
    return Report(
        report_path,
        summary_path,
        sections=tuple(item.section for item in items),
        figures=tuple(name for item in items for name in item.section.figures),
        seconds={i.section.experiment: i.data.elapsed_seconds for i in items if i.latest},
        errors=tuple(errors),
        unknown=unknown,
        configs=tuple(short_id(item.data.config_id) for item in items),
    )
