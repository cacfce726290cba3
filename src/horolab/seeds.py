"""Seeds: every run is seeded by a numpy ``SeedSequence``, recorded beside its results.

One family for every layer: :func:`fresh_seed` draws a seed where none is given,
:func:`check_seed` validates a given one, :func:`seed_sequence` makes the
``SeedSequence`` a run draws from. A seed is an integer in [0, 2**63): a fresh one is
an ordinary integer (recorded with the results), so a run can be repeated with
``--seed``, and every seed fits an int64 column.
"""

from __future__ import annotations

import secrets
from typing import TYPE_CHECKING, Any

from .validate import integer

if TYPE_CHECKING:
    import numpy as np

#: Seeds lie in [0, SEED_LIMIT): they are recorded in int64 columns.
SEED_LIMIT = 2**63


def fresh_seed() -> int:
    """A random seed in [0, 2**63), from the operating system's entropy.

    Returns
    -------
    int
        63 random bits.
    """
    return secrets.randbits(63)


def check_seed(name: str, seed: Any) -> int | None:
    """A given seed as an int in [0, 2**63); ``None`` (draw a fresh one) passes.

    Parameters
    ----------
    name : str
        What the user calls the seed (``"--seed"``, ``"seed"``), for the message.
    seed : int or None
        The seed (a whole float such as TOML's ``3.0`` is refused: a seed is an integer).

    Returns
    -------
    int or None

    Raises
    ------
    HorolabError
        When ``seed`` is not an integer in [0, 2**63).
    """
    if seed is None:
        return None
    return integer(name, seed, 0, SEED_LIMIT - 1, whole_floats=False)


def seed_sequence(seed: int | np.random.SeedSequence | None) -> np.random.SeedSequence:
    """A SeedSequence from an int, a SeedSequence, or a fresh 63-bit seed (None).

    Parameters
    ----------
    seed : int, numpy.random.SeedSequence or None
        A seed in [0, 2**63), a SeedSequence (returned as it is), or None for
        :func:`fresh_seed`.

    Returns
    -------
    numpy.random.SeedSequence
    """
    import numpy as np  # here: checking a command's --seed loads no numpy

    if isinstance(seed, np.random.SeedSequence):
        return seed
    given = check_seed("seed", seed)
    return np.random.SeedSequence(fresh_seed() if given is None else given)


def seed_record(ss: np.random.SeedSequence) -> dict[str, Any]:
    """The JSON record of a SeedSequence: its entropy and spawn key."""
    return {"entropy": int(ss.entropy), "spawn_key": [int(k) for k in ss.spawn_key]}
