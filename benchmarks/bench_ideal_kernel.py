"""Per-window time of the compiled ideal bootstrap against 0.2.0's numpy, one window per call.

    python benchmarks/bench_ideal_kernel.py [--quick]

For each route of the ideal bootstrap (exact, saddlepoint, grid convolution), a set of
windows that takes it, and the time per window (microseconds, best of a few repetitions),
each called once per window, of:

- ``kernel``: ``ideal_window_interval`` (numba), both bounds; ``high``: the upper bound
  alone (``need_low=False``, as the sparse estimator asks for it);
- ``library``: ``bootstrap_interval(window, n_resamples=None)`` (validation, then the kernels);
- ``0.2.0``: the numpy implementation it replaced (tests/stats/ideal_reference.py) through
  the same interval code, and ``0.2.0 q``: its quantile function alone on the block means.

Then batches: ``bootstrap_interval`` of K windows in one call (the kernels row by row)
against 0.2.0's vectorised numpy on the same K windows (best of a few), per window.
"""

from __future__ import annotations

import argparse
import math
import sys
import time
from collections.abc import Callable
from functools import partial
from pathlib import Path

import numpy as np

from bench_intervals import machine
from rlci.stats import bootstrap_interval
from rlci.stats._core import block_sums
from rlci.stats._ideal_kernels import (
    ROUTE_CONVOLUTION,
    ROUTE_EXACT,
    ROUTE_SADDLEPOINT,
    ideal_window_interval,
    ideal_window_interval_route,
)

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "tests" / "stats"))
from ideal_reference import ideal_quantiles, reference_interval

ALPHA = 0.05


def ar1(rows: int, n: int, rng: np.random.Generator, phi: float = 0.6) -> np.ndarray:
    """Stationary AR(1) windows."""
    noise = rng.standard_normal((rows, n + 50))
    x = np.empty_like(noise)
    x[:, 0] = noise[:, 0] / math.sqrt(1.0 - phi * phi)
    for t in range(1, n + 50):
        x[:, t] = phi * x[:, t - 1] + noise[:, t]
    return x[:, 50:]


def jump(rows: int, n: int, rng: np.random.Generator) -> np.ndarray:
    """AR(1) windows with one outlying value (a few extreme blocks: the grid route)."""
    x = ar1(rows, n, rng)
    x[np.arange(rows), rng.integers(0, n, rows)] += 3.0 * n
    return x


CASES: list[tuple[str, int, int, int, Callable[..., np.ndarray]]] = [
    ("exact", ROUTE_EXACT, 10, 2, ar1),
    ("exact", ROUTE_EXACT, 11, 2, ar1),
    ("exact", ROUTE_EXACT, 60, 30, ar1),
    ("saddlepoint", ROUTE_SADDLEPOINT, 35, 3, ar1),
    ("saddlepoint", ROUTE_SADDLEPOINT, 100, 5, ar1),
    ("convolution", ROUTE_CONVOLUTION, 35, 3, jump),
    ("convolution", ROUTE_CONVOLUTION, 100, 5, jump),
]


def per_window(call: Callable[[np.ndarray], object], windows: np.ndarray, repeats: int) -> float:
    """Best time per window (seconds) over ``repeats`` passes of one call per window."""
    best = math.inf
    for _ in range(repeats):
        start = time.perf_counter()
        for window in windows:
            call(window)
        best = min(best, (time.perf_counter() - start) / windows.shape[0])
    return best


def time_route(windows: np.ndarray, block_length: int, repeats: int) -> list[float]:
    """Seconds per window: kernel, kernel (high only), library, 0.2.0, 0.2.0 quantiles."""
    n_blocks = windows.shape[-1] // block_length
    means = block_sums(windows - windows.mean(axis=-1, keepdims=True), block_length)
    means /= block_length
    calls: list[tuple[Callable[[np.ndarray], object], np.ndarray]] = [
        (lambda w: ideal_window_interval(w, block_length, ALPHA, 0, True), windows),
        (lambda w: ideal_window_interval(w, block_length, ALPHA, 0, False), windows),
        (lambda w: bootstrap_interval(w, n_resamples=None, block_length=block_length), windows),
        (lambda w: reference_interval(w[None], block_length, ALPHA, "basic"), windows),
        (lambda b: ideal_quantiles(b[None], n_blocks, ALPHA), means),
    ]
    return [per_window(call, rows, repeats) for call, rows in calls]


def main() -> None:
    """Print the per-window times (microseconds) of each route."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="fewer windows and repetitions")
    args = parser.parse_args()
    rows, repeats = (50, 2) if args.quick else (300, 3)
    rng = np.random.default_rng(0)
    print(machine())
    columns = ["kernel", "high", "library", "0.2.0", "0.2.0 q"]
    print(f"{'route':<12} {'n':>4} {'l':>3} " + " ".join(f"{c:>9}" for c in columns)
          + f" {'0.2.0/kernel':>13}")  # fmt: skip
    for name, route, n, block_length, make in CASES:
        windows = make(rows, n, rng)
        taken = [ideal_window_interval_route(w, block_length, ALPHA, 0, True)[3] for w in windows]
        windows = windows[np.array(taken) == route]
        times = time_route(windows, block_length, repeats)
        print(f"{name:<12} {n:>4} {block_length:>3} "
              + " ".join(f"{t * 1e6:>9.1f}" for t in times)
              + f" {times[3] / times[0]:>12.0f}x")  # fmt: skip
    batches(500 if args.quick else 2000, repeats)


def per_call(call: Callable[[np.ndarray], object], windows: np.ndarray, repeats: int) -> float:
    """Best time per window (seconds) of one call on all ``windows``."""
    best = math.inf
    for _ in range(repeats):
        start = time.perf_counter()
        call(windows)
        best = min(best, time.perf_counter() - start)
    return best / windows.shape[0]


def batches(rows: int, repeats: int) -> None:
    """Print the per-window times of one call on ``rows`` windows, library against 0.2.0."""
    rng = np.random.default_rng(1)
    print(f"\n{'batch':<12} {'n':>4} {'l':>3} {'K':>6} {'library':>9} {'0.2.0':>9}")
    for name, _, n, block_length, make in CASES:
        windows = make(rows, n, rng)
        library = per_call(
            partial(bootstrap_interval, n_resamples=None, block_length=block_length),
            windows,
            repeats,
        )
        numpy = per_call(
            partial(reference_interval, block_length=block_length, alpha=ALPHA, method="basic"),
            windows,
            repeats,
        )
        times = [library, numpy]
        print(f"{name:<12} {n:>4} {block_length:>3} {rows:>6} "
              + " ".join(f"{t * 1e6:>9.1f}" for t in times))  # fmt: skip


if __name__ == "__main__":
    main()
