import numpy as np
import pytest
from stats_oracles import ar1, politis_white

from rlci.stats import auto_block_lengths, optimal_block_length, paper_block_length


@pytest.mark.parametrize(
    ("n", "expected"), [(2, 1), (3, 1), (10, 2), (50, 4), (100, 5), (400, 7), (1000, 10)]
)
def test_paper_rule_is_round_cube_root(n, expected):
    assert paper_block_length(n) == expected


@pytest.mark.parametrize("phi", [0.0, 0.5, 0.9])
@pytest.mark.parametrize("n", [20, 100, 400])
def test_optimal_block_length_matches_loop_transcription(phi, n):
    x = ar1(np.random.default_rng(int(phi * 10) + n), 6, n, phi)
    expected = [politis_white(row) for row in x]
    np.testing.assert_allclose(optimal_block_length(x), expected, rtol=1e-10)


def test_optimal_block_length_grows_with_dependence_and_is_capped():
    rng = np.random.default_rng(0)
    lengths = [np.median(optimal_block_length(ar1(rng, 50, 200, phi))) for phi in (0.0, 0.5, 0.9)]
    assert lengths[0] < lengths[1] < lengths[2]
    walk = np.cumsum(rng.standard_normal((5, 200)), axis=-1)
    assert (optimal_block_length(walk) <= np.ceil(min(3 * np.sqrt(200), 200 / 3))).all()


def test_constant_series_gets_block_length_1():
    assert optimal_block_length(np.ones((2, 50))).tolist() == [0.0, 0.0]
    assert auto_block_lengths(np.ones((2, 50))).tolist() == [1, 1]


@pytest.mark.parametrize("phi", [0.0, 0.5])
def test_agrees_with_arch_on_most_series(phi):
    arch_bootstrap = pytest.importorskip("arch.bootstrap")
    x = ar1(np.random.default_rng(1), 200, 100, phi)
    theirs = arch_bootstrap.optimal_block_length(x.T)["circular"].to_numpy()
    ours = optimal_block_length(x)
    # arch normalises the autocorrelations used to pick M slightly differently (see the
    # docstring), so on a few series it picks another M; where it picks the same, equal.
    same = np.isclose(ours, theirs, rtol=1e-10)
    assert same.mean() >= 0.9
    assert (np.rint(ours) == np.rint(theirs)).mean() >= 0.9


def test_optimal_block_length_validates_and_keeps_leading_shape():
    x = ar1(np.random.default_rng(3), 6, 50, 0.5).reshape(2, 3, 50)
    assert optimal_block_length(x).shape == (2, 3)
    assert optimal_block_length(x[0, 0]).shape == ()
    with pytest.raises(ValueError, match=r"samples must be finite"):
        optimal_block_length([1.0, np.nan, 2.0])
    with pytest.raises(ValueError, match=r"at least 2 samples"):
        optimal_block_length([1.0])


def test_auto_block_lengths_round_and_clip_the_optimal_length():
    x = ar1(np.random.default_rng(4), 12, 60, 0.9).reshape(3, 4, 60)
    lengths = auto_block_lengths(x)
    assert lengths.shape == (3, 4) and lengths.dtype == np.intp
    np.testing.assert_array_equal(lengths, np.clip(np.rint(optimal_block_length(x)), 1, 60))
    assert auto_block_lengths(x[0, 0]).shape == ()
    with pytest.raises(ValueError, match=r"samples must be finite"):
        auto_block_lengths([1.0, np.inf, 2.0])
