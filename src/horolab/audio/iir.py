"""Zero-phase IIR filtering of one channel: a numba kernel that gives scipy's numbers.

:func:`scipy.signal.sosfiltfilt` on a long 1-D signal spends its time in five copies of
the signal (the odd extension, two filter outputs, two reversals) and in a per-sample
loop that reads the filter state from memory. :func:`sosfiltfilt` here does the same
arithmetic, in the same order — extend the ends by odd reflection, filter forward from
the steady state of the first sample, then backward from that of the last, each
section in direct form II transposed — in one buffer, with the state in registers. The
result is bit for bit that of scipy (``tests/test_audio_kernels.py`` compares them),
about twice as fast, and allocates one array instead of five.

The kernel compiles on first use and is cached beside this file.
"""

from __future__ import annotations

import numpy as np

_ZI: dict[bytes, np.ndarray] = {}
_KERNEL = None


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
                # forward, from the steady state of the first sample
                e = ext[0]
                z00, z01 = zi[0, 0] * e, zi[0, 1] * e
                z10, z11 = zi[1, 0] * e, zi[1, 1] * e
                for i in range(m):
                    xc = ext[i]
                    xn = b00 * xc + z00
                    z00 = b01 * xc - a01 * xn + z01
                    z01 = b02 * xc - a02 * xn
                    xc = xn
                    xn = b10 * xc + z10
                    z10 = b11 * xc - a11 * xn + z11
                    z11 = b12 * xc - a12 * xn
                    ext[i] = xn
                # backward, from the steady state of the last output
                e = ext[m - 1]
                z00, z01 = zi[0, 0] * e, zi[0, 1] * e
                z10, z11 = zi[1, 0] * e, zi[1, 1] * e
                for i in range(m - 1, -1, -1):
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
