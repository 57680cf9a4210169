"""seeding.generator(seed) is np.random.default_rng(seed): same state, same draws, any seed."""

from __future__ import annotations

import copy
import pickle

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from ciberrato_gym.physics import seeding

EDGE_SEEDS = [0, 1, 2, 12345, 2**31 - 1, 2**31, 2**32 - 1, 2**32, 2**32 + 1, 2**63 - 1, 2**63, 2**64 - 1]


def assert_same_generator(seed: object) -> None:
    """generator(seed) and default_rng(seed) agree on state and on the draws that follow."""
    ours, numpy_rng = seeding.generator(seed), np.random.default_rng(seed)  # type: ignore[arg-type]
    assert ours.bit_generator.state == numpy_rng.bit_generator.state
    np.testing.assert_array_equal(ours.standard_normal((3, 5)), numpy_rng.standard_normal((3, 5)))
    np.testing.assert_array_equal(ours.random(7), numpy_rng.random(7))
    assert ours.integers(2**63) == numpy_rng.integers(2**63)
    assert ours.bit_generator.state == numpy_rng.bit_generator.state


@pytest.mark.parametrize("seed", EDGE_SEEDS)
def test_edge_seeds_match_default_rng(seed: int) -> None:
    assert_same_generator(seed)


@settings(max_examples=300, deadline=None)
@given(st.integers(min_value=0, max_value=2**64 - 1))
def test_any_seed_below_2_64_matches_default_rng(seed: int) -> None:
    assert_same_generator(seed)


@settings(max_examples=100, deadline=None)
@given(st.integers(min_value=0, max_value=2**32 - 1))
def test_one_word_seeds_match_default_rng(seed: int) -> None:
    assert_same_generator(seed)


def test_int_seeds_take_the_fast_path() -> None:
    """With this NumPy the self-check passes, so the state words come from seeding itself."""
    seed_seq = seeding.generator(7).bit_generator.seed_seq
    assert seeding._fast_ok is True
    assert not isinstance(seed_seq, np.random.SeedSequence)
    assert seed_seq.entropy == 7  # type: ignore[attr-defined]


@pytest.mark.parametrize("seed", [2**64, 2**200 + 5, [1, 2, 3], np.int64(5), np.random.SeedSequence(9)])
def test_other_seeds_fall_back_to_default_rng(seed: object) -> None:
    ours = seeding.generator(seed)  # type: ignore[arg-type]
    assert isinstance(ours.bit_generator.seed_seq, np.random.SeedSequence)
    if not isinstance(seed, np.random.SeedSequence):  # a SeedSequence seeds only once by spawning
        assert_same_generator(seed)


def test_negative_seed_is_refused_as_by_default_rng() -> None:
    with pytest.raises(ValueError):
        seeding.generator(-1)


def test_none_seed_falls_back_to_fresh_entropy() -> None:
    first, second = seeding.generator(None), seeding.generator(None)
    assert isinstance(first.bit_generator.seed_seq, np.random.SeedSequence)
    assert first.bit_generator.state != second.bit_generator.state


def test_seed_sequence_behaves_as_default_rngs() -> None:
    """Entropy, spawn, pickle, deepcopy and later generate_state answer as SeedSequence(seed) does."""
    seed = 2**40 + 3
    ours, numpy_rng = seeding.generator(seed), np.random.default_rng(seed)
    ours_seq, numpy_seq = ours.bit_generator.seed_seq, numpy_rng.bit_generator.seed_seq
    assert ours_seq.entropy == numpy_seq.entropy == seed  # type: ignore[attr-defined]
    assert ours_seq.spawn_key == numpy_seq.spawn_key  # type: ignore[attr-defined]
    np.testing.assert_array_equal(ours_seq.pool, numpy_seq.pool)  # type: ignore[attr-defined]
    for dtype in (np.uint32, np.uint64):
        state = ours_seq.generate_state(4, dtype)
        np.testing.assert_array_equal(state, numpy_seq.generate_state(4, dtype))
        state[0] = 0  # a fresh, writable array, as SeedSequence gives
    for child, numpy_child in zip(ours.spawn(3), numpy_rng.spawn(3)):
        assert child.bit_generator.state == numpy_child.bit_generator.state
    ours.random(11)
    numpy_rng.random(11)
    for clone in (pickle.loads(pickle.dumps(ours)), copy.deepcopy(ours)):
        assert clone.bit_generator.state == numpy_rng.bit_generator.state
        assert clone.random() == copy.deepcopy(numpy_rng).random()


