"""scipy's conventions on the interval functions: confidence_level beside alpha, axis=,
and the warning for constant windows."""

from __future__ import annotations

import subprocess
import sys
import warnings
from decimal import Decimal

import numpy as np
import pytest

from rlci._validation import check_level
from rlci.stats import bootstrap_interval, fixed_b_interval, hac_interval, normal_interval
from rlci.stats._interval import bootstrap_interval_unbounded

INTERVALS = {
    "basic": lambda x, **kw: bootstrap_interval(x, rng=3, **kw),
    "studentized": lambda x, **kw: bootstrap_interval(x, method="studentized", rng=3, **kw),
    "ideal": lambda x, **kw: bootstrap_interval(x, n_resamples=None, **kw),
    "auto": lambda x, **kw: bootstrap_interval(x, block_length="auto", rng=3, **kw),
    "normal": normal_interval,
    "hac": hac_interval,
    "fixed_b": fixed_b_interval,
    "fixed_b_sieve": lambda x, **kw: fixed_b_interval(x, calibration="sieve", **kw),
}


def _series(shape: tuple[int, ...], seed: int = 0) -> np.ndarray:
    """AR(1) series with phi = 0.6, time on the last axis."""
    e = np.random.default_rng(seed).standard_normal((*shape[:-1], shape[-1] + 50))
    x = np.zeros_like(e)
    for t in range(1, e.shape[-1]):
        x[..., t] = 0.6 * x[..., t - 1] + e[..., t]
    return x[..., 50:]


def _same(a, b) -> bool:
    return all(np.array_equal(getattr(a, f), getattr(b, f)) for f in ("low", "high", "center"))


@pytest.mark.parametrize("level", [0.5, 0.8, 0.9, 0.95, 0.99, 0.999, 1 - 1e-9])
def test_confidence_level_is_the_decimal_complement(level):
    assert check_level(None, level) == float(1 - Decimal(repr(level)))
    assert check_level(None, 0.95) == 0.05 and check_level(None, 0.9) == 0.1
    assert check_level(None, None) == 0.05 and check_level(0.2, None) == 0.2


@pytest.mark.parametrize("name", INTERVALS)
def test_confidence_level_gives_the_alpha_interval(name):
    x = _series((4, 120))
    f = INTERVALS[name]
    assert _same(f(x, confidence_level=0.9), f(x, alpha=0.1))
    assert _same(f(x, confidence_level=0.95), f(x))
    assert not np.array_equal(f(x, confidence_level=0.9).high, f(x).high)


@pytest.mark.parametrize("name", INTERVALS)
def test_time_axis_first_equals_its_transpose_bitwise(name):
    f = INTERVALS[name]
    x = _series((3, 150), seed=1)
    by_rows = f(x)
    assert _same(f(x.T, axis=0), by_rows) and _same(f(x.T, axis=-2), by_rows)
    assert _same(f(x, axis=1), by_rows)
    cube = _series((2, 4, 90), seed=2)
    middle = f(np.moveaxis(cube, -1, 1), axis=1)
    assert middle.high.shape == (2, 4) and _same(middle, f(cube))
    single = f(cube[0, 0][:, None], axis=0)
    assert single.high.shape == (1,) and np.array_equal(single.high, f(cube[0, 0][None]).high)


@pytest.mark.parametrize("name", INTERVALS)
@pytest.mark.parametrize(
    ("kwargs", "error", "match"),
    [
        (
            {"alpha": 0.9},
            ValueError,
            r"got 0.9: did you mean confidence_level=0.9\? \(alpha=0.9 is a 10% interval\)",
        ),
        ({"alpha": 0.6}, ValueError, r"alpha is 1 - confidence level \(two-sided\), in \(0, 0.5\]"),
        ({"alpha": 0.05, "confidence_level": 0.95}, ValueError, r"not both; got alpha=0.05"),
        ({"confidence_level": 95}, ValueError, r"in \[0.5, 1\) \(a fraction: 0.95.*got 95"),
        (
            {"confidence_level": 0.3},
            ValueError,
            r"in \[0.5, 1\); got 0.3: did you mean alpha=0.3\?",
        ),
        ({"confidence_level": 1.0}, ValueError, r"confidence_level must be in \[0.5, 1\); got 1.0"),
        ({"confidence_level": np.nan}, ValueError, r"confidence_level must be .*; got nan"),
        ({"confidence_level": "0.9"}, TypeError, r"confidence_level must be a real number"),
        ({"axis": 2}, ValueError, r"axis must be in \[-2, 2\) for samples with 2 dim.*got 2"),
        ({"axis": -3}, ValueError, r"axis must be in \[-2, 2\).*got -3"),
        ({"axis": 0.0}, TypeError, r"axis must be an integer; got float 0.0"),
        ({"axis": 0}, ValueError, r"at least 2 samples"),  # time would be of length 1
    ],
)
def test_levels_and_axes_are_validated(name, kwargs, error, match):
    with pytest.raises(error, match=match):
        INTERVALS[name](_series((1, 60)), **kwargs)


@pytest.mark.parametrize("name", INTERVALS)
def test_constant_windows_warn_once_naming_how_many(name):
    x = _series((5, 80), seed=4)
    x[1], x[3] = 2.5, -1.0
    f = INTERVALS[name]
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        try:
            interval = f(x)
        except ValueError as err:  # studentized: no spread to studentize by, refused
            assert name == "studentized" and "no finite bound" in str(err)
            return
    texts = [str(w.message) for w in caught if w.category is RuntimeWarning]
    assert len(texts) == 1 and caught[0].filename == __file__
    assert "2 of 5 window(s) are constant" in texts[0] and "batch index (1,)" in texts[0]
    np.testing.assert_array_equal(interval.width[[1, 3]], 0.0)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        f(_series((5, 80), seed=4))  # no constant window: no warning
        f(np.moveaxis(x, -1, 0)[:, [0, 2, 4]], axis=0)


def test_one_constant_window_and_the_online_route_are_quiet_where_they_should_be():
    with pytest.warns(
        RuntimeWarning, match=r"1 of 1 window\(s\) are constant \(all values equal\)"
    ):
        normal_interval(np.full(30, 4.0))
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        ci = bootstrap_interval_unbounded(np.full((2, 30), 4.0), rng=0)
    np.testing.assert_array_equal(ci.width, 0.0)


def test_the_default_fixed_b_interval_imports_no_scipy():
    # The default level's critical values are stored: the first call needs no solve.
    code = (
        "import sys, numpy as np\n"
        "from rlci.stats import fixed_b_interval\n"
        "fixed_b_interval(np.random.default_rng(0).standard_normal((3, 100)))\n"
        "fixed_b_interval(np.random.default_rng(0).standard_normal((3, 100)).T, axis=0)\n"
        "print(sorted(m for m in ('scipy.optimize', 'scipy.stats') if m in sys.modules))\n"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.strip() == "[]"
