"""rlci's environments in Gymnasium's registry: their ids, time limits and string entry points.

The entry points are strings (``"rlci.envs.flashing_goal:FlashingGoalEnv"``), so registering
imports no environment module: Gymnasium imports one when ``gymnasium.make`` first builds
it. This module imports nothing but the standard library; Gymnasium itself is imported
only by :func:`register_envs`.

Who registers (the ids are registered once; registering again is a no-op):

- ``import rlci.envs`` (and so ``import rlci.agents`` or ``import rlci.experiments``);
- ``import rlci``, without importing Gymnasium: it calls :func:`register_with_gymnasium`,
  which registers at once if Gymnasium has been imported and otherwise as soon as it is
  (:class:`_RegisterOnImport`). So ``import rlci`` followed by ``gymnasium.make("rlci/...")``
  works in either import order, ``gymnasium.make("rlci:rlci/FlashingGoal-v0")`` works
  without importing rlci first, and ``import rlci.stats`` loads neither Gymnasium nor
  the environments.
"""

from __future__ import annotations

import importlib.abc
import importlib.machinery
import importlib.util
import sys
from collections.abc import Sequence
from types import ModuleType
from typing import Any

__all__ = ["ENV_IDS", "MAX_EPISODE_STEPS", "register_envs", "register_with_gymnasium"]

_ENTRY_POINTS: dict[str, str] = {
    "rlci/FlashingGoal-v0": "rlci.envs.flashing_goal:FlashingGoal",
    "rlci/MovingGoal-v0": "rlci.envs.moving_goal:MovingGoal",
    "rlci/MovingGoal-v1": "rlci.envs.moving_goal_v1:MovingGoalV1",
    "rlci/PoleBalancing-v0": "rlci.envs.pole_balancing:PoleBalancing",
}
"""Each id's entry point without its ``Env`` / ``VectorEnv`` suffix."""

ENV_IDS: tuple[str, ...] = tuple(_ENTRY_POINTS)
"""The ids rlci registers (MovingGoal in two versions)."""

MAX_EPISODE_STEPS: dict[str, int] = {
    "rlci/FlashingGoal-v0": 200,
    "rlci/MovingGoal-v0": 200,
    "rlci/MovingGoal-v1": 200,
    "rlci/PoleBalancing-v0": 1000,
}
"""The registered time limit (``max_episode_steps``) of each id; the vector envs' default."""


def register_envs() -> None:
    """Register every id of :data:`ENV_IDS` with Gymnasium (imports Gymnasium).

    Each has a single-env entry point (``...Env``, wrapped by ``gymnasium.make`` in a
    ``TimeLimit`` of ``max_episode_steps``) and a ``vector_entry_point`` (``...VectorEnv``,
    which applies the same limit itself) for ``gymnasium.make_vec(id, num_envs=N,
    vectorization_mode="vector_entry_point")``. Registering again is a no-op.
    """
    import gymnasium

    for env_id, entry_point in _ENTRY_POINTS.items():
        if env_id in gymnasium.registry:
            continue
        gymnasium.register(
            id=env_id,
            entry_point=f"{entry_point}Env",
            vector_entry_point=f"{entry_point}VectorEnv",
            max_episode_steps=MAX_EPISODE_STEPS[env_id],
        )


class _RegisterOnImport(importlib.abc.MetaPathFinder):
    """A one-shot import hook: once ``gymnasium`` has been imported, :func:`register_envs`.

    It finds nothing itself: asked for ``gymnasium``, it leaves ``sys.meta_path``, finds
    the module as it would have been found without it and has its loader run
    :func:`register_envs` right after executing the module (the loader's own method is
    restored first, so the module, its spec and its loader are Gymnasium's own).
    """

    def find_spec(
        self,
        fullname: str,
        path: Sequence[str] | None,
        target: ModuleType | None = None,
    ) -> importlib.machinery.ModuleSpec | None:
        if fullname != "gymnasium":
            return None
        sys.meta_path.remove(self)
        spec = importlib.util.find_spec(fullname)
        loader: Any = None if spec is None else spec.loader
        if loader is None or not hasattr(loader, "exec_module"):
            return spec

        def exec_module(module: ModuleType) -> None:
            del loader.exec_module
            loader.exec_module(module)
            register_envs()

        loader.exec_module = exec_module
        return spec


def register_with_gymnasium() -> None:
    """:func:`register_envs` now if Gymnasium is imported, else as soon as it is."""
    if "gymnasium" in sys.modules:
        register_envs()
    elif not any(isinstance(finder, _RegisterOnImport) for finder in sys.meta_path):
        sys.meta_path.insert(0, _RegisterOnImport())