def test_a_wrong_algorithm_is_caught_and_default_rng_used(monkeypatch: pytest.MonkeyPatch) -> None:
    """The first call's check against default_rng catches a seeding that differs (as a future
    NumPy's could): from then on every seed goes to default_rng, so the states still match."""
    monkeypatch.setattr(seeding, "_MIX_MULT_L", seeding._MIX_MULT_L ^ 1)
    monkeypatch.setattr(seeding, "_state_words", seeding._compile_state_words())
    monkeypatch.setattr(seeding, "_fast_ok", None)
    wrong = seeding._fast_generator(5).bit_generator.state
    assert wrong != np.random.default_rng(5).bit_generator.state  # the patch does break seeding
    for seed in (5, 0, 2**32, 2**63 - 1):
        assert_same_generator(seed)
        assert isinstance(seeding.generator(seed).bit_generator.seed_seq, np.random.SeedSequence)
    assert seeding._fast_ok is False


@settings(max_examples=200, deadline=None)
@given(st.integers(min_value=0, max_value=2**64 - 1), st.integers(min_value=0, max_value=3))
def test_child_seed_is_integers_2_63(seed: int, before: int) -> None:
    """child_seed draws what integers(2**63) draws and leaves the Generator in the same state,
    also after a 32-bit draw left half a word buffered."""
    ours, numpy_rng = np.random.default_rng(seed), np.random.default_rng(seed)
    for rng in (ours, numpy_rng):
        rng.random(before)
        rng.integers(7, size=before)  # 32-bit draws: a buffered half word when `before` is odd
    for _ in range(3):
        drawn = seeding.child_seed(ours)
        assert type(drawn) is int
        assert drawn == int(numpy_rng.integers(2**63))
    assert ours.bit_generator.state == numpy_rng.bit_generator.state
    assert ours.integers(2**40, size=3).tolist() == numpy_rng.integers(2**40, size=3).tolist()
    assert ours.random() == numpy_rng.random()


@pytest.mark.parametrize("bit_generator", [np.random.MT19937, np.random.Philox, np.random.SFC64])
def test_child_seed_of_other_bit_generators_is_integers(bit_generator: type) -> None:
    ours, theirs = np.random.Generator(bit_generator(3)), np.random.Generator(bit_generator(3))
    assert [seeding.child_seed(ours) for _ in range(4)] == [int(theirs.integers(2**63)) for _ in range(4)]
    assert ours.random(5).tolist() == theirs.random(5).tolist()  # the same state after (MT19937's is an array)


@settings(max_examples=200, deadline=None)
@given(st.integers(min_value=0, max_value=2**64 - 1), st.integers(min_value=0, max_value=3))
def test_uniform_pair_is_random_2(seed: int, before: int) -> None:
    """uniform_pair draws what random(2) draws and leaves the Generator in the same state, also
    after a 32-bit draw left half a word buffered."""
    ours, numpy_rng = np.random.default_rng(seed), np.random.default_rng(seed)
    for rng in (ours, numpy_rng):
        rng.integers(7, size=before)  # 32-bit draws: a buffered half word when `before` is odd
    for _ in range(3):
        pair = seeding.uniform_pair(ours)
        assert all(type(v) is float for v in pair)
        assert list(pair) == numpy_rng.random(2).tolist()
    assert ours.bit_generator.state == numpy_rng.bit_generator.state
    assert ours.integers(2**40, size=3).tolist() == numpy_rng.integers(2**40, size=3).tolist()


@pytest.mark.parametrize("bit_generator", [np.random.MT19937, np.random.Philox, np.random.SFC64])
def test_uniform_pair_of_other_bit_generators_is_random_2(bit_generator: type) -> None:
    ours, theirs = np.random.Generator(bit_generator(3)), np.random.Generator(bit_generator(3))
    assert [seeding.uniform_pair(ours) for _ in range(4)] == [tuple(theirs.random(2).tolist()) for _ in range(4)]
    assert ours.random(5).tolist() == theirs.random(5).tolist()


