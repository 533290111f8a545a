"""The random-stream helpers every layer of rlci uses."""

import numpy as np
import pytest

from rlci._rng import as_generator, as_seed_sequence, run_seed_sequence, spawn_generators


def test_as_generator_passes_a_generator_through():
    rng = np.random.default_rng(1)
    assert as_generator(rng) is rng


@pytest.mark.parametrize("seed", [0, 7, np.int64(7), np.random.SeedSequence(7)])
def test_as_generator_is_reproducible(seed):
    # A SeedSequence is not consumed by building a Generator from it, so reuse is safe.
    np.testing.assert_array_equal(as_generator(seed).random(3), as_generator(seed).random(3))


@pytest.mark.parametrize(
    ("rng", "error", "match"),
    [
        (-1, ValueError, r"rng must be a non-negative integer seed; got -1"),
        (1.5, TypeError, r"rng must be None, an int seed.*got float 1.5"),
        (True, TypeError, r"got bool True"),
        ("7", TypeError, r"got str '7'"),
    ],
)
def test_as_generator_rejects_bad_input(rng, error, match):
    with pytest.raises(error, match=match):
        as_generator(rng)


def test_as_seed_sequence_rejects_bad_input():
    with pytest.raises(ValueError, match=r"seed must be a non-negative integer; got -3"):
        as_seed_sequence(-3)
    with pytest.raises(TypeError, match=r"seed must be None, an int or a numpy SeedSequence"):
        as_seed_sequence(np.random.default_rng(0))


def test_spawned_child_does_not_depend_on_how_many_are_spawned():
    few = spawn_generators(11, 2)
    many = spawn_generators(11, 5)
    np.testing.assert_array_equal(few[1].random(4), many[1].random(4))


def test_run_seed_sequence_equals_the_spawned_child():
    for run in (0, 3, 29):
        child = np.random.SeedSequence(42).spawn(run + 1)[run]
        np.testing.assert_array_equal(
            np.random.default_rng(run_seed_sequence(42, run)).integers(0, 2**32, 4),
            np.random.default_rng(child).integers(0, 2**32, 4),
        )
    with pytest.raises(ValueError, match=r"seed=-1"):
        run_seed_sequence(-1, 0)
