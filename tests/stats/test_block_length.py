import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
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


@settings(max_examples=60, deadline=None)
@given(
    n=st.integers(min_value=11, max_value=60),
    phi=st.floats(min_value=-0.9, max_value=0.95),
    seed=st.integers(min_value=0, max_value=2**32 - 1),
)
def test_both_lengths_match_the_loop_transcription_on_short_series(n, phi, seed):
    x = ar1(np.random.default_rng(seed), 3, n, phi)
    for bootstrap, d_factor in (("circular", 4.0 / 3.0), ("stationary", 2.0)):
        expected = [politis_white(row, d_factor) for row in x]
        np.testing.assert_allclose(
            optimal_block_length(x, bootstrap=bootstrap), expected, rtol=1e-10, atol=1e-12
        )


def test_stationary_length_is_a_fixed_fraction_of_the_circular_one_below_the_cap():
    x = ar1(np.random.default_rng(5), 40, 200, 0.5)
    circular = optimal_block_length(x)
    stationary = optimal_block_length(x, bootstrap="stationary")
    below = circular < np.ceil(min(3 * np.sqrt(200), 200 / 3))
    assert below.sum() > 30
    np.testing.assert_allclose(stationary[below], circular[below] * (2 / 3) ** (1 / 3))


# Recorded with arch 9.0.0, arch.bootstrap.optimal_block_length(x) (columns "circular",
# "stationary"), x = ar1(np.random.default_rng(seed), 1, n, phi)[0] of stats_oracles.
ARCH_9_0_0 = [
    # seed, n, phi, circular, stationary
    (11, 50, 0.5, 1.642253485616281, 1.4346405631794774),
    (12, 120, 0.8, 9.103320434933362, 7.9524828961925325),
    (13, 300, 0.3, 4.991491114111855, 4.36046912719294),
    (14, 60, 0.9, 7.815036732458019, 6.827063420671922),
    (18, 30, 0.5, 2.1218633761947707, 1.8536183942831603),
]


@pytest.mark.parametrize(("seed", "n", "phi", "circular", "stationary"), ARCH_9_0_0)
def test_agrees_with_recorded_arch_values(seed, n, phi, circular, stationary):
    x = ar1(np.random.default_rng(seed), 1, n, phi)[0]
    assert float(optimal_block_length(x)) == pytest.approx(circular, rel=1e-12)
    assert float(optimal_block_length(x, bootstrap="stationary")) == pytest.approx(
        stationary, rel=1e-12
    )


def test_keeps_the_papers_autocorrelations_where_arch_differs():
    # arch 9.0.0 gives 7.342959589853622 here: its |rho_k| divides by sums of squares over
    # n - k - 1 terms, so lags inside the band of PW04's R(k) / R(0) fall outside it.
    x = ar1(np.random.default_rng(17), 1, 30, 0.9)[0]
    ours = float(optimal_block_length(x))
    assert ours == pytest.approx(politis_white(x), rel=1e-12)
    assert abs(ours - 7.342959589853622) > 1.0


def test_block_lengths_take_a_time_axis_and_a_known_bootstrap():
    x = ar1(np.random.default_rng(6), 6, 80, 0.7).reshape(2, 3, 80)
    time_first = np.moveaxis(x, -1, 0)
    np.testing.assert_array_equal(optimal_block_length(time_first, axis=0), optimal_block_length(x))
    np.testing.assert_array_equal(auto_block_lengths(time_first, axis=0), auto_block_lengths(x))
    assert optimal_block_length(time_first, axis=0, bootstrap="stationary").shape == (2, 3)
    with pytest.raises(ValueError, match=r"bootstrap must be one of \('circular', 'stationary'\)"):
        optimal_block_length(x, bootstrap="moving")  # type: ignore[arg-type]
    with pytest.raises(ValueError, match=r"axis must be in \[-3, 3\)"):
        auto_block_lengths(x, axis=3)
