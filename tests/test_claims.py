"""Every claim rule on made-up figure numbers, on both sides of its threshold.

The rules are pure functions of numbers, so each is tried where it must hold, where it
must fail, and where it must refuse to judge (no power, no recording, too few seeds).
"""

from __future__ import annotations

import math

import pytest

from horolab.figures.claims import CLAIMS
from horolab.figures.verdicts import (
    Above,
    Below,
    Nearer,
    NotJudged,
    Stat,
    Within,
    combine,
    critical_value,
    estimate,
    fisher_p,
    shape_verdict,
)


def claim(figure: str, part: str):
    (c,) = [c for c in CLAIMS if c.figure == figure and part in c.statement]
    return c


def verdict(figure: str, part: str, numbers):
    return claim(figure, part).evaluate(numbers).reproduced


def seeds(make, values):
    """Numbers of one figure for several seeds, ``make(value)`` each."""
    return [make(v) for v in values]


# --- the machinery ----------------------------------------------------------------------


def test_estimate_over_seeds_uses_the_standard_error_and_student_t():
    est = estimate([Stat(1.0), Stat(2.0), Stat(3.0)])
    assert est.value == pytest.approx(2.0)
    assert est.se == pytest.approx(1.0 / math.sqrt(3))
    assert est.crit == pytest.approx(4.3027, abs=1e-3)  # t(0.975, 2)
    assert critical_value(1) == pytest.approx(1.95996, abs=1e-4)
    assert critical_value(8) == pytest.approx(2.3646, abs=1e-3)


def test_estimate_of_one_seed_needs_an_honest_within_run_error():
    assert estimate([Stat(1.0, 0.1)]).se == 0.1
    assert isinstance(estimate([Stat(1.0, 0.1)], needs_seeds="correlated"), NotJudged)
    assert isinstance(estimate([Stat(1.0)]), NotJudged)
    # fewer than half the seeds with a value: not judged; half or more: judged on those
    assert isinstance(estimate([NotJudged("x"), NotJudged("x"), Stat(1.0, 0.1)]), NotJudged)
    assert estimate([NotJudged("x"), Stat(1.0), Stat(1.2)]).value == pytest.approx(1.1)


def test_decision_rules_on_both_sides():
    w = Within(1.15, 1.25, max_half=0.035)
    assert w(1.20, 0.01, 2.0) is True
    assert w(1.28, 0.01, 2.0) is False  # 1.28 − 0.02 > 1.25
    assert w(1.27, 0.02, 2.0) is None  # reaches the band, half-width 0.04: no power
    assert w(1.40, 0.05, 2.0) is False  # half-width 0.1, yet the band is missed: rejected
    assert w(1.05, 0.03, 2.0) is False  # below the band, however uncertain
    near = Nearer(1.2, 1.27, 0.035)
    assert near(1.21, 0.005, 2.0) is True
    assert near(1.25, 0.005, 2.0) is False  # nearer 1.27
    assert near(1.235, 0.01, 2.0) is None  # reaches both
    assert near(1.45, 0.1, 2.0) is False  # far off: contradicted, however uncertain
    assert near(1.30, 0.1, 2.0) is None  # reaches 1.2, but cannot tell it from 1.27
    up = Above(0.0, resolution=0.1)
    assert up(0.3, 0.1, 2.0) is True
    assert up(0.0, 0.02, 2.0) is False  # any effect is below the resolution
    assert up(-0.3, 0.1, 2.0) is False  # the other sign
    assert up(0.1, 0.1, 2.0) is None  # cannot tell
    down = Below(1.5, resolution=0.05)
    assert down(1.3, 0.05, 2.0) is True
    assert down(1.52, 0.01, 2.0) is False
    assert down(1.45, 0.05, 2.0) is None
    assert combine([True, True]) is True
    assert combine([True, None]) is None
    assert combine([None, False]) is False


