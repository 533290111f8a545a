"""Batch steps per CPU second of batched Sarsa(lambda) through ``train``, against rlci 0.2.0.

A script, not a test. For each policy (epsilon-greedy, softmax, optimistic initialisation,
normal UCB, bootstrap UCB with B = 1000 resamples, bootstrap UCB with the ideal bootstrap,
confidence-tuned lambda) on each task (FlashingGoal-v0 with the exploration experiment's
agent: 8 tilings of 8 x 8 tiles, alpha 0.5, lambda 0.9; PoleBalancing-v0 with the lambda
experiment's: 8 tilings of 6 tiles per dimension, optimistic Q_0 = 100), a fresh agent of
R = 30 runs (seed 0) trains ``--episodes`` episodes in one ``train`` call, and the script
prints batch steps per CPU second (a batch step advances every run once) and env steps
per second (the steps that enter the runs' records) for this tree and for the baseline
tree (rlci 0.2.0, commit 5fefe35, checked out beside the project with
``git worktree add ../rlci-0.2.0 5fefe35``), measured in the same run, one after the other,
each in its own process, and their ratio: the best of ``--repeats`` measurements of each
tree, taken in turn (this machine's speed drifts by a third from minute to minute). The
compiled kernels are compiled (or loaded from numba's cache) by a one-episode warm-up
before the timed call.

The machine is shared: the load average is printed beside the figures; compare ratios,
which hold when the absolute figures do not.

    python benchmarks/bench_agents.py [--runs 30] [--episodes 20] [--repeats 3]
        [--baseline ../rlci-0.2.0] [--only epsilon ideal] [--tasks flashing pole]
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import subprocess
import sys
import time
from pathlib import Path
from typing import Any

os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")

POLICIES = ("epsilon", "softmax", "optimistic", "normal", "bootstrap", "ideal", "tuned")
TASKS = {"flashing": "rlci/FlashingGoal-v0", "pole": "rlci/PoleBalancing-v0"}
ROOT = Path(__file__).resolve().parent.parent


def agent_settings(policy: str, task: str) -> dict[str, Any]:
    """The agent's keywords: the experiment's features and step size, the policy's own."""
    import rlci.agents as agents

    if task == "flashing":
        base: dict[str, Any] = {"num_tilings": 8, "tiles_per_dim": 8, "alpha": 0.5, "lam": 0.9}
    else:
        base = {"num_tilings": 8, "tiles_per_dim": 6, "alpha": 0.5, "lam": 0.9}
    optimistic = 10.0 if task == "flashing" else 100.0
    return (
        base
        | {
            "epsilon": {"policy": agents.EpsilonGreedy(0.1)},
            "softmax": {"policy": agents.Softmax(1.0)},
            "optimistic": {"policy": agents.Greedy(), "initial_value": optimistic},
            "normal": {"policy": agents.NormalUCB(window=100)},
            "bootstrap": {"policy": agents.BootstrapUCB(window=100, n_resamples=1000)},
            "ideal": {"policy": agents.BootstrapUCB(window=100, n_resamples=None)},
            "tuned": {
                "policy": agents.Greedy(),
                "initial_value": optimistic,
                "lam": agents.ConfidenceLambda(agents.BootstrapUCB(window=100)),
            },
        }[policy]
    )


def measure(policy: str, task: str, runs: int, episodes: int) -> dict[str, float]:
    """One timed ``train`` call of a fresh agent (after a one-episode warm-up)."""
    import gymnasium as gym

    import rlci  # noqa: F401 - registers the tasks
    from rlci.agents import SarsaLambda, train

    def make() -> tuple[Any, Any]:
        env = gym.make_vec(TASKS[task], num_envs=runs, vectorization_mode="vector_entry_point")
        return SarsaLambda.for_env(env, seed=0, **agent_settings(policy, task)), env

    train(*make(), 1)
    agent, env = make()
    cpu, wall = time.process_time(), time.perf_counter()
    result = train(agent, env, episodes)
    cpu, wall = time.process_time() - cpu, time.perf_counter() - wall
    # The loop runs until the last run is done: its steps plus one autoreset step per
    # episode boundary (the compiled loop steps the env inside one call, so count them so).
    batch = int((result.steps.sum(axis=1) + episodes - 1).max())
    return {"batch_per_cpu_s": batch / cpu, "env_steps_per_s": result.total_steps / wall}


