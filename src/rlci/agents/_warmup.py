"""Compile (or load from numba's cache) every kernel an agent uses, before the real work.

The first process on a machine compiles rlci's kernels, several CPU seconds; numba caches
them on disk, so later processes only load them. :func:`warm_up` triggers that once, in the
process that starts the workers of an experiment, so that the workers find the cache ready
instead of each compiling the same code, and says so when it is slow (the first run only).
"""

from __future__ import annotations

import sys
import threading
import time
from collections.abc import Callable
from typing import TextIO

import gymnasium as gym

from rlci.agents.lambda_tuning import ConfidenceLambda
from rlci.agents.policies import BootstrapUCB, EpsilonGreedy, NormalUCB
from rlci.agents.sarsa import SarsaLambda
from rlci.agents.train import train

__all__ = ["warm_up"]

_NOTICE_AFTER = 1.5
"""Seconds of warm-up after which it says it is compiling (loading the cache is faster)."""


def _tiny_trainings() -> list[Callable[[], object]]:
    """One short training per kind of kernel: the compiled loop, each bound, tuned lambda."""
    import rlci.envs  # noqa: F401 - registers the tasks

    def run(policy: object, lam: object = 0.9, env_id: str = "rlci/FlashingGoal-v0") -> object:
        env = gym.make_vec(
            env_id, num_envs=2, vectorization_mode="vector_entry_point", max_episode_steps=12
        )
        agent = SarsaLambda.for_env(env, policy=policy, lam=lam, seed=0)  # type: ignore[arg-type]
        return train(agent, env, 1)

    return [
        lambda: run(EpsilonGreedy()),
        lambda: run(NormalUCB()),
        lambda: run(BootstrapUCB()),
        lambda: run(BootstrapUCB(n_resamples=None)),
        lambda: run(EpsilonGreedy(), ConfidenceLambda(), "rlci/PoleBalancing-v0"),
    ]


def warm_up(stream: TextIO | None = sys.stderr) -> float:
    """Compile or load every agent kernel; returns the seconds it took.

    If it takes more than a second or two (the kernels were not cached yet), one line
    "compiling kernels (first run only)..." goes to ``stream`` (None: silent).
    """
    start = time.perf_counter()
    notice = threading.Timer(
        _NOTICE_AFTER,
        lambda: (
            stream is not None
            and print("compiling kernels (first run only)...", file=stream, flush=True)
        ),
    )
    notice.daemon = True
    notice.start()
    try:
        for training in _tiny_trainings():
            training()
    finally:
        notice.cancel()
    return time.perf_counter() - start
