"""Dense (real-valued) features for linear value functions: phi(s) as any vectorised function."""

from __future__ import annotations

from collections.abc import Callable
from typing import Any, Literal

import numpy as np

from rlci._typing import FloatArray
from rlci._validation import check_int, show

__all__ = ["DenseFeatures"]


class DenseFeatures:
    """Features phi(s) = ``function(obs)``: observations (R, D) -> real features (R, d).

    For global (dense) representations, whose confidence intervals come from windows of
    whole weight vectors (the paper's section 4.1; :class:`rlci.stats.GlobalWindowEstimator`).

    Parameters
    ----------
    function : callable
        Maps a float64 array (R, D) to an array (R, num_features), vectorised over rows.
    num_features : int
        d, the length of phi(s).
    """

    def __init__(self, function: Callable[[FloatArray], Any], num_features: int) -> None:
        if not callable(function):
            raise TypeError(f"function must be callable; got {show(function)}")
        self.function = function
        self.num_features = check_int(num_features, "num_features", minimum=1)

    def __repr__(self) -> str:
        return f"DenseFeatures({self.function!r}, num_features={self.num_features})"

    kind: Literal["dense"] = "dense"
    """:class:`rlci.features.Representation` kind: real-valued features."""
    active_per_state: int = 1
    """Every feature counts once: an agent's ``alpha`` is the step size itself."""
    distinct: bool = True
    """Unused for dense features (part of :class:`rlci.features.Representation`)."""

    def encode(self, obs: Any) -> FloatArray:
        """:meth:`features` (the :class:`rlci.features.Representation` method)."""
        return self.features(obs)

    def features(self, obs: Any) -> FloatArray:
        """phi(s) for each row of ``obs`` (R, D) -> (R, d), checked finite."""
        obs_a = np.asarray(obs, dtype=np.float64)
        if obs_a.ndim == 1:
            obs_a = obs_a[None, :]
        phi = np.asarray(self.function(obs_a), dtype=np.float64)
        if phi.shape != (obs_a.shape[0], self.num_features):
            raise ValueError(
                f"function must return shape ({obs_a.shape[0]}, "
                f"{self.num_features}); got {phi.shape}"
            )
        if not np.isfinite(phi).all():
            raise ValueError("function returned non-finite features")
        return phi
