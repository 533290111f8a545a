"""Steps per second of rlci's environments with random actions.

For each task: the native vector env at N = 30 (the experiments' batch of runs), its
compiled form (``rlci.envs._kernels.vector_step`` looped inside one numba function, the
uniforms drawn in blocks of ``--block`` per sub-env by ``rlci._rng.UniformBlocks``: what a
compiled training loop pays for the env), the same through Gymnasium's SyncVectorEnv of 30
single envs, and one single env (``gymnasium.make``, with its wrappers, and unwrapped). A
"step" is one sub-env step: a vector step at N = 30 counts 30. Actions are drawn in
advance, so the figures are the environments' own cost.

    python benchmarks/bench_envs.py [--steps 20000] [--repeats 3] [--num-envs 30] [--block 4096]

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
import numba
import numpy as np

import rlci
from rlci._rng import UniformBlocks
from rlci.envs import ENV_IDS
from rlci.envs._compiled_form import compiled_form
from rlci.envs._kernels import vector_step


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


@numba.njit(cache=True)
def _segment(
    code: int,
    params: np.ndarray,
    state: np.ndarray,
    elapsed: np.ndarray,
    autoreset: np.ndarray,
    max_steps: int,
    actions: np.ndarray,
    start: int,
    u: np.ndarray,
    u_pos: np.ndarray,
    obs: np.ndarray,
    reward: np.ndarray,
    terminated: np.ndarray,
    truncated: np.ndarray,
    outcome: np.ndarray,
) -> int:
    """vector_step over ``actions[start:]`` until they or some row's uniforms run out."""
    t = start
    while t < actions.shape[0]:
        if not vector_step(
            code, params, state, elapsed, autoreset, max_steps, actions[t], u, u_pos,
            obs, reward, terminated, truncated, outcome,
        ):  # fmt: skip
            break
        t += 1
    return t - start


def compiled_run(envs: gym.vector.VectorEnv, actions: np.ndarray, block: int) -> Callable[[], int]:
    """A timed rollout of a vector env's compiled form over ``actions`` (T, N)."""

    def run() -> int:
        envs.reset(seed=0)
        form = compiled_form(envs)
        assert form is not None
        blocks = UniformBlocks(form.generators, block)
        n = actions.shape[1]
        outs = (
            np.empty((n, form.obs_dim)), np.empty(n), np.empty(n, dtype=np.bool_),
            np.empty(n, dtype=np.bool_), np.empty(n, dtype=np.int64),
        )  # fmt: skip
        need = max(form.n_step_uniforms, form.n_reset_uniforms)
        t = 0
        while t < len(actions):
            blocks.refill(blocks.remaining < need)
            t += _segment(
                form.task_code, form.params, form.state, form.elapsed, form.autoreset,
                form.max_steps, actions, t, blocks.buffer, blocks.position, *outs,
            )  # fmt: skip
        blocks.settle()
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
    parser.add_argument("--block", type=int, default=4096, help="uniforms per sub-env per refill")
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
                f"compiled vector_step, N={n}",
                compiled_run(
                    gym.make_vec(env_id, num_envs=n, vectorization_mode="vector_entry_point"),
                    batch_actions,
                    args.block,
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
