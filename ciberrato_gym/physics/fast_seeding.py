"""SeedSequence's 4 PCG64 state words compiled with numba (the ``fast`` extra; imports numba).

:mod:`~ciberrato_gym.physics.seeding` computes ``SeedSequence(seed).generate_state(4, np.uint64)``
in Python integer arithmetic (~15 µs, most of a fast env's reset seeding); this is the same
algorithm (NEP 19's ``mix_entropy`` then ``generate_state``) as one compiled loop (~0.5 µs),
used by simulators with compiled sensing (``fast=True``). Its hash constants come in as a table
built by ``seeding`` (``cache=True`` keeps the machine code for the next process and checks
only this file, so no other module's constant is read as a global). Python ints become int64
here: a product of two 32-bit words wraps modulo 2**64, which keeps its low 32 bits, the only
ones SeedSequence's 32-bit arithmetic keeps. ``seeding`` checks this kernel against its own
words on a few seeds before using it; tests/core/test_seeding.py checks it on many.
"""

from __future__ import annotations

import numba  # type: ignore[import-untyped,import-not-found,unused-ignore]
import numpy as np

# The constants table (one array: each array argument costs the call ~0.4 µs of type checks):
# pool size, 32-bit mask, the mix's two multipliers, the shift, then from TABLE on the (xor,
# multiply) pairs of the pool's 16 hash steps, then those of the 8 output words' steps.
POOL, MASK, MIX_L, MIX_R, SHIFT, TABLE = range(6)


@numba.njit(cache=True)
def state_words(low: int, high: int, params: np.ndarray, words: np.ndarray) -> None:
    """The 4 uint64 ``words`` for the seed ``high * 2**32 + low`` (both words < 2**32; a zero
    ``high`` is the one-word seed's zero padding), with the constants table ``params``. Filled,
    not returned: a returned array costs the call ~1.4 µs."""
    n, mask, shift = params[POOL], params[MASK], params[SHIFT]
    mix = params[TABLE : TABLE + 2 * n * n].reshape((n * n, 2))
    out = params[TABLE + 2 * n * n :].reshape((2 * n, 2))
    pool = np.zeros(n, np.int64)
    pool[0], pool[1] = low, high
    for i in range(n):  # hash every entropy word (and the zero padding) into the pool
        v = ((pool[i] ^ mix[i, 0]) * mix[i, 1]) & mask
        pool[i] = v ^ (v >> shift)
    k = n
    for src in range(n):  # mix every word into every other
        for dst in range(n):
            if src != dst:
                v = ((pool[src] ^ mix[k, 0]) * mix[k, 1]) & mask
                v = (params[MIX_L] * pool[dst] - params[MIX_R] * (v ^ (v >> shift))) & mask
                pool[dst] = v ^ (v >> shift)
                k += 1
    for j in range(n):  # 8 hashed 32-bit words, cycling over the pool; uint64 j is words 2j, 2j+1
        v = ((pool[(2 * j) % n] ^ out[2 * j, 0]) * out[2 * j, 1]) & mask
        lo = v ^ (v >> shift)
        v = ((pool[(2 * j + 1) % n] ^ out[2 * j + 1, 0]) * out[2 * j + 1, 1]) & mask
        words[j] = np.uint64(lo) | (np.uint64(v ^ (v >> shift)) << np.uint64(32))
