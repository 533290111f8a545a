"""Seeded coverage simulations: AR(1), phi = 0.7, centred Exp(1) innovations, n = 100.

Reference figures measured with arch's MovingBlockBootstrap (issue 2): the paper's basic
interval with l = 5 covers the true mean 0 about 81% of the time, the iid normal about 58%.
Each check allows the Monte Carlo error of the 2,000 replications (4 binomial standard errors,
about 3.5 points) plus 1.5 points for the reference figure's own Monte Carlo error.
"""

import math

import numpy as np
import pytest
from stats_oracles import ar1

from rlci.stats import bootstrap_interval, normal_interval

REPLICATIONS = 2000


@pytest.fixture(scope="module")
def windows():
    return ar1(np.random.default_rng(20240601), REPLICATIONS, 100, 0.7)


def _tolerance(p):
    return 4.0 * math.sqrt(p * (1.0 - p) / REPLICATIONS) + 0.015


def _coverage(interval):
    return float(np.mean((interval.low <= 0.0) & (interval.high >= 0.0)))


@pytest.mark.slow
def test_basic_interval_covers_about_81_percent(windows):
    ci = bootstrap_interval(windows, rng=1)  # l = round(100^(1/3)) = 5, B = 1000
    assert abs(_coverage(ci) - 0.81) <= _tolerance(0.81)
    # most misses on the upper side: the interval lies below the mean 0 (skewed innovations)
    assert np.mean(ci.high < 0.0) > np.mean(ci.low > 0.0)


@pytest.mark.slow
def test_normal_interval_covers_about_58_percent(windows):
    assert abs(_coverage(normal_interval(windows)) - 0.58) <= _tolerance(0.58)


@pytest.mark.slow
def test_studentized_and_auto_improve_on_the_basic_interval(windows):
    basic = _coverage(bootstrap_interval(windows, rng=2))
    studentized = _coverage(bootstrap_interval(windows, method="studentized", rng=2))
    auto = _coverage(bootstrap_interval(windows, method="studentized", block_length="auto", rng=2))
    # both differences are several standard errors (paired, same windows) at these figures
    assert studentized > basic + 0.01
    assert auto > studentized + 0.01


@pytest.mark.slow
def test_iid_data_basic_interval_is_near_nominal():
    rng = np.random.default_rng(7)
    windows = rng.standard_normal((REPLICATIONS, 100))
    coverage = _coverage(bootstrap_interval(windows, block_length=1, rng=3))
    # the basic bootstrap undercovers slightly at n = 100 (about 94%)
    assert abs(coverage - 0.94) <= _tolerance(0.94)