@settings(max_examples=50, deadline=None)
@given(st.lists(st.integers(min_value=0, max_value=2**64 - 1), min_size=1, max_size=40))
def test_batch_words_are_the_python_words(seeds: list[int]) -> None:
    """The vectorised kernel gives each seed's state words, hence default_rng's state."""
    words = seeding._batch_words(np.array(seeds, np.uint64))
    for row, seed in zip(words, seeds):
        np.testing.assert_array_equal(row, seeding._state_words(seed))
    assert seeding._batch_matches()


@settings(max_examples=40, deadline=None)
@given(st.integers(min_value=0, max_value=2**64 - 1), st.lists(st.integers(0, 3), min_size=1, max_size=40))
def test_child_seeds_draw_and_seed_as_child_seed_and_default_rng(seed: int, between: list[int]) -> None:
    """ChildSeeds.draw is child_seed, whatever else draws from the parent between (a prediction
    gone wrong), and generator(seed) is default_rng(seed) for every seed drawn, predicted or not;
    a reseeded parent (a new Generator) starts a new stream."""
    children, parent, twin = seeding.ChildSeeds(), np.random.default_rng(seed), np.random.default_rng(seed)
    for k, extra in enumerate(between):
        if k == len(between) // 2:  # as Env.reset(seed=...) does: a new parent Generator
            parent, twin = np.random.default_rng(seed + 1), np.random.default_rng(seed + 1)
        drawn = children.draw(parent)
        assert drawn == seeding.child_seed(twin)
        assert seeding.generator(drawn).bit_generator.state == np.random.default_rng(drawn).bit_generator.state
        for rng in (parent, twin):
            rng.random(extra if extra < 3 else 0)  # 0 mostly: runs of predicted draws
    assert parent.bit_generator.state == twin.bit_generator.state


def test_child_seeds_predict_unseeded_resets() -> None:
    """Resets without a seed (draws in a row from one parent) find their words computed ahead."""
    children, parent = seeding.ChildSeeds(), np.random.default_rng(3)
    drawn = [children.draw(parent) for _ in range(seeding.ChildSeeds.FIRST)]
    assert all(seed not in seeding._AHEAD for seed in drawn)  # the FIRST-th draw predicts what follows
    for _ in range(4 * seeding.ChildSeeds.BATCH):  # across batches growing to BATCH and beyond
        seed = children.draw(parent)
        assert seed in seeding._AHEAD
        assert seeding.generator(seed).bit_generator.state == np.random.default_rng(seed).bit_generator.state
        assert seed not in seeding._AHEAD  # taken


@pytest.mark.parametrize("seed", [0, 7, 2**40 + 1, 2**64 - 1, 2**64, 2**70 + 3])
def test_env_reset_seed_sets_gymnasiums_np_random(seed: int) -> None:
    """reset(seed=...) leaves env.np_random and np_random_seed as gymnasium's own seeding does."""
    import gymnasium as gym
    from gymnasium.utils import seeding as gym_seeding

    env = gym.make("ciberrato_gym:CiberRato-C4-v0").unwrapped
    env.reset(seed=seed)
    rng, np_seed = gym_seeding.np_random(seed)
    rng.integers(2**63)  # the reset's one draw: the simulator's seed
    assert env.np_random_seed == np_seed == seed
    assert env.np_random.bit_generator.state == rng.bit_generator.state
    assert env.np_random.random(3).tolist() == rng.random(3).tolist()
    assert [child.random() for child in env.np_random.spawn(2)] == [child.random() for child in rng.spawn(2)]


@pytest.mark.parametrize("seed", [-1, True, 1.5, np.int64(3)])
def test_env_reset_odd_seeds_behave_as_gymnasiums(seed: object) -> None:
    """Odd seeds reach gymnasium unchanged: refused or accepted as there."""
    import gymnasium as gym
    from gymnasium.utils import seeding as gym_seeding

    env = gym.make("ciberrato_gym:CiberRato-C4-v0").unwrapped
    try:
        rng, _ = gym_seeding.np_random(seed)  # type: ignore[arg-type]
    except gym.error.Error:
        with pytest.raises(gym.error.Error):
            env.reset(seed=seed)  # type: ignore[arg-type]
        return
    env.reset(seed=seed)  # type: ignore[arg-type]
    rng.integers(2**63)
    assert env.np_random.bit_generator.state == rng.bit_generator.state
