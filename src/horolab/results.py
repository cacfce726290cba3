"""The base of every result (analysis, audio, gas): a frozen dataclass that turns itself
into JSON-ready data with named fields (units in the names), never a bare tuple."""

from __future__ import annotations

import dataclasses
from typing import Any

import numpy as np


def internal(**kwargs: Any) -> Any:
    """A dataclass field kept on the object but left out of :meth:`Result.to_dict` and repr."""
    return dataclasses.field(repr=False, metadata={"internal": True}, **kwargs)


def _plain(value: Any) -> Any:
    if isinstance(value, Result) or (dataclasses.is_dataclass(value) and hasattr(value, "to_dict")):
        return value.to_dict()
    if isinstance(value, np.ndarray):
        return value.tolist()
    if isinstance(value, (list, tuple)):
        return [_plain(v) for v in value]
    if isinstance(value, dict):
        return {str(k): _plain(v) for k, v in value.items()}
    if isinstance(value, np.generic):
        return value.item()
    return value


class Result:
    """Mixin for result dataclasses: ``to_dict()`` gives nested plain Python data.

    Fields declared with :func:`internal` (large arrays kept for plotting or for
    methods) are left out; nested results, arrays and numpy scalars become plain
    dicts, lists and numbers.
    """

    def to_dict(self) -> dict[str, Any]:
        """The fields (but the internal ones) as plain Python data, for JSON.

        Returns
        -------
        dict
        """
        out: dict[str, Any] = {}
        for f in dataclasses.fields(self):  # type: ignore[arg-type]
            if f.metadata.get("internal"):
                continue
            out[f.name] = _plain(getattr(self, f.name))
        return out
