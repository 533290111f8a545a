"""The progress bar of ``train(..., progress=True)``: finished episodes of all runs."""

from __future__ import annotations

import sys
from collections.abc import Callable
from typing import Any

from rlci.agents._results import EpisodeSummary

OFF_TERMINAL_SECONDS = 30.0
"""Seconds between two refreshes of the bar when stderr is not a terminal (a log file)."""


def episode_bar(
    n_runs: int, n_episodes: int, on_episode: Callable[[EpisodeSummary], None] | None
) -> tuple[Callable[[EpisodeSummary], None], Any]:
    """A tqdm bar over the ``n_runs * n_episodes`` episodes, and the ``on_episode`` callback
    that advances it (and calls the caller's ``on_episode``, if any).

    A diverged run finishes no more episodes: its remaining ones are counted at once, so
    the bar ends full. Off a terminal the bar is redrawn at most every
    :data:`OFF_TERMINAL_SECONDS`.
    """
    from tqdm.auto import tqdm

    bar = tqdm(
        total=n_runs * n_episodes,
        desc="train",
        unit="episode",
        file=sys.stderr,
        dynamic_ncols=True,
        mininterval=0.1 if sys.stderr.isatty() else OFF_TERMINAL_SECONDS,
    )

    def advance(summary: EpisodeSummary) -> None:
        bar.update(n_episodes - summary.episode if summary.outcome == "diverged" else 1)
        if on_episode is not None:
            on_episode(summary)

    return advance, bar
