"""Allan, modified Allan and time deviation: NBS14 reference values and clock conventions."""

from __future__ import annotations

import contextlib
import io
import math

import allantools
import numpy as np
import pytest

from horolab.analysis import (
    accuracy,
    clock_stability,
    fractional_gaussian_noise,
    identify_noise,
    stability,
)
from horolab.errors import HorolabError

# NBS14 test suite, NIST SP 1065 (Riley, Handbook of Frequency Stability Analysis, 2008),
# section 12.4, as also used by allantools' tests. 10-point phase data, tau0 = 1 s:
NBS14_PHASE = [
    0.0,
    103.11111,
    123.22222,
    157.33333,
    166.44444,
    48.55555,
    -96.33333,
    -2.22222,
    111.88889,
    0.0,
]
NBS14_10 = {  # tau = 1, 2
    "adev": (91.22945, 85.95287),  # overlapping Allan deviation
    "mdev": (91.22945, 74.78849),
    "tdev": (52.67135, 86.35831),
}
# 1000-point frequency data from the NBS14 generator, tau = 1, 10, 100:
NBS14_1000 = {
    "adev": (2.922319e-01, 9.159953e-02, 3.241343e-02),  # overlapping
    "mdev": (2.922319e-01, 6.172376e-02, 2.170921e-02),
    "tdev": (1.687202e-01, 3.563623e-01, 1.253382e00),
}


def nbs14_1000_frequency() -> np.ndarray:
    n = [1234567890]
    for _ in range(999):
        n.append((16807 * n[-1]) % 2147483647)
    assert n[1:4] == [395529916, 1209410747, 633705974]  # as printed in SP 1065
    return np.array(n, dtype=float) / 2147483647


def test_nbs14_10_point():
    st = stability(NBS14_PHASE, tau0_s=1.0, af=[1, 2])
    for kind, ref in NBS14_10.items():
        curve = getattr(st, kind)
        assert curve.tau_s.tolist() == [1.0, 2.0]
        assert curve.value == pytest.approx(ref, rel=1e-4)


def test_nbs14_1000_point():
    y = nbs14_1000_frequency()
    phase = np.concatenate([[0.0], np.cumsum(y)])  # tau0 = 1 s
    st = stability(phase, tau0_s=1.0, af=[1, 10, 100])
    for kind, ref in NBS14_1000.items():
        assert getattr(st, kind).value == pytest.approx(ref, rel=1e-4)


def test_nbs14_as_a_clock_with_a_two_second_period():
    # periods T_i = T0 (1 + c y_i): the clock's fractional frequency is c (y_i - mean)/
    # (1 + c mean y), one sample per period; tau must come out in seconds, m * T̄.
    t0, c = 2.0, 1e-6
    y = nbs14_1000_frequency()
    periods = t0 * (1.0 + c * y)
    st = clock_stability(periods, af=[1, 10, 100])
    assert st.tau0_s == pytest.approx(periods.mean(), rel=1e-15)
    assert st.adev.tau_s == pytest.approx([2.0, 20.0, 200.0], rel=1e-6)
    for kind in ("adev", "mdev"):
        assert getattr(st, kind).value / c == pytest.approx(NBS14_1000[kind], rel=1e-4)
    # TDEV is in seconds: scales with c * T0 (phase in s) ...
    assert st.tdev.value / (c * t0) == pytest.approx(NBS14_1000["tdev"], rel=1e-4)
    # ... and the reference period does not change any deviation
    other = clock_stability(periods, reference_period_s=1.9, af=[1, 10, 100])
    assert other.adev.value == pytest.approx(st.adev.value, rel=1e-9)


def test_noise_identification_matches_allantools():
    rng = np.random.default_rng(0)
    for trial in range(12):
        x = rng.standard_normal(400)  # white phase
        if trial % 3 == 1:
            x = np.cumsum(x)  # white frequency
        elif trial % 3 == 2:
            x = np.cumsum(np.cumsum(x))  # random-walk frequency
        for af in (1, 2, 4):
            ours = identify_noise(x, af)
            with contextlib.redirect_stdout(io.StringIO()):
                alpha, alpha_f, d, rho = allantools.autocorr_noise_id(x, af)
            assert (ours.alpha, ours.differences) == (alpha, d)
            assert ours.alpha_estimate == pytest.approx(alpha_f, abs=1e-9)
    assert identify_noise(np.cumsum(rng.standard_normal(4000)), 1).alpha == 0


