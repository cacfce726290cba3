"""Everything about one period series at once: :func:`analyze_periods` and its report.

Each part of the analysis that needs more data than the record has is skipped, and the
report says, in ``skipped``, how much it needs; the rest is still computed.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field
from typing import Any, TypeVar

import numpy as np
from numpy.typing import ArrayLike

from ..errors import HorolabError
from ..results import Result
from ..validate import count
from ._validate import optional, period_series, positive
from .accuracy import (
    AccumulatedError,
    Accuracy,
    Rate,
    accumulated_error,
    accuracy,
    rate,
)
from .entropy import EntropyBudget, entropy_budget
from .fractal import (
    BIAS_NOTE,
    BoxCounting,
    Cover,
    DimensionVsLength,
    HiguchiDimension,
    box_counting,
    dimension_vs_length,
    higuchi_dimension,
)
from .hurst import HurstEstimate, hurst_dfa, hurst_rs, surrogate_spread
from .periods import (
    Autocorrelation,
    PeriodHistogram,
    PeriodStatistics,
    TailExcess,
    autocorrelation,
    period_histogram,
    period_statistics,
    tail_excess,
)
from .stability import Stability, clock_stability
from .total_error import TotalError, total_error

#: Fewest periods :func:`analyze_periods` accepts.
MIN_PERIODS = 10

T = TypeVar("T")


@dataclass(frozen=True, eq=False)
class DimensionCheck(Result):
    """The relation ``D = 2 - H`` between the error curve's dimension and the periods' H.

    ``expected_dimension = 2 - hurst_dfa``. Higuchi's estimate is expected to agree within
    ``tolerance`` (three times the DFA uncertainty, at least 0.03); the box-counting value
    of a finite record lies below it (see ``note``).
    """

    hurst_dfa: float
    expected_dimension: float
    box_dimension: float | None
    higuchi_dimension: float | None
    box_minus_expected: float | None
    higuchi_minus_expected: float | None
    tolerance: float
    higuchi_consistent: bool | None
    note: str = BIAS_NOTE


@dataclass(frozen=True, eq=False)
class AdevAccuracy(Result):
    """``1 / ADEV²(tau0)``, which equals ``N`` for independent periods."""

    tau0_s: float
    adev_tau0: float
    accuracy_from_adev: float
    ratio_to_accuracy_N: float | None


@dataclass(frozen=True, eq=False)
class SummaryCheck(Result):
    """The analysis against a simulated run's own summary (its sidecar)."""

    rows: tuple[dict[str, Any], ...]
    agrees: bool


