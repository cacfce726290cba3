"""Per-clock random streams that the kernels draw in place: xoshiro256++ and a ziggurat.

Each clock owns a xoshiro256++ generator (:mod:`horolab.engine.xoshiro`) whose four
state words are drawn from the clock's numpy ``Generator`` — so the seed a run
records still determines everything. The lane kernel (:mod:`horolab.engine.lanes`)
advances every clock's generator in the same vectorised loop as its dynamics;
:func:`fill_raw` produces the very same stream into an array, for the event scheme,
the naive reference and the tests.

The stream of one clock, word by word (``w_0, w_1, …`` = successive outputs):

* **uniforms** (Maxwell–Boltzmann, gas table): ``u_i = (w_i >> 11)·2⁻⁵³`` ∈ [0, 1);
* **normals**: the exact ziggurat of :mod:`horolab.engine.ziggurat`, one word per
  normal for 99.88 % of them, further words for the rest.

The lane kernel does the ziggurat's first test in its vector loop and marks a word
that fails it with a NaN; the event pass finishes that draw with
:func:`~horolab.engine.ziggurat.normal_slow` from the lane's own generator, as the
scalar paths do, so every path gives the same numbers.
"""

from __future__ import annotations

from numba import njit

from .xoshiro import STATE_WORDS, next_word, seed_state, unit
from .ziggurat import normal, normal_fast, normal_slow

__all__ = [
    "STATE_WORDS",
    "fill_raw",
    "next_word",
    "normal",
    "normal_fast",
    "normal_slow",
    "seed_state",
    "unit",
]


@njit(cache=True, nogil=True, error_model="numpy")
def fill_raw(state, kind, out):
    """Fill ``out`` with the stream's next ``len(out)`` raw numbers; advance ``state``.

    ``state``: uint64[4] (updated). ``kind``: 0 zeros (no words used), 1 normals,
    2 uniforms.
    """
    s0, s1, s2, s3 = state[0], state[1], state[2], state[3]
    n = out.shape[0]
    if kind == 0:
        out[:] = 0.0
    elif kind == 1:
        for i in range(n):
            w, s0, s1, s2, s3 = next_word(s0, s1, s2, s3)
            out[i], s0, s1, s2, s3 = normal(w, s0, s1, s2, s3)
    else:
        for i in range(n):
            w, s0, s1, s2, s3 = next_word(s0, s1, s2, s3)
            out[i] = unit(w)
    state[0], state[1], state[2], state[3] = s0, s1, s2, s3