def test_confidence_intervals_cover_the_true_deviation():
    # white FM with unit frequency variance: ADEV(m) = 1/sqrt(m) exactly. A 68.3 %
    # interval should cover it in 68.3 % of records; over 200 records the coverage has a
    # binomial standard error of 0.033, so we accept 0.683 +- 4 * 0.033.
    rng = np.random.default_rng(3)
    hits = np.zeros(2)
    reps = 200
    for _ in range(reps):
        phase = np.concatenate([[0.0], np.cumsum(rng.standard_normal(256))])
        st = stability(phase, tau0_s=1.0, af=[1, 8])
        truth = np.array([1.0, 1.0 / math.sqrt(8)])
        hits += (st.adev.ci_low <= truth) & (truth <= st.adev.ci_high)
    assert hits / reps == pytest.approx([0.683, 0.683], abs=4 * 0.033)


def test_accuracy_equals_inverse_adev_squared_for_independent_periods():
    # With tau0 = T̄ and y = (T - T_R)/T̄, ADEV^2(tau0) = <(T_{i+1} - T_i)^2>/(2 T̄^2),
    # which for independent periods is sigma^2/T̄^2 = 1/N. Over 50 offline realisations
    # of 20000 Gaussian periods, N * ADEV^2 had mean 1.0008 and spread 0.0067: 4 sigma.
    rng = np.random.default_rng(11)
    periods = 2.0 + 1e-3 * rng.standard_normal(20000)
    st = clock_stability(periods)
    n_acc = accuracy(periods).accuracy_N
    assert 1.0 / st.adev.value[0] ** 2 / n_acc == pytest.approx(1.0, abs=4 * 0.0067)
    assert st.dominant_noise_alpha == 0 and "white frequency" in st.dominant_noise
    assert st.adev_slope == pytest.approx(-0.5, abs=0.1)
    assert st.adev.tau_s[:3] == pytest.approx(periods.mean() * np.array([1, 2, 4]))
    rec = st.adev.records()[0]
    assert set(rec) >= {"tau_s", "adev", "ci_low", "ci_high"}
    assert rec["ci_low"] < rec["adev"] < rec["ci_high"]
    assert set(st.mdev.records()[0]) >= {"tau_s", "mdev", "ci_low", "ci_high"}
    assert set(st.tdev.records()[0]) >= {"tau_s", "tdev", "ci_low", "ci_high"}


def test_persistent_periods_are_not_white_fm():
    rng = np.random.default_rng(12)
    periods = 2.0 + 1e-3 * fractional_gaussian_noise(8192, 0.95, rng)
    st = clock_stability(periods)
    assert st.dominant_noise_alpha == -1  # flicker FM: S_y ~ f^(1 - 2H) = f^-0.9
    assert st.adev_slope > -0.25


def test_stability_rejects_bad_input():
    with pytest.raises(HorolabError, match="at least 4"):
        clock_stability([1.0, 1.0, 1.0])
    with pytest.raises(HorolabError, match="zero or negative"):
        clock_stability([1.0, 1.0, -1.0, 1.0, 1.0])
    with pytest.raises(HorolabError, match="averaging factors"):
        stability(np.arange(10.0) ** 2, 1.0, af=[20])
    with pytest.raises(HorolabError, match="no fluctuation"):
        clock_stability([1.0] * 10)
    with pytest.raises(HorolabError, match="tau0_s"):
        stability(np.arange(10.0) ** 2, 0.0)


# --- the module's own estimators against allantools, on the same data ----------------


def _quiet_call(fn, *args, **kw):
    with contextlib.redirect_stdout(io.StringIO()):
        return fn(*args, **kw)


