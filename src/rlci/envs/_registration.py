"""Registration of rlci's environments with Gymnasium, by lazy string entry points."""

from __future__ import annotations


def register_envs() -> None:
    """Register ``rlci/FlashingGoal-v0``, ``rlci/MovingGoal-v0`` and ``rlci/PoleBalancing-v0``."""
