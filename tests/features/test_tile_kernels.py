"""TileCoder's compiled kernels against rlci 0.2.0's numpy encoder, bit for bit.

Two oracles: :func:`indices_v020`, a transcription of 0.2.0's vectorised ``TileCoder._indices``
(from the coder's public attributes only), and :data:`DIGESTS_V020`, SHA-256 digests of what
0.2.0's ``TileCoder.encode`` itself returned on the cases :func:`case` builds (recorded with
``python tests/features/test_tile_kernels.py`` before the kernels replaced it), so the
transcription cannot drift from the code it stands for.
"""

from __future__ import annotations

import hashlib
import platform
import sys
from typing import Any

import numba
import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from rlci.features import TileCoder
from rlci.features.tile_coding import encode_row, encode_rows

_MIX_1 = np.uint64(0xBF58476D1CE4E5B9)
_MIX_2 = np.uint64(0x94D049BB133111EB)
_GOLDEN = np.uint64(0x9E3779B97F4A7C15)


def _splitmix64(z: np.ndarray) -> np.ndarray:
    """SplitMix64's finaliser on uint64 arrays (0.2.0's ``_splitmix64``)."""
    z = (z ^ (z >> np.uint64(30))) * _MIX_1
    z = (z ^ (z >> np.uint64(27))) * _MIX_2
    return z ^ (z >> np.uint64(31))


def indices_v020(coder: TileCoder, obs: Any) -> np.ndarray:
    """rlci 0.2.0's ``TileCoder.indices`` (validated input), transcribed."""
    obs = np.asarray(obs, dtype=np.float64)
    obs = obs[None, :] if obs.ndim == 1 else obs
    t = coder.num_tilings
    tiles = np.asarray(coder.tiles_per_dim, dtype=np.int64)
    wrap = np.asarray(coder.wrap, dtype=bool)
    scale = np.asarray(coder.tiles_per_dim, dtype=np.float64) / (coder.high - coder.low)
    x = np.clip((obs - coder.low) * scale, 0.0, tiles)
    if wrap.any():  # 0.2.0 warned (invalid) here on an infinite clipped value, masked out
        with np.errstate(invalid="ignore"):
            x = np.where(wrap, np.mod((obs - coder.low) * scale, tiles), x)
    q = np.floor(x * t).astype(np.int64)
    dims = np.arange(coder.low.size, dtype=np.int64)
    offset_rem = (np.arange(t, dtype=np.int64)[:, None] * (2 * dims + 1)) % t
    coords = (q[:, None, :] + offset_rem) // t
    coords = np.where(wrap, coords % tiles, coords).astype(np.intp)
    grid = np.asarray(coder.grid_shape, dtype=np.int64)
    if not coder.hashed:
        strides = np.asarray([int(np.prod(grid[k + 1 :])) for k in range(grid.size)])
        base = np.arange(t, dtype=np.int64) * int(np.prod(grid))
        return (coords @ strides.astype(np.int64) + base).astype(np.intp)
    h = np.broadcast_to(np.arange(t, dtype=np.int64).astype(np.uint64), coords.shape[:-1])
    h = _splitmix64(h + _GOLDEN)
    for k in range(coords.shape[-1]):
        h = _splitmix64(h ^ (coords[..., k].astype(np.uint64) + _GOLDEN))
    return (h % np.uint64(coder.table_size)).astype(np.intp)


def _observations(rng: np.random.Generator, coder: TileCoder, n: int) -> np.ndarray:
    """Observations of every kind: inside, outside, on tile and sub-tile edges, extreme."""
    low, high = coder.low, coder.high
    width = high - low
    d = low.size
    wrap = np.asarray(coder.wrap, dtype=bool)
    tiles = np.asarray(coder.tiles_per_dim, dtype=np.float64)
    edges = rng.integers(0, coder.num_tilings * tiles + 1, (n, d)) / (coder.num_tilings * tiles)
    kinds = [
        rng.uniform(low, high, (n, d)),
        rng.uniform(low - 2 * width, high + 2 * width, (n, d)),
        low + edges * width,  # sub-tile edges (1/T of a tile) and the box's faces
        np.where(rng.random((n, d)) < 0.5, low, high),
    ]
    extreme = rng.choice([-np.inf, np.inf, -1e300, 1e300, -0.0, -1e-300, -5e-324, 1e-300], (n, d))
    large = rng.choice([-1e9, 1e9, -1e-300, -5e-324, -0.0, 0.0], (n, d))
    kinds.append(np.where(wrap, large + low, extreme))  # wrapped dimensions must be finite
    kinds.append(low - rng.choice([1e-15, 1e-12, 0.0], (n, d)) * width)
    obs = np.concatenate(kinds)
    return obs[rng.permutation(obs.shape[0])]


