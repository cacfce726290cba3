"""The parameters a fit may free: which keys, in which ranges, on which scale.

``--free section.key[=LO:HI]`` names a numeric key of the model. Without a range the
prior spans a factor of 100 either side of the configured value. A range with LO > 0
is searched on a log scale (scale parameters: a noise strength, Q, a torque), one
that reaches 0 or below on a linear scale. The prior is uniform on that scale.
"""

from __future__ import annotations

import copy
import math
from dataclasses import dataclass
from typing import Any

import numpy as np

from ..config import KIND_SECTIONS, SECTIONS, DottedKey, clock_from_config, section_keys
from ..errors import HorolabError

#: The key that holds each noise kind's strength (the default free noise parameter).
NOISE_STRENGTH_KEYS = {
    "white": ("std_Nm", "intensity_N2m2s"),
    "maxwell-boltzmann": ("amplitude_Nm",),
}
#: Keys a fit sets itself (the length, from the measured mean period).
CALIBRATED_KEYS = ("pendulum.length_m",)
#: Default prior: this factor either side of the configured value.
DEFAULT_SPAN = 100.0


@dataclass(frozen=True)
class FreeParameter(DottedKey):
    """One fitted key with its prior range.

    Attributes
    ----------
    key : ``section.key``.
    low, high : the prior's range, in the key's units.
    log : whether the prior is uniform in log(value).
    """

    key: str
    low: float
    high: float
    log: bool

    def to_internal(self, value: float) -> float:
        """The value on the prior's scale (log or linear)."""
        return math.log(value) if self.log else float(value)

    def from_internal(self, u: float) -> float:
        """The value for a point on the prior's scale."""
        return math.exp(u) if self.log else float(u)

    @property
    def bounds(self) -> tuple[float, float]:
        """The prior's range on its own scale."""
        return self.to_internal(self.low), self.to_internal(self.high)


def get_value(config: dict[str, Any], key: str) -> Any:
    """The value of ``section.key`` in ``config`` (the model's default if absent)."""
    section, name = key.split(".", 1)
    values = config.get(section, {})
    if name in values:
        return values[name]
    clock = clock_from_config(config)
    return getattr(getattr(clock, section), name)


def with_values(config: dict[str, Any], values: dict[str, float]) -> dict[str, Any]:
    """A copy of ``config`` with ``{section.key: value}`` set."""
    cfg = {
        section: dict(v) if isinstance(v, dict) else copy.deepcopy(v)
        for section, v in config.items()
    }
    for key, value in values.items():
        section, name = key.split(".", 1)
        cfg.setdefault(section, {})[name] = float(value)
    return cfg


def _check_key(config: dict[str, Any], key: str, what: str) -> None:
    if key.count(".") != 1:
        raise HorolabError(f"{what} {key!r}: expected section.key")
    section, name = key.split(".", 1)
    if section not in SECTIONS:
        raise HorolabError(
            f"{what} {key!r}: unknown section {section!r}; allowed: {', '.join(SECTIONS)}"
        )
    if section in KIND_SECTIONS:
        registry, default = KIND_SECTIONS[section]
        kind = config.get(section, {}).get("kind", default)
        keys = section_keys(section, kind)[1:]
        where = f"{section} kind {kind!r}"
    else:
        keys = section_keys(section)
        where = section
    if name not in keys:
        raise HorolabError(
            f"{what} {key!r}: {where} has no key {name!r}; its keys: {', '.join(keys)}"
        )


def _number(text: str, spec: str) -> float:
    try:
        v = float(text)
    except ValueError:
        raise HorolabError(f"--free {spec!r}: {text!r} is not a number") from None
    if not math.isfinite(v):
        raise HorolabError(f"--free {spec!r}: the range must be finite")
    return v


def parse_free(config: dict[str, Any], spec: str) -> FreeParameter:
    """A :class:`FreeParameter` from ``section.key`` or ``section.key=LO:HI``.

    Raises
    ------
    HorolabError
        A key the model does not have, a non-numeric key, a key the fit calibrates
        itself, a malformed or empty range, or a range the key does not allow.
    """
    key, _, rng = (s.strip() for s in spec.partition("="))
    _check_key(config, key, "--free")
    if key in CALIBRATED_KEYS:
        raise HorolabError(
            f"--free {spec!r}: the length is brought to the measured mean period; "
            "pass --fixed-length to keep the configured one instead"
        )
    value = get_value(config, key)
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise HorolabError(f"--free {spec!r}: {key} = {value!r} is not a number")
    if rng:
        lo_text, sep, hi_text = rng.partition(":")
        if not sep:
            raise HorolabError(f"--free {spec!r}: expected a range LO:HI after '='")
        lo, hi = _number(lo_text, spec), _number(hi_text, spec)
        if not lo < hi:
            raise HorolabError(f"--free {spec!r}: the range needs LO < HI")
    else:
        if not value > 0:
            raise HorolabError(f"--free {spec!r}: {key} = {value!r}; give a range LO:HI")
        lo, hi = value / DEFAULT_SPAN, value * DEFAULT_SPAN
    for v in (lo, hi):
        try:
            clock_from_config(with_values(config, {key: v}))
        except HorolabError as exc:
            raise HorolabError(
                f"--free {spec!r}: {v:g} is outside what {key} allows ({exc})"
            ) from None
    return FreeParameter(key, float(lo), float(hi), log=lo > 0)


def default_free(config: dict[str, Any]) -> list[str]:
    """The keys a fit frees when none are named: the noise's strength and Q."""
    noise = config.get("noise", {})
    kind = noise.get("kind", KIND_SECTIONS["noise"][1])
    if kind not in NOISE_STRENGTH_KEYS:
        if kind == "none":
            raise HorolabError(
                "the model has no noise to fit (noise.kind = 'none'); set noise.kind to "
                "'white' or 'maxwell-boltzmann'"
            )
        raise HorolabError(
            f"noise.kind = {kind!r} cannot be fitted; use 'white' or 'maxwell-boltzmann'"
        )
    keys = NOISE_STRENGTH_KEYS[kind]
    strength = next((k for k in keys if noise.get(k) is not None), keys[0])
    return [f"noise.{strength}", "pendulum.quality_factor"]


def clip_inside(free: list[FreeParameter], u: np.ndarray) -> np.ndarray:
    """``u`` moved just inside each parameter's prior range."""
    out = np.array(u, dtype=float)
    for i, p in enumerate(free):
        lo, hi = p.bounds
        pad = 1e-6 * (hi - lo)
        out[i] = min(max(out[i], lo + pad), hi - pad)
    return out


def free_parameters(config: dict[str, Any], specs: list[str] | None) -> list[FreeParameter]:
    """The :class:`FreeParameter` list for ``specs`` (default: :func:`default_free`).

    Raises
    ------
    HorolabError
        As :func:`parse_free`, or when a key is freed twice.
    """
    params = [parse_free(config, s) for s in (specs or default_free(config))]
    keys = [q.key for q in params]
    if len(set(keys)) != len(keys):
        raise HorolabError(f"a key is freed twice: {', '.join(keys)}")
    return params
