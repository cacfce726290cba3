"""Zero-phase IIR filtering of one channel: a numba kernel that gives scipy's numbers.

:func:`scipy.signal.sosfiltfilt` on a long 1-D signal spends its time in five copies of
the signal (the odd extension, two filter outputs, two reversals) and in a per-sample
loop that reads the filter state from memory. :func:`sosfiltfilt` here does the same
arithmetic, in the same order — extend the ends by odd reflection, filter forward from
the steady state of the first sample, then backward from that of the last, each
section in direct form II transposed — in one buffer, with the state in registers. The
result is bit for bit that of scipy (``tests/test_audio_kernels.py`` compares them),
about twice as fast, and allocates one array instead of five.

A recursive filter is a chain: each output waits for the one before, so one signal
cannot go faster than the latency of that chain (~4 ns a sample and direction here).
Independent signals can: :class:`Lanes` filters up to :data:`LANES` blocks of equal
length side by side, one *lane* each (lane index innermost, so the compiler puts the
lanes in vector registers), each lane with exactly the arithmetic of
:func:`sosfiltfilt`: the same numbers again, about twice as fast. Its buffers live as
long as it does: a fresh 28 MB array per group costs more in page faults on this
kind of virtual machine than the filter itself.

The kernels compile on first use and are cached beside this file.
"""

from __future__ import annotations

import numpy as np

_ZI: dict[bytes, np.ndarray] = {}
_KERNEL = None
_LANE_KERNELS = None

#: Blocks filtered side by side by :class:`Lanes` (8 doubles: two AVX2 registers).
LANES = 8


def _steady_state(sos: np.ndarray) -> np.ndarray:
    """scipy's ``sosfilt_zi(sos)`` (a linear solve per section), kept per filter."""
    key = sos.tobytes()
    zi = _ZI.get(key)
    if zi is None:
        from scipy import signal

        zi = np.ascontiguousarray(signal.sosfilt_zi(sos), dtype=np.float64)
        _ZI[key] = zi
    return zi


def _kernel():
    global _KERNEL
    if _KERNEL is None:
        import numba

        @numba.njit(cache=True, nogil=True)
        def filtfilt_odd(sos, zi, x, padlen):  # pragma: no cover - compiled
            n = x.size
            p = padlen
            ext = np.empty(n + 2 * p)
            x0 = x[0]
            xl = x[n - 1]
            for i in range(p):
                ext[i] = 2.0 * x0 - x[p - i]
            for i in range(n):
                ext[p + i] = x[i]
            for i in range(p):
                ext[p + n + i] = 2.0 * xl - x[n - 2 - i]
            m = ext.size
            ns = sos.shape[0]
            if ns == 2:
                b00, b01, b02 = sos[0, 0], sos[0, 1], sos[0, 2]
                a01, a02 = sos[0, 4], sos[0, 5]
                b10, b11, b12 = sos[1, 0], sos[1, 1], sos[1, 2]
                a11, a12 = sos[1, 4], sos[1, 5]
                # forward from the steady state of the first sample, then backward
                # from that of the last output (the branch on the direction is
                # invariant in the loop, which the compiler takes out of it)
                for direction in range(2):
                    e = ext[0] if direction == 0 else ext[m - 1]
                    z00, z01 = zi[0, 0] * e, zi[0, 1] * e
                    z10, z11 = zi[1, 0] * e, zi[1, 1] * e
                    for j in range(m):
                        i = j if direction == 0 else m - 1 - j
                        xc = ext[i]
                        xn = b00 * xc + z00
                        z00 = b01 * xc - a01 * xn + z01
                        z01 = b02 * xc - a02 * xn
                        xc = xn
                        xn = b10 * xc + z10
                        z10 = b11 * xc - a11 * xn + z11
                        z11 = b12 * xc - a12 * xn
                        ext[i] = xn
            else:
                z = np.empty((ns, 2))
                for direction in range(2):
                    e = ext[0] if direction == 0 else ext[m - 1]
                    for s in range(ns):
                        z[s, 0] = zi[s, 0] * e
                        z[s, 1] = zi[s, 1] * e
                    for j in range(m):
                        i = j if direction == 0 else m - 1 - j
                        xc = ext[i]
                        for s in range(ns):
                            xn = sos[s, 0] * xc + z[s, 0]
                            z[s, 0] = sos[s, 1] * xc - sos[s, 4] * xn + z[s, 1]
                            z[s, 1] = sos[s, 2] * xc - sos[s, 5] * xn
                            xc = xn
                        ext[i] = xc
            return ext[p : p + n]

        _KERNEL = filtfilt_odd
    return _KERNEL


def sosfiltfilt(sos: np.ndarray, x: np.ndarray, padlen: int) -> np.ndarray:
    """``scipy.signal.sosfiltfilt(sos, x, padlen=padlen)`` for a 1-D signal, same numbers.

    Parameters
    ----------
    sos : second-order sections, shape (sections, 6), ``a0 = 1`` (as scipy designs them).
    x : the signal, 1-D; 0 < ``padlen`` < ``x.size`` (odd extension at both ends).
    """
    sos = np.ascontiguousarray(sos, dtype=np.float64)
    x = np.ascontiguousarray(x, dtype=np.float64)
    if x.ndim != 1 or not 0 < padlen < x.size:
        raise ValueError("sosfiltfilt: a 1-D signal longer than padlen > 0")
    return _kernel()(sos, _steady_state(sos), x, int(padlen))