@dataclass(frozen=True, eq=False)
class AnalysisReport(Result):
    """All statistics of one period series (see :func:`analyze_periods`).

    Sections that could not be computed are ``None`` and listed in ``skipped`` with the
    reason (usually how much data they need).
    """

    n_periods: int
    reference_period_s: float
    statistics: PeriodStatistics
    histogram: PeriodHistogram | None
    tails: TailExcess | None
    autocorrelation: Autocorrelation | None
    accuracy: Accuracy | None
    accumulated_error: AccumulatedError | None
    rate: Rate | None
    total_error: TotalError
    box_counting: BoxCounting | None
    box_counting_points: BoxCounting | None
    dimension_vs_length: DimensionVsLength | None
    higuchi: HiguchiDimension | None
    hurst_dfa: HurstEstimate | None
    hurst_dfa_uncertainty: float | None
    hurst_rs: HurstEstimate | None
    hurst_rs_uncertainty: float | None
    hurst_rs_corrected: HurstEstimate | None
    dimension_check: DimensionCheck | None
    stability: Stability | None
    adev_accuracy: AdevAccuracy | None
    entropy: EntropyBudget | None
    summary_check: SummaryCheck | None
    skipped: dict[str, str] = field(default_factory=dict)
    source: dict[str, Any] = field(default_factory=dict)

    def to_dict(self) -> dict[str, Any]:
        """The ``--json`` object: headline numbers first, then every section in full."""

        def get(obj: Any, attr: str) -> Any:
            return None if obj is None else getattr(obj, attr)

        s = self.statistics
        out: dict[str, Any] = {
            "periods": self.n_periods,
            "mean_period_s": s.mean_period_s,
            "std_period_s": s.std_period_s,
            "skewness": s.skewness,
            "excess_kurtosis": s.excess_kurtosis,
            "accuracy_N": get(self.accuracy, "accuracy_N"),
            "accuracy_N_stderr": get(self.accuracy, "accuracy_N_stderr"),
            "reference_period_s": self.reference_period_s,
            "rate_s_per_day": get(self.rate, "rate_s_per_day"),
            "rate_stderr_s_per_day": get(self.rate, "rate_stderr_s_per_day"),
            "box_dimension": get(self.box_counting, "dimension"),
            "box_dimension_k_range": (
                None
                if self.box_counting is None
                else [self.box_counting.k_min, self.box_counting.k_max]
            ),
            "box_dimension_cover": get(self.box_counting, "cover"),
            "higuchi_dimension": get(self.higuchi, "dimension"),
            "hurst_dfa": get(self.hurst_dfa, "hurst"),
            "hurst_dfa_uncertainty": self.hurst_dfa_uncertainty,
            "hurst_rs": get(self.hurst_rs, "hurst"),
            "hurst_rs_uncertainty": self.hurst_rs_uncertainty,
            "dominant_noise": get(self.stability, "dominant_noise"),
            "adev": [] if self.stability is None else self.stability.adev.records(),
            "mdev": [] if self.stability is None else self.stability.mdev.records(),
            "tdev": [] if self.stability is None else self.stability.tdev.records(),
            "entropy_per_period_J_per_K": get(self.entropy, "entropy_measured_J_per_K"),
            "skipped": dict(self.skipped),
            "source": dict(self.source),
        }
        for name in (
            "statistics",
            "histogram",
            "tails",
            "autocorrelation",
            "accuracy",
            "accumulated_error",
            "rate",
            "total_error",
            "box_counting",
            "box_counting_points",
            "dimension_vs_length",
            "higuchi",
            "hurst_dfa",
            "hurst_rs",
            "hurst_rs_corrected",
            "dimension_check",
            "stability",
            "adev_accuracy",
            "entropy",
            "summary_check",
        ):
            obj = getattr(self, name)
            key = {"hurst_dfa": "hurst_dfa_fit", "hurst_rs": "hurst_rs_fit"}.get(name, name)
            out[key] = None if obj is None else obj.to_dict()
        return out


#: (summary key, how to read the same number from the report, absolute tolerance)
_SUMMARY_KEYS: tuple[tuple[str, Callable[[AnalysisReport], Any], float], ...] = (
    ("periods", lambda r: r.n_periods, 0.0),
    ("mean_period_s", lambda r: r.statistics.mean_period_s, 0.0),
    ("std_period_s", lambda r: r.statistics.std_period_s, 0.0),
    ("accuracy_N", lambda r: r.accuracy and r.accuracy.accuracy_N, 0.0),
    ("mean_amplitude_rad", lambda r: r.entropy and r.entropy.mean_amplitude_rad, 0.0),
    ("energy_in_per_period_J", lambda r: r.entropy and r.entropy.energy_in_J, 0.0),
    ("energy_dissipated_per_period_J", lambda r: r.entropy and r.entropy.energy_dissipated_J, 0.0),
    ("energy_noise_per_period_J", lambda r: r.entropy and r.entropy.energy_noise_J, 0.0),
    (
        "entropy_per_period_J_per_K",
        lambda r: r.entropy and r.entropy.entropy_measured_J_per_K,
        0.0,
    ),
    (
        "entropy_paper_J_per_K",
        lambda r: r.entropy and r.entropy.entropy_paper_per_radian_J_per_K,
        0.0,
    ),
    (
        "entropy_paper_per_period_J_per_K",
        lambda r: r.entropy and r.entropy.entropy_paper_per_period_J_per_K,
        0.0,
    ),
    ("energy_balance_relative", lambda r: r.entropy and r.entropy.balance_residual_relative, 1e-9),
)


def _summary_check(report: AnalysisReport, summary: Mapping[str, Any]) -> SummaryCheck | None:
    rows = []
    for key, read, atol in _SUMMARY_KEYS:
        theirs = summary.get(key)
        try:
            ours = read(report)
        except AttributeError:
            ours = None
        if not isinstance(theirs, (int, float)) or ours is None:
            continue
        ours_f, theirs_f = float(ours), float(theirs)
        if not (math.isfinite(ours_f) and math.isfinite(theirs_f)):
            continue
        diff = abs(ours_f - theirs_f)
        ok = diff <= atol + 1e-9 * max(abs(ours_f), abs(theirs_f))
        rows.append(
            {
                "key": key,
                "analysis": ours_f,
                "summary": theirs_f,
                "difference": ours_f - theirs_f,
                "agrees": bool(ok),
            }
        )
    if not rows:
        return None
    return SummaryCheck(rows=tuple(rows), agrees=all(r["agrees"] for r in rows))


