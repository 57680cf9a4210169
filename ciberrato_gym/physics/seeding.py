"""``np.random.default_rng(seed)``, bit-identical, at about half its cost for int seeds (less for an env's resets).

Every reset seeds a fresh Generator from a Python int. ``default_rng`` spends most of its
~30 µs in ``SeedSequence``: it mixes the seed's 32-bit words into a pool of 4 and hashes the
pool into 4 64-bit words, a few dozen 32-bit operations wrapped in much NumPy array handling.
That algorithm is NumPy's documented, stable seeding (NEP 19; ``SeedSequence`` in
``bit_generator.pyx``, after Melissa O'Neill's ``seed_seq_fe``), so here it is redone in plain
Python integer arithmetic and the 4 words are handed to ``PCG64``, which seeds itself from
them exactly as it does from a real ``SeedSequence`` (``pcg64_set_seed``: state and increment
from the words, then PCG's ``srandom`` steps). Everything drawn afterwards is therefore the
same as from ``default_rng(seed)``. (Doing PCG's steps in Python and assigning
``PCG64.state`` instead is slower: a new PCG64 has to be built anyway, and the setter alone
costs more than its C seeding.)

An env reseeds its simulator every reset with a child seed of its own Generator
(:func:`child_seed`, ``integers(2**63)`` drawn as one raw word). Those seeds can be predicted on
a copy of the parent, so :class:`ChildSeeds` computes the words of the next ones ahead, up to
a thousand at a time, with the same steps on NumPy arrays (``_state_words_batch``, ~0.5 µs a
seed in a long batch instead of ~14); :func:`generator` finds them in a memo keyed by the seed. A wrong prediction
(the parent reseeded or drawn from between resets) only costs time: the words are a function of
the seed alone.

Only ints in [0, 2**64) (one or two entropy words) take this path; anything else (``None``,
negative or larger ints, arrays, SeedSequences, ...) goes to ``default_rng`` itself. Because
the result must stay bit-identical whatever NumPy is installed, the first call checks a few
seeds against ``default_rng``; if any state differs (a future NumPy changed its seeding) every
call uses ``default_rng`` from then on: slower, never different.
"""

from __future__ import annotations

import copy
import struct
import sys
from collections.abc import Callable
from typing import Any

import numpy as np
from numpy.random.bit_generator import ISpawnableSeedSequence, SeedSequence

# SeedSequence's constants (NEP 19 / bit_generator.pyx), for 32-bit words.
_MASK32 = 0xFFFF_FFFF
_POOL_SIZE = 4
_INIT_A = 0x43B0D7E5
_MULT_A = 0x931E8875
_INIT_B = 0x8B51F9DD
_MULT_B = 0x58F38DED
_MIX_MULT_L = 0xCA01F9DD
_MIX_MULT_R = 0x4973F715
_XSHIFT = 16  # half the bits of a word

# Seeds the fast path takes: the ints whose entropy is one or two 32-bit words.
_FAST_LIMIT = 1 << 64
# Seeds the first call checks against default_rng: both word counts and their edges.
_CHECK_SEEDS = (0, 1, 12345, (1 << 32) - 1, 1 << 32, (1 << 63) - 1, (1 << 64) - 1)
# PCG64 reads the 4 state words as native uint64s; the words are built little-endian.
_LITTLE_ENDIAN = sys.byteorder == "little"
_UINT64 = np.dtype("<u8")
# Looked up once: a reset should not pay for attribute lookups it can skip.
_Generator, _PCG64 = np.random.Generator, np.random.PCG64


def _hash_constants(init: int, mult: int, count: int) -> list[tuple[int, int]]:
    """The (xor, multiply) constants of successive hash steps: the constant is stepped between."""
    steps, const = [], init
    for _ in range(count):
        nxt = (const * mult) & _MASK32
        steps.append((const, nxt))
        const = nxt
    return steps