def case(i: int) -> tuple[TileCoder, np.ndarray]:
    """Coder ``i`` of the recorded cases and its observations (deterministic in ``i``)."""
    rng = np.random.default_rng([20261220, i])
    d = 1 + i % 4
    num_tilings = int(rng.choice([1, 2, 3, 4, 5, 8, 16]))
    if rng.random() < 0.5:
        tiles: int | list[int] = int(rng.integers(1, 11))
        grid_tiles = [tiles] * d
    else:
        grid_tiles = [int(v) for v in rng.integers(1, 11, d)]
        tiles = grid_tiles
    wrap_kind = i // 4 % 3
    wrap = [False] * d if wrap_kind == 0 else [bool(w) for w in rng.random(d) < 0.5]
    if wrap_kind == 2:
        wrap = [True] * d
    cells = num_tilings * int(
        np.prod([g if w else g + 1 for g, w in zip(grid_tiles, wrap, strict=True)])
    )
    table_size = int(
        rng.choice([cells, cells - 1 if cells > 1 else 1, 2**40, 64, 1000, 4096, 2**20 + 7])
    )
    low = np.round(rng.uniform(-10, 5, d), 3)
    high = low + np.round(rng.uniform(0.01, 10, d), 3)
    if i % 7 == 0:
        low, high = np.full(d, -np.pi), np.full(d, np.pi)
    coder = TileCoder(
        low, high, num_tilings=num_tilings, tiles_per_dim=tiles, table_size=table_size, wrap=wrap
    )
    return coder, _observations(rng, coder, 16)


N_CASES = 240


def _digest(indices: np.ndarray) -> str:
    """SHA-256 of the indices as little-endian int64, with their shape."""
    data = np.ascontiguousarray(indices, dtype="<i8")
    return hashlib.sha256(repr(indices.shape).encode() + data.tobytes()).hexdigest()


