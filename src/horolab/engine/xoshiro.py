"""xoshiro256++ (Blackman & Vigna 2018): the per-clock generator, as straight-line code.

256-bit state, period 2²⁵⁶ − 1; a step is a handful of additions, shifts, rotations
and exclusive-ors on four 64-bit words, so a loop over clocks vectorises. The state
is seeded from a numpy ``Generator``, so the seed a run records determines it.
"""

from __future__ import annotations

import numpy as np
from numba import njit

#: words of generator state per clock
STATE_WORDS = 4
TWO_M53 = 2.0**-53

_U11 = np.uint64(11)
_U17 = np.uint64(17)
_U23 = np.uint64(23)
_U41 = np.uint64(41)
_U45 = np.uint64(45)
_U19 = np.uint64(19)

_FLAGS = {"cache": True, "nogil": True, "inline": "always", "error_model": "numpy"}


def seed_state(rng: np.random.Generator) -> np.ndarray:
    """Four xoshiro256++ state words drawn from ``rng`` (never all zero)."""
    while True:
        s = rng.integers(0, 2**64, size=STATE_WORDS, dtype=np.uint64, endpoint=False)
        if s.any():
            return s


@njit(**_FLAGS)
def next_word(s0, s1, s2, s3):
    """One xoshiro256++ step: (output, new state words)."""
    x = s0 + s3
    out = ((x << _U23) | (x >> _U41)) + s0
    t = s1 << _U17
    s2 ^= s0
    s3 ^= s1
    s1 ^= s2
    s0 ^= s3
    s2 ^= t
    s3 = (s3 << _U45) | (s3 >> _U19)
    return out, s0, s1, s2, s3


@njit(**_FLAGS)
def unit(w):
    """The uniform in [0, 1) of a word: its top 53 bits × 2⁻⁵³."""
    return float(np.int64(w >> _U11)) * TWO_M53
