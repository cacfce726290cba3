"""The clock's digital twin: a model calibrated to a measured clock (:func:`fit`).

The module itself is callable: ``horolab.fit(periods, clock, free=[...])`` is
:func:`horolab.fit.api.fit`.
"""

import sys
import types

from .api import FitResult, fit
from .lna import LinearPeriodModel, linear_period_model

__all__ = ["FitResult", "LinearPeriodModel", "fit", "linear_period_model"]


class _CallableModule(types.ModuleType):
    """``horolab.fit`` is both this package and the function :func:`fit`."""

    def __call__(self, *args, **kwargs) -> FitResult:
        return fit(*args, **kwargs)


sys.modules[__name__].__class__ = _CallableModule