def _reference_edf(alpha, m, n, modified):
    """How the EDF was taken from allantools before (Greenhall, else the simple one)."""
    try:
        e = _quiet_call(
            allantools.edf_greenhall, alpha=alpha, d=2, m=m, N=n, overlapping=True,
            modified=modified,
        )  # fmt: skip
        e = float(e)
        if np.isfinite(e) and e > 0:
            return e
    except (NotImplementedError, AssertionError, ZeroDivisionError):
        pass
    return float(_quiet_call(allantools.edf_simple, n, m, alpha))


@pytest.mark.parametrize("n", [5, 17, 200, 4097, 100_001])
def test_deviations_equal_allantools(n):
    from horolab.analysis import _allan

    rng = np.random.default_rng(n)
    for x in (
        np.cumsum(rng.standard_normal(n)),  # white FM
        rng.standard_normal(n),  # white PM
        1e-3 * np.cumsum(np.cumsum(rng.standard_normal(n))),  # random-walk FM
    ):
        tau0 = 1.8000510097220042
        rate = 1.0 / tau0
        ms = 2 ** np.arange(int(np.log2(max(1, (n - 1) // 2))) + 1)
        taus = ms * tau0
        for ours, ref in (
            (_allan.oadev(x, taus * rate, rate), allantools.oadev),
            (_allan.mdev(x, taus * rate, rate), allantools.mdev),
        ):
            t_r, d_r, _, n_r = _quiet_call(ref, x, rate=rate, data_type="phase", taus=taus)
            np.testing.assert_array_equal(ours[0], t_r)
            np.testing.assert_allclose(ours[1], d_r, rtol=1e-12, atol=0)
            np.testing.assert_array_equal(ours[2], n_r)
        st = stability(x, tau0, af=ms[ms <= (n - 1) // 2]) if n > 5 else None
        if st is not None:
            t_r, d_r, _, n_r = _quiet_call(allantools.tdev, x, rate=rate, taus=st.tdev.tau_s)
            np.testing.assert_allclose(st.tdev.value, d_r, rtol=1e-12, atol=0)


def test_edf_and_confidence_intervals_equal_allantools():
    from horolab.analysis import _allan
    from horolab.analysis.stability import ONE_SIGMA, _edf

    for n in (10, 31, 257, 4097, 1_000_001):
        for m in (1, 2, 3, 8, 33, 64, 1024, 65536):
            if m > (n - 1) // 4 and m != 1:
                continue
            for alpha in (4, 3, 2, 1, 0, -1, -2, -3):
                for modified in (False, True):
                    ours = _edf(alpha, m, n, modified)
                    if alpha in (4, 3, -3):  # outside Greenhall's tables: the simple formula
                        assert ours == n - 1
                    ref = _reference_edf(alpha, m, n, modified)
                    assert ours == pytest.approx(ref, rel=1e-12), (n, m, alpha, modified)
                    for conf in (ONE_SIGMA, 0.95):
                        lo, hi = _allan.confidence_intervals(
                            np.array([0.3]), np.array([ours]), conf
                        )
                        r_lo, r_hi = _quiet_call(allantools.confidence_interval, 0.3, ref, ci=conf)
                        assert lo[0] == pytest.approx(r_lo, rel=1e-12)
                        assert hi[0] == pytest.approx(r_hi, rel=1e-12)


def test_quadratic_detrend_equals_polyfit():
    from horolab.analysis.stability import _detrend

    rng = np.random.default_rng(5)
    for n in (30, 31, 1000, 100_001):
        t = np.arange(n, dtype=np.float64)
        for x in (
            np.cumsum(rng.standard_normal(n)),
            1e3 + 2.0 * t - 3e-4 * t**2 + rng.standard_normal(n),
        ):
            ref = x - np.polyval(np.polyfit(t, x, 2), t)
            # both are least-squares solutions: they agree to round-off of the fit,
            # eps times the size of the data (the trend removed), per point
            scale = np.max(np.abs(x)) * n * np.finfo(np.float64).eps
            np.testing.assert_allclose(_detrend(x, 2), ref, rtol=0, atol=scale)
