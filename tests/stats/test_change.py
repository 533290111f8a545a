"""Tests of rlci.stats._change: the level-shift (one-step forecast) test of a window's end."""

from __future__ import annotations

import numpy as np
import pytest
from scipy import signal
from scipy import stats as sps

from rlci.stats import LevelShift, level_shift_test
from rlci.stats._change import forecast_statistic


def _ar1(rng: np.random.Generator, shape: tuple[int, int], phi: float) -> np.ndarray:
    """Stationary Gaussian AR(1) windows with unit variance (burn-in of 300 steps)."""
    e = rng.standard_normal((shape[0], shape[1] + 300)) * np.sqrt(1.0 - phi**2)
    return signal.lfilter([1.0], [1.0, -phi], e, axis=-1)[:, 300:]


def _oracle(x: np.ndarray, m: int) -> float:
    """t by an independent route: lstsq fit, forecast errors, the (X'X)^-1 variance."""
    k = x.size - m
    design = np.column_stack([np.ones(k - 1), x[: k - 1]])
    coef, rss, *_ = np.linalg.lstsq(design, x[1:k], rcond=None)
    s2 = float(rss[0]) / (k - 3)
    b = np.clip(coef[1] + (1 + 3 * coef[1]) / (k - 1), -1, 1)
    a = x[1:k].mean() - b * x[: k - 1].mean()
    errors = x[k:] - (a + b * x[k - 1 : -1])
    u = np.array([m, x[k - 1 : -1].sum()])  # the sum of the recent regressor rows
    variance = s2 * (m + u @ np.linalg.inv(design.T @ design) @ u)
    return float(errors.sum() / np.sqrt(variance))


# --------------------------------------------------------------------------- validation


@pytest.mark.parametrize(
    ("kwargs", "error", "match"),
    [
        ({"samples": np.zeros(9)}, ValueError, r"at least 10 samples .* shape \(9,\)"),
        ({"samples": np.zeros(8), "recent": 4}, ValueError, r"at least 9"),
        ({"samples": [1.0] * 20 + [np.nan]}, ValueError, r"samples must be finite; got nan"),
        ({"samples": ["a"] * 20}, TypeError, r"samples must be an array of real numbers"),
        ({"samples": np.zeros(20), "recent": 0}, ValueError, r"recent must be an integer in"),
        ({"samples": np.zeros(20), "recent": 2.0}, TypeError, r"recent must be an integer"),
        (
            {"samples": np.zeros(20), "alpha": 0.5},
            ValueError,
            r"alpha must be in \(0\.0, 0\.5\); got 0\.5",
        ),
        ({"samples": np.zeros(20), "alpha": "x"}, TypeError, r"alpha must be a real number"),
        (
            {"samples": np.zeros(20), "alternative": "down"},
            ValueError,
            r"alternative must be one of \('less', 'greater', 'two-sided'\); got 'down'",
        ),
    ],
)
def test_validation(kwargs: dict, error: type, match: str) -> None:
    samples = kwargs.pop("samples")
    with pytest.raises(error, match=match):
        level_shift_test(samples, **kwargs)


# --------------------------------------------------------------------------- the statistic


def test_statistic_matches_a_least_squares_oracle() -> None:
    rng = np.random.default_rng(3)
    for phi, n, m in ((0.0, 30, 3), (0.8, 100, 5), (0.95, 60, 20)):
        x = _ar1(rng, (4, n), phi) + 7.0
        got = forecast_statistic(x, m)
        np.testing.assert_allclose(got, [_oracle(row, m) for row in x], rtol=1e-9)


def test_batch_shape_is_kept_and_rows_are_independent() -> None:
    x = _ar1(np.random.default_rng(4), (6, 50), 0.5).reshape(2, 3, 50)
    result = level_shift_test(x, recent=5, alpha=0.01)
    assert isinstance(result, LevelShift)
    assert result.statistic.shape == result.alarm.shape == (2, 3)
    assert result.df == 50 - 5 - 3
    np.testing.assert_array_equal(
        result.statistic[1, 2], level_shift_test(x[1, 2], recent=5, alpha=0.01).statistic
    )


def test_critical_values_are_student_t_quantiles() -> None:
    x = np.random.default_rng(5).standard_normal(40)
    df = 40 - 5 - 3
    for alternative, q in (("less", 0.01), ("greater", 0.99), ("two-sided", 0.995)):
        got = level_shift_test(x, alpha=0.01, alternative=alternative).critical
        assert got == pytest.approx(sps.t.ppf(q, df), rel=1e-10)


