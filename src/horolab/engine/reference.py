"""A naive, plain-Python reference of the fixed-step scheme, for testing the kernel.

It integrates the same velocity-Verlet scheme as :mod:`horolab.engine.kernel` on the
same raw noise, but in the most obvious way: it stores the whole trajectory first
and finds the events afterwards, with its own torque, noise and interpolation code.
Only for short runs (it is ~1000× slower than the kernel).
"""

from __future__ import annotations

import math

import numpy as np

from ..model import Clock, GrasshopperEscapement
from ..model.escapements import (
    ChronometerEscapement,
    DeadbeatEscapement,
    NoEscapement,
    RecoilEscapement,
)

#: the escapements that impulse over a lift and release the pallets leaving it
_LIFT = (DeadbeatEscapement, RecoilEscapement)


def _sgn(x: float) -> float:
    return float(x > 0) - float(x < 0)


def torque_escapement(esc, alpha: float, omega: float, relay: float) -> float:
    if isinstance(esc, NoEscapement):
        return 0.0
    if isinstance(esc, GrasshopperEscapement):
        if esc.form == "driving":
            return esc.torque_Nm * relay
        g = _sgn(alpha - esc.alpha_r_rad * _sgn(omega))
        return -esc.torque_Nm * g if esc.form == "driving-memoryless" else esc.torque_Nm * g
    if isinstance(esc, ChronometerEscapement):
        active = abs(alpha) < esc.half_width_rad and (esc.swings == "both" or omega > 0)
        return esc.torque_Nm * _sgn(omega) if active else 0.0
    if isinstance(esc, _LIFT):
        if abs(alpha) < esc.half_lift_rad:
            return esc.torque_Nm * _sgn(omega)
        if isinstance(esc, DeadbeatEscapement):
            # locking friction on the dead faces, against the motion
            return -esc.friction_coefficient * esc.torque_Nm * _sgn(omega)
        # the wheel pushing the pallet back toward the centre
        return -esc.torque_Nm * _sgn(alpha)
    raise TypeError(esc)


def torque_noise(clock: Clock, raw: float, dt: float) -> float:
    kn = clock.noise.kernel_noise(dt)
    p = kn.params
    if kn.code == 0:
        return 0.0
    if kn.code == 1:
        return p[0] * raw
    if kn.code == 2:
        mb = clock.noise
        norm = math.sqrt(mb.mass / (2 * math.pi * mb.kT))
        u, s = raw, 1.0
        if mb.sign == "random":
            u, s = (2 * raw, 1.0) if raw < 0.5 else (2 * raw - 1.0, -1.0)
        v = mb.v_max * u
        val = mb.amplitude_Nm * v * norm * math.exp(-mb.mass * v * v / (2 * mb.kT))
        if mb.sign == "random":
            return s * val
        if mb.sign == "mean-removed":
            return val - p[4]
        return val
    table = kn.table
    return p[0] * table[min(int(raw * len(table)), len(table) - 1)]


def hermite(y0, y1, d0, d1, dt, th):
    h00 = 2 * th**3 - 3 * th**2 + 1
    h10 = th**3 - 2 * th**2 + th
    h01 = -2 * th**3 + 3 * th**2
    h11 = th**3 - th**2
    return h00 * y0 + h10 * dt * d0 + h01 * y1 + h11 * dt * d1


def hermite_dot(y0, y1, d0, d1, dt, th):
    return (
        (6 * th**2 - 6 * th) * y0 / dt
        + (3 * th**2 - 4 * th + 1) * d0
        + (-6 * th**2 + 6 * th) * y1 / dt
        + (3 * th**2 - 2 * th) * d1
    )


def solve_level(y0, y1, d0, d1, dt, level):
    """Newton's method from the linear guess, kept in [0, 1] (as the kernel)."""
    th = (level - y0) / (y1 - y0) if y1 != y0 else 0.5
    th = min(max(th, 0.0), 1.0)
    for _ in range(6):
        f = hermite(y0, y1, d0, d1, dt, th) - level
        df = hermite_dot(y0, y1, d0, d1, dt, th) * dt
        if df == 0:
            break
        step = f / df
        th = min(max(th - step, 0.0), 1.0)
        if abs(step) < 1e-15:
            break
    return th