def test_fisher_and_shape_rules():
    # three seeds each with p = 0.1 combine to p ≈ 0.032: pooling gives power
    assert fisher_p([0.1, 0.1, 0.1]) == pytest.approx(0.0318, abs=5e-4)
    assert fisher_p([0.5]) == pytest.approx(0.5)
    assert shape_verdict(0.4, 0.001) is True
    assert shape_verdict(0.01, 0.001) is False
    assert shape_verdict(0.4, 0.3) is None


def test_every_claim_has_a_rule_and_a_basis_and_evaluates_on_nothing():
    for c in CLAIMS:
        assert c.rule and c.basis in ("simulation", "measured clock", "gas run")
        v = c.evaluate({})
        assert v.reproduced is None and v.reason


# --- Fig. 1b ----------------------------------------------------------------------------


def widths(w, se=1e-3):
    return {f"Q={q}": {"relative_width": x, "relative_width_stderr": se}
            for q, x in zip(("1000", "2000", "4000"), w, strict=True)}  # fmt: skip


def test_wider_minimum_compares_relative_widths_with_their_errors():
    part = "wider minimum"
    assert verdict("period-vs-torque", part, widths((0.20, 0.15, 0.10))) is True
    # the 0.4.0 quick run's relative widths: not monotonic
    assert verdict("period-vs-torque", part, widths((0.143, 0.158, 0.147))) is False
    # ordered, but within the curvature fit's error: cannot tell
    assert verdict("period-vs-torque", part, widths((0.150, 0.149, 0.148), se=0.01)) is None
    # equal widths, well measured: not wider
    assert verdict("period-vs-torque", part, widths((0.150, 0.150, 0.150), se=1e-4)) is False
    assert verdict("period-vs-torque", part, {}) is None


# --- Fig. 5 and 6 -----------------------------------------------------------------------


@pytest.mark.parametrize("q", ["Q = 4000", "Q = 1000"])
def test_linear_slope_within_its_interval_with_power(q):
    key = q.replace(" ", "")

    def n(s, se, pts=12):
        return {key: {"slope_loglog": s, "slope_loglog_stderr": se, "region2_points": pts}}

    assert verdict("accuracy-vs-entropy", f"({q})", n(0.99, 0.01)) is True
    assert verdict("accuracy-vs-entropy", f"({q})", n(0.954, 0.010)) is False  # 0.4.0
    assert verdict("accuracy-vs-entropy", f"({q})", n(0.95, 0.2)) is None  # no power
    assert verdict("accuracy-vs-entropy", f"({q})", n(1.0, 0.01, pts=3)) is None
    # over seeds: judged on the spread of the slope, not on each fit's error
    over = [n(s, 1e-6) for s in (0.90, 0.93, 0.91, 0.92)]
    assert verdict("accuracy-vs-entropy", f"({q})", over) is False
    v = claim("accuracy-vs-entropy", f"({q})").evaluate([n(s, 1e-6) for s in (0.99, 1.01, 1.0)])
    assert v.reproduced is True and v.seeds == 3 and v.fraction == pytest.approx(1 / 3)


def test_ratio_of_four_needs_seeds_and_lies_within_a_factor_one_and_a_half():
    key = "N_ratio_Q4000_over_Q1000_at_equal_entropy"
    c = "4× smaller"
    assert verdict("accuracy-vs-entropy", c, seeds(lambda r: {key: r}, (3.9, 4.2, 4.0))) is True
    assert verdict("accuracy-vs-entropy", c, seeds(lambda r: {key: r}, (2.0, 2.1, 1.9))) is False
    assert verdict("accuracy-vs-entropy", c, {key: 4.0}) is None  # one run: no honest error
    assert verdict("accuracy-vs-entropy", c, seeds(lambda r: {key: r}, (1.0, 8.0, 3.0))) is None


def test_peak_ratio_has_both_bounds_and_needs_saturation():
    key = "peak_N_ratio_Q4000_over_Q1000"
    c = "peak accuracy"
    assert verdict("accuracy-vs-entropy", c, seeds(lambda r: {key: r}, (1.5, 1.6, 1.4))) is True
    assert verdict("accuracy-vs-entropy", c, seeds(lambda r: {key: r}, (2.5, 2.6, 2.7))) is False
    assert verdict("accuracy-vs-entropy", c, seeds(lambda r: {key: r}, (0.7, 0.8, 0.75))) is False
    assert verdict("accuracy-vs-entropy", c, [{key: None}] * 3) is None  # no region 3


