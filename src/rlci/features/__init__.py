"""Feature constructions for linear value functions: Sutton's tile coding, dense features.

>>> from rlci.features import TileCoder
>>> coder = TileCoder([0.0, 0.0], [1.0, 1.0], num_tilings=4, tiles_per_dim=4)
>>> coder.indices([[0.5, 0.5]]).shape
(1, 4)

See :mod:`rlci.features.tile_coding` for the algorithm and how indices are assigned, and
:mod:`rlci.features.env_tiling` for coders built from an environment's bounds.
"""

from rlci.features.dense import DenseFeatures
from rlci.features.env_tiling import tile_coder_for, tiling_bounds
from rlci.features.representation import Representation, RepresentationKind
from rlci.features.tile_coding import TileCoder, tile_coder_from_json, tile_coder_to_json

__all__ = [
    "DenseFeatures",
    "Representation",
    "RepresentationKind",
    "TileCoder",
    "tile_coder_for",
    "tile_coder_from_json",
    "tile_coder_to_json",
    "tiling_bounds",
]
