"""One step of a bootstrap-UCB agent's sparse-weight estimator: ``record`` and ``upper``.

    python benchmarks/bench_sparse_estimator.py [--steps 30] [--ideal]

R = 30 runs, 4 actions, 10 tiles: each step records the new values of the 10 tiles of one
action per run (300 changed weights) and then asks ``upper`` for all 4 x 10 bounds of every
run (1,200 queries, the 300 changed ones dirty), at w = 100, B = 1000 (the defaults), with
every history full. Prints the median seconds of one ``record`` and one ``upper`` call,
wall and CPU time (the CPU time of the process: steadier on a shared machine; with a
multi-threaded BLAS it adds up the threads, so compare at ``OPENBLAS_NUM_THREADS=1``).
Plan draws are included (one per (run, grid length) per ``plan_refresh`` = 100 calls). Run
it with another version first on the path (``PYTHONPATH=<tree>/src``) to compare.
"""

from __future__ import annotations

import argparse
import time

import numpy as np

from rlci.stats import SparseWeightEstimator

R, A, T = 30, 4, 10
FEATURES = 256


def main() -> None:
    """Fill every queried history, then time ``record`` and ``upper`` step by step."""
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--steps", type=int, default=30)
    parser.add_argument("--ideal", action="store_true", help="the ideal bootstrap (B = inf)")
    args = parser.parse_args()
    rng = np.random.default_rng(0)
    est = SparseWeightEstimator(R, A * FEATURES, rng=1, n_resamples=None if args.ideal else 1000)
    tiles = rng.choice(FEATURES, size=(R, T))  # each run's state: the same tiles each step
    query = (np.arange(A)[None, :, None] * FEATURES + tiles[:, None, :]).astype(np.intp)
    level = rng.standard_normal((R, A, T))
    run_idx = np.repeat(np.arange(R, dtype=np.intp), A * T)
    for _ in range(110):  # every queried history full (w = 100)
        level += 0.05 * rng.standard_normal(level.shape)
        est.record(run_idx, query.ravel(), level.ravel())
    est.upper(query)  # the first plans of every (run, grid length)
    record_times: list[tuple[float, float]] = []
    upper_times: list[tuple[float, float]] = []
    runs = np.arange(R, dtype=np.intp).repeat(T)
    for step in range(args.steps):
        action = step % A
        level[:, action] += 0.05 * rng.standard_normal((R, T))
        weights = query[:, action].ravel()
        values = level[:, action].ravel()
        wall, cpu = time.perf_counter(), time.process_time()
        est.record(runs, weights, values)
        record_times.append((time.perf_counter() - wall, time.process_time() - cpu))
        wall, cpu = time.perf_counter(), time.process_time()
        est.upper(query)
        upper_times.append((time.perf_counter() - wall, time.process_time() - cpu))
    for name, times in (
        (f"record of {runs.size} values", record_times),
        (f"upper of {query.shape} with {runs.size} dirty", upper_times),
    ):
        wall_s, cpu_s = np.median(times, axis=0)
        print(f"{name}: {wall_s:.6f} s wall, {cpu_s:.6f} s CPU (medians)")


if __name__ == "__main__":
    main()
