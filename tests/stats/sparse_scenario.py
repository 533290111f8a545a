"""A scripted random sequence of record/upper/interval/forget calls on a sparse estimator.

Run as a script with the estimator of a reference version on the path to write the expected
arrays ``data/sparse_scenario.npz`` that ``test_sparse_kernels.py`` compares with:
``PYTHONPATH=<reference>/src python tests/stats/sparse_scenario.py``.
"""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

import numpy as np

from rlci.stats import SparseWeightEstimator

EXPECTED = Path(__file__).parent / "data" / "sparse_scenario.npz"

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
    """Feed ``est`` a scripted random sequence; return every bound it gave and its streams."""
    rng = np.random.default_rng(seed)
    level = rng.standard_normal((3, 16))
    out: list[np.ndarray] = []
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
        if kind == 0:
            out.append(est.upper(rng.integers(0, 16, (3, 2, 5))).ravel())
        elif kind == 1:
            subset = np.flatnonzero(rng.random(3) < 0.6) if step % 8 else np.array([1])
            if subset.size == 0:
                subset = np.array([0, 2])
            out.append(est.upper(rng.integers(0, 16, (subset.size, 7)), runs=subset).ravel())
        else:
            ci = est.interval(rng.integers(0, 16, (3, 6)))
            out += [ci.low.ravel(), ci.high.ravel(), ci.center.ravel()]
        if step % 37 == 36:
            est.forget([int(rng.integers(0, 3))])
    generators = est.state()["plans"]["generators"]
    return {"bounds": np.concatenate(out), "generators": json.dumps(generators)}


def main() -> None:
    """Write the expected arrays of every configuration."""
    arrays = {}
    for name in CONFIGS:
        result = drive(make(name))
        arrays[f"{name}/bounds"] = result["bounds"]
        arrays[f"{name}/generators"] = np.array(result["generators"])
    EXPECTED.parent.mkdir(exist_ok=True)
    np.savez_compressed(EXPECTED, **arrays)


if __name__ == "__main__":
    main()
