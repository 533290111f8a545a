"""What the classic analysis computes per policy and task (read by its figures too)."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Literal, TypeAlias

import numpy as np

from rlci.experiments.types import Estimate, SettingData

TaskVerdict: TypeAlias = Literal["better", "no different", "worse", "inconclusive"]
"""Bootstrap UCB against the best other policy on one task (rule in :mod:`.analysis`)."""


@dataclass(frozen=True)
class PolicyResult:
    """One policy on one task at its best setting."""

    policy: str
    best: SettingData
    returns: np.ndarray
    """(R, E) returns of the best setting."""
    mean_return: Estimate
    final: np.ndarray
    """(R,) final returns."""
    final_return: Estimate
    """Mean final return, Student-t interval (and the bootstrap's numbers)."""
    final_mean: Estimate
    """Mean final return, stratified bootstrap interval."""
    final_iqm: Estimate
    steps_per_second: float


@dataclass(frozen=True)
class TaskAnalysis:
    """Everything the report says about one task."""

    task: str
    episodes: int
    results: dict[str, PolicyResult]
    sweep_rows: list[str]
    improvement: dict[str, Estimate]
    """P(bootstrap UCB > policy) on final return, per other policy."""
    best_other: str | None
    verdict: TaskVerdict
