"""Every figure of the paper, recreated from its description (``horolab reproduce``).

One module per figure; :data:`FIGURES` maps the command-line names to them.
"""

from __future__ import annotations

import importlib
from types import ModuleType

#: Figure names in the paper's order, and their modules.
_MODULES = {
    "period-vs-torque": "period_vs_torque",
    "recording": "recording",
    "period-histogram": "period_histogram",
    "histogram-q-kt": "histogram_q_kt",
    "total-error": "total_error",
    "accuracy-vs-entropy": "accuracy_vs_entropy",
    "escapements": "escapements",
    "escapement-error": "escapement_error",
    "self-similarity": "self_similarity",
    "box-counting": "box_counting",
    "dimension-vs-length": "dimension_vs_length",
    "gas-velocities": "gas_velocities",
}
FIGURE_NAMES = tuple(_MODULES)


def figure_module(name: str) -> ModuleType:
    """The module that makes figure ``name``."""
    return importlib.import_module(f".{_MODULES[name]}", __name__)


def available() -> list[str]:
    """The figures whose modules exist."""
    out = []
    for name in FIGURE_NAMES:
        try:
            figure_module(name)
        except ModuleNotFoundError:
            continue
        out.append(name)
    return out
