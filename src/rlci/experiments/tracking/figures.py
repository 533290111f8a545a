"""The tracking figures: new-goal fractions around the move, and paths on the room."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from rlci.experiments import _plotting
from rlci.experiments._estimates import fraction_band
from rlci.experiments.tracking.sweep import LAST_EPISODES, MOVE_AFTER
from rlci.experiments.types import Estimate, SettingData


def new_goal(data: SettingData, episodes: int) -> np.ndarray:
    """(R, E): the episode ended in the new goal region."""
    return np.asarray(data.per_run("outcome", episodes) == "new")


def _old_goal(data: SettingData, episodes: int) -> np.ndarray:
    """(R, E): the episode ended in the old goal region."""
    return np.asarray(data.per_run("outcome", episodes) == "old")


def tracking_figure(
    best: dict[str, SettingData], fractions: dict[str, Estimate], episodes: int, out_dir: Path
) -> str:
    """Converged fractions (one bar per policy), then per-episode goals around the move as
    small multiples, one panel per policy: the new goal with its Wilson band and the old
    goal as a second line, so no policy's lines hide another's."""
    names = list(best)
    ncols = 2 if len(names) > 1 else 1
    fig, bars, axes = _plotting.bars_and_panels(len(names), ncols=ncols)
    values = [fractions[p].value for p in names]
    errors = np.array(
        [
            [fractions[p].value - fractions[p].low for p in names],
            [fractions[p].high - fractions[p].value for p in names],
        ]
    )
    bars.bar(
        range(len(names)),
        values,
        yerr=errors,
        capsize=4,
        color=[_plotting.colour(p) for p in names],
        width=0.6,
    )
    bars.set_xticks(range(len(names)), [_plotting.label(p) for p in names], rotation=30, ha="right")
    bars.tick_params(axis="x", labelsize=8)
    bars.set_ylim(0, 1.05)
    bars.set_ylabel("fraction of runs")
    bars.set_title(
        f"Converged to the new goal\n(last {LAST_EPISODES} episodes; 95% Wilson)", fontsize=9
    )
    start = max(0, MOVE_AFTER - 20)
    x = np.arange(start + 1, episodes + 1)
    n_runs = next(iter(best.values())).n_runs
    for ax, (policy, data) in zip(axes, best.items(), strict=True):
        mean, low, high = fraction_band(new_goal(data, episodes)[:, start:])
        _plotting.band(ax, x, mean, low, high, policy, text="new goal", ls="-")
        old = _old_goal(data, episodes)[:, start:].mean(axis=0)
        ax.plot(x, old, color="0.35", ls="--", lw=1.0, label="old goal")
        ax.axvline(MOVE_AFTER + 0.5, color="0.5", ls=":", lw=1.0)
        ax.set_xlim(start + 1, episodes)
        ax.set_ylim(-0.02, 1.02)
        ax.set_title(_plotting.label(policy), fontsize=9, color=_plotting.colour(policy))
        ax.set_xlabel("episode (dotted: the goal moves)", fontsize=8)
    for ax in axes[::ncols]:
        ax.set_ylabel("fraction of runs ending there", fontsize=9)
    axes[0].legend(frameon=False, fontsize=8, loc="center right")
    fig.suptitle(
        f"Tracking: per-episode goal around the move ({n_runs} runs; 95% Wilson bands)",
        fontsize=10,
    )
    fig.tight_layout()
    return _plotting.save(fig, out_dir, "tracking.png")


def trajectories(best: dict[str, SettingData], out_dir: Path, env_id: str) -> str | None:
    """Before-move and last-episode paths of one run per policy, on the moved room."""
    import gymnasium as gym

    from rlci.envs import plot_trajectory

    layout = gym.make(env_id).unwrapped.layout_for(True)  # type: ignore[attr-defined]
    fig, axes = _plotting.figure(len(best), width=3.4, height=3.6)
    axes = np.atleast_1d(axes)
    drawn = False
    for i, (ax, (policy, data)) in enumerate(zip(axes, best.items(), strict=True)):
        paths = sorted(data.trajectories, key=lambda t: (t.run, t.episode))
        paths = [t for t in paths if paths and t.run == paths[0].run]
        if not paths:
            ax.set_axis_off()
            continue
        plot_trajectory(
            layout,
            [t.positions for t in paths],
            ax=ax,
            labels=[f"episode {t.episode + 1}: {t.outcome}" for t in paths],
            title=f"{_plotting.label(policy)} (run {paths[0].run})",
        )
        _plotting.room_panel(ax, first=i == 0)
        drawn = True
    return _plotting.save(fig, out_dir, "tracking_trajectories.png") if drawn else None
