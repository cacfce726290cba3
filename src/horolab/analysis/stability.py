"""Frequency stability of the clock: Allan, modified Allan and time deviation.

Conventions (the clock is its own sampler: one sample per period)
-----------------------------------------------------------------
* Phase ``x_i = E_T,i`` in seconds, the total error after ``i`` periods (``x_0 = 0``).
  This is the time-and-frequency phase with the opposite sign (a clock whose periods are
  long loses time, ``x_TF = -E_T``); every deviation here is even in ``x``.
* Sample interval ``tau0 = T̄``, the mean period: the samples are one period apart in
  true time. Averaging times are ``tau = m * tau0`` in seconds.
* Fractional frequency ``y_i = (x_{i+1} - x_i) / tau0 = (T_i - T_R) / T̄``. To first
  order in ``sigma_T / T̄`` this is minus the clock's fractional frequency offset
  ``(f_i - f_R) / f_R``.

With this convention ``ADEV^2(tau0) = <(T_{i+1} - T_i)^2> / (2 T̄^2)``, which for
independent periods equals ``sigma_T^2 / T̄^2 = 1 / N``: the paper's accuracy
``N = (T̄ / sigma_T)^2`` is ``1 / ADEV^2(tau0)``. (A frequency offset, i.e. the choice of
``T_R``, drops out of every deviation.)

``adev`` is the *overlapping* Allan deviation (NIST SP 1065 eq. 11, allantools
``oadev``), the estimator SP 1065 recommends; ``mdev`` and ``tdev`` are the modified
Allan and time deviations. Confidence intervals use the noise type identified at each
tau by the lag-1 autocorrelation method (Riley 2004) and Greenhall's equivalent degrees
of freedom (allantools ``edf_greenhall``), chi-squared at the requested confidence.
The estimators are allantools' (same formulas, same conventions), computed in
:mod:`horolab.analysis._allan` with numpy and scipy.special: importing allantools loads
scipy.stats, 1.8 s of a 10⁶-period ``horolab analyze`` that should take 3. allantools
stays the oracle: the tests compare the two on the same data over many lengths,
factors and noise types.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import ArrayLike

from ..errors import HorolabError, require
from ..results import Result
from . import _allan
from ._validate import finite_series, need, optional, period_series, positive

#: Fewest phase points per tau needed to identify the noise type (Riley).
NOISE_ID_MIN_POINTS = 30
#: Default largest averaging factor: (points - 1) / STOP_RATIO (Stable32's stop ratio).
STOP_RATIO = 4
#: Fewest periods for a stability analysis.
MIN_PERIODS = 4
ONE_SIGMA = math.erf(1 / math.sqrt(2))

NOISE_NAMES = {
    2: "white phase (WPM)",
    1: "flicker phase (FPM)",
    0: "white frequency (WFM)",
    -1: "flicker frequency (FFM)",
    -2: "random-walk frequency (RWFM)",
}


def _lag1_acf(x: np.ndarray) -> float:
    d = x - x.mean()
    return float(np.dot(d[:-1], d[1:]) / np.dot(d, d))


def _detrend(x: np.ndarray, deg: int) -> np.ndarray:
    """``x`` less its least-squares polynomial of degree ``deg`` in the sample index."""
    if deg != 2:
        t = np.arange(x.size, dtype=np.float64)
        return x - np.polyval(np.polyfit(t, x, deg), t)
    # the quadratic on the discrete orthogonal polynomials of the grid (1, u, u^2 - c
    # with u centred): three dot products instead of a Vandermonde solve; the same
    # least-squares fit, as well conditioned
    n = x.size
    u = np.arange(n, dtype=np.float64) - (n - 1) / 2.0
    p2 = u * u
    p2 -= p2.mean()
    out = x - x.mean()
    out -= (np.dot(out, u) / np.dot(u, u)) * u
    out -= (np.dot(out, p2) / np.dot(p2, p2)) * p2
    return out


@dataclass(frozen=True, eq=False)
class NoiseId(Result):
    """Power-law noise type at one averaging factor (lag-1 ACF method, Riley 2004).

    ``alpha`` is the exponent of the fractional-frequency spectrum ``S_y(f) ~ f**alpha``:
    2 white phase, 1 flicker phase, 0 white frequency, -1 flicker frequency, -2 random
    walk frequency.
    """

    alpha: int
    alpha_estimate: float
    differences: int
    rho: float

    @property
    def name(self) -> str:
        return NOISE_NAMES.get(self.alpha, f"alpha={self.alpha}")


def identify_noise(phase_s: ArrayLike, af: int = 1, dmax: int = 2) -> NoiseId:
    """Noise type of phase data at averaging factor ``af`` by lag-1 autocorrelation.

    The same algorithm as ``allantools.autocorr_noise_id`` for phase data (decimate by
    ``af``, remove a quadratic, difference until ``rho < 0.25``), vectorised so that it
    takes milliseconds on 10**6 points; the tests check that the two agree.

    Parameters
    ----------
    phase_s : array_like
        Phase (time error) samples in seconds.
    af : int
        Averaging factor ``m`` (tau = m * tau0).
    dmax : int
        Most differences to take (2 for the Allan family).
    """
    x = finite_series("phase_s", phase_s, min_count=1)[:: int(af)]
    need(x.size, NOISE_ID_MIN_POINTS, f"noise identification at averaging factor {af}", "points")
    x = _detrend(x, 2)
    d = 0
    while True:
        require(bool(np.any(x != x[0])), "noise identification: the phase has no fluctuation")
        r1 = _lag1_acf(x)
        rho = r1 / (1.0 + r1)
        if rho < 0.25 or d >= dmax:
            alpha = -2.0 * (rho + d) + 2.0
            alpha_int = int(-1.0 * np.round(2 * rho) - 2.0 * d) + 2
            return NoiseId(alpha=alpha_int, alpha_estimate=alpha, differences=d, rho=rho)
        x = np.diff(x)
        d += 1


@dataclass(frozen=True, eq=False)
class DeviationCurve(Result):
    """One deviation against averaging time, with confidence intervals.

    Attributes
    ----------
    kind : str
        ``"adev"`` (overlapping Allan), ``"mdev"`` or ``"tdev"``.
    tau_s : ndarray
        Averaging times in s.
    af : ndarray
        Averaging factors ``m`` (tau = m * tau0).
    value : ndarray
        The deviation (dimensionless for adev and mdev, seconds for tdev).
    ci_low, ci_high : ndarray
        Confidence interval at ``confidence``.
    edf : ndarray
        Equivalent degrees of freedom used.
    alpha : ndarray
        Noise exponent assumed at each tau.
    n_terms : ndarray
        Terms in each estimate.
    """

    kind: str
    tau_s: np.ndarray
    af: np.ndarray
    value: np.ndarray
    ci_low: np.ndarray
    ci_high: np.ndarray
    edf: np.ndarray
    alpha: np.ndarray
    n_terms: np.ndarray
    confidence: float

    def records(self) -> list[dict[str, Any]]:
        """One dict per tau: ``{tau_s, <kind>, ci_low, ci_high, edf, alpha}``."""
        return [
            {
                "tau_s": float(t),
                self.kind: float(v),
                "ci_low": float(lo),
                "ci_high": float(hi),
                "edf": float(e),
                "alpha": int(a),
            }
            for t, v, lo, hi, e, a in zip(
                self.tau_s,
                self.value,
                self.ci_low,
                self.ci_high,
                self.edf,
                self.alpha,
                strict=True,
            )
        ]

    def to_dict(self) -> dict[str, Any]:
        return {"kind": self.kind, "confidence": self.confidence, "points": self.records()}


@dataclass(frozen=True, eq=False)
class Stability(Result):
    """Allan, modified Allan and time deviations of one phase record.

    Attributes
    ----------
    tau0_s : float
        Sample interval (s).
    n_phase : int
        Phase samples.
    adev, mdev, tdev : DeviationCurve
        The three deviations.
    noise_alpha : ndarray
        Noise exponent identified at each averaging factor of ``adev`` (where the
        decimated record has at least 30 points; beyond, the last identified value
        is carried).
    dominant_noise_alpha : int
        The noise type identified most often (ties: the shortest tau).
    dominant_noise : str
        Its name.
    adev_slope : float
        Log-log slope of ADEV against tau (-1 WPM/FPM, -1/2 WFM, 0 FFM, +1/2 RWFM).
    """

    tau0_s: float
    n_phase: int
    adev: DeviationCurve
    mdev: DeviationCurve
    tdev: DeviationCurve
    noise_alpha: np.ndarray
    noise_identified: np.ndarray
    dominant_noise_alpha: int
    dominant_noise: str
    adev_slope: float
    convention: str = (
        "phase x = E_T in s, one sample per period, tau0 = mean period, "
        "y = (T_i - T_R)/mean period; adev is the overlapping Allan deviation"
    )


def _edf(alpha: int, m: int, n: int, modified: bool) -> float:
    try:
        e = _allan.edf_greenhall(alpha, m, n, modified)
        if np.isfinite(e) and e > 0:
            return e
    except _allan.EdfUndefined:
        pass
    return float(_allan.edf_simple(n, m, alpha))


def _curve(
    kind: str,
    taus: np.ndarray,
    values: np.ndarray,
    ns: np.ndarray,
    tau0: float,
    n_phase: int,
    alphas: np.ndarray,
    confidence: float,
) -> DeviationCurve:
    af = np.round(taus / tau0).astype(np.int64)
    edfs = np.array(
        [
            _edf(int(a), int(m), n_phase, modified=kind != "adev")
            for m, a in zip(af, alphas, strict=True)
        ],
        dtype=np.float64,
    )
    lo, hi = _allan.confidence_intervals(values, edfs, confidence)
    return DeviationCurve(
        kind=kind,
        tau_s=taus,
        af=af,
        value=values,
        ci_low=lo,
        ci_high=hi,
        edf=edfs,
        alpha=np.asarray(alphas, dtype=np.int64),
        n_terms=np.asarray(ns, dtype=np.int64),
        confidence=confidence,
    )


def default_averaging_factors(n_phase: int) -> np.ndarray:
    """Octave averaging factors 1, 2, 4, ... up to (n_phase - 1) / 4."""
    top = max(1, (n_phase - 1) // STOP_RATIO)
    return 2 ** np.arange(int(np.floor(np.log2(top))) + 1)


def stability(
    phase_s: ArrayLike,
    tau0_s: float,
    af: ArrayLike | None = None,
    confidence: float = ONE_SIGMA,
) -> Stability:
    """Overlapping Allan, modified Allan and time deviation of phase data, with CIs.

    Parameters
    ----------
    phase_s : array_like
        Phase (time error) in seconds, evenly sampled, at least 5 points.
    tau0_s : float
        Sample interval in seconds.
    af : array_like of int, optional
        Averaging factors ``m`` (tau = m * tau0). Default: octaves up to
        ``(n - 1) / 4``.
    confidence : float
        Two-sided confidence of the intervals (default 68.3 %, one sigma).

    Returns
    -------
    Stability
    """
    x = finite_series("phase_s", phase_s, min_count=MIN_PERIODS + 1)
    require(
        bool(np.any(np.diff(x, 2) != 0)),
        "stability: the phase has no fluctuation (periods all equal); every deviation is 0",
    )
    tau0 = optional(positive, "tau0_s", tau0_s)
    assert tau0 is not None
    require(0 < confidence < 1, f"confidence must lie in (0, 1); got {confidence}")
    n = x.size
    if af is None:
        ms = default_averaging_factors(n)
    else:
        ms = np.unique(np.asarray(af, dtype=np.int64))
        require(
            ms.size > 0 and ms.min() >= 1 and ms.max() <= (n - 1) // 2,
            f"averaging factors must lie in 1..{(n - 1) // 2} for {n} phase points",
        )
    taus = ms * tau0
    rate = 1.0 / tau0
    t_a, adev, n_a = _allan.oadev(x, taus * rate, rate)
    t_m, mdev, n_m = _allan.mdev(x, taus * rate, rate)
    t_t, tdev, n_t = t_m, t_m * mdev / np.sqrt(3.0), n_m  # NIST SP 1065 eq. (15)

    identified: dict[int, int | None] = {}

    def alphas_for(t: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        out = np.zeros(t.size, dtype=np.int64)
        known = np.zeros(t.size, dtype=bool)
        last = 0  # white FM when nothing can be identified (fewer than 30 points)
        for j, m in enumerate(np.round(t / tau0).astype(np.int64)):
            if n // m >= NOISE_ID_MIN_POINTS:
                if int(m) not in identified:
                    try:
                        identified[int(m)] = identify_noise(x, int(m)).alpha
                    except HorolabError:  # nothing left after removing the quadratic
                        identified[int(m)] = None
                if identified[int(m)] is not None:
                    last = identified[int(m)]
                    known[j] = True
            out[j] = last
        return out, known

    alpha_a, known_a = alphas_for(t_a)
    alpha_m, _ = alphas_for(t_m)
    alpha_t, _ = alphas_for(t_t)
    if known_a.any():
        vals, counts = np.unique(alpha_a[known_a], return_counts=True)
        best = vals[counts == counts.max()]
        dominant = int(next(a for a in alpha_a[known_a] if a in best))
    else:
        dominant = 0
    fit = t_a.size >= 2 and bool(np.all(adev > 0))
    slope = float(np.polyfit(np.log(t_a), np.log(adev), 1)[0]) if fit else float("nan")
    return Stability(
        tau0_s=tau0,
        n_phase=n,
        adev=_curve("adev", t_a, adev, n_a, tau0, n, alpha_a, confidence),
        mdev=_curve("mdev", t_m, mdev, n_m, tau0, n, alpha_m, confidence),
        tdev=_curve("tdev", t_t, tdev, n_t, tau0, n, alpha_t, confidence),
        noise_alpha=alpha_a,
        noise_identified=known_a,
        dominant_noise_alpha=dominant,
        dominant_noise=NOISE_NAMES.get(dominant, f"alpha={dominant}"),
        adev_slope=slope,
    )


def clock_stability(
    periods_s: ArrayLike,
    reference_period_s: float | None = None,
    tau0_s: float | None = None,
    af: ArrayLike | None = None,
    confidence: float = ONE_SIGMA,
) -> Stability:
    """Stability of a clock from its periods: phase ``E_T``, one sample per period.

    Parameters
    ----------
    periods_s : array_like
        Periods in s (at least 4).
    reference_period_s : float, optional
        ``T_R`` of the total error (default: the mean period). It does not change any
        deviation; it is accepted so the phase matches :func:`total_error`.
    tau0_s : float, optional
        Sample interval; default the mean period (see the module docstring).
    af, confidence
        As for :func:`stability`.
    """
    p = period_series("periods_s", periods_s, min_count=MIN_PERIODS)
    t_ref = optional(positive, "reference_period_s", reference_period_s)
    t_ref = float(p.mean()) if t_ref is None else t_ref
    phase = np.concatenate([[0.0], np.cumsum(p - t_ref)])
    tau0 = float(p.mean()) if tau0_s is None else positive("tau0_s", tau0_s)
    return stability(phase, tau0, af=af, confidence=confidence)  # type: ignore[arg-type]
