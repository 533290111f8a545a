"""How the report words a verdict: stated, or indicative beside the full study's verdict.

A verdict computed from fewer than :data:`DECISIVE_RUNS` runs per setting (a quick run's)
is shown as "indicative (N runs)", in plain type, with what the full study measured
(:data:`FULL_RUN`) beside it, so that such a run is read as a check of the pipeline, not
of the paper's claims. :data:`FULL_RUN` holds the verdicts of the README's "What we
measured" table (one full ``rlci reproduce``: 30 runs per setting, the coverage study
2,000 replications per cell, rlci 0.3.0); update both together.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass
from types import MappingProxyType

from rlci.experiments.types import ExperimentData, Section

DECISIVE_RUNS = 10
"""Fewest runs per setting behind a verdict that the report states as one; a verdict from
fewer is shown as "indicative (N runs)" with the full run's verdict beside it."""


@dataclass(frozen=True)
class FullRunVerdict:
    """One experiment's verdict in the full study and what it rests on."""

    runs: int
    """Runs (replications, for coverage) per setting of the full study."""
    verdict: str
    """The verdict the full study's report computed."""
    measured: str
    """The figures behind it, in one sentence."""


FULL_RUN_VERSION = "0.3.0"
"""The rlci version of the full study below."""

FULL_RUN: Mapping[str, FullRunVerdict] = MappingProxyType(
    {
        "exploration": FullRunVerdict(
            30,
            "reproduced",
            "bootstrap UCB had the highest cumulative reward (1008 over 200 episodes) and "
            "60% of its runs converged to the flashing goal, normal UCB 50%, the others 0%; "
            "the same at 100 runs, only under the visits reading of section 4.2",
        ),
        "lambda": FullRunVerdict(
            30,
            "partly",
            "bootstrap-tuned lambda balanced 470 steps against 422 for the best fixed lambda, "
            "but normal-tuned lambda (456) was not worse, and neither differed from the "
            "control without any interval (460)",
        ),
        "tracking": FullRunVerdict(
            30,
            "not reproduced",
            "reversed: bootstrap UCB converged to the moved goal in 0% of runs, optimistic "
            "initialisation in 40%; the same at 100 runs",
        ),
        "coverage": FullRunVerdict(
            2000,
            "reproduced",
            "the paper's interval was closer to 95% than the iid normal interval in every "
            "cell, yet covered only 82% at AR(1) phi = 0.7, n = 100",
        ),
        "classic": FullRunVerdict(
            30,
            "not reproduced",
            "bootstrap UCB was the worst or next-to-worst explorer on Mountain Car, Acrobot "
            "and CartPole",
        ),
    }
)
"""The full study's verdict of each experiment of ``rlci reproduce``, by name."""


def verdict_runs(data: ExperimentData) -> int:
    """The fewest finite runs behind any setting of the analysed data (0 if none)."""
    return min((s.n_runs for s in data.settings), default=0)


def is_indicative(section: Section, data: ExperimentData) -> bool:
    """Whether the verdict rests on fewer than :data:`DECISIVE_RUNS` runs of a setting.

    Such a verdict (a quick run's) is shown as "indicative (N runs)", in plain type and
    beside what the full study measured: a handful of runs checks the pipeline, it does
    not decide a claim.
    """
    return section.verdict != "inconclusive" and verdict_runs(data) < DECISIVE_RUNS


def _full_run_text(name: str) -> str:
    """What the full study measured for experiment ``name`` ("" if it has none)."""
    full = FULL_RUN.get(name)
    if full is None:
        return ""
    return (
        f"The full study (rlci {FULL_RUN_VERSION}, {full.runs} runs per setting) measured: "
        f"{full.verdict}: {full.measured}."
    )


def verdict_cell(section: Section, data: ExperimentData) -> str:
    """The overview's verdict: bold, or plain "indicative (N runs)" and the full study's."""
    if not is_indicative(section, data):
        return f"**{section.verdict}**"
    full = FULL_RUN.get(section.experiment)
    beside = f"; full study: {full.verdict}" if full is not None else ""
    return f"indicative ({verdict_runs(data)} runs){beside}"


def verdict_lines(section: Section, data: ExperimentData) -> list[str]:
    """The section's verdict, its rule and, for an indicative one, the full study's."""
    if not is_indicative(section, data):
        return [f"**Verdict: {section.verdict}.** Rule: {section.verdict_rule}.", ""]
    lines = [
        f"Verdict: indicative ({verdict_runs(data)} runs; fewer than {DECISIVE_RUNS} runs "
        f"per setting decide nothing): the rule gives {section.verdict!r} on these runs. "
        f"Rule: {section.verdict_rule}.",
        "",
    ]
    full = _full_run_text(section.experiment)
    return [*lines, full, ""] if full else lines
