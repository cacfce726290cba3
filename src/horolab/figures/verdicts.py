"""How a claim is judged: statistics over seeds, fixed decision rules, combined verdicts.

Everything here is a pure function of numbers, so every rule can be tried on made-up
inputs on both sides of its threshold (``tests/test_claims.py``).

A claim's statistic is computed per seed (one realisation of every simulation the
figure makes). Over ``n >= 2`` seeds it is judged on the mean ± the standard error of
the mean (the spread over seeds divided by √n), with the two-sided 95 % critical value
of Student's t with ``n − 1`` degrees of freedom: this uncertainty needs no assumption
about correlations inside a run. With one seed a statistic is judged only where the
run itself gives an honest standard error (say, a regression over independent runs);
otherwise the claim is not judged, and says that it needs ``--seeds``.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

from scipy import stats

#: Two-sided confidence of every decision.
CONFIDENCE = 0.95


@dataclass(frozen=True)
class Stat:
    """One seed's value of a statistic, with its within-run standard error if it has one."""

    value: float
    se: float | None = None


@dataclass(frozen=True)
class NotJudged:
    """Why a statistic cannot be computed from what was run."""

    reason: str


@dataclass(frozen=True)
class Estimate:
    """A statistic over seeds: the mean, its standard error, and the critical value used.

    Attributes
    ----------
    value : float
        Mean over seeds (the value itself for one seed).
    se : float
        Standard error of the mean over seeds, or the within-run standard error.
    crit : float
        Multiplier of ``se`` for a two-sided 95 % interval (Student's t, ``n − 1`` dof;
        the normal 1.96 for one seed with a within-run error).
    values : tuple of float
        The per-seed values.
    """

    value: float
    se: float
    crit: float
    values: tuple[float, ...]

    @property
    def seeds(self) -> int:
        return len(self.values)


def critical_value(seeds: int) -> float:
    """Two-sided 95 % multiplier: Student's t with ``seeds − 1`` dof, or 1.96 for one."""
    q = 0.5 + CONFIDENCE / 2
    return float(stats.t.ppf(q, seeds - 1)) if seeds >= 2 else float(stats.norm.ppf(q))


def estimate(per_seed: Sequence[Stat | NotJudged], needs_seeds: str = "") -> Estimate | NotJudged:
    """Combine one statistic over seeds.

    Parameters
    ----------
    per_seed : sequence of Stat or NotJudged
        The statistic of every seed.
    needs_seeds : str
        Non-empty when a single run has no honest standard error for this statistic:
        the reason, quoted when only one seed was run.

    Returns
    -------
    Estimate or NotJudged
        Not judged when no seed, or fewer than half of them, gave a finite value.
    """
    good = [s for s in per_seed if isinstance(s, Stat) and math.isfinite(s.value)]
    if not good or 2 * len(good) < len(per_seed):
        reasons = [s.reason for s in per_seed if isinstance(s, NotJudged)]
        why = reasons[0] if reasons else "no finite value"
        if len(per_seed) > 1:
            why = f"{why} (in {len(per_seed) - len(good)} of {len(per_seed)} seeds)"
        return NotJudged(why)
    values = tuple(float(s.value) for s in good)
    n = len(values)
    if n >= 2:
        mean = sum(values) / n
        sd = math.sqrt(sum((v - mean) ** 2 for v in values) / (n - 1))
        return Estimate(mean, sd / math.sqrt(n), critical_value(n), values)
    se = good[0].se
    if needs_seeds or se is None or not math.isfinite(se):
        return NotJudged(f"needs --seeds 2 or more: {needs_seeds or 'no within-run error'}")
    return Estimate(values[0], float(se), critical_value(1), values)


@dataclass(frozen=True)
class Within:
    """Consistent with the band [lo, hi] at 95 %, with the power to tell ``max_half`` apart.

    ``False`` when the whole 95 % interval lies outside the band: the paper's value is
    contradicted, however wide the interval (a rejection needs no power). ``None`` (not
    judged) when the interval reaches the band but its half-width exceeds ``max_half``:
    the run cannot tell the paper's value from one ``max_half`` away, so agreement
    would mean nothing. ``True`` otherwise.
    """

    lo: float
    hi: float
    max_half: float | None = None

    def __call__(self, value: float, se: float, crit: float) -> bool | None:
        half = crit * se
        if value + half < self.lo or value - half > self.hi:
            return False
        if self.max_half is not None and half > self.max_half:
            return None
        return True

    def words(self, scale: str = "") -> str:
        band = f"{self.lo:.4g}" if self.lo == self.hi else f"[{self.lo:.4g}, {self.hi:.4g}]"
        power = (
            f"; not judged if it does and the 95 % half-width exceeds {self.max_half:.3g}"
            if self.max_half is not None
            else ""
        )
        return f"{scale}the 95 % interval overlaps {band} (no: it misses it){power}"