def _hash(value: int, xor: int, mult: int) -> int:
    """SeedSequence's ``hashmix`` of a 32-bit word with given hash constants."""
    v = ((value ^ xor) * mult) & _MASK32
    return v ^ (v >> _XSHIFT)


def _state_words_source() -> str:
    """Source of ``state_words(seed)``: ``SeedSequence(seed).generate_state(4, np.uint64)`` for
    0 <= seed < 2**64, as straight-line code.

    The algorithm (mix_entropy, then generate_state) is a fixed sequence of 32-bit steps whose
    hash constants do not depend on the seed, so it is written out once, here, with every
    constant folded in: a loop over the steps, or NumPy arithmetic, costs several times more.
    The seed's words are p0 and p1; the pool's other two words start from zero padding, which
    is the same whether the seed has one word or two, so those are computed here too.
    """
    steps_a = iter(_hash_constants(_INIT_A, _MULT_A, _POOL_SIZE * _POOL_SIZE))
    lines = ["def state_words(seed):", f"    p0 = seed & {_MASK32}", "    p1 = seed >> 32"]
    known: dict[int, int] = {}  # pool words that do not depend on the seed yet
    for i in range(_POOL_SIZE):  # hash every entropy word into the pool
        x, m = next(steps_a)
        if i < 2:
            lines.append(f"    v = ((p{i} ^ {x}) * {m}) & {_MASK32}; p{i} = v ^ (v >> {_XSHIFT})")
        else:
            known[i] = _hash(0, x, m)
    for src in range(_POOL_SIZE):  # mix every word into every other (mix_entropy's ``mix``)
        for dst in range(_POOL_SIZE):
            if src == dst:
                continue
            x, m = next(steps_a)
            left = f"{(_MIX_MULT_L * known.pop(dst)) & _MASK32}" if dst in known else f"{_MIX_MULT_L} * p{dst}"
            lines.append(
                f"    v = ((p{src} ^ {x}) * {m}) & {_MASK32}; "
                f"v = ({left} - {_MIX_MULT_R} * (v ^ (v >> {_XSHIFT}))) & {_MASK32}; "
                f"p{dst} = v ^ (v >> {_XSHIFT})"
            )
    outs = []  # generate_state: 8 uint32 words, cycling over the pool
    for i, (x, m) in enumerate(_hash_constants(_INIT_B, _MULT_B, 2 * _POOL_SIZE)):
        lines.append(f"    v = ((p{i % _POOL_SIZE} ^ {x}) * {m}) & {_MASK32}; o{i} = v ^ (v >> {_XSHIFT})")
        outs.append(f"o{i}")
    lines.append(f"    return frombuffer(pack({', '.join(outs)}), uint64)")
    return "\n".join(lines) + "\n"


def _compile_state_words() -> Callable[[int], np.ndarray]:
    """``state_words`` compiled; its 8 uint32 words are packed so that uint64 k is words 2k, 2k+1."""
    namespace: dict[str, Any] = {"pack": struct.Struct("<8I").pack, "frombuffer": np.frombuffer, "uint64": _UINT64}
    exec(_state_words_source(), namespace)  # our own generated source: no outside input
    return namespace["state_words"]  # type: ignore[no-any-return]


_state_words = _compile_state_words()