def _lane_kernels():
    global _LANE_KERNELS
    if _LANE_KERNELS is None:
        import numba

        # three functions, each compiled on its own: every loop stays vectorised
        @numba.njit(cache=True, nogil=True)
        def to_lanes(xs, k_n, p, ext):  # pragma: no cover - compiled
            n = xs.shape[1]
            for i in range(p):  # odd extension at both ends, as scipy's odd_ext
                for k in range(k_n):
                    ext[i, k] = 2.0 * xs[k, 0] - xs[k, p - i]
            for i in range(n):  # one sequential stream per lane
                for k in range(k_n):
                    ext[p + i, k] = xs[k, i]
            for i in range(p):
                for k in range(k_n):
                    ext[p + n + i, k] = 2.0 * xs[k, n - 1] - xs[k, n - 2 - i]

        @numba.njit(cache=True, nogil=True)
        def biquads(sos, zi, ext, m, edge, step, z):  # pragma: no cover - compiled
            k_n = ext.shape[1]
            b00, b01, b02 = sos[0, 0], sos[0, 1], sos[0, 2]
            a01, a02 = sos[0, 4], sos[0, 5]
            b10, b11, b12 = sos[1, 0], sos[1, 1], sos[1, 2]
            a11, a12 = sos[1, 4], sos[1, 5]
            for k in range(k_n):  # the steady state of the edge sample
                e = ext[edge, k]
                z[0, k] = zi[0, 0] * e
                z[1, k] = zi[0, 1] * e
                z[2, k] = zi[1, 0] * e
                z[3, k] = zi[1, 1] * e
            z00, z01, z10, z11 = z[0], z[1], z[2], z[3]
            for j in range(m):
                row = ext[edge + step * j]
                for k in range(k_n):
                    xc = row[k]
                    xn = b00 * xc + z00[k]
                    z00[k] = b01 * xc - a01 * xn + z01[k]
                    z01[k] = b02 * xc - a02 * xn
                    xc = xn
                    xn = b10 * xc + z10[k]
                    z10[k] = b11 * xc - a11 * xn + z11[k]
                    z11[k] = b12 * xc - a12 * xn
                    row[k] = xn

        @numba.njit(cache=True, nogil=True)
        def from_lanes(ext, k_n, p, out):  # pragma: no cover - compiled
            n = out.shape[1]
            for i in range(n):
                for k in range(k_n):
                    out[k, i] = ext[p + i, k]

        _LANE_KERNELS = (to_lanes, biquads, from_lanes)
    return _LANE_KERNELS


class Lanes:
    """:func:`sosfiltfilt` of up to :data:`LANES` equal-length signals at once, same numbers.

    For a two-section filter (the 4th-order high-pass). The buffers are kept from one
    call to the next while the signals keep their length, the output too: what a call
    returns is overwritten two calls later (copy it to keep it longer).
    """

    def __init__(self, sos: np.ndarray, padlen: int) -> None:
        self.sos = np.ascontiguousarray(sos, dtype=np.float64)
        if self.sos.shape[0] != 2:
            raise ValueError("Lanes: a filter of two second-order sections")
        self.zi = _steady_state(self.sos)
        self.padlen = int(padlen)
        self._n = -1

    def __call__(self, xs: list[np.ndarray]) -> np.ndarray:
        """The filtered signals, one row each (valid until the call after next)."""
        k_n, n, p = len(xs), xs[0].size, self.padlen
        if not 1 <= k_n <= LANES or any(x.ndim != 1 or x.size != n for x in xs):
            raise ValueError(f"Lanes: 1 to {LANES} 1-D signals of one length")
        if not 0 < p < n:
            raise ValueError("Lanes: signals longer than padlen > 0")
        if n != self._n:
            self._n = n
            self._in = np.empty((LANES, n))
            self._ext = np.empty((n + 2 * p, LANES))
            self._z = np.empty((4, LANES))
            self._out = [np.empty((LANES, n)), np.empty((LANES, n))]
            self._turn = 0
        to_lanes, biquads, from_lanes = _lane_kernels()
        for k, x in enumerate(xs):
            self._in[k] = x
        ext = self._ext if k_n == LANES else self._ext[:, :k_n]
        ext = np.ascontiguousarray(ext) if k_n != LANES else ext
        to_lanes(self._in, k_n, p, ext)
        m = n + 2 * p
        biquads(self.sos, self.zi, ext, m, 0, 1, self._z[:, :k_n].copy())
        biquads(self.sos, self.zi, ext, m, m - 1, -1, self._z[:, :k_n].copy())
        self._turn ^= 1
        out = self._out[self._turn][:k_n]
        from_lanes(ext, k_n, p, out)
        return out