@dataclass(frozen=True)
class Nearer:
    """Within ``tol`` of ``target`` at 95 %, and distinguishable from ``rival``.

    For a value the paper prefers over a rival (D ≈ 1.2 for Maxwell–Boltzmann noise
    against 1.27 for Gaussian noise): ``False`` when the 95 % interval, widened by
    ``tol``, does not reach ``target`` (contradicted, however wide the interval);
    ``None`` when it reaches both, or when it reaches ``target`` but the 95 % half-width
    alone exceeds half the distance between them (the run cannot tell them apart);
    ``True`` when it reaches ``target`` and not ``rival``.
    """

    target: float
    rival: float
    tol: float

    def __call__(self, value: float, se: float, crit: float) -> bool | None:
        half = crit * se + self.tol
        if abs(value - self.target) > half:
            return False
        if crit * se > abs(self.target - self.rival) / 2:
            return None
        if abs(value - self.rival) <= half:
            return None
        return True

    def words(self, scale: str = "") -> str:
        return (
            f"{scale}the 95 % interval widened by {self.tol:.3g} reaches {self.target:.4g} "
            f"and not {self.rival:.4g} (no: it does not reach {self.target:.4g}); not judged "
            f"if it reaches both, or its half-width exceeds "
            f"{abs(self.target - self.rival) / 2:.3g}"
        )


@dataclass(frozen=True)
class Above:
    """An effect above ``lo``: ``True`` if the whole 95 % interval lies above ``lo``.

    ``False`` if the interval lies below ``lo + resolution`` (any effect is smaller than
    ``resolution``, or of the other sign); ``None`` otherwise (the run cannot tell).
    """

    lo: float
    resolution: float

    def __call__(self, value: float, se: float, crit: float) -> bool | None:
        half = crit * se
        if value - half > self.lo:
            return True
        if value + half < self.lo + self.resolution:
            return False
        return None

    def words(self, scale: str = "") -> str:
        return (
            f"{scale}the 95 % interval lies above {self.lo:.4g} (no: it lies below "
            f"{self.lo + self.resolution:.4g}; else not judged)"
        )


@dataclass(frozen=True)
class Below:
    """Below ``hi``: ``True`` if the whole 95 % interval lies below ``hi``.

    ``False`` if it lies above ``hi − resolution``; ``None`` otherwise.
    """

    hi: float
    resolution: float

    def __call__(self, value: float, se: float, crit: float) -> bool | None:
        half = crit * se
        if value + half < self.hi:
            return True
        if value - half > self.hi - self.resolution:
            return False
        return None

    def words(self, scale: str = "") -> str:
        return (
            f"{scale}the 95 % interval lies below {self.hi:.4g} (no: it lies above "
            f"{self.hi - self.resolution:.4g}; else not judged)"
        )


def combine(parts: Sequence[bool | None]) -> bool | None:
    """All parts must hold: ``False`` if any fails, else ``None`` if any is not judged."""
    if any(p is False for p in parts):
        return False
    if any(p is None for p in parts):
        return None
    return True


def fisher_p(p_values: Sequence[float]) -> float:
    """Fisher's combination of independent p-values (one per seed)."""
    ps = [min(max(float(p), 1e-300), 1.0) for p in p_values]
    return float(stats.chi2.sf(-2.0 * sum(math.log(p) for p in ps), 2 * len(ps)))


def shape_verdict(p_claimed: float, p_alternative: float, level: float = 0.05) -> bool | None:
    """A goodness-of-fit claim judged with power.

    ``False`` when the claimed shape is rejected at ``level``; ``True`` when it is
    not, but the alternative is (the test could tell them apart); ``None`` when
    neither is rejected (the test has no power to tell them apart).
    """
    if p_claimed < level:
        return False
    return True if p_alternative < level else None
