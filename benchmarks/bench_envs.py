"""Steps per second of rlci's environments with random actions.

For each task: the native vector env at N = 30 (the experiments' batch of runs), the same
through Gymnasium's SyncVectorEnv of 30 single envs, and one single env (``gymnasium.make``,
with its wrappers, and unwrapped). A "step" is one sub-env step: a vector step at N = 30
counts 30. Actions are drawn in advance, so the figures are the environments' own cost.

    python benchmarks/bench_envs.py [--steps 20000] [--repeats 3] [--num-envs 30]

Prints the machine it ran on; the best of ``--repeats`` timings is reported, because the
machine is shared and a slower repeat measures the neighbours, not the code.
"""

from __future__ import annotations

import argparse
import os
import platform
import time
from collections.abc import Callable

import gymnasium as gym
import numpy as np

import rlci
from rlci.envs import ENV_IDS


def machine_info() -> str:
    """CPU, cores, load and library versions, for the benchmark's header."""
    cpu = platform.processor() or "unknown CPU"
    try:
        with open("/proc/cpuinfo") as f:
            cpu = next(line.split(":", 1)[1].strip() for line in f if line.startswith("model name"))
    except (OSError, StopIteration):
        pass
    load = os.getloadavg() if hasattr(os, "getloadavg") else ("?",)
    return (
        f"{platform.platform()} | {cpu} | {os.cpu_count()} logical cores | "
        f"load {' '.join(f'{x:.2f}' for x in load)}\n"
        f"Python {platform.python_version()}, numpy {np.__version__}, "
        f"gymnasium {gym.__version__}, rlci {rlci.__version__}"
    )


def best_rate(run: Callable[[], int], repeats: int) -> float:
    """The best steps/s over ``repeats`` timed calls of ``run`` (which returns its steps)."""
    rates = []
    for _ in range(repeats):
        start = time.perf_counter()
        steps = run()
        rates.append(steps / (time.perf_counter() - start))
    return max(rates)


def vector_run(envs: gym.vector.VectorEnv, actions: np.ndarray) -> Callable[[], int]:
    """A timed rollout of a vector env over the pre-drawn ``actions`` (T, N)."""

    def run() -> int:
        envs.reset(seed=0)
        for a in actions:
            envs.step(a)
        return actions.size

    return run


def single_run(env: gym.Env, actions: np.ndarray) -> Callable[[], int]:
    """A timed rollout of one env (reset at every episode end) over ``actions`` (T,)."""

    def run() -> int:
        env.reset(seed=0)
        for a in actions.tolist():
            _, _, terminated, truncated, _ = env.step(a)
            if terminated or truncated:
                env.reset()
        return actions.size

    return run


def main() -> None:
    """Run the benchmark and print one line per environment form."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--steps", type=int, default=20_000, help="sub-env steps per timing")
    parser.add_argument("--repeats", type=int, default=3, help="timings per figure (best kept)")
    parser.add_argument("--num-envs", type=int, default=30, help="vector batch size N")
    args = parser.parse_args()
    n = args.num_envs
    print(machine_info())
    print(f"random actions, best of {args.repeats}; steps/s counts sub-env steps\n")
    print(f"{'environment':24s} {'form':34s} {'steps/s':>12s}")
    rng = np.random.default_rng(0)
    for env_id in ENV_IDS:
        n_actions = int(gym.make(env_id).action_space.n)
        batch_actions = rng.integers(0, n_actions, size=(max(args.steps // n, 1), n))
        single_actions = rng.integers(0, n_actions, size=args.steps // 4)
        forms: list[tuple[str, Callable[[], int]]] = [
            (
                f"native vector env, N={n}",
                vector_run(
                    gym.make_vec(env_id, num_envs=n, vectorization_mode="vector_entry_point"),
                    batch_actions,
                ),
            ),
            (
                f"gymnasium SyncVectorEnv, N={n}",
                vector_run(
                    gym.make_vec(env_id, num_envs=n, vectorization_mode="sync"),
                    batch_actions[: max(len(batch_actions) // 4, 1)],
                ),
            ),
            ("single env, gymnasium.make", single_run(gym.make(env_id), single_actions)),
            ("single env, unwrapped", single_run(gym.make(env_id).unwrapped, single_actions)),
        ]
        for form, run in forms:
            print(f"{env_id:24s} {form:34s} {best_rate(run, args.repeats):12,.0f}")


if __name__ == "__main__":
    main()
