"""The scalar lambda-tuning kernels and their batched forms against 0.2.0's numpy, bit for bit."""

from __future__ import annotations

import itertools

import numba
import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from rlci.agents.lambda_tuning import (
    normalized_lambda,
    normalized_lambda_scalar,
    smooth,
    smooth_scalar,
    tuned_lambda,
    tuned_lambda_scalar,
)

# ---------------------------------------------------------------------------------------------
# Oracle: rlci 0.2.0's numpy functions, verbatim.


def smooth_v020(previous: np.ndarray, new: np.ndarray, beta: float) -> np.ndarray:
    with np.errstate(invalid="ignore", over="ignore"):
        blended = (1.0 - beta) * previous + beta * new
    return np.where(~np.isfinite(new), previous, np.where(np.isfinite(previous), blended, new))


def tuned_lambda_v020(
    ucb_bar: np.ndarray, center_bar: np.ndarray, ucb: np.ndarray, center: np.ndarray, beta: float
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    finite = np.isfinite(ucb) & np.isfinite(center)
    ucb_next = np.where(finite, smooth_v020(ucb_bar, ucb, beta), ucb_bar)
    center_next = np.where(finite, smooth_v020(center_bar, center, beta), center_bar)
    lam = np.where(finite, normalized_lambda_v020(ucb_next, center_next), 1.0)
    return ucb_next, center_next, lam


def normalized_lambda_v020(ucb: np.ndarray, center: np.ndarray) -> np.ndarray:
    ucb = np.asarray(ucb, dtype=np.float64)
    center = np.asarray(center, dtype=np.float64)
    finite = np.isfinite(ucb) & np.isfinite(center)
    safe_u = np.where(finite, ucb, 0.0)
    safe_c = np.where(finite, center, 0.0)
    with np.errstate(over="ignore", invalid="ignore"):
        half = np.maximum(safe_u - safe_c, 0.0)
        denominator = half + np.abs(safe_c)
        ratio = np.divide(half, denominator, out=np.zeros_like(half), where=denominator > 0)
    ratio = np.where(np.isfinite(half), ratio, 1.0)
    uncertain = ~np.isfinite(center) | np.isnan(ucb) | (ucb == np.inf)
    result = np.where(uncertain, 1.0, np.where(finite, ratio, 0.0))
    return np.clip(np.nan_to_num(result, nan=1.0), 0.0, 1.0)


# ---------------------------------------------------------------------------------------------

_PAYLOAD_NAN = np.array([0x7FF8000000000123], dtype=np.uint64).view(np.float64)[0]
SPECIAL = np.array(
    [
        *(np.nan, _PAYLOAD_NAN, np.inf, -np.inf, 0.0, -0.0, 5e-324, -5e-324, 1e-300, -1e-300),
        *(0.5, 1.0, -1.0, 3.0, -7.25, 1e154, -1e154, 1e300, -1e300, 1.7976931348623157e308),
        *(-1.7976931348623157e308, 8.98846567431158e307),
    ]
)
"""NaN (two payloads), the infinities, signed zeros, subnormals, ordinary and huge values (their
differences overflow)."""
BETAS = [0.1, 0.5, 1.0, 1e-3, 0.999, 1e-300, 1]


def assert_bits_equal(ours: np.ndarray, expected: np.ndarray) -> None:
    """Equal as float64 bit patterns (signed zeros and NaN payloads included)."""
    ours, expected = np.asarray(ours), np.asarray(expected)
    assert ours.dtype == np.float64 and ours.shape == expected.shape
    np.testing.assert_array_equal(ours.view(np.uint64), expected.astype(np.float64).view(np.uint64))


def _grid(n: int) -> list[np.ndarray]:
    """Every n-tuple of :data:`SPECIAL`, as n flat arrays."""
    return [np.ascontiguousarray(c) for c in np.array(list(itertools.product(SPECIAL, repeat=n))).T]


@pytest.mark.parametrize("beta", BETAS)
def test_smooth_on_every_pair_of_special_values(beta: float) -> None:
    previous, new = _grid(2)
    assert_bits_equal(smooth(previous, new, beta), smooth_v020(previous, new, beta))
    scalar = [smooth_scalar(p, q, beta) for p, q in zip(previous, new, strict=True)]
    assert_bits_equal(np.array(scalar), smooth_v020(previous, new, beta))


def test_normalized_lambda_on_every_pair_of_special_values() -> None:
    ucb, center = _grid(2)
    expected = normalized_lambda_v020(ucb, center)
    assert_bits_equal(normalized_lambda(ucb, center), expected)
    scalar = [normalized_lambda_scalar(u, c) for u, c in zip(ucb, center, strict=True)]
    assert_bits_equal(np.array(scalar), expected)


@pytest.mark.parametrize("beta", BETAS)
def test_tuned_lambda_on_every_quadruple_of_special_values(beta: float) -> None:
    args = _grid(4)
    for ours, expected in zip(
        tuned_lambda(*args, beta), tuned_lambda_v020(*args, beta), strict=True
    ):
        assert_bits_equal(ours, expected)


@numba.njit(cache=True)
def _tuned_in_njit(
    ucb_bar: np.ndarray, center_bar: np.ndarray, ucb: np.ndarray, center: np.ndarray, beta: float
) -> np.ndarray:
    """tuned_lambda_scalar called from njit code, as a compiled agent calls it."""
    out = np.empty((3, ucb.size))
    for i in range(ucb.size):
        out[0, i], out[1, i], out[2, i] = tuned_lambda_scalar(
            ucb_bar[i], center_bar[i], ucb[i], center[i], beta
        )
    return out


def test_the_scalar_kernels_from_njit_and_python() -> None:
    args = _grid(4)
    expected = tuned_lambda_v020(*args, 0.1)
    ours = _tuned_in_njit(*args, 0.1)
    for k in range(3):
        assert_bits_equal(ours[k], expected[k])
    picks = np.random.default_rng(0).choice(args[0].size, 500, replace=False)
    for i in picks:
        one = tuned_lambda_scalar(*(float(a[i]) for a in args), 0.1)
        assert isinstance(one, tuple) and all(isinstance(v, float) for v in one)
        assert_bits_equal(np.array(one), np.array([e[i] for e in expected]))


reals = st.floats(allow_nan=True, allow_infinity=True, allow_subnormal=True, width=64)


@settings(max_examples=300, deadline=None)
@given(
    values=st.lists(st.tuples(reals, reals, reals, reals), min_size=1, max_size=40),
    beta=st.floats(1e-6, 1.0),
)
def test_random_batches_match_v020(values: list[tuple[float, ...]], beta: float) -> None:
    ucb_bar, center_bar, ucb, center = (np.array(c) for c in zip(*values, strict=True))
    for ours, expected in zip(
        tuned_lambda(ucb_bar, center_bar, ucb, center, beta),
        tuned_lambda_v020(ucb_bar, center_bar, ucb, center, beta),
        strict=True,
    ):
        assert_bits_equal(ours, expected)
    assert_bits_equal(smooth(ucb_bar, ucb, beta), smooth_v020(ucb_bar, ucb, beta))
    assert_bits_equal(normalized_lambda(ucb, center), normalized_lambda_v020(ucb, center))


def test_batched_forms_broadcast_like_v020() -> None:
    ucb = np.array([[1.0, np.inf, 3.0], [0.0, -1.0, 2.0]])
    center = np.array([1.0, 0.0, -2.0])
    assert_bits_equal(normalized_lambda(ucb, center), normalized_lambda_v020(ucb, center))
    assert_bits_equal(normalized_lambda([3.0], 1.0), normalized_lambda_v020([3.0], 1.0))
    assert_bits_equal(normalized_lambda(3.0, 1.0), normalized_lambda_v020(3.0, 1.0))
    assert_bits_equal(smooth(ucb, center, 0.25), smooth_v020(ucb, center, 0.25))
    strided = np.linspace(-3, 3, 12)[::3]  # not contiguous
    for ours, expected in zip(
        tuned_lambda(strided, np.nan, strided[::-1], 1.0, 0.1),
        tuned_lambda_v020(strided, np.full(4, np.nan), strided[::-1], np.ones(4), 0.1),
        strict=True,
    ):
        assert_bits_equal(ours, expected)