def test_region_shift_is_judged_on_the_start_of_saturation_only():
    def n(s1000, s4000, r1000=4e-7, r4000=1e-7):
        return {
            "Q=1000": {"region1_end_J_per_K": r1000, "region3_start_J_per_K": s1000},
            "Q=4000": {"region1_end_J_per_K": r4000, "region3_start_J_per_K": s4000},
        }

    c = "boundaries"
    moved = [n(4e-6, 2e-6), n(4.4e-6, 2e-6), n(3.8e-6, 2.1e-6)]
    same = [n(2e-6, 2e-6), n(2.02e-6, 2e-6), n(1.98e-6, 2e-6)]
    unsure = [n(2e-6, 2e-6), n(3e-6, 2e-6), n(2.5e-6, 2e-6)]
    assert verdict("accuracy-vs-entropy", c, moved) is True
    assert verdict("accuracy-vs-entropy", c, same) is False
    assert verdict("accuracy-vs-entropy", c, unsure) is None
    # region 1 moves as 1/Q by construction: alone it does not count
    assert verdict("accuracy-vs-entropy", c, [n(None, None)] * 3) is None


def test_chronometer_same_n_and_same_slope():
    key = "N_ratio_chronometer_over_grasshopper_at_equal_entropy"
    c = "same N"
    assert verdict("escapements", c, seeds(lambda r: {key: r}, (0.95, 1.05, 1.0))) is True
    assert verdict("escapements", c, seeds(lambda r: {key: r}, (0.5, 0.55, 0.6))) is False

    def n(sg, sc, se=0.01):
        return {
            "grasshopper": {"slope_loglog": sg, "slope_loglog_stderr": se},
            "chronometer": {"slope_loglog": sc, "slope_loglog_stderr": se},
        }

    assert verdict("escapements", "same slope", n(0.95, 0.96)) is True
    assert verdict("escapements", "same slope", n(0.95, 0.80)) is False
    assert verdict("escapements", "same slope", n(0.95, 0.96, se=0.1)) is None


# --- Fig. 3b ----------------------------------------------------------------------------


def test_histogram_width_orderings_need_seeds_and_significance():
    def q(s):
        return {"Q": {k: {"std_period_s": v} for k, v in zip(("750", "1500", "3000"), s,
                                                             strict=True)}}  # fmt: skip

    def kt(s):
        return {"kT": {k: {"std_period_s": v} for k, v in zip(("0.45", "0.9", "1.8"), s,
                                                              strict=True)}}  # fmt: skip

    wider = [q((4e-3 * f, 3e-3 * f, 2e-3 * f)) for f in (1.0, 1.05, 0.95)]
    mixed = [q((4e-3, 2.5e-3 * f, 3e-3)) for f in (1.0, 1.05, 0.95)]
    unsure = [q((4e-3, 3e-3 * f, 3e-3)) for f in (1.0, 1.1, 0.9)]
    assert verdict("histogram-q-kt", "lower Q", wider) is True
    assert verdict("histogram-q-kt", "lower Q", mixed) is False
    assert verdict("histogram-q-kt", "lower Q", unsure) is None
    assert verdict("histogram-q-kt", "lower Q", wider[0]) is None  # one run: correlated
    hot = [kt((2e-3 * f, 3e-3 * f, 4e-3 * f)) for f in (1.0, 1.05, 0.95)]
    cold = [kt((4e-3 * f, 3e-3 * f, 2e-3 * f)) for f in (1.0, 1.05, 0.95)]
    assert verdict("histogram-q-kt", "higher kT", hot) is True
    assert verdict("histogram-q-kt", "higher kT", cold) is False


# --- the gas ----------------------------------------------------------------------------


def test_collision_count_is_never_judged():
    for c in (30000, 10000):
        v = claim("gas-velocities", "collisions").evaluate({"collisions": c})
        assert v.reproduced is None and "run length" in v.reason