def run_tree(tree: Path, policy: str, task: str, args: argparse.Namespace) -> dict[str, float]:
    """:func:`measure` in a fresh process on the sources of ``tree``."""
    env = os.environ | {"PYTHONPATH": str(tree / "src")}
    command = [
        sys.executable, __file__, "--worker", policy, task,
        "--runs", str(args.runs), "--episodes", str(args.episodes),
    ]  # fmt: skip
    out = subprocess.run(command, env=env, capture_output=True, text=True, check=True)
    result: dict[str, float] = json.loads(out.stdout.strip().splitlines()[-1])
    return result


def machine() -> str:
    """CPU model and cores, for the header line."""
    model = platform.machine()
    try:
        with open("/proc/cpuinfo") as info:
            names = [line.split(":", 1)[1].strip() for line in info if "model name" in line]
        model = names[0] if names else model
    except OSError:
        pass
    return f"{model}, {os.cpu_count()} cores, Python {platform.python_version()}"


def load() -> str:
    """The 1-minute load average."""
    return f"{os.getloadavg()[0]:.1f}" if hasattr(os, "getloadavg") else "?"


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--runs", type=int, default=30, help="R, runs stepped together")
    parser.add_argument("--episodes", type=int, default=20, help="episodes per run")
    parser.add_argument(
        "--repeats", type=int, default=3, help="measurements per tree, interleaved; the best"
    )
    parser.add_argument("--baseline", type=Path, default=ROOT.parent / "rlci-0.2.0")
    parser.add_argument("--only", nargs="+", choices=POLICIES, default=list(POLICIES))
    parser.add_argument("--tasks", nargs="+", choices=list(TASKS), default=list(TASKS))
    parser.add_argument("--worker", nargs=2, metavar=("POLICY", "TASK"), help=argparse.SUPPRESS)
    args = parser.parse_args()
    if args.worker:
        print(json.dumps(measure(args.worker[0], args.worker[1], args.runs, args.episodes)))
        return
    if not (args.baseline / "src" / "rlci").is_dir():
        parser.error(f"--baseline must be a checkout of rlci 0.2.0; got {args.baseline}")
    print(machine())
    print(f"R = {args.runs} runs, {args.episodes} episodes per run; baseline {args.baseline}")
    print(
        f"  {'task':9s} {'policy':11s} {'batch steps / CPU s':>30s}  {'env steps / s':>24s}"
        f"  {'ratio':>6s}  load"
    )
    print(f"  {'':21s} {'0.2.0':>14s} {'now':>15s}  {'0.2.0':>11s} {'now':>12s}")
    for task in args.tasks:
        for policy in args.only:
            runs = [
                (run_tree(args.baseline, policy, task, args), run_tree(ROOT, policy, task, args))
                for _ in range(args.repeats)
            ]
            before = max((b for b, _ in runs), key=lambda m: m["batch_per_cpu_s"])
            after = max((a for _, a in runs), key=lambda m: m["batch_per_cpu_s"])
            ratio = after["batch_per_cpu_s"] / before["batch_per_cpu_s"]
            print(
                f"  {task:9s} {policy:11s} {before['batch_per_cpu_s']:>14,.0f} "
                f"{after['batch_per_cpu_s']:>15,.0f}  {before['env_steps_per_s']:>11,.0f} "
                f"{after['env_steps_per_s']:>12,.0f}  {ratio:>5.1f}x  {load()}",
                flush=True,
            )


if __name__ == "__main__":
    main()
