"""xoshiro256++ (Blackman & Vigna 2018): the per-clock generator, as straight-line code.

256-bit state, period 2²⁵⁶ − 1; a step is a handful of additions, shifts, rotations
and exclusive-ors on four 64-bit words, so a loop over clocks vectorises. The state
is seeded from a numpy ``Generator``, so the seed a run records determines it.
"""

from __future__ import annotations

import numpy as np
from numba import njit

from .vecmath import biased_float, fma

#: words of generator state per clock
STATE_WORDS = 4
TWO_M53 = 2.0**-53

_U11 = np.uint64(11)
_U17 = np.uint64(17)
_U23 = np.uint64(23)
_U41 = np.uint64(41)
_U45 = np.uint64(45)
_U19 = np.uint64(19)
_U32 = np.uint64(32)
_LOW21 = np.uint64((1 << 21) - 1)
TWO_52 = 2.0**52
TWO_21 = 2.0**21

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
    """The uniform in [0, 1) of a word: its top 53 bits × 2⁻⁵³.

    The 53-bit integer is converted exactly in two parts of 32 and 21 bits, each by
    :func:`~horolab.engine.vecmath.biased_float`; the fused multiply-add of the parts is
    exact, the integer being below 2⁵³."""
    hi = biased_float(w >> _U32) - TWO_52
    lo = biased_float((w >> _U11) & _LOW21) - TWO_52
    return fma(hi, TWO_21, lo) * TWO_M53
