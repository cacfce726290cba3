"""The total error of the clock, E_T(t) = Σ (T_i − T_R) (the paper's Eq. ET)."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike

from ..errors import require
from ..results import Result, internal
from ._validate import finite_series, optional, period_series, positive


@dataclass(frozen=True, eq=False)
class TotalError(Result):
    """Total error after each period against a perfect clock of period ``T_R``.

    Attributes
    ----------
    time_s : ndarray
        ``n + 1`` times: the start of the first period, then the end of each period, s.
    error_s : ndarray
        ``E_T`` at those times (``E_T = 0`` at the start), s. Positive: the clock is
        behind (it has lost time).
    reference_period_s : float
        ``T_R``.
    final_error_s, max_abs_error_s, rms_error_s : float
        Summaries of ``error_s``.
    """

    reference_period_s: float
    n_periods: int
    final_error_s: float
    max_abs_error_s: float
    rms_error_s: float
    time_s: np.ndarray = internal()
    error_s: np.ndarray = internal()


def total_error(
    periods_s: ArrayLike,
    reference_period_s: float | None = None,
    start_s: ArrayLike | None = None,
) -> TotalError:
    """``E_T,i = Σ_{j<=i} (T_j − T_R)``, the error accumulated after each period.

    Parameters
    ----------
    periods_s : array_like
        Periods in s.
    reference_period_s : float, optional
        ``T_R`` in s; default the mean period (so the record ends at ``E_T = 0``).
    start_s : array_like, optional
        Start time of each period (s), e.g. the ``start_s`` column of a period table;
        the time axis is then ``start_s[0]`` followed by ``start_s + periods_s`` (which
        keeps gaps where outlying periods were removed). Default: contiguous periods
        from ``t = 0``.
    """
    p = period_series("periods_s", periods_s, min_count=1)
    t_ref = optional(positive, "reference_period_s", reference_period_s)
    t_ref = float(p.mean()) if t_ref is None else t_ref
    err = np.concatenate([[0.0], np.cumsum(p - t_ref)])
    if start_s is None:
        time = np.concatenate([[0.0], np.cumsum(p)])
    else:
        s = finite_series("start_s", start_s, min_count=1)
        require(s.size == p.size, f"start_s has {s.size} values for {p.size} periods")
        time = np.concatenate([[s[0]], s + p])
    return TotalError(
        reference_period_s=t_ref,
        n_periods=int(p.size),
        final_error_s=float(err[-1]),
        max_abs_error_s=float(np.max(np.abs(err))),
        rms_error_s=float(np.sqrt(np.mean(err**2))),
        time_s=time,
        error_s=err,
    )
