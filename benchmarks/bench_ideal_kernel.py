"""Per-window time of the compiled ideal bootstrap against numpy, one window per call.

    python benchmarks/bench_ideal_kernel.py [--quick]

For each route of the ideal bootstrap (exact enumeration, saddlepoint, grid convolution),
a set of windows that takes it, and the time per window (microseconds, best of a few
repetitions) of ``ideal_window_interval`` (the numba kernel) and of
``bootstrap_interval(window, n_resamples=None)`` (numpy, validation included) and of
``ideal_quantiles`` on the window's block means (numpy's quantile kernel alone), each
called once per window.
"""

from __future__ import annotations

import argparse
import math
import time
from collections.abc import Callable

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
from rlci.stats._saddlepoint import ideal_quantiles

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


def time_route(windows: np.ndarray, block_length: int, repeats: int) -> tuple[float, ...]:
    """Seconds per window of the kernel, of bootstrap_interval and of ideal_quantiles."""
    n_blocks = windows.shape[-1] // block_length
    means = block_sums(windows - windows.mean(axis=-1, keepdims=True), block_length)
    means /= block_length
    kernel = per_window(
        lambda w: ideal_window_interval(w, block_length, ALPHA, 0, True), windows, repeats
    )
    numpy = per_window(
        lambda w: bootstrap_interval(w, n_resamples=None, block_length=block_length),
        windows,
        repeats,
    )
    quantiles = per_window(lambda b: ideal_quantiles(b[None], n_blocks, ALPHA), means, repeats)
    return kernel, numpy, quantiles


def main() -> None:
    """Print the per-window times of each route."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="fewer windows and repetitions")
    args = parser.parse_args()
    rows, repeats = (50, 2) if args.quick else (300, 3)
    rng = np.random.default_rng(0)
    print(machine())
    print(f"{'route':<12} {'n':>4} {'l':>3} {'kernel us':>10} {'numpy us':>10} "
          f"{'quantiles us':>13} {'speed-up':>9}")  # fmt: skip
    for name, route, n, block_length, make in CASES:
        windows = make(rows, n, rng)
        taken = [ideal_window_interval_route(w, block_length, ALPHA, 0, True)[3] for w in windows]
        windows = windows[np.array(taken) == route]
        kernel, numpy, quantiles = time_route(windows, block_length, repeats)
        print(f"{name:<12} {n:>4} {block_length:>3} {kernel * 1e6:>10.1f} {numpy * 1e6:>10.1f} "
              f"{quantiles * 1e6:>13.1f} {numpy / kernel:>8.0f}x")  # fmt: skip


if __name__ == "__main__":
    main()
