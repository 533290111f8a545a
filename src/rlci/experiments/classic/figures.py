"""The classic figures: learning curves per task and final performance per policy."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np

from rlci.experiments import _plotting
from rlci.experiments._estimates import mean_band
from rlci.experiments.classic.tasks import TASKS
from rlci.experiments.classic.types import TaskAnalysis


def learning_curves(analyses: list[TaskAnalysis], out_dir: Path) -> str:
    """Mean return per episode of each policy's best setting, 95% t bands; one panel a task."""
    from matplotlib.ticker import MaxNLocator

    fig, axes = _plotting.figure(len(analyses), width=4.3, height=3.6)
    axes = np.atleast_1d(axes)
    for ax, a in zip(axes, analyses, strict=True):
        x = np.arange(1, a.episodes + 1)
        # A t band can reach beyond the returns an episode can have; clip it to them.
        lowest, highest = TASKS[a.task].return_range
        # a curve of a few episodes is a few points: mark them, or one point draws nothing
        marks: dict[str, Any] = {"marker": "o", "ms": 3} if a.episodes <= 12 else {}
        for policy, r in a.results.items():
            mean, low, high = mean_band(r.returns)
            low, high = np.clip(low, lowest, highest), np.clip(high, lowest, highest)
            _plotting.band(ax, x, mean, low, high, policy, **marks)
        n = min(r.returns.shape[0] for r in a.results.values())
        ax.set_title(f"{TASKS[a.task].title} ({n} runs)", fontsize=10)
        ax.set_xlabel("episode")
        ax.set_xlim(1, max(a.episodes, 2))
        ax.xaxis.set_major_locator(MaxNLocator(integer=True))
    axes[0].set_ylabel("return (mean over runs, 95% t band)")
    handles, labels = axes[0].get_legend_handles_labels()
    fig.legend(handles, labels, loc="upper center", ncol=len(labels), frameon=False,
               bbox_to_anchor=(0.5, 0.0))  # fmt: skip
    fig.suptitle("Learning curves, each policy at its best setting", fontsize=11)
    return _plotting.save(fig, out_dir, "classic_learning_curves.png")


def final_figure(analyses: list[TaskAnalysis], out_dir: Path) -> str:
    """Final return per policy: mean (circle) and IQM (square) with 95% intervals."""
    fig, axes = _plotting.figure(len(analyses), width=4.3, height=3.2)
    axes = np.atleast_1d(axes)
    for ax, a in zip(axes, analyses, strict=True):
        policies = list(a.results)
        for i, policy in enumerate(policies):
            r = a.results[policy]
            for shift, est, marker in ((-0.15, r.final_mean, "o"), (0.15, r.final_iqm, "s")):
                y = len(policies) - 1 - i + shift
                ax.errorbar(
                    est.value,
                    y,
                    xerr=[[est.value - est.low], [est.high - est.value]],
                    fmt=marker,
                    color=_plotting.colour(policy),
                    ms=5,
                    capsize=2,
                    lw=1.2,
                )
        ax.set_yticks(range(len(policies)))
        first = ax is axes[0]
        ax.set_yticklabels([_plotting.label(p) for p in reversed(policies)] if first else [])
        ax.set_title(TASKS[a.task].title, fontsize=10)
        ax.set_xlabel("final return")
    fig.suptitle(
        "Final return (last 10% of episodes): mean ● and IQM ■, 95% stratified bootstrap",
        fontsize=10,
    )
    return _plotting.save(fig, out_dir, "classic_final_return.png")