def analyze_periods(
    periods_s: ArrayLike,
    *,
    start_s: ArrayLike | None = None,
    reference_period_s: float | None = None,
    table: Mapping[str, np.ndarray] | None = None,
    config: Mapping[str, Any] | None = None,
    summary: Mapping[str, Any] | None = None,
    box_k_min: int | None = None,
    box_k_max: int | None = None,
    box_cover: Cover = "segments",
    lengths: ArrayLike | None = None,
    length_method: str = "windows",
    dfa_scales: tuple[int | None, int | None] = (None, None),
    rs_scales: tuple[int | None, int | None] = (None, None),
    higuchi_k_max: int | None = None,
    bins: int | None = None,
    tau0_s: float | None = None,
    n_surrogates: int = 16,
    seed: int = 0,
    source: Mapping[str, Any] | None = None,
) -> AnalysisReport:
    """Analyse a period series: statistics, accuracy, entropy, fractal dimension, H, ADEV.

    Parameters
    ----------
    periods_s : array_like
        Periods in s (at least 10), simulated or measured.
    start_s : array_like, optional
        Start time of each period (s), for the time axis of E_T(t).
    reference_period_s : float, optional
        ``T_R`` for the total error and the rate; default the mean period.
    table, config : mapping, optional
        A simulated run's period table and configuration (sidecar ``"config"``) for the
        entropy and energy balance.
    summary : mapping, optional
        A simulated run's sidecar ``"summary"``, checked against this analysis.
    box_k_min, box_k_max, box_cover
        Box counting of E_T(t): levels fitted and cover (see
        :func:`horolab.analysis.fractal.box_counting`).
    lengths, length_method
        Record lengths (periods) and method for D vs length.
    dfa_scales, rs_scales : (int or None, int or None)
        Window sizes fitted by DFA and R/S (None: the defaults).
    higuchi_k_max : int, optional
        Largest delay for Higuchi's dimension.
    bins : int, optional
        Histogram bins.
    tau0_s : float, optional
        Sample interval of the Allan deviations (default the mean period).
    n_surrogates, seed
        Surrogate fGn series for the Hurst uncertainties (0 to skip).
    source : mapping, optional
        Where the data came from, copied into the report.
    """
    p = period_series("periods_s", periods_s, min_count=1)
    if p.size < MIN_PERIODS:
        raise HorolabError(f"analysis needs at least {MIN_PERIODS} periods; got {p.size}")
    t_ref = optional(positive, "reference_period_s", reference_period_s)
    t_ref = float(p.mean()) if t_ref is None else t_ref
    _check_options(
        box_k_min, box_k_max, box_cover, length_method, dfa_scales, rs_scales, higuchi_k_max, bins
    )
    count("n_surrogates", n_surrogates, 0, MAX_SURROGATES)
    skipped: dict[str, str] = {}

    def attempt(name: str, fn: Callable[[], T]) -> T | None:
        try:
            return fn()
        except HorolabError as exc:
            skipped[name] = str(exc)
            return None

    stats_ = period_statistics(p)
    te = total_error(p, t_ref, start_s=start_s)
    acc = attempt("accuracy", lambda: accuracy(p))
    dfa = attempt("hurst_dfa", lambda: hurst_dfa(p, dfa_scales[0], dfa_scales[1]))
    rs = attempt("hurst_rs", lambda: hurst_rs(p, rs_scales[0], rs_scales[1]))
    rs_al = attempt(
        "hurst_rs_corrected",
        lambda: hurst_rs(p, rs_scales[0], rs_scales[1], correction="anis-lloyd"),
    )
    dfa_unc = rs_unc = None
    if n_surrogates and n_surrogates >= 2:
        if dfa is not None:
            dfa_unc = surrogate_spread(dfa, n_surrogates, seed)
        if rs is not None:
            rs_unc = surrogate_spread(rs, n_surrogates, seed + 1)
    box = attempt(
        "box_counting",
        lambda: box_counting(te.time_s, te.error_s, box_k_min, box_k_max, cover=box_cover),
    )
    other: Cover = "points" if box_cover == "segments" else "segments"
    box_other = attempt(
        "box_counting_points", lambda: box_counting(te.time_s, te.error_s, cover=other)
    )
    hig = attempt("higuchi", lambda: higuchi_dimension(te.error_s, k_max=higuchi_k_max))
    check = None
    if dfa is not None:
        expected = 2.0 - dfa.hurst
        tol = max(3.0 * (dfa_unc if dfa_unc is not None else dfa.stderr), 0.03)
        hd = None if hig is None else hig.dimension
        bd = None if box is None else box.dimension
        check = DimensionCheck(
            hurst_dfa=dfa.hurst,
            expected_dimension=expected,
            box_dimension=bd,
            higuchi_dimension=hd,
            box_minus_expected=None if bd is None else bd - expected,
            higuchi_minus_expected=None if hd is None else hd - expected,
            tolerance=tol,
            higuchi_consistent=None if hd is None else bool(abs(hd - expected) <= tol),
        )
    stab = attempt("stability", lambda: clock_stability(p, t_ref, tau0_s=tau0_s))
    adev_acc = None
    if stab is not None and stab.adev.af.size and stab.adev.af[0] == 1:
        a0 = float(stab.adev.value[0])
        from_adev = 1.0 / a0**2 if a0 > 0 else float("inf")
        adev_acc = AdevAccuracy(
            tau0_s=stab.tau0_s,
            adev_tau0=a0,
            accuracy_from_adev=from_adev,
            ratio_to_accuracy_N=None if acc is None else from_adev / acc.accuracy_N,
        )
    ent = None
    if table is not None and "energy_dissipated_J" in table:
        if config is None:
            skipped["entropy"] = "entropy needs the run's configuration (the table's .json sidecar)"
        else:
            ent = attempt(
                "entropy",
                lambda: entropy_budget(table, config, None if acc is None else acc.accuracy_N),
            )
    else:
        skipped["entropy"] = "entropy needs a simulated run (energy columns and its sidecar)"
    report = AnalysisReport(
        n_periods=int(p.size),
        reference_period_s=t_ref,
        statistics=stats_,
        histogram=attempt("histogram", lambda: period_histogram(p, bins)),
        tails=attempt("tails", lambda: tail_excess(p)),
        autocorrelation=attempt("autocorrelation", lambda: autocorrelation(p)),
        accuracy=acc,
        accumulated_error=attempt("accumulated_error", lambda: accumulated_error(p)),
        rate=attempt("rate", lambda: rate(p, t_ref)),
        total_error=te,
        box_counting=box,
        box_counting_points=box_other,
        dimension_vs_length=attempt(
            "dimension_vs_length",
            lambda: dimension_vs_length(
                te.time_s,
                te.error_s,
                lengths,
                method=length_method,
                cover=box_cover,  # type: ignore[arg-type]
            ),
        ),
        higuchi=hig,
        hurst_dfa=dfa,
        hurst_dfa_uncertainty=dfa_unc,
        hurst_rs=rs,
        hurst_rs_uncertainty=rs_unc,
        hurst_rs_corrected=rs_al,
        dimension_check=check,
        stability=stab,
        adev_accuracy=adev_acc,
        entropy=ent,
        summary_check=None,
        skipped=skipped,
        source=dict(source or {}),
    )
    if summary:
        sc = _summary_check(report, summary)
        if sc is not None:
            object.__setattr__(report, "summary_check", sc)
    return report