class _IntSeedSequence(ISpawnableSeedSequence):
    """The seed sequence of a fast-seeded Generator: ``SeedSequence(seed)`` for what it is asked.

    PCG64 asks it once for its 4 state words, already computed. Anything else (``spawn``,
    ``pool``, other ``generate_state`` sizes, pickling) is answered by a real
    ``SeedSequence(seed)``, made on first need, so a Generator from ``generator`` spawns and
    pickles as one from ``default_rng`` does.
    """

    __slots__ = ("entropy", "_words", "_real")

    def __init__(self, seed: int, words: np.ndarray) -> None:
        self.entropy = seed
        self._words: np.ndarray | None = words
        self._real: SeedSequence | None = None

    def _seed_sequence(self) -> SeedSequence:
        if self._real is None:
            self._real = SeedSequence(self.entropy)
        return self._real

    def generate_state(self, n_words: int, dtype: Any = np.uint32) -> np.ndarray:
        words, self._words = self._words, None
        if words is not None and n_words == _POOL_SIZE and dtype is np.uint64:
            return words  # PCG64's one request (later ones get a fresh, writable array)
        return self._seed_sequence().generate_state(n_words, dtype)

    def spawn(self, n_children: int) -> list[Any]:
        return self._seed_sequence().spawn(n_children)

    def __getattr__(self, name: str) -> Any:  # whatever SeedSequence has
        if name.startswith("_"):  # our own slots (and protocol probes) never reach SeedSequence
            raise AttributeError(name)
        return getattr(self._seed_sequence(), name)

    def __reduce__(self) -> Any:  # pickles as the SeedSequence it stands for
        return self._seed_sequence().__reduce__()

    def __repr__(self) -> str:
        return repr(self._seed_sequence())


def _fast_generator(seed: int, words: np.ndarray | None = None) -> np.random.Generator:
    """``default_rng(seed)`` for 0 <= seed < 2**64, seeding PCG64 from precomputed words
    (``words``, the seed's ``_state_words`` computed ahead; by default computed here)."""
    return _Generator(_PCG64(_IntSeedSequence(seed, _state_words(seed) if words is None else words)))


def _fast_path_matches() -> bool:
    """Whether this NumPy seeds as ``_fast_generator`` does (checked on a few edge seeds)."""
    if not _LITTLE_ENDIAN:
        return False
    try:
        return all(
            _fast_generator(s).bit_generator.state == np.random.default_rng(s).bit_generator.state for s in _CHECK_SEEDS
        )
    except Exception:  # any NumPy that refuses the seed sequence: use default_rng
        return False


# --- many seeds at once ------------------------------------------------------------------------


