"""Timing in rounds, for a machine whose speed wanders for minutes at a time.

Tries one after the other share one minute, fast or slow, and a ratio of two rows
timed minutes apart compares two minutes as much as two programs. In rounds, every
task runs once per round, in turn, and a task's figure is its best round: the tries
of every row, its baseline's included, are spread over the whole section alike.
"""

from __future__ import annotations

import math
from collections.abc import Callable

#: rounds per timed section
ROUNDS = 5


def best_of_rounds(tasks: dict[str, Callable[[], float]], rounds: int = ROUNDS) -> dict[str, float]:
    """The least of ``rounds`` values of each task, every task once per round, in turn."""
    best = dict.fromkeys(tasks, math.inf)
    for _ in range(rounds):
        for name, task in tasks.items():
            best[name] = min(best[name], task())
    return best
