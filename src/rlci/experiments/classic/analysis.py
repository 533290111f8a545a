"""The classic analysis: best setting per policy and task, final performance, verdicts.

Definitions (per task):

- **Mean return** of a run: the mean of its episode returns over all its episodes (the
  area under its learning curve). The best setting of a policy is the one with the
  highest mean over runs of this (ties to the first in sweep order), the criterion of
  the paper's Figure 1 ("best parameter setting for each exploration policy").
- **Final return** of a run: the mean of its returns over the last 10% of its episodes
  (at least one episode): 5 of 50 on Mountain Car and CartPole, the last 1 of 10 on
  Acrobot. Per policy (best setting), across runs: the mean and the interquartile mean
  (IQM), each with a 95% stratified bootstrap percentile interval (Agarwal et al. 2021,
  :func:`rlci.stats.aggregate_mean`, :func:`rlci.stats.aggregate_iqm`; one task, so the
  strata are the runs; summary.json's ``final_return`` carries the Student-t interval
  too), and the probability that a bootstrap-UCB run's final return beats another
  policy's, P(bootstrap UCB > X), with its 95% interval
  (:func:`rlci.stats.probability_of_improvement`, ties count one half). Every bootstrap
  uses the report's B and seed (:mod:`rlci.experiments._estimates`).
- **Steps per second**: the env steps of all the policy's settings over the sum of their
  jobs' wall times (each job timed on its worker, env and agent construction included).

Verdict per task. The best other policy is the non-bootstrap policy with the highest
mean final return. Bootstrap UCB is **better** than it if the 95% interval of
P(bootstrap UCB > best other) lies above 1/2, **worse** if it lies below 1/2, and **no
different** otherwise. The experiment's verdict on the claim: reproduced if bootstrap
UCB is better on all three tasks, partly if on one or two, not reproduced if on none
(inconclusive if a task has no data for bootstrap UCB and another policy).
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np

from rlci.experiments import _plotting
from rlci.experiments._estimates import (
    BOOTSTRAP_RESAMPLES,
    BOOTSTRAP_SEED,
    LEVEL,
    mean_estimate,
)
from rlci.experiments.classic.figures import final_figure, learning_curves
from rlci.experiments.classic.sweep import NAME, POLICIES, task_episodes
from rlci.experiments.classic.tasks import TASKS
from rlci.experiments.classic.types import PolicyResult, TaskAnalysis, TaskVerdict
from rlci.experiments.types import Estimate, ExperimentData, Section, SettingData, Verdict
from rlci.stats import probability_of_improvement

FINAL_SHARE = 0.1
"""The share of a run's last episodes whose mean is its final return."""


def final_episodes(episodes: int) -> int:
    """How many last episodes make the final return: 10% of ``episodes``, at least 1."""
    return max(1, math.ceil(FINAL_SHARE * episodes - 1e-9))


def _probability(x: np.ndarray, y: np.ndarray) -> Estimate:
    """P(X > Y) of two policies' final returns with its 95% stratified bootstrap interval,
    resampled as the report's other bootstrap numbers are (same B, same seed)."""
    if x.size < 2 or y.size < 2:
        return Estimate(math.nan, math.nan, math.nan, int(x.size))
    p = probability_of_improvement(
        x, y, alpha=round(1.0 - LEVEL, 12), n_resamples=BOOTSTRAP_RESAMPLES, rng=BOOTSTRAP_SEED
    )
    return Estimate(float(p.estimate), float(p.low), float(p.high), int(x.size))


def _final_estimates(final: np.ndarray) -> tuple[Estimate, Estimate, Estimate]:
    """(mean with its t interval, mean with its bootstrap interval, IQM with its bootstrap
    interval) of the final returns; the bootstrap numbers are the report's everywhere
    (:func:`rlci.experiments._estimates.bootstrapped`, as ``rlci compare`` computes them)."""
    mean = mean_estimate(final)
    b = mean.bootstrap
    if b is None or b.iqm is None or b.iqm_low is None or b.iqm_high is None:
        nan = Estimate(mean.value, math.nan, math.nan, mean.n)
        return mean, nan, nan
    return (
        mean,
        Estimate(mean.value, b.mean_low, b.mean_high, mean.n),
        Estimate(b.iqm, b.iqm_low, b.iqm_high, mean.n),
    )