def _state_words_batch(low: np.ndarray, high: np.ndarray, table: np.ndarray) -> np.ndarray:
    """``_state_words`` of many seeds ``high * 2**32 + low`` (int64 arrays of 32-bit words) at once,
    as the bits of the uint64 words in an int64 (seeds, 4) array; ``table``: :data:`_BATCH_TABLE`.

    The same steps as ``_state_words`` (its loop form), on arrays: ~0.5 µs a seed in batches of
    a thousand (a batch costs ~330 µs however small), where one seed in Python ints costs ~14.
    An int64 product wraps modulo 2**64 (silently, for arrays), which keeps its low 32 bits:
    the only ones SeedSequence's 32-bit arithmetic keeps.
    """
    n, mask, mult_l, mult_r, shift = table[0], table[1], table[2], table[3], table[4]
    steps = table[5:].reshape(((table.shape[0] - 5) // 2, 2))  # (xor, multiply) of each hash step
    pool = np.zeros((n, low.shape[0]), np.int64)
    pool[0], pool[1] = low, high  # the words past the seed's are its zero padding
    for i in range(n):  # hash every entropy word into the pool
        v = ((pool[i] ^ steps[i, 0]) * steps[i, 1]) & mask
        pool[i] = v ^ (v >> shift)
    k = n
    for src in range(n):  # mix every word into every other
        for dst in range(n):
            if src != dst:
                v = ((pool[src] ^ steps[k, 0]) * steps[k, 1]) & mask
                v = (mult_l * pool[dst] - mult_r * (v ^ (v >> shift))) & mask
                pool[dst] = v ^ (v >> shift)
                k += 1
    words = np.empty((low.shape[0], n), np.int64)
    for j in range(n):  # 8 hashed 32-bit words cycling over the pool; uint64 j is words 2j, 2j+1
        v = ((pool[(2 * j) % n] ^ steps[k, 0]) * steps[k, 1]) & mask
        first = v ^ (v >> shift)
        v = ((pool[(2 * j + 1) % n] ^ steps[k + 1, 0]) * steps[k + 1, 1]) & mask
        words[:, j] = first | ((v ^ (v >> shift)) << 32)
        k += 2
    return words


# _state_words_batch's table: pool size, mask, the mix's multipliers, the shift, then the hash
# steps' (xor, multiply) pairs: the pool's 16, then the 8 output words'.
_BATCH_TABLE = np.array(
    [_POOL_SIZE, _MASK32, _MIX_MULT_L, _MIX_MULT_R, _XSHIFT]
    + [c for pair in _hash_constants(_INIT_A, _MULT_A, _POOL_SIZE * _POOL_SIZE) for c in pair]
    + [c for pair in _hash_constants(_INIT_B, _MULT_B, 2 * _POOL_SIZE) for c in pair],
    np.int64,
)


def _batch_words(seeds: np.ndarray) -> np.ndarray:
    """The uint64 (len(seeds), 4) state words of uint64 ``seeds``."""
    low = (seeds & np.uint64(_MASK32)).astype(np.int64)
    high = (seeds >> np.uint64(32)).astype(np.int64)
    return _state_words_batch(low, high, _BATCH_TABLE).view(_UINT64)


_fast_ok: bool | None = None  # None until the first int seed checks the fast path
# The state words of seeds just drawn by a ChildSeeds, for generator() to take: a memo of
# _state_words (every entry is that pure function's answer, whoever asks), mostly of one entry.
_AHEAD: dict[int, np.ndarray] = {}
_AHEAD_LIMIT = 64  # entries nobody took (seeds drawn, never seeded with) are dropped past this


def generator(seed: int | None) -> np.random.Generator:
    """A Generator in the state of ``np.random.default_rng(seed)``, made faster for int seeds, and
    faster still when a :class:`ChildSeeds` expected ``seed`` (its words are then computed)."""
    global _fast_ok
    if type(seed) is int and 0 <= seed < _FAST_LIMIT:
        if _fast_ok is None:
            _fast_ok = _fast_path_matches()
        if _fast_ok:
            return _fast_generator(seed, _AHEAD.pop(seed, None))
    return np.random.default_rng(seed)


_SEED_SHIFT = 1  # a 64-bit raw draw, halved: 63 bits, the range of integers(2**63)


def child_seed(rng: np.random.Generator) -> int:
    """``int(rng.integers(2**63))``, the same draw and the same state after it, at a fifth of its cost.

    For ``[0, 2**63)`` NumPy's bounded-integer draw is Lemire's method with range ``2**63``: one
    ``next_uint64`` ``x``, then the high word of ``x * 2**63``, i.e. ``x >> 1``; its rejection
    threshold ``(2**64 - 2**63) % 2**63`` is 0, so it never draws again. ``random_raw`` is that
    ``next_uint64`` for PCG64 (other bit generators' raw words may be 32 bits wide: they keep
    ``integers``). tests/core/test_seeding.py checks draws and states against ``integers``.
    """
    bit_generator = rng.bit_generator
    if type(bit_generator) is _PCG64:
        return bit_generator.random_raw() >> _SEED_SHIFT  # type: ignore[no-any-return]
    return int(rng.integers(2**63))


_DOUBLE_SHIFT, _DOUBLE_SCALE = 11, 1.0 / (1 << 53)  # a double of 53 random bits from a 64-bit word


def uniform_pair(rng: np.random.Generator) -> tuple[float, float]:
    """``tuple(rng.random(2).tolist())``, the same numbers and the same state after, at ~2/3 of its cost.

    For PCG64 NumPy's ``next_double`` is ``(next_uint64 >> 11) * 2**-53`` and ``random(2)`` takes
    two of them; ``random_raw`` is that ``next_uint64`` (as in :func:`child_seed`; the product of
    an int below 2**53 and a power of two is exact in Python too). tests/core/test_seeding.py
    checks the numbers and the states against ``random``.
    """
    bit_generator = rng.bit_generator
    if type(bit_generator) is _PCG64:
        raw = bit_generator.random_raw
        return (raw() >> _DOUBLE_SHIFT) * _DOUBLE_SCALE, (raw() >> _DOUBLE_SHIFT) * _DOUBLE_SCALE
    first, second = rng.random(2).tolist()
    return first, second


class ChildSeeds:
    """``child_seed`` for one env's resets, the state words of the seeds to come computed ahead.

    An env seeds every episode's simulator with a child seed of its own Generator, and reseeding
    costs ~14 µs of Python arithmetic (``_state_words``) per reset. A vectorised batch of them
    costs ~330 µs however small, then ~0.5 µs a seed: it pays only for a parent that goes on
    drawing. So once :data:`FIRST` draws in a row came from the same parent unpredicted, the
    next :data:`FIRST_BATCH` draws are predicted on a copy of the parent (its next raw words) and
    their words computed at once; each batch used up is followed at once by one twice as long,
    up to :data:`BATCH`. A predicted draw leaves its words in :data:`_AHEAD`, where
    :func:`generator` finds them. Nothing depends on the prediction being right: a seed not
    expected (a reseeded parent, a parent drawn from between resets) is computed as before; only
    the cost differs. Misses in a row predict at 32, 64, 128, … of them, so a parent drawn
    from between resets wastes few batches, and a short run (a vector env's N sub-envs reset a
    few times each) none.
    """

    FIRST = 32  # unpredicted draws in a row before the first prediction (a power of two)
    FIRST_BATCH = 64  # the first batch: ~5 µs a seed, the break-even with Python at ~26 used
    BATCH = 1024  # the longest batch (~0.5 µs a seed)

    def __init__(self) -> None:
        self._parent: np.random.Generator | None = None  # the last draw's Generator
        self._expected: list[int] = []  # the seeds predicted next, the next one last
        self._words = np.empty((0, _POOL_SIZE), _UINT64)  # the predicted seeds' words, in draw order
        self._misses = 0  # unpredicted draws in a row from _parent

    def draw(self, rng: np.random.Generator) -> int:
        """The next child seed of ``rng`` (``child_seed(rng)``)."""
        seed = child_seed(rng)
        expected = self._expected
        if rng is self._parent and expected and expected[-1] == seed:
            expected.pop()
            if len(_AHEAD) > _AHEAD_LIMIT:
                _AHEAD.clear()
            _AHEAD[seed] = self._words[len(self._words) - 1 - len(expected)]
            self._misses = 0
            if not expected:  # the batch is used up: the parent goes on drawing, predict twice as many
                self._predict(rng, min(2 * len(self._words), self.BATCH))
            return seed
        if rng is not self._parent:
            self._parent, self._misses = rng, 0
        self._misses += 1
        misses = self._misses
        self._expected = []
        if misses >= self.FIRST and misses & (misses - 1) == 0 and _fast_ok and type(rng.bit_generator) is _PCG64:
            self._predict(rng, self.FIRST_BATCH)
        return seed

    def _predict(self, rng: np.random.Generator, size: int) -> None:
        if not _batch_matches():
            return
        twin = copy.copy(rng.bit_generator)  # the parent's state; drawing from it leaves the parent's
        seeds = twin.random_raw(size) >> np.uint64(_SEED_SHIFT)
        self._words = _batch_words(seeds)
        self._expected = seeds.tolist()[::-1]


_batch_ok: bool | None = None  # whether _state_words_batch passed its check (None: not asked yet)


def _batch_matches() -> bool:
    """Whether the batch kernel gives ``_state_words``'s words on the check seeds (asked once)."""
    global _batch_ok
    if _batch_ok is None:
        got = _batch_words(np.array(_CHECK_SEEDS, np.uint64))
        _batch_ok = all(np.array_equal(row, _state_words(s)) for row, s in zip(got, _CHECK_SEEDS))
    return _batch_ok
