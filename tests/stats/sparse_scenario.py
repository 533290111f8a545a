"""A scripted random sequence of record/upper/interval/forget calls on a sparse estimator.

Run as a script with the estimator of a reference version on the path to write the expected
arrays ``data/sparse_scenario.npz`` (and a state to resume from) that
``test_sparse_kernels.py`` compares with:
``PYTHONPATH=<reference>/src python tests/stats/sparse_scenario.py``. The stored files were
written by rlci 0.2.0 (the numpy query path, before the compiled kernels).
"""

from __future__ import annotations

import gzip
import json
import pickle
from pathlib import Path
from typing import Any

import numpy as np

from rlci.stats import SparseWeightEstimator

EXPECTED = Path(__file__).parent / "data" / "sparse_scenario.npz"
STATE = Path(__file__).parent / "data" / "sparse_scenario_state.pkl.gz"
"""A state of configuration :data:`RESUMED` after 80 steps, written by the reference."""
RESUMED = "percentile-recentre"

CONFIGS: dict[str, dict[str, Any]] = {
    "basic": {"method": "basic"},
    "percentile-recentre": {"method": "percentile", "width_refresh": 3},
    "basic-refresh1": {"method": "basic", "plan_refresh": 1},
    "normal": {"method": "normal"},
}
"""Settings beyond the common ones of :func:`make` (R = 3, w = 40: grid 10, 15, 23, 35, 40)."""


def make(name: str) -> SparseWeightEstimator:
    """The estimator of configuration ``name``."""
    kwargs: dict[str, Any] = {"n_resamples": 200, "alpha": 0.1, "plan_refresh": 3}
    kwargs.update(CONFIGS[name])
    return SparseWeightEstimator(3, 16, window=40, initial=0.25, rng=7, **kwargs)


def drive(est: SparseWeightEstimator, seed: int = 0, steps: int = 150) -> dict[str, Any]:
    """Feed ``est`` a scripted random sequence; return every bound it gave, their interval
    widths and its streams' final states (JSON)."""
    rng = np.random.default_rng(seed)
    level = rng.standard_normal((3, 16))
    out: list[np.ndarray] = []
    widths: list[np.ndarray] = []
    for step in range(steps):
        m = int(rng.integers(0, 30))
        runs = rng.integers(0, 3, m)
        weights = rng.integers(0, 16, m)
        level[runs, weights] += 0.3 * rng.standard_normal(m)
        values = level[runs, weights] + 0.1 * rng.standard_normal(m)
        values[weights == 0] = 1.5  # weight 0: a constant history
        values[weights == 1] *= 1e-35  # weight 1: tiny values (the rescaled general path)
        if m > 2 and step % 5 == 0:
            runs[1], weights[1] = runs[0], weights[0]  # a duplicate key, kept in order
        if m > 3 and step % 7 == 0:
            values[2] = est._pool.current[runs[2], weights[2]]  # no change: skipped
        est.record(runs, weights, values)
        kind = step % 4
        if kind < 2:
            subset = np.flatnonzero(rng.random(3) < 0.6) if step % 8 else np.array([1])
            if kind == 0 or subset.size == 0:
                subset = np.arange(3)
            idx = rng.integers(0, 16, (subset.size, 2, 5))
            high = est.upper(idx, runs=None if kind == 0 else subset)
            # the cached lows of the same weights give each upper bound's interval width
            low = est._low[subset[:, None, None], idx]
            out += [high.ravel()]
            widths += [(high - low).ravel()]
        else:
            ci = est.interval(rng.integers(0, 16, (3, 6)))
            out += [ci.low.ravel(), ci.high.ravel(), ci.center.ravel()]
            widths += [(ci.high - ci.low).ravel()] * 3
        if step % 37 == 36:
            est.forget([int(rng.integers(0, 3))])
    generators = est.state()["plans"]["generators"]
    return {
        "bounds": np.concatenate(out),
        "widths": np.concatenate(widths),
        "generators": json.dumps(generators),
    }


def main() -> None:
    """Write the expected arrays of every configuration, and a state to resume from."""
    arrays = {}
    for name in CONFIGS:
        result = drive(make(name))
        for field in ("bounds", "widths", "generators"):
            arrays[f"{name}/{field}"] = np.asarray(result[field])
    est = make(RESUMED)
    drive(est, seed=0, steps=80)
    state = est.state()
    result = drive(est, seed=1, steps=60)
    for field in ("bounds", "widths", "generators"):
        arrays[f"resumed/{field}"] = np.asarray(result[field])
    EXPECTED.parent.mkdir(exist_ok=True)
    np.savez_compressed(EXPECTED, **arrays)
    with gzip.open(STATE, "wb") as file:
        pickle.dump(state, file)


if __name__ == "__main__":
    main()
