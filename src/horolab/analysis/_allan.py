"""Overlapping Allan and modified Allan deviation of phase data, Greenhall's equivalent
degrees of freedom and chi-squared confidence intervals.

The estimators and their conventions are those of allantools (``oadev``, ``mdev``,
``tdev``, ``edf_greenhall``, ``edf_simple``, ``confidence_interval``), written here with
numpy and scipy.special so that a run loads neither allantools nor scipy.stats (which
take a second or two to import); the tests compare the two on the same data.

References: NIST SP 1065 (Riley 2008) eqs. (11), (14), (15) and Table 5; C. A.
Greenhall and W. J. Riley, "Uncertainty of stability variances based on finite
differences", 35th PTTI Meeting (2003/2004), eqs. (7)-(10) and Tables 1-3.
"""

from __future__ import annotations

import math

import numpy as np

#: Longest sum written out term by term in Greenhall's EDF (his ``J_max``).
J_MAX = 100
#: Greenhall's Tables 1 (modified variances) and 2 (unmodified) for the Allan family
#: (d = 2): ``alpha -> (a0, a1)``.
_TABLE1_D2 = {
    2: (7.0 / 9.0, 1.0 / 2.0),
    1: (0.997, 0.616),
    0: (1.033, 0.607),
    -1: (1.048, 0.534),
    -2: (1.302, 0.535),
}
_TABLE2_D2 = {
    2: (35.0 / 18.0, 1.0),
    1: (790.0, 410.0),
    0: (2.0 / 3.0, 1.0 / 3.0),
    -1: (0.852, 0.375),
    -2: (1.079, 0.368),
}
#: Table 3 (alpha = 1, d = 2): ``(b0, b1)``.
_TABLE3_D2 = (15.23, 12.0)


class EdfUndefined(ValueError):
    """Greenhall's EDF has no formula for this case (the caller falls back)."""


def _split(ms: np.ndarray, rate: float) -> tuple[np.ndarray, np.ndarray]:
    """Averaging factors and their taus as allantools forms them: ``m = round(tau rate)``,
    ``tau = m / rate``."""
    m = np.unique(np.round(np.asarray(ms, dtype=np.float64)))
    m = m[m > 0]
    return m, m / float(rate)


