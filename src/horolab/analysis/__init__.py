"""Timekeeping statistics of a period series, simulated or measured.

The parts, each usable alone:

* :mod:`.periods` — moments, histogram with fitted Gaussian, tail excess, autocorrelation
* :mod:`.accuracy` — ``N = (T̄/σ_T)²``, growth of the accumulated error, rate in s/day
* :mod:`.entropy` — entropy per period (measured and the paper's formula), energy balance
* :mod:`.total_error` — ``E_T(t) = Σ (T_i − T_R)``
* :mod:`.fractal` — box counting (the paper's method), D vs length, Higuchi's dimension
* :mod:`.hurst` — Hurst exponent by DFA and rescaled range
* :mod:`.stability` — Allan, modified Allan and time deviation (allantools' estimators)
* :mod:`.report` — :func:`analyze_periods`, everything at once; :mod:`.plots` — figures
* :mod:`.synthetic` — fractional Gaussian noise and other series with known answers
"""

from .accuracy import (
    AccumulatedError,
    Accuracy,
    Rate,
    accumulated_error,
    accuracy,
    rate,
)
from .entropy import EntropyBudget, entropy_budget, pendulum_constants
from .fractal import (
    BoxCounting,
    DimensionVsLength,
    HiguchiDimension,
    box_counting,
    dimension_vs_length,
    higuchi_dimension,
)
from .hurst import HurstEstimate, hurst_dfa, hurst_rs, surrogate_spread
from .loading import PeriodRecord, load_period_record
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
from .report import AnalysisReport, analyze_periods, format_report
from .stability import (
    DeviationCurve,
    NoiseId,
    Stability,
    clock_stability,
    identify_noise,
    stability,
)
from .synthetic import fractional_brownian_motion, fractional_gaussian_noise, sierpinski_points
from .total_error import TotalError, total_error

__all__ = [
    "Accuracy",
    "AccumulatedError",
    "AnalysisReport",
    "Autocorrelation",
    "BoxCounting",
    "DeviationCurve",
    "DimensionVsLength",
    "EntropyBudget",
    "HiguchiDimension",
    "HurstEstimate",
    "NoiseId",
    "PeriodHistogram",
    "PeriodRecord",
    "PeriodStatistics",
    "Rate",
    "Stability",
    "TailExcess",
    "TotalError",
    "accumulated_error",
    "accuracy",
    "analyze_periods",
    "autocorrelation",
    "box_counting",
    "clock_stability",
    "dimension_vs_length",
    "entropy_budget",
    "format_report",
    "fractional_brownian_motion",
    "fractional_gaussian_noise",
    "higuchi_dimension",
    "hurst_dfa",
    "hurst_rs",
    "identify_noise",
    "load_period_record",
    "pendulum_constants",
    "period_histogram",
    "period_statistics",
    "rate",
    "sierpinski_points",
    "stability",
    "surrogate_spread",
    "tail_excess",
    "total_error",
]
