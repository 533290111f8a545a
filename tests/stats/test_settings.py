"""IntervalSettings (validated once) and the table of interval methods everyone reads."""

from __future__ import annotations

import dataclasses
import typing
from decimal import Decimal

import numpy as np
import pytest

from rlci._validation import DEFAULT_ALPHA, check_level
from rlci.stats import (
    BOOTSTRAP_METHODS,
    ESTIMATOR_METHODS,
    INTERVAL_METHODS,
    ONLINE_METHODS,
    TRACE_METHODS,
    GlobalWindowEstimator,
    IntervalSettings,
    SparseWeightEstimator,
    ValueTrace,
    bootstrap_interval,
)
from rlci.stats._core import ENDPOINTS, QUANTILE_ENDPOINTS
from rlci.stats._methods import BootstrapMethod, OnlineMethod, interval_method


@pytest.mark.parametrize(
    ("kwargs", "error", "match"),
    [
        (
            {"method": "bca"},
            ValueError,
            r"method must be one of \('basic', .*'normal'\); got 'bca'",
        ),
        ({"method": "hac"}, ValueError, r"method must be one of .*; got 'hac'"),
        ({"window": 1}, ValueError, r"window must be an integer in \[2, inf\); got 1"),
        ({"window": 10.0}, TypeError, r"window must be an integer; got float 10.0"),
        ({"alpha": 0.0}, ValueError, r"alpha must be in \(0, 0.5\] \(1 - confidence level"),
        ({"alpha": np.nan}, ValueError, r"alpha must be a finite real number; got nan"),
        ({"alpha": "0.05"}, TypeError, r"alpha must be a real number; got str"),
        (
            {"alpha": 0.95},
            ValueError,
            r"alpha is 1 - confidence level \(two-sided\), in \(0, 0.5\]; got 0.95: "
            r"did you mean confidence_level=0.95\?",
        ),
        (
            {"confidence_level": 0.05},
            ValueError,
            r"confidence_level is 1 - alpha, in \[0.5, 1\); got 0.05: did you mean alpha=0.05\?",
        ),
        ({"confidence_level": 1.0}, ValueError, r"confidence_level must be in \[0.5, 1\); got 1.0"),
        ({"confidence_level": "95%"}, TypeError, r"confidence_level must be a real number"),
        (
            {"alpha": 0.05, "confidence_level": 0.95},
            ValueError,
            r"give alpha or confidence_level, not both",
        ),
        ({"min_history": 1}, ValueError, r"min_history must be an integer in \[2, inf\); got 1"),
        ({"min_history": 200}, ValueError, r"min_history must be in \[2, window=100\]; got 200"),
        ({"n_resamples": 10}, ValueError, r"n_resamples must be at least 27 for alpha=0.05"),
        ({"n_resamples": 2.5}, TypeError, r"n_resamples must be an integer; got float"),
        (
            {"method": "normal", "n_resamples": 0},
            ValueError,
            r"n_resamples must be an integer in \[1, inf\); got 0",
        ),
        (
            {"method": "studentized", "n_resamples": None},
            ValueError,
            r"method='studentized' has no ideal form \(n_resamples=None\)",
        ),
        ({"block_length": 6}, ValueError, r"an integer in \[1, min_history // 2 = 5\] .*got 6"),
        ({"block_length": "paper"}, ValueError, r"block_length must be an int, 'auto' or None"),
        ({"block_length": 2.0}, TypeError, r"block_length must be an integer, 'auto' or None"),
        ({"unvisited": -1.0}, ValueError, r"unvisited must be 'inf', 'value' or a float >= 0"),
        ({"unvisited": "big"}, ValueError, r"unvisited must be .*; got 'big'"),
        ({"unvisited": None}, TypeError, r"unvisited must be 'inf', 'value' or a float >= 0"),
        ({"history": "all"}, ValueError, r"history must be one of \('changes', 'visits'\)"),
        ({"precision": "half"}, ValueError, r"precision must be one of \('float64', 'float32'\)"),
        (
            {"precision": "float32", "n_resamples": None},
            ValueError,
            r"the ideal bootstrap \(n_resamples=None\) has none",
        ),
        (
            {"precision": "float32", "method": "studentized"},
            ValueError,
            r"precision='float32' needs method 'basic' or 'percentile' .* and a "
            r"fixed block-length rule; got method='studentized'",
        ),
        ({"precision": "float32", "block_length": "auto"}, ValueError, r"block_length='auto'"),
    ],
)
def test_every_setting_is_validated_with_its_name_and_value(kwargs, error, match):
    with pytest.raises(error, match=match):
        IntervalSettings(**kwargs)


@pytest.mark.parametrize(("level", "alpha"), [(0.95, 0.05), (0.9, 0.1), (0.99, 0.01), (0.5, 0.5)])
def test_a_confidence_level_is_exactly_the_alpha_it_names(level, alpha):
    by_level = IntervalSettings(window=30, confidence_level=level)
    assert by_level.alpha == alpha  # decimal: 1 - 0.95 is 0.05, not 0.050000000000000044
    assert by_level == IntervalSettings(window=30, alpha=alpha)
    assert by_level.confidence_level == level


def test_settings_and_the_interval_functions_read_a_level_alike():
    levels = np.random.default_rng(0).uniform(0.5, 1.0, 500)
    grid = np.round(np.arange(0.5, 1.0, 0.001), 3)
    for level in [*levels.tolist(), *grid.tolist(), np.float64(0.95), np.float32(0.9)]:
        alpha = IntervalSettings(method="normal", confidence_level=level).alpha
        assert alpha == check_level(None, level) == float(1 - Decimal(repr(float(level))))
        assert IntervalSettings(method="normal", alpha=alpha).alpha == check_level(alpha, None)
    with pytest.raises(ValueError, match=r"not both; got alpha=0.05 and confidence_level=0.9"):
        IntervalSettings(alpha=0.05, confidence_level=0.9)
    assert IntervalSettings(alpha=DEFAULT_ALPHA, confidence_level=0.9).alpha == 0.1