def oadev(x: np.ndarray, ms: np.ndarray, rate: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Overlapping Allan deviation of phase ``x`` at averaging factors ``ms``.

    Parameters
    ----------
    x : ndarray
        Phase in s, one sample every ``1 / rate`` s.
    ms : ndarray of int
        Averaging factors (below ``len(x)``).
    rate : float
        Sample rate in Hz.

    Returns
    -------
    taus, dev, n : ndarray
        Averaging times in s, the deviation (dimensionless) and the number of terms;
        factors that leave fewer than two terms are dropped.
    """
    return _per_factor(x, ms, rate, _oadev_one)


def _per_factor(x: np.ndarray, ms: np.ndarray, rate: float, one) -> tuple:
    """``one(x, m, tau, rate) -> (dev, n)`` at each averaging factor of ``ms`` (as allantools
    forms them); factors that leave fewer than two terms are dropped."""
    m_all, taus = _split(ms, rate)
    dev = np.zeros(m_all.size)
    ns = np.zeros(m_all.size)
    for j, mf in enumerate(m_all):
        dev[j], ns[j] = one(x, int(mf), taus[j], rate)
    keep = ns > 1
    return taus[keep], dev[keep], ns[keep]


def _oadev_one(x: np.ndarray, m: int, tau: float, rate: float) -> tuple[float, int]:
    """The overlapping Allan deviation at factor ``m`` (NIST SP 1065 eq. 11), its terms."""
    n = max(0, x.size - 2 * m)
    v = x[2 * m : 2 * m + n] - 2 * x[m : m + n] + x[:n]
    s = np.sum(v * v)
    n = max(n, 1)
    return np.sqrt(s / (2.0 * n)) / m * rate, n


def mdev(x: np.ndarray, ms: np.ndarray, rate: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Modified Allan deviation of phase ``x`` (NIST SP 1065 eq. 14), one running sum
    per averaging factor; arguments and returns as for :func:`oadev`."""
    return _per_factor(x, ms, rate, _mdev_one)


def _mdev_one(x: np.ndarray, m: int, tau: float, rate: float) -> tuple[float, int]:
    """The modified Allan deviation at factor ``m`` (NIST SP 1065 eq. 14), its terms."""
    n_x = x.size
    # the first inner sum (j = 0), then each next one by adding its change
    e0 = max(0, min(m, n_x - 2 * m))
    v = np.sum(x[2 * m : 2 * m + e0] - 2 * x[m : m + e0] + x[:e0])
    s = v * v
    e = max(0, n_x - 3 * m)
    n = e + 1
    step = x[3 * m : 3 * m + e] - 3 * x[2 * m : 2 * m + e] + 3 * x[m : m + e] - x[:e]
    v_arr = v + np.cumsum(step)
    s = s + np.sum(v_arr * v_arr)
    s /= 2.0 * m * m * tau * tau * n
    return np.sqrt(s), n


def _sw(t: np.ndarray, alpha: int) -> np.ndarray:
    """Greenhall's eq. (7)."""
    if alpha in (2, 0, -2, -4):
        p = {2: 1, 0: 3, -2: 5, -4: 7}[alpha]
        out = np.abs(t**p)
        return -out if alpha == 2 else out
    if alpha in (1, -1, -3):
        p = {1: 2, -1: 4, -3: 6}[alpha]
        with np.errstate(divide="ignore", invalid="ignore"):
            out = t**p * np.log(np.abs(t))
        return np.where(t == 0, 0.0, out)
    raise EdfUndefined(f"no Greenhall sw for alpha = {alpha}")


def _sx(t: np.ndarray, f: float, alpha: int) -> np.ndarray:
    """Greenhall's eq. (8); ``f = inf`` is the limit of an unmodified variance."""
    if f == math.inf:
        return _sw(t, alpha + 2)
    a = 2 * _sw(t, alpha)
    b = _sw(t - 1.0 / float(f), alpha)
    c = _sw(t + 1.0 / float(f), alpha)
    return f**2 * (a - b - c)


def _sz(t: np.ndarray, f: float, alpha: int) -> np.ndarray:
    """Greenhall's eq. (9) for second differences (d = 2)."""
    a = 6 * _sx(t, f, alpha)
    b = 4 * _sx(t - 1.0, f, alpha)
    c = 4 * _sx(t + 1.0, f, alpha)
    dd = _sx(t - 2.0, f, alpha)
    e = _sx(t + 2.0, f, alpha)
    return a - b - c + dd + e


def _basic_sum(j_top: float, big_m: float, s: float, f: float, alpha: int) -> float:
    """Greenhall's eq. (10)."""
    first = float(_sz(np.array([0.0]), f, alpha)[0]) ** 2
    jj = float(j_top)
    second = (1 - jj / float(big_m)) * float(_sz(np.array([jj / float(s)]), f, alpha)[0]) ** 2
    j = np.arange(1, int(j_top), dtype=np.float64)
    third = float(np.sum(2 * (1.0 - j / float(big_m)) * _sz(j / float(s), f, alpha) ** 2))
    return first + second + third


def _sz0_sq(f: float, alpha: int) -> float:
    return float(_sz(np.array([0.0]), f, alpha)[0]) ** 2


def edf_greenhall(alpha: int, m: int, n: int, modified: bool) -> float:
    """Greenhall's equivalent degrees of freedom of the overlapping Allan (or, with
    ``modified``, modified Allan) variance at averaging factor ``m`` of ``n`` phase
    points, for power-law noise ``alpha`` (2 ... -2).

    Raises
    ------
    EdfUndefined
        Where the formula does not apply (alpha outside 2 ... -2, white PM with too
        few terms): the caller uses the simple formulas instead.
    """
    d = 2
    if alpha not in _TABLE1_D2:
        raise EdfUndefined(f"Greenhall's EDF is tabulated for alpha = 2 ... -2; got {alpha}")
    f = 1 if modified else int(m)
    s = int(m)
    big_l = m / f + m * d
    big_m = 1 + np.floor(s * (n - big_l) / m)
    j_top = min(big_m, (d + 1) * s)
    r = big_m / s
    with np.errstate(divide="ignore", invalid="ignore", over="ignore"):
        if modified:
            if j_top <= J_MAX:
                inv = (1.0 / (_sz0_sq(1, alpha) * big_m)) * _basic_sum(j_top, big_m, s, 1, alpha)
            elif r > d + 1:
                a0, a1 = _TABLE1_D2[alpha]
                inv = (1.0 / r) * (a0 - a1 / r)
            else:
                mp = J_MAX / r
                inv = (1.0 / (_sz0_sq(f, alpha) * J_MAX)) * _basic_sum(J_MAX, J_MAX, mp, 1, alpha)
        elif alpha <= 0:
            if j_top <= J_MAX:
                mp = m if m * (d + 1) <= J_MAX else math.inf
                inv = (1.0 / (_sz0_sq(mp, alpha) * big_m)) * _basic_sum(j_top, big_m, s, mp, alpha)
            elif r > d + 1:
                a0, a1 = _TABLE2_D2[alpha]
                inv = (1.0 / r) * (a0 - a1 / r)
            else:
                mp = J_MAX / r
                inv = (1.0 / (_sz0_sq(math.inf, alpha) * J_MAX)) * _basic_sum(
                    J_MAX, J_MAX, mp, math.inf, alpha
                )
        elif alpha == 1:
            b0, b1 = _TABLE3_D2
            if j_top <= J_MAX:
                inv = (1.0 / (_sz0_sq(m, 1) * big_m)) * _basic_sum(j_top, big_m, s, m, 1)
            elif r > d + 1:
                a0, a1 = _TABLE2_D2[alpha]
                inv = (1.0 / ((b0 + b1 * np.log(m)) ** 2 * r)) * (a0 - a1 / r)
            else:
                mp = J_MAX / r
                inv = (1.0 / ((b0 + b1 * np.log(m)) ** 2 * J_MAX)) * _basic_sum(
                    J_MAX, J_MAX, mp, mp, 1
                )
        elif alpha == 2:
            if np.ceil(r) <= d:
                raise EdfUndefined("Greenhall's EDF for white PM needs more terms")
            a0 = math.comb(4 * d, 2 * d) / math.comb(2 * d, d) ** 2
            inv = (1.0 / big_m) * (a0 - (d / 2.0) / r)
        else:
            raise EdfUndefined(f"no Greenhall EDF for alpha = {alpha}")
        return float(1.0 / np.float64(inv))


def edf_simple(n: int, m: int, alpha: int) -> float:
    """The simple EDF formulas of NIST SP 1065 Table 5 (``n - 1`` for other noises)."""
    big_n, mm = float(n), float(m)
    if alpha == 2:
        return (big_n + 1) * (big_n - 2 * mm) / (2 * (big_n - mm))
    if alpha == 0:
        return ((3 * (big_n - 1) / (2 * mm)) - (2 * (big_n - 2) / big_n)) * (
            (4 * mm**2) / ((4 * mm**2) + 5)
        )
    if alpha == 1:
        a = (big_n - 1) / (2 * mm)
        b = (2 * mm + 1) * (big_n - 1) / 4
        return float(np.exp(np.sqrt(np.log(a) * np.log(b))))
    if alpha == -1:
        if mm == 1:
            return 2 * (big_n - 2) / (2.3 * big_n - 4.9)
        return 5 * big_n**2 / (4 * mm * (big_n + (3 * mm)))
    if alpha == -2:
        a = (big_n - 2) / (mm * (big_n - 3) ** 2)
        return a * ((big_n - 1) ** 2 - 3 * mm * (big_n - 1) + 4 * mm**2)
    return big_n - 1


def confidence_intervals(
    dev: np.ndarray, edf: np.ndarray, confidence: float
) -> tuple[np.ndarray, np.ndarray]:
    """Chi-squared interval of each deviation (NIST SP 1065 eq. 45), two-sided at
    ``confidence``: ``(low, high)``."""
    from scipy.special import gammaincinv  # chi2.ppf(q, k) = 2 P^-1(k / 2, q)

    ci_l = min(abs(confidence), abs(confidence - 1)) / 2
    ci_h = 1 - ci_l
    edf = np.asarray(edf, dtype=np.float64)
    chi2_l = 2 * gammaincinv(edf / 2, ci_l)
    chi2_h = 2 * gammaincinv(edf / 2, ci_h)
    variance = np.asarray(dev, dtype=np.float64) ** 2
    return np.sqrt(edf * variance / chi2_h), np.sqrt(edf * variance / chi2_l)