def _speed(settings: list[SettingData], episodes: int) -> float:
    """Env steps per second over all the policy's settings (NaN if no time was recorded)."""
    steps = sum(float(s.per_run("steps", episodes).sum()) for s in settings)
    seconds = sum(s.compute_seconds for s in settings)
    return steps / seconds if seconds > 0 else math.nan


def _policy_result(
    task: str, policy: str, settings: list[SettingData], episodes: int
) -> tuple[PolicyResult, list[tuple[SettingData, Estimate]]]:
    """The policy's best setting and its numbers; every setting with its mean return."""
    scored = [
        (s, mean_estimate(s.per_run("return", episodes).astype(np.float64).mean(axis=1)))
        for s in settings
    ]
    index = max(range(len(scored)), key=lambda i: (scored[i][1].value, -i))
    best, mean_return = scored[index]
    returns = best.per_run("return", episodes).astype(np.float64)
    final = returns[:, -final_episodes(episodes) :].mean(axis=1)
    final_return, final_mean, final_iqm = _final_estimates(final)
    result = PolicyResult(
        policy,
        best,
        returns,
        mean_return,
        final,
        final_return,
        final_mean,
        final_iqm,
        _speed(settings, episodes),
    )
    return result, scored


def task_verdict(low: float, high: float) -> TaskVerdict:
    """The per-task rule of the module docstring, from P(bootstrap > best other)'s interval."""
    if not (math.isfinite(low) and math.isfinite(high)):
        return "inconclusive"
    if low > 0.5:
        return "better"
    if high < 0.5:
        return "worse"
    return "no different"


def classic_verdict(verdicts: list[TaskVerdict]) -> Verdict:
    """The experiment's verdict from the task verdicts (module docstring)."""
    if len(verdicts) < len(TASKS) or "inconclusive" in verdicts:
        return "inconclusive"
    better = verdicts.count("better")
    return "reproduced" if better == len(verdicts) else "partly" if better else "not reproduced"


def _improvement(results: dict[str, PolicyResult]) -> dict[str, Estimate]:
    """P(bootstrap > X) with its interval for every other policy X."""
    if "bootstrap_ucb" not in results:
        return {}
    x = results["bootstrap_ucb"].final
    return {p: _probability(x, r.final) for p, r in results.items() if p != "bootstrap_ucb"}


def analyse_task(task: str, settings: dict[str, list[SettingData]], episodes: int) -> TaskAnalysis:
    """Best settings, final returns, improvement probabilities and the verdict of a task."""
    results: dict[str, PolicyResult] = {}
    rows = []
    for policy in POLICIES:
        if policy not in settings:
            continue
        result, scored = _policy_result(task, policy, settings[policy], episodes)
        results[policy] = result
        for s, estimate in scored:
            steps = float(s.per_run("steps", episodes).sum())
            speed = steps / s.compute_seconds if s.compute_seconds > 0 else math.nan
            mark = " **(best)**" if s is result.best else ""
            label = s.setting.label.split("/", 1)[1]
            rows.append(
                f"| {TASKS[task].title} | `{label}`{mark} | {estimate.value:.1f} "
                f"[{estimate.low:.1f}, {estimate.high:.1f}] | {speed:,.0f} | {estimate.n} |"
            )
    improvement = _improvement(results)
    others = [p for p in results if p != "bootstrap_ucb"]
    best_other = max(others, key=lambda p: results[p].final_mean.value) if others else None
    if best_other is None or best_other not in improvement:
        verdict: TaskVerdict = "inconclusive"
    else:
        p = improvement[best_other]
        verdict = task_verdict(p.low, p.high)
    return TaskAnalysis(task, episodes, results, rows, improvement, best_other, verdict)


def _final_table(analyses: list[TaskAnalysis]) -> list[str]:
    """The final-performance table: one row per task and policy."""
    lines = [
        "| task | policy (best setting) | mean return | final return, mean [95% CI] | "
        "final return, IQM [95% CI] | P(bootstrap UCB > policy) [95% CI] | env steps/s |",
        "|---|---|---:|---:|---:|---:|---:|",
    ]
    for a in analyses:
        for policy, r in a.results.items():
            p = a.improvement.get(policy)
            prob = "—" if p is None else f"{p.value:.2f} [{p.low:.2f}, {p.high:.2f}]"
            label = r.best.setting.label.split("/", 1)[1]
            lines.append(
                f"| {TASKS[a.task].title} | {_plotting.label(policy)} (`{label}`) | "
                f"{r.mean_return.value:.1f} | {r.final_mean.value:.1f} "
                f"[{r.final_mean.low:.1f}, {r.final_mean.high:.1f}] | {r.final_iqm.value:.1f} "
                f"[{r.final_iqm.low:.1f}, {r.final_iqm.high:.1f}] | {prob} | "
                f"{r.steps_per_second:,.0f} |"
            )
    return lines