def _check_options(
    box_k_min: int | None,
    box_k_max: int | None,
    box_cover: str,
    length_method: str,
    dfa_scales: tuple[int | None, int | None],
    rs_scales: tuple[int | None, int | None],
    higuchi_k_max: int | None,
    bins: int | None,
) -> None:
    """Reject bad options at once (data-dependent limits are reported as skips)."""
    from ..errors import require
    from .fractal import MAX_LEVEL

    require(
        box_cover in ("segments", "points"),
        f"box cover must be segments or points; got {box_cover!r}",
    )
    require(
        length_method in ("windows", "prefix"),
        f"length method must be windows or prefix; got {length_method!r}",
    )
    lo = 1 if box_k_min is None else box_k_min
    require(0 <= lo < MAX_LEVEL, f"box k_min must be in 0..{MAX_LEVEL - 1}; got {box_k_min}")
    if box_k_max is not None:
        require(
            lo < box_k_max <= MAX_LEVEL,
            f"box k_max must be in {lo + 1}..{MAX_LEVEL}; got {box_k_max}",
        )
    for name, (a, b) in (("DFA", dfa_scales), ("R/S", rs_scales)):
        if a is not None and b is not None:
            require(2 <= a < b, f"{name} scales must satisfy 2 <= MIN < MAX; got {a} {b}")
    if higuchi_k_max is not None:
        require(higuchi_k_max >= 2, f"Higuchi k_max must be >= 2; got {higuchi_k_max}")
    if bins is not None:
        count("bins", bins, 1, MAX_BINS)


