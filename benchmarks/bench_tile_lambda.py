"""Microseconds per call of TileCoder.encode and tuned_lambda at the experiments' batch (R = 30).

Coders: MountainCar's (2-D, 8 tilings x 8 tiles, exact), a 4-D hashed one (CartPole-like,
16 tilings x 10 tiles into 4096) and a 2-D one with a wrapped angle. ``tuned_lambda`` gets 30
runs of finite bounds and centres. With ``--against REV`` the same calls are timed on the
modules as they were at git revision REV (e.g. ``e648547``, rlci 0.2.0's numpy code), loaded
from ``git show``, side by side.

    python benchmarks/bench_tile_lambda.py [--against REV] [--runs 30] [--repeats 5]

Times are this process's CPU time (``time.process_time``), the best of ``--repeats``: the
machine is shared, and wall time or a slower repeat would measure the neighbours. Each call
is made once before timing (numba loads or compiles its kernels then).
"""

from __future__ import annotations

import argparse
import importlib.util
import subprocess
import sys
import tempfile
import time
import timeit
import types
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np

from rlci.agents import lambda_tuning
from rlci.features import tile_coding

ROOT = Path(__file__).resolve().parent.parent


def module_at(rev: str, path: str) -> types.ModuleType:
    """The module at ``path`` (under the repository) as it was at git revision ``rev``, loaded
    from a temporary copy (numba caches compiled kernels next to their source file)."""
    source = subprocess.run(
        ["git", "show", f"{rev}:{path}"], cwd=ROOT, check=True, capture_output=True, text=True
    ).stdout
    name = f"_at_{rev}_" + Path(path).stem
    copy = Path(tempfile.mkdtemp(prefix="rlci-bench-")) / f"{name}.py"
    copy.write_text(source)
    spec = importlib.util.spec_from_file_location(name, copy)
    assert spec is not None and spec.loader is not None
    module = importlib.util.module_from_spec(spec)
    sys.modules[name] = module  # dataclasses look their module up
    spec.loader.exec_module(module)
    return module


def best_us(call: Callable[[], Any], repeats: int) -> float:
    """Best CPU time of one call, in microseconds, over ``repeats`` batches of calls."""
    call()
    clock = time.process_time  # this process's CPU time: a shared machine's waits left out
    number = max(1, int(0.1 / max(timeit.timeit(call, clock, number=10) / 10, 1e-9)))
    return min(timeit.repeat(call, clock, number=number, repeat=repeats)) / number * 1e6


def cases(tiles: Any, runs: int) -> dict[str, tuple[Any, np.ndarray]]:
    """The coders of the module docstring, built from module ``tiles``, and R observations."""
    rng = np.random.default_rng(0)
    mountain = tiles.TileCoder([-1.2, -0.07], [0.6, 0.07], num_tilings=8, tiles_per_dim=8)
    hashed = tiles.TileCoder(
        [-2.4, -3.0, -0.21, -3.5], [2.4, 3.0, 0.21, 3.5], num_tilings=16, tiles_per_dim=10
    )
    angle = tiles.TileCoder(
        [-np.pi, -8.0], [np.pi, 8.0], num_tilings=8, tiles_per_dim=[10, 8], wrap=[True, False]
    )
    return {
        "encode 2-D exact (T=8)": (mountain, rng.uniform(mountain.low, mountain.high, (runs, 2))),
        "encode 4-D hashed (T=16)": (hashed, rng.uniform(hashed.low, hashed.high, (runs, 4))),
        "encode 2-D wrapped (T=8)": (angle, rng.uniform(angle.low, angle.high, (runs, 2))),
    }


def timings(tiles: Any, lam: Any, runs: int, repeats: int) -> dict[str, float]:
    """Microseconds per call of every case, for the modules given."""
    out = {}
    for name, (coder, obs) in cases(tiles, runs).items():
        out[name] = best_us(lambda c=coder, o=obs: c.encode(o), repeats)
    rng = np.random.default_rng(1)
    ucb_bar, center_bar = rng.uniform(1, 2, runs), rng.uniform(0, 1, runs)
    ucb, center = rng.uniform(1, 2, runs), rng.uniform(0, 1, runs)
    out["tuned_lambda"] = best_us(
        lambda: lam.tuned_lambda(ucb_bar, center_bar, ucb, center, 0.1), repeats
    )
    return out


def main(argv: list[str] | None = None) -> None:
    """Print the table."""
    parser = argparse.ArgumentParser(description=__doc__.split("\n", 1)[0])
    parser.add_argument("--against", default=None, help="git revision to compare with")
    parser.add_argument("--runs", type=int, default=30)
    parser.add_argument("--repeats", type=int, default=5)
    args = parser.parse_args(argv)
    now = timings(tile_coding, lambda_tuning, args.runs, args.repeats)
    before = None
    if args.against:
        old_tiles = module_at(args.against, "src/rlci/features/tile_coding.py")
        old_lam = module_at(args.against, "src/rlci/agents/lambda_tuning.py")
        before = timings(old_tiles, old_lam, args.runs, args.repeats)
    print(f"R = {args.runs}; CPU microseconds per call (best of {args.repeats})")
    head = f"{'':28s}{'now':>10s}"
    print(head + (f"{args.against:>12s}{'speed-up':>10s}" if before else ""))
    for name, us in now.items():
        row = f"{name:28s}{us:10.2f}"
        if before:
            row += f"{before[name]:12.2f}{before[name] / us:9.1f}x"
        print(row)


if __name__ == "__main__":
    main()