def _verdict_lines(analyses: list[TaskAnalysis]) -> list[str]:
    """One plain sentence per task."""
    lines = []
    for a in analyses:
        title = TASKS[a.task].title
        if a.best_other is None or a.best_other not in a.improvement:
            lines.append(
                f"- **{title}**: inconclusive (bootstrap UCB or every other policy missing)."
            )
            continue
        p = a.improvement[a.best_other]
        lines.append(
            f"- **{title}**: bootstrap UCB **{a.verdict}** than the best other policy, "
            f"{_plotting.label(a.best_other)} (P(bootstrap UCB > it) = {p.value:.2f} "
            f"[{p.low:.2f}, {p.high:.2f}] on final return)."
        )
    return lines


def _summary(analyses: list[TaskAnalysis]) -> dict[str, Estimate]:
    """The stable summary.json keys ``classic.<task>.<policy>.<measure>``."""
    out: dict[str, Estimate] = {}
    for a in analyses:
        for policy, r in a.results.items():
            key = f"{NAME}.{a.task}.{policy}"
            out[f"{key}.final_return"] = r.final_return
            out[f"{key}.final_return_iqm"] = r.final_iqm
            out[f"{key}.mean_return"] = r.mean_return
            out[f"{key}.steps_per_second"] = Estimate(
                r.steps_per_second, math.nan, math.nan, r.final_mean.n
            )
        for policy, p in a.improvement.items():
            out[f"{NAME}.{a.task}.bootstrap_ucb.beats_{policy}"] = p
    return out


def analyse_classic(data: ExperimentData, out_dir: Path) -> Section:
    """Every task: sweep table, best settings, final performance, figures and verdicts."""
    by_task: dict[str, dict[str, list[SettingData]]] = {}
    for group, settings in data.groups().items():
        task, policy = group.split("/", 1)
        by_task.setdefault(task, {})[policy] = settings
    analyses = []
    for task in TASKS:
        if task in by_task:
            episodes = task_episodes(
                by_task[task][next(iter(by_task[task]))][0].setting, data.episodes
            )
            analyses.append(analyse_task(task, by_task[task], episodes))
    verdict = classic_verdict([a.verdict for a in analyses])
    figures = []
    if analyses:
        figures = [learning_curves(analyses, out_dir), final_figure(analyses, out_dir)]
    measured = "; ".join(
        f"{TASKS[a.task].title}: bootstrap UCB {a.verdict}"
        + (f" than {_plotting.label(a.best_other)}" if a.best_other else "")
        for a in analyses
    )
    episodes_text = ", ".join(f"{TASKS[a.task].title} {a.episodes}" for a in analyses)
    markdown = "\n".join(
        [
            f"Episodes per run: {episodes_text}. Final return: the mean return of a run's "
            "last 10% of episodes. Best setting per policy: highest mean return over all "
            "episodes.",
            "",
            *_verdict_lines(analyses),
            "",
            "Final performance of each policy at its best setting (intervals: 95% "
            "stratified bootstrap over runs, Agarwal et al. 2021):",
            "",
            *_final_table(analyses),
            "",
            "Every setting of every sweep (mean return over all episodes, 95% t interval; "
            "env steps per second of the setting's jobs):",
            "",
            "| task | setting | mean return [95% CI] | env steps/s | runs |",
            "|---|---|---:|---:|---:|",
            *[row for a in analyses for row in a.sweep_rows],
        ]
    )
    return Section(
        experiment=NAME,
        verdict=verdict,
        verdict_rule=(
            "per task: bootstrap UCB better than the best other policy (highest mean final "
            "return) if the 95% interval of P(bootstrap UCB > it) on final return lies above "
            "1/2, worse if below, no different otherwise; reproduced if better on all three "
            "tasks, partly if on one or two, not reproduced if on none"
        ),
        measured=measured,
        markdown=markdown,
        figures=tuple(figures),
        summary=_summary(analyses),
    )