#: Most histogram bins (a bin per period of a 10⁶-period record).
MAX_BINS = 1_000_000
#: Most fGn surrogates for the Hurst uncertainties (each is a record as long as the data).
MAX_SURROGATES = 10_000


def _fmt(x: Any, spec: str = ".6g", unit: str = "") -> str:
    if x is None or (isinstance(x, float) and not math.isfinite(x)):
        return "n/a"
    return f"{x:{spec}}{unit}"


def format_report(r: AnalysisReport) -> str:
    """A readable plain-text summary of a report (what ``horolab analyze`` prints)."""
    s = r.statistics
    lines = [f"horolab analyze — {r.n_periods} periods"]
    src = r.source.get("path")
    if src:
        lines[0] += f" from {src} ({r.source.get('input', '')})"
    lines += [
        "",
        "Periods",
        f"  mean               {_fmt(s.mean_period_s, '.9g', ' s')}  "
        f"(± {_fmt(s.stderr_mean_s, '.2g', ' s')} if independent)",
        f"  std                {_fmt(s.std_period_s, '.6g', ' s')}",
        f"  skewness           {_fmt(s.skewness, '.3f')}",
        f"  excess kurtosis    {_fmt(s.excess_kurtosis, '.3f')}",
    ]
    if r.tails is not None:
        for tc in r.tails.tails:
            lines.append(
                f"  beyond {tc.threshold_sigma:g} sigma     {tc.observed} observed, "
                f"{tc.expected:.1f} Gaussian (x{tc.ratio:.2f}, p = {tc.p_value:.2g})"
            )
        lines.append(
            f"  kurtosis test      z = {_fmt(r.tails.kurtosis_z, '.2f')}, "
            f"p = {_fmt(r.tails.kurtosis_p_value, '.2g')} (heavier tails than Gaussian)"
        )
    if r.autocorrelation is not None:
        a = r.autocorrelation
        lines.append(
            f"  lag-1 correlation  {a.lag1:.3f} (independent: |r| < {a.white_noise_band:.3f})"
        )
    lines += ["", "Accuracy"]
    if r.accuracy is not None:
        lines.append(
            f"  N = (T/sigma)^2    {_fmt(r.accuracy.accuracy_N, '.6g')} "
            f"± {_fmt(r.accuracy.accuracy_N_stderr, '.2g')}"
        )
    if r.adev_accuracy is not None:
        lines.append(
            f"  1/ADEV^2(tau0)     {_fmt(r.adev_accuracy.accuracy_from_adev, '.6g')} "
            f"(ratio to N {_fmt(r.adev_accuracy.ratio_to_accuracy_N, '.3f')})"
        )
    if r.accumulated_error is not None:
        ae = r.accumulated_error
        lines.append(
            f"  var(sum of n)      grows as n^{ae.growth_exponent:.3f} "
            f"(1 if independent); at n = {ae.n_periods[-1]}: {ae.ratio[-1]:.3g} x n sigma^2"
        )
    if r.rate is not None:
        lines.append(
            f"  rate               {_fmt(r.rate.rate_s_per_day, '.4g')} "
            f"± {_fmt(r.rate.rate_stderr_s_per_day, '.2g')} s/day "
            f"against T_R = {r.rate.reference_period_s:.9g} s (+ = gains)"
        )
    te = r.total_error
    lines.append(
        f"  total error E_T    final {_fmt(te.final_error_s, '.4g', ' s')}, "
        f"max |E_T| {_fmt(te.max_abs_error_s, '.4g', ' s')}"
    )
    if r.entropy is not None:
        e = r.entropy
        lines += [
            "",
            f"Entropy (T_env = {e.temperature_K:g} K)",
            f"  measured           {_fmt(e.entropy_measured_J_per_K, '.5g', ' J/K')} per period "
            "(dissipated energy / T_env)",
            f"  paper formula      {_fmt(e.entropy_paper_per_radian_J_per_K, '.5g', ' J/K')} "
            f"(I w0^2 A^2 / 2QT, per radian); x 2pi = "
            f"{_fmt(e.entropy_paper_per_period_J_per_K, '.5g', ' J/K')} per period",
            f"  energy in / noise / dissipated per period  {_fmt(e.energy_in_J, '.5g')} / "
            f"{_fmt(e.energy_noise_J, '.3g')} / {_fmt(e.energy_dissipated_J, '.5g')} J "
            f"(imbalance {_fmt(e.relative_imbalance, '.2g')})",
            f"  N per entropy      {_fmt(e.accuracy_per_entropy_K_per_J, '.5g', ' K/J')}",
        ]
    lines += ["", "Fractal dimension of E_T(t) and memory"]
    if r.box_counting is not None:
        b = r.box_counting
        lines.append(
            f"  box counting       D = {b.dimension:.3f} ({b.cover}, k = {b.k_min}..{b.k_max}, "
            f"2^k boxes per side)"
        )
    if r.box_counting_points is not None:
        b = r.box_counting_points
        lines.append(f"    with {b.cover:<13s}D = {b.dimension:.3f} (k = {b.k_min}..{b.k_max})")
    if r.higuchi is not None:
        lines.append(
            f"  Higuchi            D = {r.higuchi.dimension:.3f} (k = {r.higuchi.k_min}.."
            f"{r.higuchi.k_max})"
        )
    if r.hurst_dfa is not None:
        h = r.hurst_dfa
        lines.append(
            f"  Hurst (DFA1)       H = {h.hurst:.3f} ± {_fmt(r.hurst_dfa_uncertainty, '.3f')} "
            f"(windows {h.scale_min}..{h.scale_max} periods)"
        )
    if r.hurst_rs is not None:
        h = r.hurst_rs
        lines.append(
            f"  Hurst (R/S)        H = {h.hurst:.3f} ± {_fmt(r.hurst_rs_uncertainty, '.3f')} "
            f"(windows {h.scale_min}..{h.scale_max}; biased toward 0.5)"
        )
    if r.hurst_rs_corrected is not None:
        lines.append(f"  Hurst (R/S, Anis-Lloyd corrected) H = {r.hurst_rs_corrected.hurst:.3f}")
    if r.dimension_check is not None:
        c = r.dimension_check
        verdict = {True: "consistent", False: "NOT consistent", None: "n/a"}[c.higuchi_consistent]
        lines.append(
            f"  D = 2 - H          2 - H = {c.expected_dimension:.3f}; Higuchi "
            f"{_fmt(c.higuchi_minus_expected, '+.3f')} ({verdict}, tol {c.tolerance:.3f}); "
            f"box {_fmt(c.box_minus_expected, '+.3f')}"
        )
    lines.append(f"  note: {BIAS_NOTE}")
    if r.stability is not None:
        st = r.stability
        lines += [
            "",
            f"Stability (tau0 = mean period = {st.tau0_s:.6g} s; phase = E_T)",
            "  tau [s]        ADEV [ci]                     MDEV          TDEV [s]",
        ]
        for j in range(st.adev.tau_s.size):
            md = st.mdev.value[j] if j < st.mdev.value.size else float("nan")
            td = st.tdev.value[j] if j < st.tdev.value.size else float("nan")
            lines.append(
                f"  {st.adev.tau_s[j]:<12.6g} {st.adev.value[j]:.4e} "
                f"[{st.adev.ci_low[j]:.3e}, {st.adev.ci_high[j]:.3e}]  {md:.4e}    {td:.4e}"
            )
        lines.append(f"  dominant noise: {st.dominant_noise}; ADEV slope {st.adev_slope:.2f}")
    if r.summary_check is not None:
        bad = [row["key"] for row in r.summary_check.rows if not row["agrees"]]
        lines += [
            "",
            "Run summary check: "
            + ("agrees" if not bad else "DISAGREES on " + ", ".join(bad))
            + f" ({len(r.summary_check.rows)} numbers)",
        ]
    if r.skipped:
        lines += ["", "Skipped"]
        lines += [f"  {k}: {v}" for k, v in r.skipped.items()]
    return "\n".join(lines)