def test_wall_hit_shape_needs_the_power_to_tell_gaussian_from_rayleigh():
    def n(pg, pr):
        return {
            "fits": {"gaussian": {"ks_pvalue_eff": pg}, "flux_maxwellian": {"ks_pvalue_eff": pr}},
            "n_eff": 200.0,
        }

    c = "Maxwell–Boltzmann"
    assert verdict("gas-velocities", c, [n(0.5, 0.001)]) is True
    assert verdict("gas-velocities", c, [n(0.001, 0.4)]) is False
    v = claim("gas-velocities", c).evaluate([n(0.4, 0.3), n(0.6, 0.5)])
    assert v.reproduced is None and "no power" in v.reason  # the 0.4.0 situation
    # pooled over seeds a weak disagreement in each becomes a rejection
    assert verdict("gas-velocities", c, [n(0.5, 0.1)] * 3) is True


# --- the measured clock -----------------------------------------------------------------


def real(d, is_real=True):
    return {**d, "measured_real": is_real}


def test_measured_clock_claims_are_null_without_a_recording():
    good = {
        "std_period_s": 0.009,
        "std_period_stderr_s": 2e-4,
        "mean_period_s": 1.805,
        "mean_period_stderr_s": 1e-3,
    }
    for part in ("σ_T", "mean period"):
        assert verdict("recording", part, real(good)) is True
        assert verdict("recording", part, real(good, False)) is None
        assert verdict("recording", part, good) is None
    assert verdict("recording", "σ_T", real({**good, "std_period_s": 0.004})) is False
    assert verdict("recording", "σ_T", real({**good, "std_period_stderr_s": 0.003})) is None
    assert verdict("recording", "mean period", real({**good, "mean_period_s": 1.797})) is False
    assert verdict("recording", "mean period", real({**good, "mean_period_s": 1.7995})) is None


def test_measured_tails_and_hurst_on_a_recording_only():
    def tails(k, se=0.1):
        return {"measured": {"excess_kurtosis": k, "excess_kurtosis_stderr_eff": se}}

    assert verdict("period-histogram", "measured periods", real(tails(0.5))) is True
    assert verdict("period-histogram", "measured periods", real(tails(0.0, se=0.02))) is False
    assert verdict("period-histogram", "measured periods", real(tails(0.05))) is None
    assert verdict("period-histogram", "measured periods", real(tails(0.5), False)) is None

    def h(x, se=0.02):
        return {"measured": {"hurst_dfa": x, "hurst_dfa_stderr": se}}

    assert verdict("dimension-vs-length", "Hurst", real(h(0.71))) is True
    assert verdict("dimension-vs-length", "Hurst", real(h(0.5))) is False
    assert verdict("dimension-vs-length", "Hurst", real(h(0.5, se=0.2))) is None
    assert verdict("dimension-vs-length", "Hurst", h(0.71)) is None


def test_self_similarity_fails_for_a_straight_line():
    def n(dw, dp, se=0.02):
        return real(
            {
                "dimension_whole": dw,
                "dimension_whole_stderr": se,
                "dimension_part": dp,
                "dimension_part_stderr": se,
            }
        )

    c = "self-similar"
    assert verdict("self-similarity", c, n(1.30, 1.28)) is True
    assert verdict("self-similarity", c, n(1.0, 1.0, se=1e-3)) is False  # a straight line
    assert verdict("self-similarity", c, n(1.40, 1.10)) is False  # part unlike the whole
    assert verdict("self-similarity", c, {**n(1.30, 1.28), "measured_real": False}) is None


# --- the LEGO model ---------------------------------------------------------------------


def test_simulated_tails_over_seeds():
    def n(k):
        return {"simulated": {"excess_kurtosis": k}}

    c = "Maxwell–Boltzmann simulation"
    assert verdict("period-histogram", c, seeds(n, (0.30, 0.35, 0.40))) is True
    assert verdict("period-histogram", c, seeds(n, (0.0, 0.01, -0.01))) is False
    assert verdict("period-histogram", c, seeds(n, (0.0, 0.3, -0.1))) is None
    assert verdict("period-histogram", c, n(0.3)) is None  # one run: correlated periods


