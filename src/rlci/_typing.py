"""Array aliases shared by every layer of rlci."""

from __future__ import annotations

from typing import TypeAlias

import numpy as np
import numpy.typing as npt

FloatArray: TypeAlias = npt.NDArray[np.float64]
"""A float64 array; float32 arrays are named explicitly where they are used."""

IntArray: TypeAlias = npt.NDArray[np.intp]
"""An array of indices."""

BoolArray: TypeAlias = npt.NDArray[np.bool_]
"""A boolean mask."""

RNGLike: TypeAlias = "np.random.Generator | np.random.SeedSequence | int | None"
"""What a keyword-only ``rng`` argument accepts; see :func:`rlci._rng.as_generator`."""