def test_directions() -> None:
    x = np.random.default_rng(6).standard_normal((2, 100))
    x[0, -5:] -= 6.0
    x[1, -5:] += 6.0
    assert level_shift_test(x, alternative="less").alarm.tolist() == [True, False]
    assert level_shift_test(x, alternative="greater").alarm.tolist() == [False, True]
    assert level_shift_test(x, alternative="two-sided").alarm.tolist() == [True, True]


def test_constant_reference() -> None:
    x = np.full((3, 30), 2.0)
    x[1, -1] = 1.5  # the only departure: infinitely significant
    x[2, -1] = 2.5
    result = level_shift_test(x)
    assert result.statistic.tolist() == [0.0, -np.inf, np.inf]
    assert result.alarm.tolist() == [False, True, False]


def test_a_continuing_trend_is_forecast_not_flagged() -> None:
    # A learning agent's weight falls steadily: the reference shows the trend, so the
    # recent values (which continue it) are no change.
    rng = np.random.default_rng(7)
    t = np.arange(100)
    x = -0.05 * t + 0.2 * rng.standard_normal((200, 100))
    assert level_shift_test(x, alpha=0.001).alarm.mean() < 0.02


# --------------------------------------------------------------------------- detection


def test_a_hand_made_fall_is_flagged_at_once() -> None:
    # A weight that settled on 5.0 with a small wobble, then falls to 3.0 (a goal that
    # stopped paying): the first recent value below the old level raises the alarm.
    wobble = 0.1 * np.sin(np.arange(100) * 1.3)
    x = 5.0 + wobble
    delays = []
    for at in range(95, 100):
        y = x.copy()
        y[at:] -= 2.0
        delays.append(level_shift_test(y).alarm.item())
    assert delays == [True] * 5


@pytest.mark.parametrize(("fall", "delay"), [(5.0, 5), (6.0, 3)])
def test_a_fall_is_flagged_within_the_stated_delay(fall: float, delay: int) -> None:
    # The stated delay, for a Gaussian AR(1) with phi = 0.8 (a weight history's lag-1
    # autocorrelation) and unit variance, tested once per new sample as an agent does:
    # a fall of 5 standard deviations is flagged within 5 samples, one of 6 within 3,
    # each in at least 99% of windows.
    rng = np.random.default_rng(8)
    x = _ar1(rng, (2000, 100 + delay), 0.8)
    x[:, 100:] -= fall
    flagged = np.zeros(2000, dtype=bool)
    for j in range(1, delay + 1):  # the window of w = 100 ending j samples after the fall
        flagged |= level_shift_test(x[:, j : 100 + j]).alarm
    assert flagged.mean() >= 0.99
    # Before the fall, the same windows raise (almost) no alarm.
    assert level_shift_test(x[:, :100]).alarm.mean() < 0.01


# --------------------------------------------------------------------------- false alarms


@pytest.mark.slow
@pytest.mark.parametrize("alpha", [0.01, 0.001])
@pytest.mark.parametrize("phi", [0.0, 0.8])
def test_false_alarm_rate_on_a_stationary_ar1_is_alpha(phi: float, alpha: float) -> None:
    rng = np.random.default_rng(int(1000 * phi + 1 / alpha))
    reps = 100_000
    alarms = sum(
        int(level_shift_test(_ar1(rng, (reps // 4, 100), phi), alpha=alpha).alarm.sum())
        for _ in range(4)
    )
    assert sps.binomtest(alarms, reps, alpha).pvalue > 0.001


@pytest.mark.parametrize("factor", [1e-200, 1e-100, 1e100, 1e160, 2.0**-1000, 2.0**1000])
def test_the_statistic_does_not_depend_on_the_scale(factor: float) -> None:
    """Tiny or huge windows give the statistic and the alarm of the same window at scale 1
    (their sums of squares would underflow or overflow without the rescaling)."""
    rng = np.random.default_rng(11)
    x = rng.standard_normal((6, 60))
    x[1, -5:] -= 4.0
    reference = level_shift_test(x, recent=5, alpha=1e-3)
    scaled = level_shift_test(x * factor, recent=5, alpha=1e-3)
    assert np.isfinite(scaled.statistic).all()
    np.testing.assert_allclose(scaled.statistic, reference.statistic, rtol=1e-12)
    np.testing.assert_array_equal(scaled.alarm, reference.alarm)
    if np.log2(factor).is_integer():  # an exact power of two: the same bits
        np.testing.assert_array_equal(scaled.statistic, reference.statistic)