def reference_run(clock: Clock, raw: np.ndarray, alpha0: float, relay0: float):
    """Integrate one step per entry of ``raw`` from rest at ``alpha0``.

    Returns (crossings, ticks) in the kernel's layout: crossings rows (time, E_in,
    E_diss, E_noise, α_max, α_min, ω) and ticks rows (time, side).
    """
    p = clock.pendulum
    esc = clock.escapement
    inertia = p.inertia
    gamma = p.damping_Nms
    mgl = p.gravity_torque_Nm
    dt = clock.integration.dt_s
    n = len(raw)
    raw = [float(x) for x in raw]
    alpha = [alpha0]
    omega = [0.0]
    half = [0.0]  # ω½ of step i is half[i + 1]
    relay = [relay0]
    m_start, m_end, noise = [], [], []
    ticks = []
    for i in range(n):
        a, w, s = alpha[i], omega[i], relay[i]
        xi = torque_noise(clock, raw[i], dt)
        m0 = torque_escapement(esc, a, w, s)
        wh = w + 0.5 * dt * (-mgl * math.sin(a) - gamma * w + m0 + xi) / inertia
        a1 = a + dt * wh
        s1 = s
        if isinstance(esc, GrasshopperEscapement) and esc.form == "driving":
            if s > 0 and a1 >= esc.alpha_r_rad:
                s1 = -1.0
            elif s < 0 and a1 <= -esc.alpha_r_rad:
                s1 = 1.0
        m1 = torque_escapement(esc, a1, wh, s1)
        w1 = (wh + 0.5 * dt * (-mgl * math.sin(a1) + m1 + xi) / inertia) / (
            1 + 0.5 * dt * gamma / inertia
        )
        alpha.append(a1)
        omega.append(w1)
        half.append(wh)
        relay.append(s1)
        m_start.append(m0)
        m_end.append(m1)
        noise.append(xi)
    # events, from the stored trajectory
    crossings = []
    e_in = e_diss = e_noise = 0.0
    a_max, a_min = -math.inf, math.inf
    for i in range(n):
        a0, a1, w0, w1 = alpha[i], alpha[i + 1], omega[i], omega[i + 1]
        da = a1 - a0
        d_in = 0.5 * (m_start[i] + m_end[i]) * da
        d_diss = gamma * 0.5 * (w0 + w1) * da
        d_noise = noise[i] * da
        th = None
        side = 0.0
        if isinstance(esc, GrasshopperEscapement) and esc.form == "driving":
            if relay[i + 1] != relay[i]:
                side = 1.0 if relay[i] > 0 else -1.0
                th = solve_level(a0, a1, w0, w1, dt, side * esc.alpha_r_rad)
        elif isinstance(esc, GrasshopperEscapement):
            m0, m1 = m_start[i], m_end[i]
            if m0 != 0 and m1 != 0 and _sgn(m0) != _sgn(m1):
                if _sgn(w0) == _sgn(w1) and w1 != 0:
                    th = solve_level(a0, a1, w0, w1, dt, esc.alpha_r_rad * _sgn(w1))
                else:
                    th = w0 / (w0 - w1) if w0 != w1 else 0.5
                side = -_sgn(m1) if esc.form == "driving-memoryless" else _sgn(m1)
        elif isinstance(esc, ChronometerEscapement):
            if m_start[i] == 0 and m_end[i] != 0:
                side = _sgn(half[i + 1])
                th = solve_level(a0, a1, w0, w1, dt, -esc.half_width_rad * side)
        elif isinstance(esc, _LIFT):
            # released: leaving the lift outwards, the torque switching
            lift = esc.half_lift_rad
            if abs(a0) < lift <= abs(a1) and m_start[i] != m_end[i]:
                side = _sgn(a1)
                th = solve_level(a0, a1, w0, w1, dt, side * lift)
        if th is not None:
            ticks.append(((i + th) * dt, side))
        if (w0 > 0 and w1 <= 0) or (w0 < 0 and w1 >= 0):
            ext = a0 + w0 * w0 * dt / (2 * (w0 - w1))
            if w0 > 0:
                a_max = max(a_max, ext)
            else:
                a_min = min(a_min, ext)
        if a0 < 0 <= a1:
            th = solve_level(a0, a1, w0, w1, dt, 0.0)
            w_c = hermite_dot(a0, a1, w0, w1, dt, th)
            crossings.append(
                (
                    (i + th) * dt,
                    e_in + th * d_in,
                    e_diss + th * d_diss,
                    e_noise + th * d_noise,
                    a_max,
                    a_min,
                    w_c,
                )
            )
            e_in, e_diss, e_noise = (1 - th) * d_in, (1 - th) * d_diss, (1 - th) * d_noise
            a_max, a_min = -math.inf, math.inf
        else:
            e_in += d_in
            e_diss += d_diss
            e_noise += d_noise
    return np.array(crossings).reshape(-1, 7), np.array(ticks).reshape(-1, 2)


# --------------------------------------------------------------------------------------
# The Δt-invariant scheme (RK4 with event location), naively.


def _rk4(f, a, w, h):
    k1 = (w, f(a, w))
    k2 = (w + h / 2 * k1[1], f(a + h / 2 * k1[0], w + h / 2 * k1[1]))
    k3 = (w + h / 2 * k2[1], f(a + h / 2 * k2[0], w + h / 2 * k2[1]))
    k4 = (w + h * k3[1], f(a + h * k3[0], w + h * k3[1]))
    a1 = a + h / 6 * (k1[0] + 2 * k2[0] + 2 * k3[0] + k4[0])
    w1 = w + h / 6 * (k1[1] + 2 * k2[1] + 2 * k3[1] + k4[1])
    return a1, w1


