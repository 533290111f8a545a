"""The dict-of-algorithms entry points: aggregate, pairwise_improvement, performance_profiles."""

import numpy as np
import pytest

from rlci.stats import (
    AGGREGATE_METRICS,
    aggregate,
    aggregate_iqm,
    aggregate_mean,
    aggregate_median,
    aggregate_optimality_gap,
    pairwise_improvement,
    performance_profile,
    performance_profiles,
    probability_of_improvement,
)

ARRAY_FUNCTIONS = {
    "median": aggregate_median,
    "iqm": aggregate_iqm,
    "mean": aggregate_mean,
    "optimality_gap": lambda x, **kw: aggregate_optimality_gap(x, threshold=0.5, **kw),
}
FAST = {"n_resamples": 200}


def _scores(seed, shape):
    rng = np.random.default_rng(seed)
    return rng.gamma(2.0, 1.0, shape) - 1.0


def _algorithms():
    return {"A": _scores(1, (8, 3)), "B": _scores(2, (11, 3)), "C": _scores(3, (6, 3))}


def _child(seed, n, i):
    return np.random.SeedSequence(seed).spawn(n)[i]


def _same(a, b):
    for field in ("estimate", "low", "high"):
        np.testing.assert_array_equal(getattr(a, field), getattr(b, field))


# --------------------------------------------------------------------------- aggregate


def test_each_interval_is_the_array_functions_on_the_algorithms_child_stream():
    scores = _algorithms()
    estimates = aggregate(scores, threshold=0.5, rng=7, **FAST)
    assert list(estimates) == ["A", "B", "C"]
    for i, (name, x) in enumerate(scores.items()):
        assert list(estimates[name]) == list(AGGREGATE_METRICS)
        for metric, function in ARRAY_FUNCTIONS.items():
            expected = function(x, rng=_child(7, 3, i), **FAST)
            _same(estimates[name][metric], expected)
            assert estimates[name][metric].metric == metric


def test_the_settings_reach_every_interval():
    x = {"A": _scores(4, (9, 2))}
    got = aggregate(x, "iqm", alpha=0.2, method="basic", task_bootstrap=True, rng=3, **FAST)
    expected = aggregate_iqm(
        x["A"], alpha=0.2, method="basic", task_bootstrap=True, rng=_child(3, 1, 0), **FAST
    )
    _same(got["A"]["iqm"], expected)
    assert got["A"]["iqm"].alpha == 0.2 and got["A"]["iqm"].method == "basic"


def test_same_seed_same_numbers_and_algorithms_get_independent_streams():
    x = _scores(5, (10, 2))
    first = aggregate({"A": x, "B": x}, ("mean",), rng=11, **FAST)
    again = aggregate({"A": x, "B": x}, ("mean",), rng=11, **FAST)
    _same(first["A"]["mean"], again["A"]["mean"])
    _same(first["B"]["mean"], again["B"]["mean"])
    # the same scores under two algorithms' names are resampled differently
    assert first["A"]["mean"].low != first["B"]["mean"].low


def test_a_generator_is_spawned_from_and_moves_on():
    scores = {"A": _scores(6, (10, 2))}
    generator = np.random.default_rng(9)
    first = aggregate(scores, "iqm", rng=generator, **FAST)
    second = aggregate(scores, "iqm", rng=generator, **FAST)
    _same(first["A"]["iqm"], aggregate(scores, "iqm", rng=9, **FAST)["A"]["iqm"])
    assert first["A"]["iqm"].low != second["A"]["iqm"].low


def test_leading_axes_are_a_batch_such_as_checkpoints_of_a_learning_curve():
    curve = _scores(7, (5, 10, 2))  # 5 checkpoints of 10 runs of 2 tasks
    estimates = aggregate({"A": curve, "B": curve[:, :6]}, ("iqm", "mean"), rng=0, **FAST)
    assert estimates["A"]["iqm"].estimate.shape == (5,)
    assert estimates["B"]["mean"].low.shape == (5,)


def test_one_metric_name_alone_is_one_metric():
    estimates = aggregate(_algorithms(), "median", rng=0, **FAST)
    assert [list(m) for m in estimates.values()] == [["median"]] * 3


# --------------------------------------------------------------------------- pairs, profiles