DIGESTS_V020: dict[int, str] = {
    0: "a788f34d7f597a270ff5ef77b25328af9c1948820d72936a9fa7d735af4a9b16",
    1: "490dddab02c3490c7295c91280a3c9ed7654e1740a0340871ab9c2447e7623d7",
    2: "97541de65290b39e9bbc6801333432396ef02fd46124c369d281bb5ae2f20feb",
    3: "1e79815e20534e4e58c8a7f8ff32ba9b6ce37abfb32b06aef21f587bde995c83",
    4: "6b4d33d07434e5f0233769e9b7b85aa4af61ce2cc764a87815d8f8f094c5d3f0",
    5: "df96201d2930eeec33bf2e69117c922f30f061a3322904b500b3b54e75cd046d",
    6: "101df66ebe6ef233e73c8213d3deb43188be2356669a0345ebe3f18da1bb17d8",
    7: "2d1de36a0fd8ccf6cdccaf5e79ae1fc89058d30b11ce71f260fc372e11fc59c7",
    8: "e5b0bd410d374e348b801ae3c0bda362be39532dda7f5fcead44c2e21a246d2b",
    9: "8b75dd869a8eee7f925cec151859464b9cbc04aae5e51f99530f210809436b85",
    10: "3f72e65b18fb9b0992e5829d76eff39a9fe2dec60cbb814857864f9e3f4b1c94",
    11: "e52a2b27d725df31daca7a139686e0081b07afa8ff35cc6a3995dbcfd81c9aff",
    12: "8cf29bb68e5dd9418649872d72b3a6cdf618832a4c066b43775113c7c8a5cd99",
    13: "09f92477caced2a0fbc447b1b9354c6d8fa592a30e9a2549fe2d13e777bff7de",
    14: "5f78df4d70ded6436bd4a6851f425a65d1d37a5c888e46f86ca506774c6ea8db",
    15: "55a9c41d15ac166b3f9b27bf9f06c3da9669d64ae2285d1b9c02041b5d0dc336",
    16: "cd352b5f2d3590a3317a05c9ab3547761445ec2f86fb62716f988a2bb06a67ec",
    17: "acdbb29bbf05a76f9bc68004b0830094481b096e5551fd1fb440dc8d2ec1bd11",
    18: "2820a1abe38cd2e80b3d5fc8fb0a98b40c9d6355168d22ba9559ecafbf474f16",
    19: "37e488971d7bfa3787832850eab0712d8c529bd370c22d432c3fe9607aa88ac7",
    20: "0b38a9d1ea18aad234d388fba2edd05e708cca8f177cf5b9d0f3320da4102653",
    21: "002b9709502ce8359ffe6dd178efde62dfeedf85f3d1d1b3cefd1983603cd051",
    22: "894926424516304e4dbc32818f0c89bed1620771e711ae65bb18738f1622ed9d",
    23: "0db9b19485bc02f5c5ebceb2ac780a96d9c5fc50f0ac9a3d9e129a318128a83e",
    24: "a3d305589b5edc3a5ce152d2791d12738cb00a135b669f4f0dfe27e2dc94ed76",
    25: "2c13898bcdbcf733da4eaa966219779b28b8f562fb75fa8a9dfa4f3c557f564b",
    26: "325f8fa33d11bf3e6f3175551116a61930d99a6c31b1a337b9669288da0c2401",
    27: "2997cb2288eda62b96e4f4338685f458a22eec3399b8fddec0191be60c4ae9da",
    28: "b6068accb469437c016d8061000206e394569588d23edbdce2bfa6a01da30e11",
    29: "46bfe0a297804919991a45d3f51a71d9ffb79e9f130a341be681c32c72f00c51",
    30: "0fd8ee361e3233f4feee2a59c412e590553aa2e4ed7f042977245c567397c0cb",
    31: "fa61db68a78fd2d44ff1eb9ae2d940d379c1aa2f1f317382023965a05f1c106c",
    32: "222e2c50163d2cca017d4f9f492cbd8ddd37f9fa6aaacd624eb79c0467b685fe",
    33: "ec009fa537c8279f31f6b3966a6c1925f73549e3180225621a0aee2b5ff8c336",
    34: "3019feb09106b0a1bf62ee0824ebf26a61f8e1f627cf8321086d5286498b847d",
    35: "86d950da080245f1e95d5f2ab4aebfbc069d545656dafb9597884cfdf76c2f33",
    36: "4702cd0889ae30a62f897368d0bf277adb151dbda6c95f2d9c714861574e2ec2",
    37: "7fee105c07654e62033dc6e8d97862d2218e57b6e2e5c49bf354edb5d611e047",
    38: "bf7874ec125530c9457bc2ac7219cb781e2c5e196eaf16a3de94c59c77e67075",
    39: "e86f26796b47419f33d56d1616a9419f3652d80de3961a68c7d972cb936b75ab",
    40: "6838c95b6f8ecd43f008e83389bbf1235c7df6d81c9e6fececb2277c0740a422",
    41: "09dcc84ab4f258a99d1e95989564c00a53bd290f2b724f41b4fb4b314f076d1a",
    42: "28227548b0fe76d1986bd2c8b1dc1ab154167dc693258507d4241f67bda9f6a0",
    43: "fc819844c401b122076d386f4929152d87d8df6bf150fc57fceecc155b0745cf",
    44: "7adb9c0f4d4d91700d5263e7c19745fd9a33987596872fac86db9b85a36dd488",
    45: "d889695bfff062ecd84ba569e4b8035e585a1f870b4c3ee283a6a504d8f904b5",
    46: "961781873fda65aae3a46c6f9743e43b4b3f24a9c3c61176d31763d928913043",
    47: "fb7e39bc75d0e74f13b1e22836cba58b3c766a655c6969e7621341eef7ff5046",
    48: "c24753c0b9b58dd1c32ad42e5a163e1c1dd355790ac550d6f3a7b401be5184ab",
    49: "4f0c8866742fd9cbfcd5cea7a52ead034ffe648c8bda4b53bd32ec1dc1a41739",
    50: "f91ac784522d6a972a35d8a3b21db76fc5c94966d1a29747b6a328f7e22a65f0",
    51: "ff1663718368631a0606c1907fd7d31753dde6ab952b89e17a357dd84cc37ce3",
    52: "b189a3302ced1de865fb1787142391dd55a8d90122c82bb5eb7b9e060eb54ff9",
    53: "70f5c9d86e80b549852df9b148884779e3ed264e8642f92656dbd2ba2b016c01",
    54: "72eaa107aec5f182e2bab6bcb82fe75eaa2d2b9f87c6be6d895b345327702238",
    55: "4464cfd97920b7d758f31a92fa7effd71bc08cf4966845b33091f452fcfcf881",
    56: "589b07ba7da0e7dfd39cf635131254dee9d86374761215ab46e985be06de04d6",
    57: "ba11fc305fc6877dc0ea903cfa17ba2d9a819061de192564868ba8bccd51f2cf",
    58: "82544a79e2ed662db452331d1fa1efba3f91ab78faadc6f453d1fb39d8850d41",
    59: "abf540a830069313c189d82c6f789a3afcb0f2076749afaac723beb31211d185",
    60: "618ba4b18c94ee81ff4462618f5c457e16b44c12436c25bef2c1e790ac1e1c3f",
    61: "bdeb997c29d4df9e1c767adca79bbe8e3abac7e8d1193fbd00eec983bfd74c99",
    62: "8d0fff30d19f0e9fa136f47fb85ae957d01c69793b75ab129cdffe57a1b8b2ff",
    63: "37bd1d516ccb3d3aa192a809532c8950d1b4dc828456fe778e7e96038e55d349",
    64: "54281fa20aaaf8415313ea97e61bbd1c7b7aea973c107b0925e13f964c69a9d0",
    65: "7396c520d780443babc2faa815d480eb33f174bfcc16b0567848657e27de75b9",
    66: "0ec641aaccc95de32de5aab66cf52bc63e7cf6997da1d6c25b3e7eda55151940",
    67: "df8fe669be98e4f012d69e6e0355acdfe749e17e1029cd0f84aa2edf3f8a68be",
    68: "ad21efeae16d5fee53e4b624ef3d53b76fd90c5600acb9a063e4616193af405d",
    69: "eb8fa58e40e568da49d21fe7461587b8f454924ee8b2afbd42a3f4fcb73f195e",
    70: "b4b78361f8e85867b17a4834fb2d7f0fe1ef34c5799b2aadd6310cf9cb93af2f",
    71: "80b322d3dcc8677642041fd762acca2aed36bab9f58feec00dee61fe09b4f4e7",
    72: "5a09949775105b536749090a782e09514d2af0f9d60d960c64572cb81d9452dc",
    73: "ac69acbdfb54941024177842f1a7a54991abfe962da2ff033d5f650fb2709201",
    74: "7f2f8459dc800e078e53f16390d4127af689d594aa02899d0d6d81816515034b",
    75: "f74ac51e160548534fda170dc26f9f981d07f9d893e00fab97158c90557fb1b0",
    76: "d5d616a810c6fd30e0ace00b30bb4abf259d173fe1d27c47390567771023a409",
    77: "17e7e839a96301c368cb5a4204010c3eaef30629ce92cf8b5ccfefa76d28179e",
    78: "de8bd8a44fbb942565f0e0c848a586f3fe1793374a6915caa725b6c20a07f891",
    79: "a6ea1132cd5771031095e7978fc9624bbb36164ebad4216c306d7230f2285ae3",
    80: "fad09150926c6ca648d59d72fc5212906b632d55f501f42fa3f851876129300c",
    81: "bc0bc21dabb255371a6dbf3cc43a4249e4fe56869d31ac2047a12c1a268eab0e",
    82: "34ac0bc9cfbdf933e34550fe410420eceb49d6781237b9e071e818fd64f99759",
    83: "7c3660623227a0025f0280e72ecd97841a7c64577c95d7bc4c89741d7783379e",
    84: "d7a5e5a99e9a2ba40c85dcbbbf8932849c06aade19943579238f9daa8e49e548",
    85: "a19a248542d65a8b5fac7d16c22ed4d75d6d84facc348cadaf28462bb28377a9",
    86: "b81f9b3bef858a4b323ac30293f52b3e8b79bc168a09c293312dd9071631b579",
    87: "dda78fa7f0a325de6e3c21db3c2042cbc6bb28fa725791ddab1a9df0c3727e76",
    88: "d77276eaaaebc018601dd8dbc2223d329e6dc3271e2caec344d69f473e8c003a",
    89: "17a9b9cc9b4f12572226140724ac07299164c81bda3cc23a75e74236102640f3",
    90: "7d477cb6929ed4baf877daf45b6915daeb4a9749f5e5cffe63f9831ab209d0b9",
    91: "850f682ca4534abdec81af591e1b8206afc7c64ba18a725e2e20681172fdadf9",
    92: "47440ad41bdb4d3f0018e4162ed9b67ff33e748016ad1c4b16ac14912e56cec1",
    93: "d0a8a307cf0897414407c4a8cb172c60f3575ab4325450fdf5656ff0d0e6f3eb",
    94: "53c25dc9d19cc1bfa1d7cbc22c3f6ecf452b0f87143dc4b25db37309cb8a2369",
    95: "3866279bce4eb3db46554c075a5f5c75c4b51d55c2a237671a7ea76c40edffa3",
    96: "84d1c574d2674d714af95bed853eac162a95cf418856e5415fabd1a183e6ec02",
    97: "c17d0d3212080766e2bc27b3f75b465d72a75ed537669a0011a96e67f502b1f3",
    98: "41ac379f2c96dc33144eb8aaf2129c68cb93c0a03b6496fd462c9315d4a74bdb",
    99: "c32de737134ff996e2388305be66273336f778e22d8654d419a3afc9500a3dbc",
    100: "e098bb6daee6061d934414ca455ebf0a3fa0df3803f784441e0b7c3796628a0d",
    101: "4dd44096d61422e09fe0bcf20214f5f4c432e5b90e00f62513365fa4f0ec931a",
    102: "ef751d92c4aa20b2c34eaf40163518bfae8e44f4d5b1874674f738e214be8fa1",
    103: "0a7ddada7fd6910fc4c73c585d6cda7ad2d654b2f7fe64b6480a02dadc9b6de6",
    104: "aab39e1664bc3f4bddcb2b18613b46ffb5ae77d2c888aaaeaa6f8a30f8198715",
    105: "bbb0159eccd19a9513ea72fa81149d8d51671c5a5f6cd05b23a64819cddb3e6d",
    106: "5a37ce5154547fc3e81fa57e8758041081eae5fb916b3ae6d32ad8a7e6055417",
    107: "4ad839fab96ad4b94936715a3556d59797efc25c781b7d226a8c17dd26b53f6f",
    108: "1c23d0437660170b430ebfd0a6e5bd88978e85bc03f33081aec15857720f60f2",
    109: "6346dcae2dac6fde3cabe4b2cfb1f7d7e4a549b1909d58f43fa17c88b35fb954",
    110: "398069b452c6ff9ac9833007ee3173aa8084f5b43a49d6c50bc3b3a897088970",
    111: "dfe23b6bf684fd0d04bd08be87e5fba7d0c818e07b64b940c6ae5a76639fc39f",
    112: "e6216c28a900da50f19f9495954a697233065da490ad6d0727061b4f6a956b36",
    113: "73fa82819270767fa4484b2993892bf336e97735cb1f5944f14fbb1c4fae1e97",
    114: "6f7eb1800014a88b3cc1d00e5d7080a4550d68688b86f032dbced31b6c210f0a",
    115: "110eff255f61640d6e6ce7d4e69562065f02f73fbcc4bfdde43d2261d3485167",
    116: "abf5b7f09f4be8ff49911e41a0c8ca45b95106a9234d80f6e8cc2f9b8b0382ec",
    117: "ed69ceffbd78bdd5004816185cac6044fc244904b3b0877c1655fe38767e04c7",
    118: "4946469e4604894bda5209c3c9541060c45a63b3c7810aff3f69deebc2ca3ccd",
    119: "88b0718fa6f1e77822e8990e1a66c739263b4038800425b2a9c1338ee7ad7000",
    120: "35a9113093037b818ecad808dcd3b14cefa494bb24afc221efd84ed72fc5767c",
    121: "ff381208a820180376f2e7de9bbccde56573d38e5427e41eb969577c782101a9",
    122: "fdd4323d6e6953b7efe85da3bec708dae485d4352185cc513e5f77a487369de8",
    123: "ab210542e59132312c626fda2e3aa0e8b3022e3000e2332be5dd43e93e26d87b",
    124: "76cb81ef4c65891865d1f43f2aca75a77259fe2423f77d6de7b2b3777a076a9f",
    125: "703eb8e23167be020742505a65dd36cd6a06b10d90f22dbb034ceced8c7fbbfe",
    126: "0944377cec4611eabe1997141e3147482d11b2b5f16866200c0b1ff98b16dbf5",
    127: "8d29c669793c8b802e59037394c84cbc0a0ee592a827aeb502a94d35796b20fe",
    128: "1c34058060f07606e604e033809a24252d3c4e10e10c4de43b8a57ecbb515c3a",
    129: "158fa88ad420fdffcd700b98684df50b710993f672a4ba949f8cf2168be4a35c",
    130: "5f447e08edc8bb11c6e33afe096f3f349a0275d9edb75d73506a9bcc4b40692c",
    131: "1a18ed36ff7a2314f895b0fb2023faa22b06583c17c2bda504ffa79b0130b9ff",
    132: "0cede6f724b85e38519e37b90cf3f1b962ee8943616e3e7ff0e0d17c6c7ad029",
    133: "e38056df9e08e42cb17ce16b350dfbc148114b2dccf3bf8c8800170855f404cc",
    134: "f8cefdc377d94912efd3f9de337fa7a4aa7f1dae6de500f1ea450018fade5f64",
    135: "f6582b6f92d5ae3c8fa012177cd1dc57162e7a7532dd380bd0174420fe60cd6b",
    136: "96b176dd34ee1ca98db2c0874b3febc772470bf99f63f0342d01e0c1602087bb",
    137: "3b8052b8347c605a9671670426643f122ad07e64d39d98479ed43e9cee16328e",
    138: "a1d0725b6dee6f450d2a8672fd7cdfdecf4a057a06160d7e7694a542e55ddb33",
    139: "44d5ad3cf37a64d29fd6d9fdfb7ba6f939e91227d1cb59eed0370095d8f49c6e",
    140: "2de3b6a994590036a4874f571780e2fa4f339df9a080ef4b8bda08fe46837165",
    141: "e377293ae0acf443667c05566050604b1036b6a99158d8d4df8cff21293811af",
    142: "0e271c7707df0a1df21a6cad5d1a63fd6e67c2cce185dc893077706745c25c06",
    143: "8eadac1a453121664fe24b5cd17a7272197a73c784c20e39a5e53ce1ba1475c9",
    144: "cb06f3e7a311f2b6bd94fdedebfb3f94c08c3f0b5225adee5d604ed53c8de0a4",
    145: "22fc8478d8dee34811514998498339a8e65d3fb9bc0e0b92ef5f1c092c5c54dc",
    146: "3798449bf0a686a2cda4e42de8353417d8e59ff8720239cc78154935a54cd1e4",
    147: "d0567ab8b12db76d55a6388693074ea72c041df09b20e7acd6c8605fabded81a",
    148: "407ea85e47c4974415d11acefca57b78127be7e68b34ca5fb58f537562c06c5d",
    149: "46468502e76e792f3e0e0515efa011357aba29e2ddf6d201b25f940a6c970bcc",
    150: "4e9dac53748f17dc892b6b7c52d531ddd015d5c83de725897360d4a1325190ca",
    151: "8dc1eeee42261a180a036b0cc86a7abb1c2f431028d9e0a1f2aadb98e8e1cd47",
    152: "8eadac1a453121664fe24b5cd17a7272197a73c784c20e39a5e53ce1ba1475c9",
    153: "1ede9d1ab2408f7473dceb5b9fba822de281fbceed451e28b1e30cb8bfed1eb3",
    154: "f4b0f0b4edeeb34fadd0e1b4a9a7928be53f55a24aa0817f8856ffad6b40ba57",
    155: "3019feb09106b0a1bf62ee0824ebf26a61f8e1f627cf8321086d5286498b847d",
    156: "ff4fe1a365bae8cb241310de0c1aecd6cfa80983a23b931d883687421317dc32",
    157: "4b27d7499eb6dbd5d99255313e714d66f964519eea2c2a41eb737d185eebf4bb",
    158: "bf1befdf9032f3c5d979e38fa4eb0b4eeecf0583a034547c3c51f52e982a0468",
    159: "8e62cf7d1110648c2a3f8e46ffe9467e0def6536c4027ed3e4a5283655d17b34",
    160: "6cd7269288f62fc21dd5cb717c7ef1b8f7f82437dac58f603400617097ead105",
    161: "0c20c9a271e0277d43e250b6b99aed621b4f066931298402ff655e58165034b1",
    162: "635a4654323e3e5ffb9662678051f505a7771d6686a30e92ebb0d4bdcb78d087",
    163: "700b64050dec6c4c8208c141f18f6ed957b39baf4073fa85a1d64bcae6609359",
    164: "bbc3197d9beca5718afc58b504c58b9a173dc8802a45ebe928362efa29be2306",
    165: "c09072d547bfd6c3eab1c7a459539777a8b11b8bfc8aecd931c1804a898da57b",
    166: "990db901ed0a403820fa6d5b8da694c0827d2fdd0b3f8cde243c530464cd72e1",
    167: "8478d2f77901aa1ef43df3363b28abc15065e36de430d38cd1d81c94cdd9a687",
    168: "95a9f1104fe98493ec445560df449a2fc2c929c9fb812eb8138358eb5f432b84",
    169: "45f2230bd729a79bf4136e290d7afb21d6cc0e4bf3f5abbbccd2bce4854781b0",
    170: "aeead389470e74870a788de5bd8e5bf65e69b2d316f8792497fad937e10fe266",
    171: "bf6eadccc5cad5891de1dc80b20c1678a0f0c1bc0e98b545d9043a475b4a21aa",
    172: "8ec499fc8e174f807ab8b7797f566bdec585c1ccb3a28cf935a872f14622fa82",
    173: "f952d4ef2ad0f2b16fc8389d6438c45e41c51c082429aff9322710ff03cb9ee8",
    174: "f98ea4cadb7f100ae830255a0970392d658876448590d759a9fbd9f1cbd79a3a",
    175: "e3a700b43b7b1f97dab9c0c4661e4f06505e1fe1ee6969a54ad9f8aad244f7d4",
    176: "5096d380fbee3472f48edff11e52a5070284014f5ada7ba36b1f8e27feab9246",
    177: "63e5db559961c0f4aee4c83768cc3100c03063a27a124d5618c1f2f848a388a3",
    178: "600b87971390ad81c01b5fc34d7c13bf50171cae695c38a0f88d8a40de533822",
    179: "49f41099e0a6619f4c75c84a6a48423983eed8c9d57616eecb07b624be4535cc",
    180: "9bd9569dcd20fc9f4c666ed2d4148482699afa4f02f549a29e29b10928c87de8",
    181: "6c7dff19a6dd420da82415c7a6fee4fbcca68265553948f6f1443b80d38f4f30",
    182: "33bae4685ae572c12a886b60b1e9e6765d6893ba3992f5c5c0897281f81b6ce2",
    183: "b6473865c5759efed65c0f46fd8273c838770d64bdbe5a0e2c7c735fbe4b79d9",
    184: "a3a1af4ab39c7171c3f6070ea83aee95473e700d53fdc5e6932527795d910529",
    185: "f1d0398cbb77a8465f72b6fd61c5014ceddf4f3053d4f523557be9365d0978f6",
    186: "dd44f1ee69d180491c3048e6e77f93b416efe181a10cf06c76885cc19dd1b91f",
    187: "b32f8b3df10a92efa0beb4141d784011ba1750a716a0543c52f6393cbb8a3089",
    188: "7256d7ab5d7946c5bb5bb474f00585a9ed31883e1dc0dd6511f1ac0890054a5b",
    189: "c566b5c7b959bea6a2d98898b74c0fd949899cf99e0149d78d6b998b1ce8d8a2",
    190: "525c7d508f1f0909b9a083cd7c10579e2ddd6bb207ad58bc598b0fd5ae1abec1",
    191: "c535acc89188d153e304939c97ca79ff3dfb2105afd08ebe5670dde22c00c639",
    192: "4b458e27f12a8d4905f8c3856a27fec3363397cdd8f0eae8bc2a289e7466d5af",
    193: "7247ff681c98a80cb01d3995c8ff1ca6c49202c099ff15cc23eeeb8063b6f62d",
    194: "7b6f6047594c4eb6826fb0af2ddacb5e0ced70d00588a12ff3e48bccf68ca6d8",
    195: "de4876a8c757ea0d78d4b5cb4557c1d4f0e0e041137e81bc3d16b316fcd973e0",
    196: "c315c2f9cf1a81ee31536754f7368b5c4113d828c040268d66911e7155887a72",
    197: "43e483701a43ea56e91573a163b4b016ce4d5763dacd580fe596a43d5d532fd3",
    198: "68b3f937136e3dd77e74e0d7b89783c9323e572f012e602b92e131523f136cf7",
    199: "72db1acfebdc268305cc604ba2ed99a7a16cbbab48e4663fde72b282052fcf45",
    200: "7895cc59de8e3b6d71f409f3a4dc7fa356956dcf98eafe69f3ed4e4677e7dee7",
    201: "5765dd682f47aa993722b9aa053c5a2056a495468247d7ac45a793f744fce830",
    202: "2117329d28aefc33ba510f2cdca43e0a38fb97f63b273a38edabe417972c216d",
    203: "80913106059dbebbc56d884fed9a45a38b4380fe22149dfc3eb7a489f82c01fb",
    204: "1c2ce8b0d8eca9b307d9591dc97b166da5f61b99132516f1747b8a5f5a917c30",
    205: "b8e18e78feb2807ff68e00dd521d9817fb2578ce3b5278d84d6aaed77f6e750d",
    206: "9bc636fa581089db4b61cff2cf5fd4b2a7da2a1a74bcc2c759d09659a64b6fdc",
    207: "b1265476633587f42bb4ebeb28da219e9d9893be020ee3e5905c4610287d0d62",
    208: "22b666e4a9a4cf2321bc29f8243b945e88ea8941003b121e933978ad50ac415f",
    209: "06e7bdad1cf265734aa74c8abb81bd5532d77c3a03ed04598e4e8c3fdb23bdbc",
    210: "fcba3ccad60aa773ce98468e79d120e71966891229ea31b4715a9b5a0e201071",
    211: "b1fd07b901dd9c57f0409ff20d696fba8cbe99a8e3fda0a3f0edf60e7ae4d8c1",
    212: "ddcc0199b1676a2b5a0bd47c911ec45d94d11a918b173095fef838fb1a60d2e7",
    213: "62734f7af3b3bb7c751d83a7ec2d1f0af65a811cff6e6109e83bccf6b44c3902",
    214: "78d2788e9beaf86ce46ddedcbd53e34c30426b999e2aaa16274581ef647a1e85",
    215: "1e0421285ea19b115bfa284ba0bb4c2553f47f1a710594c4572d3906de012cb1",
    216: "2928078d34f17602a358b4c8634b2d43d5b60087ada3243cd8daed68816206c7",
    217: "bdd3349ede28f9e3dfb16207542996dc785c72a3d0ef01dfc19c6f3fface8e82",
    218: "bd478be759626f5571ff2456d96552eec8470f6a89b441912cec5ac9e781b084",
    219: "cb46a645ee3f7ef4b6f84ee8ffaae5e0cdc9b0bd3e85e7eea95e6d7803062ac9",
    220: "71320c5aaa53c859985f7288ff7ad47cf6d231b7d209778e1310c6744ebd3884",
    221: "98a5de7d7a0d2a87107141596fc2124c8530e4b90dc473e98afe8c176937a181",
    222: "8eb97716dde72a723b094f1aca45cf7ff5e109a7eb09a60cf36bc416b9e93688",
    223: "ac388e273b5ecd58b31b49b1934eac9719437018c83999ac6b89fe785068f15c",
    224: "4c0af1b5b84f05122e2e45b92466dc970b63be59e1d1f8b60d63c3f863ff49c5",
    225: "f10d5735faf79f59ecabc991b22a090db2764d151d664ce47e59160a86336326",
    226: "ab63d495b73e19535af6d77d0e9ca1b8047f548ab7324b607dfe08c8d8bed096",
    227: "fb4f400136ba8975438d8288fa967b0eb8b7a704658c6bca02e3bbc4b7b0f628",
    228: "747d80b9a991cfb52f9ce27d44120f4127b04eacc6e39143a14f12c6725505e9",
    229: "b87e43e6abbbe7966a2bda9ed6aaf23c8e2e5d2122b725cab2d0f78b6c39424d",
    230: "b7faa1f1b3304efbb0b742074aded2717cfb025c8f894808cb416bf75cb32b8e",
    231: "3546118fea8939a1973b5cd170ca8a502bc4a574f2f74b58c244b52dc29bffdc",
    232: "14e2732d17eac29b20aabfebca19f43b03d351d59df9c2638767b8c141893874",
    233: "d241e04fa075f65bca9016385ba3fdc46f5bfc9767e98af1f7662313b4973ebc",
    234: "80b0702f650952a7e4c29d3976e8eb4883b4eb634446244dd9b5eacf665b8c5e",
    235: "720199137234ce43f6d92564f51b46f67097c5abcfca9712fdeff3c2f0f113ff",
    236: "d430a5485641daa4ad26c604d3ca7569beca7aeccfe34c67dda5cd739674e423",
    237: "bbd0ddf0c6dce2fa656f8bbf3caf37872e915af2ca1ddd834907a19dd8fa65c6",
    238: "6cd7269288f62fc21dd5cb717c7ef1b8f7f82437dac58f603400617097ead105",
    239: "6cd7269288f62fc21dd5cb717c7ef1b8f7f82437dac58f603400617097ead105",
}


