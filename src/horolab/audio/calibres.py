"""Lift angles of common watch calibres, for ``horolab listen --calibre NAME``.

The lift angle λ is the angle the balance turns through while its impulse jewel is in
the fork; with the lift time it gives the amplitude (:mod:`.lift`). Makers give it in
their technical documents and timegrapher makers in their tables. The values here are
the ones those publications state; a watchmaker with the maker's document for a
particular movement should give ``--lift-angle`` instead.
"""

from __future__ import annotations

import re
from dataclasses import dataclass

from ..errors import HorolabError


@dataclass(frozen=True)
class Calibre:
    """A movement's lift angle and beat.

    Attributes
    ----------
    name : the calibre as its maker names it.
    lift_angle_deg : the lift angle, degrees.
    beats_per_hour : the nominal beat.
    source : where the lift angle is published.
    aliases : other names it is known by (matched like ``name``).
    """

    name: str
    lift_angle_deg: float
    beats_per_hour: int
    source: str
    aliases: tuple[str, ...] = ()


_ETA = "ETA technical communication for the calibre; Witschi calibre table"
_SEIKO = "Seiko Instruments (SII) technical guide for the calibre; Witschi calibre table"

#: The table, in no particular order.
CALIBRES: tuple[Calibre, ...] = (
    Calibre("ETA 2824-2", 50.0, 28800, _ETA, ("ETA 2824", "2824")),
    Calibre("ETA 2892-A2", 50.0, 28800, _ETA, ("ETA 2892", "2892")),
    Calibre("ETA 2836-2", 50.0, 28800, _ETA, ("ETA 2836", "2836")),
    Calibre("ETA 7750 Valjoux", 50.0, 28800, _ETA, ("ETA 7750", "Valjoux 7750", "7750")),
    Calibre("Sellita SW200-1", 50.0, 28800, "Sellita technical documentation", ("SW200",)),
    Calibre("Unitas 6497", 44.0, 18000, _ETA, ("ETA 6497", "6497")),
    Calibre("Unitas 6498", 44.0, 18000, _ETA, ("ETA 6498", "6498")),
    Calibre("Seiko 7S26", 53.0, 21600, _SEIKO, ("7S26",)),
    Calibre("Seiko 7S36", 53.0, 21600, _SEIKO, ("7S36",)),
    Calibre("Seiko NH35", 53.0, 21600, _SEIKO, ("NH35A", "NH35", "Seiko 4R35", "4R35")),
    Calibre("Seiko NH36", 53.0, 21600, _SEIKO, ("NH36A", "NH36", "Seiko 4R36", "4R36")),
    Calibre("Seiko 6R15", 53.0, 21600, _SEIKO, ("6R15",)),
    Calibre(
        "Miyota 8215",
        52.0,
        21600,
        "Citizen/Miyota specification sheet for the calibre; Witschi calibre table",
        ("8215",),
    ),
)


def _key(name: str) -> str:
    return re.sub(r"[^0-9a-z]", "", name.lower())


def _index() -> dict[str, Calibre]:
    out: dict[str, Calibre] = {}
    for c in CALIBRES:
        for n in (c.name, *c.aliases):
            out[_key(n)] = c
    return out


def calibre(name: str) -> Calibre:
    """The calibre called ``name`` (case, spaces and dashes ignored: "eta2824-2" works).

    Raises
    ------
    HorolabError
        For a name not in :data:`CALIBRES`, with the names that are.
    """
    c = _index().get(_key(str(name)))
    if c is None:
        known = ", ".join(c.name for c in CALIBRES)
        raise HorolabError(
            f"unknown calibre {name!r}: known are {known} (or give --lift-angle DEG)"
        )
    return c