def test_pairwise_improvement_defaults_to_every_pair_in_order():
    scores = _algorithms()
    probabilities = pairwise_improvement(scores, rng=4, **FAST)
    assert list(probabilities) == [("A", "B"), ("A", "C"), ("B", "C")]
    for i, (x, y) in enumerate(probabilities):
        expected = probability_of_improvement(scores[x], scores[y], rng=_child(4, 3, i), **FAST)
        _same(probabilities[(x, y)], expected)


def test_pairwise_improvement_of_chosen_pairs():
    scores = _algorithms()
    probabilities = pairwise_improvement(scores, [("C", "A")], rng=4, **FAST)
    assert list(probabilities) == [("C", "A")]
    expected = probability_of_improvement(scores["C"], scores["A"], rng=_child(4, 1, 0), **FAST)
    _same(probabilities[("C", "A")], expected)


def test_performance_profiles_are_the_array_function_per_algorithm():
    scores = _algorithms()
    taus = np.linspace(-1.0, 4.0, 11)
    profiles = performance_profiles(scores, taus, kind="average_score", rng=2, **FAST)
    assert list(profiles) == ["A", "B", "C"]
    for i, (name, x) in enumerate(scores.items()):
        expected = performance_profile(x, taus, kind="average_score", rng=_child(2, 3, i), **FAST)
        for field in ("fraction", "low", "high"):
            np.testing.assert_array_equal(getattr(profiles[name], field), getattr(expected, field))


# --------------------------------------------------------------------------- validation


@pytest.mark.parametrize(
    ("scores", "kwargs", "error", "match"),
    [
        ([[1.0, 2.0], [3.0, 4.0]], {}, TypeError, "scores_by_algorithm must be a mapping"),
        ({}, {}, ValueError, "scores_by_algorithm is empty"),
        ({1: [1.0, 2.0]}, {}, TypeError, r"keys must be algorithm names \(str\); got int 1"),
        ({"A": [[1.0, 2.0], [3.0]]}, {}, ValueError, r"scores_by_algorithm\['A'\] is ragged"),
        ({"A": [1.0]}, {}, ValueError, r"scores_by_algorithm\['A'\] needs at least 2 runs"),
        ({"A": [1.0, np.nan]}, {}, ValueError, r"scores_by_algorithm\['A'\]"),
        (
            {"A": np.ones((3, 2)), "B": np.ones((3, 4))},
            {},
            ValueError,
            r"same tasks .* got tasks \{'A': 2, 'B': 4\}",
        ),
        (
            {"A": [1.0, 2.0]},
            {"metrics": ("iqm", "max")},
            ValueError,
            r"among \['median', 'iqm', 'mean', 'optimality_gap'\]; got unknown \['max'\]",
        ),
        ({"A": [1.0, 2.0]}, {"metrics": ()}, ValueError, "at least one of"),
        ({"A": [1.0, 2.0]}, {"metrics": ("iqm", "iqm")}, ValueError, "must not repeat"),
        ({"A": [1.0, 2.0]}, {"metrics": 3}, TypeError, "metrics must be a metric name"),
        ({"A": [1.0, 2.0]}, {"alpha": 1.5}, ValueError, "alpha"),
        ({"A": [1.0, 2.0]}, {"threshold": np.inf}, ValueError, "threshold"),
        ({"A": [1.0, 2.0]}, {"rng": "seed"}, TypeError, "rng must be"),
    ],
)
def test_aggregate_validation(scores, kwargs, error, match):
    with pytest.raises(error, match=match):
        aggregate(scores, **kwargs)


@pytest.mark.parametrize(
    ("pairs", "error", "match"),
    [
        ([("A", "Z")], ValueError, r"pairs names 'Z', which is not in scores_by_algorithm"),
        ([("A", "A")], ValueError, "two different algorithms"),
        ([("A", "B", "C")], TypeError, r"an \(X, Y\) pair"),
        ("AB", TypeError, "pairs must be a sequence"),
        ([], ValueError, "pairs is empty"),
    ],
)
def test_pairwise_improvement_validation(pairs, error, match):
    with pytest.raises(error, match=match):
        pairwise_improvement(_algorithms(), pairs)


def test_pairs_compared_need_the_same_leading_axes():
    scores = {"A": _scores(1, (2, 5, 3)), "B": _scores(2, (5, 3))}
    with pytest.raises(ValueError, match=r"\['A'\] and \['B'\] must have the same leading"):
        pairwise_improvement(scores)
