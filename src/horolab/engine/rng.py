"""Per-clock random streams that the kernels draw in place: xoshiro256++ and Box–Muller.

Each clock owns a xoshiro256++ generator (Blackman & Vigna 2018; 256-bit state,
period 2²⁵⁶ − 1) whose four state words are drawn from the clock's numpy
``Generator`` — so the seed a run records still determines everything. The lane
kernel (:mod:`horolab.engine.lanes`) advances every clock's generator in the same
vectorised loop as its dynamics; :func:`fill_raw` produces the very same stream into
an array, for the event scheme, the naive reference and the tests.

The stream of one clock, word by word (``w_0, w_1, …`` = successive outputs):

* **uniforms** (Maxwell–Boltzmann, gas table): ``u_i = (w_i >> 11)·2⁻⁵³`` ∈ [0, 1);
* **normals**, in Box–Muller pairs from two words: ``U = ((w_{2k} >> 11) + 1)·2⁻⁵³``
  ∈ (0, 1], ``R = √(−2 ln U)``, and an angle θ = q·π/2 + φ with quadrant
  ``q = w_{2k+1} & 3`` and φ = π/2·((w_{2k+1} >> 11)·2⁻⁵³ − ½) ∈ [−π/4, π/4);
  ``z_{2k} = R cos θ``, ``z_{2k+1} = R sin θ``. θ is uniform on the circle, so the
  pair is two independent standard normals (exact transform; tails to
  √(−2 ln 2⁻⁵³) = 8.57σ).
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from .vecmath import log_pos, sincos_quarter, sqrt

#: words of generator state per clock
STATE_WORDS = 4
TWO_M53 = 2.0**-53
HALF_PI = 0.5 * math.pi

_U11 = np.uint64(11)
_U17 = np.uint64(17)
_U23 = np.uint64(23)
_U41 = np.uint64(41)
_U45 = np.uint64(45)
_U19 = np.uint64(19)
_ZERO_U = np.uint64(0)
_ONE_U = np.uint64(1)
_TWO_U = np.uint64(2)
_ONE = np.int64(1)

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


@njit(**_FLAGS)
def normal_pair(w_radius, w_angle):
    """Box–Muller: two independent standard normals from two words (module docstring)."""
    u = float(np.int64(w_radius >> _U11) + _ONE) * TWO_M53
    rad = sqrt(-2.0 * log_pos(u))
    sn, cs = sincos_quarter(HALF_PI * (unit(w_angle) - 0.5))
    # rotate (cos φ, sin φ) by q = w_angle & 3 quarter turns: a quarter turn for the
    # low bit, a half turn (negation) for the next (selects, not a switch)
    odd = (w_angle & _ONE_U) != _ZERO_U
    half = (w_angle & _TWO_U) != _ZERO_U
    c = -sn if odd else cs
    s = cs if odd else sn
    c = -c if half else c
    s = -s if half else s
    return rad * c, rad * s


@njit(cache=True, nogil=True, error_model="numpy")
def fill_raw(state, kind, out):
    """Fill ``out`` with the stream's next ``len(out)`` raw numbers; advance ``state``.

    ``state``: uint64[4] (updated). ``kind``: 0 zeros (no words used), 1 normals,
    2 uniforms. Normals start a fresh pair at every call: call with even lengths
    (the drivers do) to keep a stream identical to the lane kernel's.
    """
    s0, s1, s2, s3 = state[0], state[1], state[2], state[3]
    n = out.shape[0]
    if kind == 0:
        out[:] = 0.0
    elif kind == 1:
        for i in range(0, n, 2):
            w_r, s0, s1, s2, s3 = next_word(s0, s1, s2, s3)
            w_a, s0, s1, s2, s3 = next_word(s0, s1, s2, s3)
            z0, z1 = normal_pair(w_r, w_a)
            out[i] = z0
            if i + 1 < n:
                out[i + 1] = z1
    else:
        for i in range(n):
            w, s0, s1, s2, s3 = next_word(s0, s1, s2, s3)
            out[i] = unit(w)
    state[0], state[1], state[2], state[3] = s0, s1, s2, s3