def test_the_default_level_is_alpha_0_05_and_the_other_settings_the_paper_s():
    settings = IntervalSettings()
    assert (settings.alpha, settings.confidence_level) == (0.05, 0.95)
    assert type(settings.alpha) is float
    assert (settings.method, settings.window, settings.n_resamples) == ("basic", 100, 1000)
    assert settings.block_length is None and settings.half_width == np.inf


def test_settings_are_frozen_hashable_and_revalidated_when_replaced():
    settings = IntervalSettings(window=20, unvisited=2)
    with pytest.raises(dataclasses.FrozenInstanceError):
        settings.window = 30  # type: ignore[misc]
    assert settings == IntervalSettings(window=20, unvisited=2.0)
    assert settings != IntervalSettings(window=20, unvisited="value")
    assert len({settings, IntervalSettings(window=20, unvisited=2.0)}) == 1
    assert dataclasses.replace(settings, window=40).window == 40
    with pytest.raises(ValueError, match=r"window must be an integer in \[2, inf\)"):
        dataclasses.replace(settings, window=1)
    assert settings.half_width == 2.0 and IntervalSettings(unvisited="value").half_width == 0.0


def test_the_method_tuples_are_views_of_the_table():
    assert tuple(n for n, m in INTERVAL_METHODS.items() if m.bootstrap) == BOOTSTRAP_METHODS
    assert ONLINE_METHODS == ESTIMATOR_METHODS == TRACE_METHODS
    assert tuple(n for n, m in INTERVAL_METHODS.items() if m.online) == ONLINE_METHODS
    assert typing.get_args(BootstrapMethod) == BOOTSTRAP_METHODS
    assert typing.get_args(OnlineMethod) == ONLINE_METHODS
    with pytest.raises(TypeError):
        INTERVAL_METHODS["new"] = INTERVAL_METHODS["basic"]  # type: ignore[index]


@pytest.mark.parametrize("name", list(INTERVAL_METHODS))
def test_every_method_has_its_function_and_its_engine(name):
    method = INTERVAL_METHODS[name]
    assert method.name == name and callable(method.compute)
    samples = np.random.default_rng(0).standard_normal(60)
    options = {"method": name, "rng": 1} if method.bootstrap else {}
    interval = method.compute(samples, alpha=0.1, **options)
    assert interval.low < samples.mean() < interval.high
    assert (name in ENDPOINTS) == method.bootstrap
    assert (name in QUANTILE_ENDPOINTS) == method.ideal


def test_an_unknown_method_names_every_method():
    listed = ", ".join(repr(name) for name in INTERVAL_METHODS)
    with pytest.raises(ValueError, match=rf"method must be one of \({listed}\); got 'bca'"):
        interval_method("bca")


def test_the_coverage_study_compares_every_registered_method():
    from rlci.experiments.coverage.methods import METHODS

    for name, method in INTERVAL_METHODS.items():
        expected = [f"mbb_{name}", f"mbb_{name}_auto"] if method.bootstrap else [name]
        assert set(expected) <= set(METHODS), name


@pytest.mark.parametrize("method", ONLINE_METHODS)
def test_every_online_method_has_a_ucb_policy_carrying_it(method):
    from rlci.agents import ucb_policy

    settings = IntervalSettings(method=method, window=30, confidence_level=0.9)
    policy = ucb_policy(settings)
    assert policy.interval == settings and policy.alpha == 0.1
    assert type(policy).from_settings(policy.interval) == policy


@pytest.mark.parametrize("method", ["basic", "studentized", "normal"])
def test_value_trace_and_estimators_from_settings_equal_their_keywords(method):
    settings = IntervalSettings(method=method, window=20, min_history=8, unvisited="value")
    keywords = {"window": 20, "min_history": 8, "unvisited": "value", "method": method}
    values = np.random.default_rng(3).standard_normal((25, 2, 3))
    a = ValueTrace.from_settings(3, settings, n_runs=2, rng=4)
    b = ValueTrace(n_queries=3, n_runs=2, rng=4, **keywords)
    dense = [
        GlobalWindowEstimator.from_settings(2, 3, settings, rng=5),
        GlobalWindowEstimator(2, 3, rng=5, **keywords),
    ]
    for q in values:
        a.push(q), b.push(q)
        for estimator in dense:
            estimator.push(q)
    assert a.settings == b.settings == settings
    np.testing.assert_array_equal(a.interval().high, b.interval().high)
    phi = np.eye(3)[None].repeat(2, axis=0)
    np.testing.assert_array_equal(*(e.interval(phi).high for e in dense))
    sparse = SparseWeightEstimator.from_settings(2, 3, settings, rng=6)
    assert sparse.settings.interval is settings


def test_value_trace_takes_the_ideal_bootstrap():
    trace = ValueTrace(30, 2, n_resamples=None, method="percentile")
    values = np.random.default_rng(2).standard_normal((40, 2)).cumsum(axis=0)
    for q in values:
        trace.push(q)
    window = np.ascontiguousarray(values[-30:].T)
    expected = bootstrap_interval(window, n_resamples=None, method="percentile")
    np.testing.assert_array_equal(trace.interval().high, expected.high)
    np.testing.assert_array_equal(trace.interval().low, expected.low)
    with pytest.raises(ValueError, match=r"method='studentized' has no ideal form"):
        ValueTrace(30, 2, n_resamples=None, method="studentized")