def reference_run_events(clock: Clock, raw: np.ndarray, alpha0: float, relay0: float):
    """The RK4-with-events scheme in plain Python; same output layout as reference_run."""
    p = clock.pendulum
    esc = clock.escapement
    inertia, gamma, mgl = p.inertia, p.damping_Nms, p.gravity_torque_Nm
    dt = clock.integration.dt_s
    relay_form = isinstance(esc, GrasshopperEscapement) and esc.form == "driving"
    level = 0.0
    if isinstance(esc, GrasshopperEscapement):
        level = esc.alpha_r_rad
    elif isinstance(esc, ChronometerEscapement):
        level = esc.half_width_rad
    elif isinstance(esc, _LIFT):
        level = esc.half_lift_rad
    crossings, ticks = [], []
    acc = {"in": 0.0, "diss": 0.0, "noise": 0.0, "max": -math.inf, "min": math.inf}

    def run_segment(t0, a, w, h, m, xi):
        def f(al, om):
            return (-mgl * math.sin(al) - gamma * om + m + xi) / inertia

        a1, w1 = _rk4(f, a, w, h)
        g0, g1 = f(a, w), f(a1, w1)

        def omega(th):  # Hermite of ω, derivatives ω'
            return hermite(w, w1, g0, g1, h, th)

        def diss(th):
            return gamma * th * h / 6 * (w**2 + 4 * omega(th / 2) ** 2 + omega(th) ** 2)

        if (w > 0 >= w1) or (w < 0 <= w1):
            th = solve_level(w, w1, g0, g1, h, 0.0)
            ext = hermite(a, a1, w, w1, h, th)
            if w > 0:
                acc["max"] = max(acc["max"], ext)
            else:
                acc["min"] = min(acc["min"], ext)
        if a < 0 <= a1:
            th = solve_level(a, a1, w, w1, h, 0.0)
            crossings.append(
                (
                    t0 + th * h,
                    acc["in"] + m * -a,
                    acc["diss"] + diss(th),
                    acc["noise"] + xi * -a,
                    acc["max"],
                    acc["min"],
                    hermite_dot(a, a1, w, w1, h, th),
                )
            )
            acc.update(
                {
                    "in": m * a1,
                    "diss": diss(1.0) - diss(th),
                    "noise": xi * a1,
                    "max": -math.inf,
                    "min": math.inf,
                }
            )
        else:
            acc["in"] += m * (a1 - a)
            acc["diss"] += diss(1.0)
            acc["noise"] += xi * (a1 - a)
        return a1, w1

    a, w, s = alpha0, 0.0, relay0
    for i, r in enumerate(float(x) for x in raw):
        xi = torque_noise(clock, r, dt)
        t0 = i * dt
        m0 = torque_escapement(esc, a, w, s)
        f0 = (m0 + xi) / inertia

        def f(al, om, f0=f0):
            return -mgl / inertia * math.sin(al) - gamma / inertia * om + f0

        a1, w1 = _rk4(f, a, w, dt)
        th = None
        if relay_form:
            lv = level if s > 0 else -level
            if (s > 0 and a1 >= lv) or (s < 0 and a1 <= lv):
                th = solve_level(a, a1, w, w1, dt, lv)
        elif not isinstance(esc, NoEscapement) and torque_escapement(esc, a1, w1, s) != m0:
            cands = [
                solve_level(a, a1, w, w1, dt, lv)
                for lv in (level, -level)
                if (a - lv) * (a1 - lv) <= 0 and a != a1
            ]
            if w * w1 <= 0 and w != w1:
                cands.append(solve_level(w, w1, f(a, w), f(a1, w1), dt, 0.0))
            th = min(cands) if cands and min(cands) <= 1 else None
        if th is None:
            a, w = run_segment(t0, a, w, dt, m0, xi)
            continue
        am, wm = run_segment(t0, a, w, th * dt, m0, xi)
        if relay_form:
            side, s = (1.0 if s > 0 else -1.0), -s
            m_after, emit = esc.torque_Nm * s, True
        else:
            m_after = torque_escapement(esc, a1, w1, s)
            if isinstance(esc, ChronometerEscapement):
                side, emit = _sgn(wm), m0 == 0 and m_after != 0
            elif isinstance(esc, _LIFT):
                side, emit = _sgn(a1), abs(a) < level <= abs(a1) and m0 != m_after
            else:
                emit = m0 != 0 and m_after != 0 and _sgn(m0) != _sgn(m_after)
                side = -_sgn(m_after) if esc.form == "driving-memoryless" else _sgn(m_after)
        if emit:
            ticks.append((t0 + th * dt, side))
        a, w = run_segment(t0 + th * dt, am, wm, (1 - th) * dt, m_after, xi)
    return np.array(crossings).reshape(-1, 7), np.array(ticks).reshape(-1, 2)
