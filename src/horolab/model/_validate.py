"""The validators of the model dataclasses: :mod:`horolab.validate` (name, value → value)."""

from __future__ import annotations

from ..validate import choice, fraction, in_range, integer, non_negative, number, positive

__all__ = ["choice", "fraction", "in_range", "integer", "non_negative", "number", "positive"]