def test_the_cases_cover_every_mode() -> None:
    coders = [case(i)[0] for i in range(N_CASES)]
    assert {c.hashed for c in coders} == {True, False}
    assert {c.low.size for c in coders} == {1, 2, 3, 4}
    assert {(any(c.wrap), all(c.wrap)) for c in coders} == {
        (False, False),
        (True, False),
        (True, True),
    }
    assert {c.hashed for c in coders if c.low.size == 4 and any(c.wrap)} == {True, False}


@pytest.mark.parametrize("i", range(N_CASES))
def test_encode_is_v020_bit_for_bit(i: int) -> None:
    coder, obs = case(i)
    ours = coder.encode(obs)
    assert ours.dtype == np.intp and ours.shape == (obs.shape[0], coder.num_tilings)
    assert _digest(ours) == DIGESTS_V020[i], coder
    np.testing.assert_array_equal(ours, indices_v020(coder, obs))
    assert ours.min() >= 0 and ours.max() < coder.num_features


@settings(max_examples=200, deadline=None)
@given(
    n_dims=st.integers(1, 4),
    num_tilings=st.integers(1, 17),
    tiles=st.lists(st.integers(1, 12), min_size=4, max_size=4),
    wrap=st.lists(st.booleans(), min_size=4, max_size=4),
    table_size=st.sampled_from([1, 7, 256, 4096, 2**31, 2**62]),
    seed=st.integers(0, 2**32 - 1),
)
def test_encode_matches_the_v020_transcription(
    n_dims: int, num_tilings: int, tiles: list[int], wrap: list[bool], table_size: int, seed: int
) -> None:
    rng = np.random.default_rng(seed)
    low = rng.uniform(-1e3, 1e3, n_dims)
    high = low + 10.0 ** rng.uniform(-3, 3, n_dims)
    coder = TileCoder(
        low,
        high,
        num_tilings=num_tilings,
        tiles_per_dim=tiles[:n_dims],
        table_size=table_size,
        wrap=wrap[:n_dims],
    )
    obs = _observations(rng, coder, 8)
    np.testing.assert_array_equal(coder.encode(obs), indices_v020(coder, obs))