def mb(d, d4=1.0, gauss=None):
    seg = {"converged_dimension": d, "dimension_at_shortest_length": d4}
    out = {"Maxwell–Boltzmann": {"converged_dimension": d, "segments_cover": seg}}
    if gauss is not None:
        out["Gaussian"] = {"converged_dimension": gauss}
    return out


def test_dimension_claims_separate_one_point_two_from_one_point_two_seven():
    c = "Maxwell–Boltzmann noise: D"
    assert verdict("dimension-vs-length", c, seeds(mb, (1.20, 1.21, 1.19, 1.20))) is True
    assert verdict("dimension-vs-length", c, seeds(mb, (1.27, 1.28, 1.26, 1.27))) is False
    assert verdict("dimension-vs-length", c, seeds(mb, (1.386, 1.39, 1.38, 1.385))) is False
    assert verdict("dimension-vs-length", c, seeds(mb, (1.0, 1.4, 1.2))) is None  # no power
    assert verdict("dimension-vs-length", c, seeds(mb, (1.20, 1.26, 1.23, 1.25))) is None
    assert verdict("dimension-vs-length", c, mb(1.2)) is None  # one run: window spread only

    def g(d):
        return mb(1.3, gauss=d)

    c = "Gaussian noise: D"
    assert verdict("dimension-vs-length", c, seeds(g, (1.27, 1.275, 1.265, 1.27))) is True
    assert verdict("dimension-vs-length", c, seeds(g, (1.20, 1.21, 1.19, 1.20))) is False


def test_dimension_starts_at_one_and_stays_below_brownian():
    # at 4 periods D is the estimator's, not the curve's: never judged
    v = claim("dimension-vs-length", "starts from 1").evaluate([mb(1.3, d4=1.0)] * 3)
    assert v.reproduced is None and "box levels" in v.reason
    c = "below Brownian"
    low = [mb(x, gauss=x + 0.05) for x in (1.30, 1.31, 1.29)]
    brown = [mb(x, gauss=1.3) for x in (1.50, 1.51, 1.505)]
    assert verdict("dimension-vs-length", c, low) is True
    assert verdict("dimension-vs-length", c, brown) is False
    unsure = [mb(x, gauss=1.3) for x in (1.30, 1.45, 1.40)]
    assert verdict("dimension-vs-length", c, unsure) is None
    # the measured part counts only with a recording
    with_meas = [{**n, "measured": {"converged_dimension": 1.6, "converged_dimension_stderr": 0.01}}
                 for n in low]  # fmt: skip
    assert verdict("dimension-vs-length", c, with_meas) is True
    assert verdict("dimension-vs-length", c, [real(n) for n in with_meas]) is False


def test_reasons_for_a_no_quote_the_theory_and_the_calibration():
    n = {
        "Q=4000": {
            "slope_loglog": 0.91,
            "slope_loglog_stderr": 0.01,
            "region2_points": 12,
            "theory_slope_loglog_region2": 0.905,
            "theory_slope_loglog_region2_long_record": 0.8,
        }
    }
    v = claim("accuracy-vs-entropy", "(Q = 4000)").evaluate(n)
    assert v.reproduced is False and "predicts slope 0.905" in v.reason

    def d(x, rw=1.39, fbm=1.15):
        cal = {
            "random walk (D = 1.5)": {"converged_dimension": rw},
            "fBm H = 0.8 (D = 1.2)": {"converged_dimension": fbm},
        }
        out = mb(x)
        out["Maxwell–Boltzmann"]["hurst_dfa"] = 0.5
        return {**out, "calibration": cal}

    c = claim("dimension-vs-length", "Maxwell–Boltzmann noise: D")
    v = c.evaluate([d(x) for x in (1.38, 1.39, 1.385)])
    assert v.reproduced is False and "that of a random walk" in v.reason
    v = c.evaluate([d(x, rw=1.6, fbm=1.33) for x in (1.32, 1.33, 1.325)])
    assert v.reproduced is False and "estimator's bias" in v.reason
