"""xoshiro256++ pseudo-random generator for the ESMC kernels.

One generator state is a ``numpy.uint64`` array of shape ``(4,)``; each replica owns
its own state, so replicas run in parallel threads without sharing anything mutable.

* :func:`next_u64` / :func:`next_double` are ``@njit(inline='always')`` and advance a
  state array in place (usable from other jitted code, and callable from Python).
* :func:`xo_next` is the register form used in hot loops: it takes and returns the four
  state words as scalars, so the state can live in registers for a whole loop.
* :func:`seed_states` derives independent states from one ``numpy.random.SeedSequence``.
* :class:`PyXoshiro256pp` is a pure-Python (arbitrary precision integer) port giving the
  identical bit stream; the slow reference implementation uses it.

Reference: D. Blackman and S. Vigna, "Scrambled linear pseudorandom number generators",
ACM TOMS 47 (2021); https://prng.di.unimi.it/xoshiro256plusplus.c . Doubles are made
from the top 53 bits: ``(x >> 11) * 2**-53``, uniform on ``[0, 1)``.
"""

from __future__ import annotations

import numpy as np
from numba import njit

__all__ = [
    "next_u64",
    "next_double",
    "xo_next",
    "xo_double",
    "seed_states",
    "PyXoshiro256pp",
]

_MASK64 = (1 << 64) - 1
_U17 = np.uint64(17)
_U23 = np.uint64(23)
_U41 = np.uint64(41)
_U45 = np.uint64(45)
_U19 = np.uint64(19)
_U11 = np.uint64(11)
_TWO_M53 = 1.0 / 9007199254740992.0  # 2**-53


@njit(inline="always")
def _rotl(x, k, kc):
    # rotate left by k; kc = 64 - k (both uint64 constants, so no int64 promotion)
    return (x << k) | (x >> kc)


@njit(inline="always")
def xo_next(s0, s1, s2, s3):
    """One xoshiro256++ step on scalar state words.

    Returns ``(x, s0, s1, s2, s3)``: the 64-bit output and the new state words.
    All arguments and results are ``uint64``.
    """
    result = _rotl(s0 + s3, _U23, _U41) + s0
    t = s1 << _U17
    s2 = s2 ^ s0
    s3 = s3 ^ s1
    s1 = s1 ^ s2
    s0 = s0 ^ s3
    s2 = s2 ^ t
    s3 = _rotl(s3, _U45, _U19)
    return result, s0, s1, s2, s3


@njit(inline="always")
def xo_double(s0, s1, s2, s3):
    """Like :func:`xo_next` but returns a double in [0, 1) first: ``(u, s0, s1, s2, s3)``."""
    x, s0, s1, s2, s3 = xo_next(s0, s1, s2, s3)
    return np.float64(x >> _U11) * _TWO_M53, s0, s1, s2, s3


@njit(inline="always")
def next_u64(state):
    """Advance ``state`` (uint64[4]) in place and return the next 64-bit output."""
    x, s0, s1, s2, s3 = xo_next(state[0], state[1], state[2], state[3])
    state[0] = s0
    state[1] = s1
    state[2] = s2
    state[3] = s3
    return x


@njit(inline="always")
def next_double(state):
    """Advance ``state`` in place and return a double uniform on [0, 1) (53 bits)."""
    return np.float64(next_u64(state) >> _U11) * _TWO_M53


def seed_states(seed_sequence, count: int) -> np.ndarray:
    """Independent xoshiro256++ states, shape ``(count, 4)``, dtype uint64.

    Spawns ``count`` children of ``seed_sequence`` (a ``numpy.random.SeedSequence``;
    an int or None is wrapped into one) and takes ``generate_state(4, np.uint64)`` of
    each. Note that spawning advances the parent's spawn counter: calling twice with the
    same SeedSequence object gives new, independent states. An all-zero state (a fixed
    point of the generator; probability 2**-256) is replaced by a fixed non-zero one.
    """
    if not isinstance(seed_sequence, np.random.SeedSequence):
        seed_sequence = np.random.SeedSequence(seed_sequence)
    count = int(count)
    if count < 0:
        raise ValueError(f"'count' must be >= 0: {count}")
    out = np.empty((count, 4), dtype=np.uint64)
    for r, child in enumerate(seed_sequence.spawn(count)):
        st = child.generate_state(4, np.uint64)
        if not np.any(st):
            st = np.array(
                [0x9E3779B97F4A7C15, 0xBF58476D1CE4E5B9, 0x94D049BB133111EB, 0x2545F4914F6CDD1D], dtype=np.uint64
            )
        out[r] = st
    return out


class PyXoshiro256pp:
    """Pure-Python xoshiro256++ on Python integers (same bits as the jitted version).

    ``PyXoshiro256pp(state)`` copies a uint64[4] array (or four ints);
    :meth:`to_array` returns the current state as a uint64[4] array.
    """

    __slots__ = ("s",)

    def __init__(self, state):
        self.s = [int(x) & _MASK64 for x in state]
        if len(self.s) != 4:
            raise ValueError(f"'state' must have 4 words: {len(self.s)}")
        if not any(self.s):
            raise ValueError("'state' must not be all zero")

    def next_u64(self) -> int:
        s = self.s
        s0, s1, s2, s3 = s
        t0 = (s0 + s3) & _MASK64
        result = ((((t0 << 23) | (t0 >> 41)) & _MASK64) + s0) & _MASK64
        t = (s1 << 17) & _MASK64
        s2 ^= s0
        s3 ^= s1
        s1 ^= s2
        s0 ^= s3
        s2 ^= t
        s3 = ((s3 << 45) | (s3 >> 19)) & _MASK64
        s[0], s[1], s[2], s[3] = s0, s1, s2, s3
        return result

    def next_double(self) -> float:
        return (self.next_u64() >> 11) * _TWO_M53

    def to_array(self) -> np.ndarray:
        return np.array(self.s, dtype=np.uint64)