@numba.njit(cache=True)
def _encode_in_njit(args: Any, obs: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """encode_rows and encode_row called from njit code, the way a compiled agent calls them."""
    by_rows = np.full((obs.shape[0], args[4].shape[0]), -1, dtype=np.int64)
    encode_rows(*args, obs, by_rows)
    one_by_one = np.full_like(by_rows, -1)
    for r in range(obs.shape[0]):
        encode_row(*args, obs[r], one_by_one[r])
    return by_rows, one_by_one


@pytest.mark.parametrize("i", [0, 5, 42, 97, 131, 203, 239])
def test_encode_rows_and_row_from_njit_and_python(i: int) -> None:
    coder, obs = case(i)
    expected = coder.encode(obs)
    for ours in _encode_in_njit(coder.kernel_args(), obs):
        np.testing.assert_array_equal(ours, expected)
    out = np.empty(coder.num_tilings, dtype=np.int64)
    encode_row(*coder.kernel_args(), obs[3], out)
    np.testing.assert_array_equal(out, expected[3])


def test_kernel_args_are_the_documented_constants() -> None:
    coder = TileCoder([0.0, -1.0], [2.0, 1.0], num_tilings=4, tiles_per_dim=[2, 5], wrap=[0, 1])
    low, scale, tiles, wrap, offset_rem, strides, base, hashed, modulus = coder.kernel_args()
    np.testing.assert_array_equal(low, [0.0, -1.0])
    np.testing.assert_array_equal(scale, [1.0, 2.5])
    np.testing.assert_array_equal(tiles, [2, 5])
    np.testing.assert_array_equal(wrap, [False, True])
    np.testing.assert_array_equal(offset_rem, [[0, 0], [1, 3], [2, 2], [3, 1]])
    assert coder.grid_shape == (3, 5)
    np.testing.assert_array_equal(strides, [5, 1])
    np.testing.assert_array_equal(base, [0, 15, 30, 45])
    assert hashed is False and modulus == np.uint64(60) == coder.num_features
    assert [a.dtype for a in (low, scale, tiles, wrap, offset_rem, strides, base)] == [
        np.float64, np.float64, np.int64, np.bool_, np.int64, np.int64, np.int64
    ]  # fmt: skip


def test_encode_keeps_its_dtype_and_shape_contract() -> None:
    coder = TileCoder([0.0, 0.0], [1.0, 1.0], num_tilings=4, tiles_per_dim=3)
    one = coder.encode([0.2, 0.7])
    assert one.dtype == np.intp and one.shape == (1, 4)
    wide = np.random.default_rng(1).uniform(0, 1, (5, 6))
    strided = coder.encode(wide[:, ::3])  # not C-contiguous
    np.testing.assert_array_equal(strided, indices_v020(coder, wide[:, ::3]))
    assert coder.encode(np.zeros((0, 2))).shape == (0, 4)
    assert coder.encode([[0, 1]]).dtype == np.intp  # integer observations
    coords = coder.coordinates(wide[:, :2])
    assert coords.dtype == np.intp and coords.shape == (5, 4, 2)


@pytest.mark.skipif(
    platform.machine().lower() not in ("x86_64", "amd64"), reason="0.2.0 relied on x86's cast"
)
@pytest.mark.parametrize("num_tilings", [3, 4, 5])
def test_overflowing_wrapped_values_keep_v020s_x86_indices(num_tilings: int) -> None:
    coder = TileCoder(
        [0.0, 0.0], [1e-3, 1.0], num_tilings=num_tilings, tiles_per_dim=6, wrap=[True, False]
    )
    obs = np.array([[1e307, 0.5], [-1e307, 0.5], [1e300, 0.0]])  # 1e307 * 6000 = inf
    with np.errstate(invalid="ignore", over="ignore"):
        expected = indices_v020(coder, obs)
    np.testing.assert_array_equal(coder.encode(obs), expected)


if __name__ == "__main__":  # record the digests (run once, with 0.2.0's encoder)
    for i in range(N_CASES):
        coder, obs = case(i)
        with np.errstate(invalid="ignore"):
            sys.stdout.write(f"    {i}: {_digest(coder.encode(obs))!r},\n")
