"""The clock's digital twin: a model calibrated to a measured clock (:func:`fit`)."""

from .api import FitResult, fit
from .lna import LinearPeriodModel, linear_period_model

__all__ = ["FitResult", "LinearPeriodModel", "fit", "linear_period_model"]
