"""The head kinematics integrator: the one model of how head axes move, used by the simulator
(pan, tilt, ln zoom of many heads at once) and by both device emulators (one ``Axis`` each, in
the emulated device's own units).

Each axis is idle, running at a velocity for a remaining time (MODE_VELOCITY's deadman), or
slewing to a target at a capped speed. Motion is integrated exactly, so ``advance(1.0)`` equals
ten ``advance(0.1)``; a velocity that runs into a limit stops there, as a motor stalls at its
mechanical stop. The simulator's zoom axis is ln(zoom), so the field of view shrinks by the same
factor per second across the range and ``zoom_rate`` 1 traverses zoom_min..zoom_max in the
head's zoom time.

Acceleration. ``advance(..., accel=None)`` (the default, and what the device emulators use) has
infinite acceleration: speeds change instantly and motion is piecewise linear, as before. With a
finite ``accel`` per axis (the simulator's cameras) motion is piecewise quadratic, still exact:

- a velocity move ramps up to its rate at ``accel``, runs, and when its ``duration`` is over
  (the deadman, or a STOP, or a new command with another rate) brakes at ``accel`` from there,
  as a real head does when it is told to stop: it cannot know in advance when that will be.
  The distance covered is still rate x duration (the ramp-up loss equals the braking overrun);
- a goto (ABSOLUTE/RELATIVE/preset) is time-optimal trapezoidal from the current speed: brake
  if moving away, accelerate to the speed cap (or to the peak of a triangle), cruise, and
  decelerate to stop on the target (overshooting and coming back only when it is already too
  fast to stop in time);
- an idle axis that still moves brakes to rest; limits stall the axis as before.

``HeadArrays.still`` is the time each axis has been at rest (inf before it ever moved): the
simulator's lens refocuses for a while after the zoom axis stops.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field, fields

import numpy as np

from .angles import wrap
from .command import (MODE_ABSOLUTE, MODE_PRESET_CLEAR, MODE_PRESET_GOTO, MODE_PRESET_SET,
                      MODE_STOP, MODE_VELOCITY, CommandError, HeadCommand, validate_command)

AXIS_IDLE, AXIS_VELOCITY, AXIS_GOTO = 0, 1, 2

# np.clip's ufunc without its Python wrapper: this runs every simulated step.
_clip = getattr(np, '_core', np).umath.clip


@dataclass
class HeadArrays:
    """Motion state of axes, arrays of any shape; the simulator uses (..., C, 3) over
    [pan, tilt, ln zoom], an ``Axis`` shape (1,)."""
    pos: np.ndarray
    mode: np.ndarray        # AXIS_* per axis
    rate: np.ndarray        # signed velocity (AXIS_VELOCITY) or speed cap >= 0 (AXIS_GOTO)
    remaining: np.ndarray   # s of velocity left (inf = until stopped)
    target: np.ndarray      # goto target
    current: np.ndarray     # signed axis speed at the end of the last advance
    still: np.ndarray = field(default=None)   # s at rest at the end of the last advance (inf: never moved)

    def __post_init__(self):
        if self.still is None:
            self.still = np.full(np.shape(self.pos), math.inf)

    @staticmethod
    def at(pos) -> 'HeadArrays':
        pos = np.array(pos, dtype=np.float64)
        z = np.zeros_like(pos)
        return HeadArrays(pos=pos, mode=np.zeros(pos.shape, dtype=np.int8), rate=z.copy(),
                          remaining=z.copy(), target=pos.copy(), current=z.copy(),
                          still=np.full(pos.shape, math.inf))

    def copy(self) -> 'HeadArrays':
        return HeadArrays(**{f.name: getattr(self, f.name).copy() for f in fields(self)})


def advance(h: HeadArrays, lo, hi, dt, accel=None) -> None:
    """Integrate all axes by ``dt`` seconds in place (``dt`` scalar or broadcastable).

    ``accel``: maximum acceleration per axis (broadcastable to the axes; inf entries allowed),
    None = infinite on every axis (piecewise-linear motion). Relies on ``remaining`` being 0 on
    every axis that is not in AXIS_VELOCITY."""
    if accel is not None:
        _advance_accel(h, lo, hi, dt, accel)
        return
    mode = h.mode
    if not np.count_nonzero(mode):      # count_nonzero: far cheaper than .any() on tiny arrays
        h.current[...] = 0.0
        h.still = h.still + dt
        return
    rate = h.rate
    vel = mode == AXIS_VELOCITY
    t_act = np.minimum(h.remaining, dt)
    p_new = _clip(h.pos + rate * t_act, lo, hi)
    rem = h.remaining - t_act
    vel_on = vel & (rem > 1e-9) & (((rate > 0) & (p_new < hi)) | ((rate < 0) & (p_new > lo)))
    current = np.where(vel_on, rate, 0.0)
    go = mode == AXIS_GOTO
    new_mode = np.where(vel_on, AXIS_VELOCITY, AXIS_IDLE).astype(np.int8)
    if np.count_nonzero(go):
        d = h.target - h.pos
        reach = rate * dt
        p_go = h.pos + _clip(d, -reach, reach)
        go_on = go & (np.abs(h.target - p_go) > 1e-12)
        p_new = np.where(go, p_go, p_new)
        current = np.where(go_on, np.sign(d) * rate, current)
        new_mode[go_on] = AXIS_GOTO
    # Time at rest: 0 if still moving, else since the move ended inside this dt (a velocity
    # move ends after its remaining time or when it stalls at a limit; a goto on arrival).
    with np.errstate(divide='ignore', invalid='ignore'):
        t_stall = np.where(rate > 0, (hi - h.pos) / rate, np.where(rate < 0, (lo - h.pos) / rate, 0.0))
        t_move = np.where(vel, np.minimum(t_act, np.maximum(t_stall, 0.0)), 0.0)
        if np.count_nonzero(go):
            t_move = np.where(go, np.minimum(np.abs(h.target - h.pos) / np.maximum(rate, 1e-300), dt), t_move)
    moved = (mode != AXIS_IDLE) & (t_move > 0)
    h.still = np.where(current != 0, 0.0, np.where(moved, dt - t_move, h.still + dt))
    h.pos, h.current, h.mode = p_new, current, new_mode
    h.remaining = np.where(vel_on, rem, 0.0)


# ----------------------------------------------------------------------------------------------
# Finite acceleration: exact piecewise-quadratic integration.
#
# Each pass computes, for every live axis, the phase it is in (constant acceleration ``acc`` for
# ``tph`` s, ending at speed ``v_end``), cuts it at the end of ``dt`` or at a limit, and
# integrates it in closed form; an axis needs at most a handful of phases per advance (brake,
# accelerate, cruise, decelerate, and one overshoot-and-return). Every phase is defined from the
# state alone (for instance the peak of a triangular goto, sqrt(a D + u^2 / 2), is the same from
# any point on its ramp), so cutting a move into shorter advances changes nothing. Small counts
# of moving axes (the single World: one to a few heads) take a scalar loop, large ones (BatchSim)
# a vectorised one; ``tests/common/test_kinematics.py`` checks that the two agree.

_EPS_P = 1e-12     # position tolerance of a goto's arrival
_EPS_V = 1e-12     # speed tolerance
_LAND = 1e-9      # relative band in which a braking goto lands exactly on its target
_MAX_PHASES = 12
_SCALAR_AXES = 24  # up to this many moving axes, the Python loop beats numpy's per-call cost


def _phase(p, v, m, r, rem, tg, a):
    """(v, acc, tph, v_end, done) of the phase an axis is in (scalars). ``v`` may be replaced:
    with infinite acceleration the speed jumps to its phase value at once."""
    inf_a = a == math.inf
    if m == AXIS_VELOCITY:
        vt = r if rem > 0 else 0.0
        if inf_a:
            v = vt
        dv = vt - v
        if abs(dv) > _EPS_V:
            tph = abs(dv) / a
            acc = math.copysign(a, dv)
            if rem > 0 and rem < tph:       # the commanded speed changes first
                return v, acc, rem, v + acc * rem, False
            return v, acc, tph, vt, False
        if rem > 0:
            return vt, 0.0, rem, vt, False
        return 0.0, 0.0, 0.0, 0.0, True
    # AXIS_GOTO
    d = tg - p
    D = abs(d)
    if D <= _EPS_P and (abs(v) <= _EPS_V or inf_a):
        return 0.0, 0.0, 0.0, 0.0, True
    sgn = 1.0 if d > 0 else -1.0 if d < 0 else -math.copysign(1.0, v)
    if inf_a:
        v = sgn * r
        return v, 0.0, D / r, v, False
    u = sgn * v
    if u < -_EPS_V:                          # moving away: brake first
        return v, sgn * a, -u / a, 0.0, False
    sd = u * u / (2.0 * a)                   # stopping distance at full braking
    if sd >= D * (1.0 - _LAND):              # brake now: onto the target, or past it
        if sd <= D * (1.0 + _LAND):          # onto it: the deceleration that lands exactly
            return v, -sgn * (u * u / (2.0 * D)), 2.0 * D / u, 0.0, False
        return v, -sgn * a, u / a, 0.0, False
    if u > r + _EPS_V:                       # above the cap (a slower goto replaced a fast one)
        return v, -sgn * a, (u - r) / a, sgn * r, False
    if u >= r - _EPS_V:                      # cruise until the braking point
        v = sgn * r
        return v, 0.0, (D - sd) / r, v, False
    vp = math.sqrt(a * D + 0.5 * u * u)      # peak of the triangle from here
    if vp >= r:
        return v, sgn * a, (r - u) / a, sgn * r, False
    return v, sgn * a, (vp - u) / a, sgn * vp, False


def _hit(p, v, acc, lo, hi):
    """Time >= 0 at which p + v t + acc t^2 / 2 first leaves [lo, hi] (inf if never)."""
    best = math.inf
    for bound, s in ((hi, 1.0), (lo, -1.0)):
        q, w, b = s * (p - bound), s * v, s * acc      # leaving means q(t) rising through 0
        if q >= 0.0 and (w > 0 or (w == 0 and b > 0)):
            return 0.0
        if b == 0.0:
            t = -q / w if w > 0 else math.inf
        else:
            disc = w * w - 2.0 * b * q
            if disc < 0:
                continue
            sq = math.sqrt(disc)
            roots = [x for x in ((-w - sq) / b, (-w + sq) / b) if x >= 0 and w + b * x > 0]
            t = min(roots) if roots else math.inf
        best = min(best, t)
    return best


def _axis(p, v, m, r, rem, tg, a, lo, hi, dt):
    """One axis over ``dt``: (p, v, mode, rem, time at rest at the end or None if never moved)."""
    if m == AXIS_IDLE:
        if v == 0.0:
            return p, 0.0, m, 0.0, None
        m, r, rem = AXIS_VELOCITY, 0.0, 0.0            # still moving: brake to rest
    if m == AXIS_VELOCITY and a != math.inf:
        # The closed form of ramp, cruise and braking (as _velocity_closed_form), when the
        # move stays inside the limits; otherwise the phase loop below finds the stall.
        T = min(rem, dt)
        dv = r - v
        s1 = 1.0 if dv > 0 else -1.0 if dv < 0 else 0.0
        t_ramp = abs(dv) / a
        t1 = min(t_ramp, T)
        v1 = r if t1 == t_ramp else v + s1 * a * t1
        t2 = T - t1
        sb = 1.0 if v1 > 0 else -1.0 if v1 < 0 else 0.0
        t_brake = abs(v1) / a
        t3 = min(max(dt - T, 0.0), t_brake)
        v3 = 0.0 if t3 == t_brake else v1 - sb * a * t3
        p_end = p + v * t1 + 0.5 * s1 * a * t1 * t1 + v1 * t2 + v1 * t3 - 0.5 * sb * a * t3 * t3
        t_star = abs(v) / a
        p_turn = p + 0.5 * v * t_star if (v * dv < 0 and v * r < 0 and t_star < t1) else p
        if lo <= p_end <= hi and lo <= p_turn <= hi:
            rem_end = max(rem - dt, 0.0)
            moved = v != 0 or (t1 + t2 + t3 > 0 and (v1 != 0 or v != 0))
            rest = 0.0 if v3 != 0.0 else (dt - (t1 + t2 + t3) if moved else None)
            return p_end, v3, (AXIS_VELOCITY if rem_end > 0 or v3 != 0 else AXIS_IDLE), rem_end, rest
    t, last = 0.0, 0.0 if v != 0.0 else None
    for _ in range(_MAX_PHASES):
        left = dt - t
        if left <= 0.0:
            break
        v, acc, tph, v_end, done = _phase(p, v, m, r, rem, tg, a)
        if done:
            if m == AXIS_GOTO:
                p = tg
            m, v, rem = AXIS_IDLE, 0.0, 0.0
            break
        tau = min(tph, left)
        # A limit can only be reached if the phase's end or its turning point lies beyond one.
        p_end = p + v * tau + 0.5 * acc * tau * tau
        v_tau = v + acc * tau
        p_ext = p - 0.5 * v * v / acc if acc != 0.0 and v * v_tau < 0.0 else p_end
        th = _hit(p, v, acc, lo, hi) if not (lo < p_end < hi and lo < p_ext < hi) else math.inf
        if th < tau:                                  # stalls at a limit
            vh = v + acc * th
            p = hi if vh > 0 else lo if vh < 0 else min(max(p, lo), hi)
            t += th
            last = t
            v = 0.0
            if m == AXIS_VELOCITY:
                m, rem = AXIS_IDLE, 0.0
                break
            continue
        p = p_end
        moving = v != 0.0 or acc != 0.0
        v = v_end if tau == tph else v_tau
        if m == AXIS_VELOCITY:
            rem = max(rem - tau, 0.0)
        t += tau
        if moving:
            last = t
    if m == AXIS_VELOCITY and rem == 0.0 and v == 0.0:
        m = AXIS_IDLE
    if m == AXIS_GOTO and abs(tg - p) <= _EPS_P and v == 0.0:
        p, m = tg, AXIS_IDLE
    return p, v, m, rem, (0.0 if v != 0.0 else None if last is None else dt - last)


def _advance_accel(h: HeadArrays, lo, hi, dt, accel) -> None:
    shape = h.pos.shape
    live = (h.mode != AXIS_IDLE) | (h.current != 0)
    n = int(np.count_nonzero(live))
    still_dt = h.still + dt
    if n == 0:
        h.current[...] = 0.0
        h.still = still_dt
        return
    if n > _SCALAR_AXES:
        _advance_accel_vector(h, lo, hi, dt, accel, live, still_dt)
        return
    # Plain Python floats: on a few axes the per-call cost of numpy scalars dominates.
    fl = lambda x: (x if np.shape(x) == shape else np.broadcast_to(x, shape)).reshape(-1).tolist()
    P, V, M, R = fl(h.pos), fl(h.current), fl(h.mode), fl(h.remaining)
    rate, tgt, acc, lo_l, hi_l = fl(h.rate), fl(h.target), fl(accel), fl(lo), fl(hi)
    dts = [float(dt)] * len(P) if np.ndim(dt) == 0 else fl(dt)
    S = np.asarray(still_dt, dtype=np.float64).reshape(-1).tolist() if np.ndim(still_dt) else [float(still_dt)] * len(P)
    for i in np.flatnonzero(live).tolist():
        p, v, m, rem, rest = _axis(P[i], V[i], M[i], rate[i], R[i], tgt[i], acc[i], lo_l[i], hi_l[i], dts[i])
        P[i], V[i], M[i], R[i] = p, v, m, rem
        if rest is not None:
            S[i] = rest
    h.pos = np.array(P).reshape(shape)
    h.current = np.array(V).reshape(shape)
    h.mode = np.array(M, dtype=np.int8).reshape(shape)
    h.remaining = np.array(R).reshape(shape)
    h.still = np.array(S).reshape(shape)


def _hit_vector(p, v, acc, lo, hi):
    """``_hit`` over arrays."""
    best = np.full(p.shape, math.inf)
    for bound, s in ((hi, 1.0), (lo, -1.0)):
        q, w, b = s * (p - bound), s * v, s * acc
        now = (q >= 0) & ((w > 0) | ((w == 0) & (b > 0)))
        with np.errstate(divide='ignore', invalid='ignore'):
            t_lin = np.where(w > 0, -q / w, math.inf)
            disc = w * w - 2.0 * b * q
            sq = np.sqrt(np.maximum(disc, 0.0))
            r1, r2 = (-w - sq) / b, (-w + sq) / b
            ok1 = (disc >= 0) & (r1 >= 0) & (w + b * r1 > 0)
            ok2 = (disc >= 0) & (r2 >= 0) & (w + b * r2 > 0)
        t_q = np.minimum(np.where(ok1, r1, math.inf), np.where(ok2, r2, math.inf))
        best = np.minimum(best, np.where(now, 0.0, np.where(b == 0, t_lin, t_q)))
    return best


def _velocity_closed_form(p, v0, r, R, a, dt):
    """Velocity-mode axes (ramp to r, cruise until the deadline R, brake) in closed form: the
    phases of ``_axis`` without a loop. Returns (p, v, t_last) with t_last the time inside dt
    the axis last moved (0 if it never did) and p_turn, the extreme position of a reversal."""
    T = np.minimum(R, dt)                               # commanded speed r until T
    dv = r - v0
    s1 = np.sign(dv)
    t_ramp = np.abs(dv) / a
    t1 = np.minimum(t_ramp, T)                          # ramp
    v1 = np.where(t1 == t_ramp, r, v0 + s1 * a * t1)
    t2 = T - t1                                         # cruise at v1 (= r unless cut)
    sb = np.sign(v1)
    t_brake = np.abs(v1) / a
    t3 = np.minimum(np.maximum(dt - T, 0.0), t_brake)   # braking after the deadline
    v3 = np.where(t3 == t_brake, 0.0, v1 - sb * a * t3)
    p_end = p + v0 * t1 + 0.5 * s1 * a * t1 * t1 + v1 * t2 + v1 * t3 - 0.5 * sb * a * t3 * t3
    # A reversal (v0 against r) turns where v crosses 0 inside the ramp.
    t_star = np.abs(v0) / a
    turns = (v0 * dv < 0) & (v0 * r < 0) & (t_star < t1)
    p_turn = np.where(turns, p + 0.5 * v0 * t_star, p)
    moved = (v0 != 0) | (t1 + t2 + t3 > 0) & ((v1 != 0) | (v0 != 0))
    t_last = np.where(moved, t1 + t2 + t3, 0.0)
    phases = (s1, t1, v1, t2, sb, T, turns)
    return p_end, v3, t_last, p_turn, moved, phases


def _reach(P, V, A, L, s):
    """First time >= 0 at which P + V t + A t^2 / 2 reaches L, moving towards it (s = +1 for an
    upper bound, -1 for a lower one); the stable root, exact to rounding like ``_hit``."""
    D, Vs, As = s * (L - P), s * V, s * A
    den = Vs + np.sqrt(np.maximum(Vs * Vs + 2.0 * As * D, 0.0))
    return np.where(D <= 0, 0.0, 2.0 * D / den)


def _velocity_stall(p, v0, a, lo, hi, p_end, p_turn, phases):
    """Where and when a closed-form velocity move that leaves [lo, hi] stalls: (limit, t_hit).
    A reversal whose turning point lies beyond the limit behind it stalls there, during the
    ramp; otherwise the move crosses the limit on its final side once, in the ramp, the cruise
    or the braking."""
    s1, t1, v1, t2, sb, T, turns = phases
    back = turns & (((v0 > 0) & (p_turn > hi)) | ((v0 < 0) & (p_turn < lo)))
    side = np.where(back, np.sign(v0), np.where(p_end > hi, 1.0, -1.0))
    L = np.where(side > 0, hi, lo)
    e1 = p + v0 * t1 + 0.5 * s1 * a * t1 * t1
    e2 = e1 + v1 * t2
    in1 = back | (side * e1 > side * L)
    in2 = ~in1 & (side * e2 > side * L)
    t_ramp = _reach(p, v0, s1 * a, L, side)
    t_cruise = t1 + _reach(e1, v1, 0.0, L, side)
    t_brake = T + _reach(e2, v1, -sb * a, L, side)
    return L, np.where(in1, t_ramp, np.where(in2, t_cruise, t_brake))


def _advance_accel_vector(h: HeadArrays, lo, hi, dt, accel, live, still_dt) -> None:
    """``_axis`` over the live axes at once. Velocity moves (and idle axes braking) take the
    closed form, stalls at a limit included; gotos and infinite accelerations the phase loop."""
    shape = h.pos.shape
    still = np.array(np.broadcast_to(still_dt, shape), dtype=np.float64)
    flat = lambda x: np.broadcast_to(x, shape).reshape(-1)
    idx = np.flatnonzero(live)
    mode = h.mode.reshape(-1)[idx]
    a_all = flat(accel)[idx].astype(np.float64)
    vel = ((mode == AXIS_VELOCITY) | (mode == AXIS_IDLE)) & np.isfinite(a_all)
    if np.count_nonzero(vel):
        vi = idx[vel]
        p0, v0 = flat(h.pos)[vi], flat(h.current)[vi]
        idle = flat(h.mode)[vi] == AXIS_IDLE
        r = np.where(idle, 0.0, flat(h.rate)[vi])
        R = np.where(idle, 0.0, flat(h.remaining)[vi])
        dtv, lo_v, hi_v = flat(dt)[vi], flat(lo)[vi], flat(hi)[vi]
        with np.errstate(divide='ignore', invalid='ignore'):
            p_end, v_end, t_last, p_turn, moved, phases = _velocity_closed_form(p0, v0, r, R, a_all[vel], dtv)
            inside = (p_end >= lo_v) & (p_end <= hi_v) & (p_turn >= lo_v) & (p_turn <= hi_v)
            rem = np.maximum(R - dtv, 0.0)
            ve = v_end
            rest = np.where(ve != 0, 0.0, np.where(moved, dtv - t_last, still.reshape(-1)[vi]))
            if not inside.all():
                # Stalls at a limit: the axis stops there and its move is over.
                L, t_hit = _velocity_stall(p0, v0, a_all[vel], lo_v, hi_v, p_end, p_turn, phases)
                out = ~inside
                p_end = np.where(out, L, p_end)
                ve = np.where(out, 0.0, ve)
                rem = np.where(out, 0.0, rem)
                rest = np.where(out, dtv - t_hit, rest)
        ok = vi
        if ok.size:
            new_mode = np.where((rem > 0) | (ve != 0), AXIS_VELOCITY, AXIS_IDLE).astype(np.int8)
            for name, val in (('pos', p_end), ('current', ve), ('mode', new_mode), ('remaining', rem)):
                out = np.array(getattr(h, name))
                out.reshape(-1)[ok] = val
                setattr(h, name, out)
            still.reshape(-1)[ok] = rest
            rest_live = live.copy()
            rest_live.reshape(-1)[ok] = False
            live = rest_live
            idx = np.flatnonzero(live)
            if idx.size == 0:
                h.still = still
                return
    h.still = still
    _advance_loop_vector(h, lo, hi, dt, accel, idx, still)


def _advance_loop_vector(h: HeadArrays, lo, hi, dt, accel, idx, still) -> None:
    shape = h.pos.shape
    flat = lambda x: np.broadcast_to(x, shape).reshape(-1)[idx].astype(np.float64)
    p, v, r, rem, tg = flat(h.pos), flat(h.current), flat(h.rate), flat(h.remaining), flat(h.target)
    m = h.mode.reshape(-1)[idx].astype(np.int8)
    a, lo_, hi_, dtv = flat(accel), flat(lo), flat(hi), flat(dt)
    idle = m == AXIS_IDLE                     # idle but still moving: brake to rest
    m[idle] = AXIS_VELOCITY
    r[idle] = 0.0
    rem[idle] = 0.0
    inf_a = np.isinf(a)
    t = np.zeros_like(p)
    last = np.where(v != 0, 0.0, -1.0)        # time of the last motion inside dt; -1: none
    active = np.ones(p.shape, dtype=bool)
    for _ in range(_MAX_PHASES):
        left = dtv - t
        active &= left > 0
        if not active.any():
            break
        vel_m = m == AXIS_VELOCITY
        with np.errstate(divide='ignore', invalid='ignore'):
            # AXIS_VELOCITY: ramp to the commanded speed (0 once the duration is over), cruise.
            vt = np.where(rem > 0, r, 0.0)
            vv = np.where(inf_a, vt, v)
            dv = vt - vv
            ch = np.abs(dv) > _EPS_V
            tph_ch = np.abs(dv) / a
            acc_ch = np.copysign(a, dv)
            cut = ch & (rem > 0) & (rem < tph_ch)
            V_acc = np.where(ch, acc_ch, 0.0)
            V_tph = np.where(ch, np.where(cut, rem, tph_ch), rem)
            V_vend = np.where(cut, vv + acc_ch * rem, vt)
            V_done = ~ch & (rem <= 0)
            V_v = np.where(~ch & (rem > 0), vt, vv)
            # AXIS_GOTO: trapezoid (brake if moving away, ramp, cruise, brake onto the target).
            d = tg - p
            D = np.abs(d)
            G_done = (D <= _EPS_P) & ((np.abs(v) <= _EPS_V) | inf_a)
            sgn = np.where(d > 0, 1.0, np.where(d < 0, -1.0, -np.copysign(1.0, v)))
            u = sgn * v
            sd = u * u / (2.0 * a)
            away = u < -_EPS_V
            brake = ~away & (sd >= D * (1.0 - _LAND))
            land = brake & (sd <= D * (1.0 + _LAND))
            above = ~away & ~brake & (u > r + _EPS_V)
            cruise = ~away & ~brake & ~above & (u >= r - _EPS_V)
            vp = np.sqrt(a * D + 0.5 * u * u)
            capped = ~away & ~brake & ~above & ~cruise & (vp >= r)
            G_acc = np.where(away, sgn * a, np.where(brake | above, -sgn * a, np.where(cruise, 0.0, sgn * a)))
            G_acc = np.where(land, -sgn * (u * u / (2.0 * D)), G_acc)
            G_tph = np.select([away, land, brake, above, cruise, capped],
                              [-u / a, 2.0 * D / u, u / a, (u - r) / a, (D - sd) / r, (r - u) / a], (vp - u) / a)
            G_vend = np.select([away | brake, above | cruise | capped], [0.0, sgn * r], sgn * vp)
            G_v = np.where(cruise, sgn * r, v)
            G_v = np.where(inf_a, sgn * r, G_v)
            G_acc = np.where(inf_a, 0.0, G_acc)
            G_tph = np.where(inf_a, D / r, G_tph)
            G_vend = np.where(inf_a, sgn * r, G_vend)
        done = np.where(vel_m, V_done, G_done) & active
        if done.any():
            p = np.where(done & ~vel_m, tg, p)
            v = np.where(done, 0.0, v)
            rem = np.where(done, 0.0, rem)
            m = np.where(done, AXIS_IDLE, m).astype(np.int8)
            active &= ~done
        v = np.where(active, np.where(vel_m, V_v, G_v), v)
        acc = np.where(active, np.where(vel_m, V_acc, G_acc), 0.0)
        tph = np.where(vel_m, V_tph, G_tph)
        vend = np.where(vel_m, V_vend, G_vend)
        tau = np.minimum(tph, left)
        th = _hit_vector(p, v, acc, lo_, hi_)
        stall = active & (th < tau)
        tau = np.where(stall, th, tau)
        p_new = p + v * tau + 0.5 * acc * tau * tau
        v_new = np.where(tau == tph, vend, v + acc * tau)
        moving = (v != 0) | (acc != 0)
        if stall.any():
            vh = v + acc * np.where(stall, th, 0.0)
            p_new = np.where(stall, np.where(vh > 0, hi_, np.where(vh < 0, lo_, np.clip(p, lo_, hi_))), p_new)
            v_new = np.where(stall, 0.0, v_new)
        p = np.where(active, p_new, p)
        v = np.where(active, v_new, v)
        rem = np.where(active & vel_m, np.maximum(rem - tau, 0.0), rem)
        t = np.where(active, t + tau, t)
        last = np.where(active & (moving | stall), t, last)
        stop_v = stall & vel_m
        if stop_v.any():
            m = np.where(stop_v, AXIS_IDLE, m).astype(np.int8)
            rem = np.where(stop_v, 0.0, rem)
            active &= ~stop_v
    m = np.where((m == AXIS_VELOCITY) & (rem == 0) & (v == 0), AXIS_IDLE, m).astype(np.int8)
    arrived = (m == AXIS_GOTO) & (np.abs(tg - p) <= _EPS_P) & (v == 0)
    p = np.where(arrived, tg, p)
    m = np.where(arrived, AXIS_IDLE, m).astype(np.int8)
    rest = np.where(v != 0, 0.0, np.where(last >= 0, dtv - last, still.reshape(-1)[idx]))
    # Fresh arrays, as the infinite-acceleration path returns: callers may hold the old ones.
    for name, val in (('pos', p), ('current', v), ('mode', m), ('remaining', rem)):
        out = np.array(getattr(h, name))
        out.reshape(-1)[idx] = val
        setattr(h, name, out)
    still.reshape(-1)[idx] = rest
    h.still = still


def apply_command(h: HeadArrays, c: int, cmd: HeadCommand, lo: np.ndarray, hi: np.ndarray,
                  max_rate: np.ndarray, presets: dict, accel: np.ndarray | None = None) -> None:
    """Start ``cmd`` on head ``c`` of arrays (C, 3) over [pan, tilt, ln zoom]; every axis's
    previous motion is replaced. Targets and rates are clamped to the head's limits; invalid
    commands raise CommandError and leave the head unchanged. ``presets`` maps preset
    number -> position (3,). ``max_rate[c, 2]`` is the ln-zoom speed at zoom_rate 1.
    ``accel`` (C, 3), as for ``advance``: with a finite one STOP brakes instead of halting."""
    validate_command(cmd)
    m = cmd.mode
    pos, lo_c, hi_c, mx = h.pos[c], lo[c], hi[c], max_rate[c]
    if m == MODE_PRESET_GOTO and cmd.preset not in presets:
        raise CommandError(f'preset: {cmd.preset} is not set on this head')
    if m == MODE_VELOCITY:
        rates = [min(max(float(r), -float(x)), float(x))
                 for r, x in zip((cmd.pan_rate, cmd.tilt_rate, cmd.zoom_rate * mx[2]), mx)]
        h.mode[c] = [AXIS_VELOCITY if r != 0 else AXIS_IDLE for r in rates]
        h.rate[c] = rates
        h.remaining[c] = [float(cmd.duration) if r != 0 else 0.0 for r in rates]
        return
    if m == MODE_STOP:
        h.mode[c] = AXIS_IDLE
        h.remaining[c] = 0.0
        if accel is None:
            h.current[c] = 0.0
        else:   # an idle axis that still moves brakes at its acceleration (instantly if inf)
            h.current[c] = np.where(np.isfinite(accel[c]), h.current[c], 0.0)
        return
    if m == MODE_PRESET_SET:
        presets[cmd.preset] = pos.copy()
        return
    if m == MODE_PRESET_CLEAR:
        presets.pop(cmd.preset, None)
        return
    if m == MODE_PRESET_GOTO:
        target, caps = presets[cmd.preset].copy(), mx.copy()
        move = np.ones(3, dtype=bool)
    else:
        if m == MODE_ABSOLUTE:
            target = np.array([wrap(float(cmd.pan)), cmd.tilt,
                               math.log(cmd.zoom) if cmd.zoom > 0 else pos[2]])
            move = np.array([True, True, cmd.zoom > 0])
        else:  # RELATIVE
            z = math.exp(pos[2]) + cmd.zoom
            target = np.array([pos[0] + cmd.pan, pos[1] + cmd.tilt,
                               math.log(max(z, math.exp(lo_c[2]))) if cmd.zoom != 0 else pos[2]])
            move = np.array([cmd.pan != 0, cmd.tilt != 0, cmd.zoom != 0])
        caps = np.array([cmd.pan_rate, cmd.tilt_rate, cmd.zoom_rate * mx[2]])
        caps = np.where(caps > 0, np.minimum(caps, mx), mx)
    target = np.clip(target, lo_c, hi_c)
    h.mode[c] = np.where(move, AXIS_GOTO, AXIS_IDLE)
    h.rate[c] = caps
    h.target[c] = np.where(move, target, pos)
    h.remaining[c] = 0.0


class Axis:
    """One motor axis of an emulated device on the shared integrator: constant-velocity jog
    (until stopped, a limit, or ``duration``) or slew to a target, hard limits ``lo`` < ``hi``.
    The unit is whatever the caller uses consistently (degrees, raw zoom, normalised)."""

    def __init__(self, lo: float, hi: float, position: float = 0.0, accel: float = math.inf):
        """``accel``: maximum acceleration in the axis's units per s^2; inf (the default) keeps
        the instant speed changes the emulators have always had."""
        if not lo < hi:
            raise ValueError(f'axis limits must satisfy lo < hi, got {lo}, {hi}')
        if not accel > 0:
            raise ValueError(f'axis accel must be > 0 (inf = instant), got {accel}')
        self.lo, self.hi = float(lo), float(hi)
        self._accel = None if math.isinf(accel) else np.array([float(accel)])
        self._lo, self._hi = np.array([self.lo]), np.array([self.hi])
        self._h = HeadArrays.at([min(max(float(position), self.lo), self.hi)])
        self.travelled = 0.0     # total distance, for tests and logs

    @property
    def position(self) -> float:
        return float(self._h.pos[0])

    @position.setter
    def position(self, value: float) -> None:
        self._h.pos[0] = min(max(float(value), self.lo), self.hi)

    @property
    def velocity(self) -> float:
        """Signed jog velocity, 0 unless jogging."""
        return float(self._h.rate[0]) if self._h.mode[0] == AXIS_VELOCITY else 0.0

    @property
    def target(self) -> float | None:
        return float(self._h.target[0]) if self._h.mode[0] == AXIS_GOTO else None

    @property
    def moving(self) -> bool:
        return bool(self._h.mode[0] != AXIS_IDLE or self._h.current[0] != 0)

    def jog(self, velocity: float, duration: float = math.inf) -> None:
        v = float(velocity)
        h = self._h
        h.mode[0] = AXIS_VELOCITY if v != 0 else AXIS_IDLE
        h.rate[0] = v
        h.remaining[0] = duration if v != 0 else 0.0

    def slew(self, target: float, speed: float) -> None:
        if not speed > 0:
            raise ValueError(f'slew speed must be > 0, got {speed}')
        h = self._h
        h.mode[0] = AXIS_GOTO
        h.rate[0] = float(speed)
        h.target[0] = min(max(float(target), self.lo), self.hi)
        h.remaining[0] = 0.0

    def stop(self) -> None:
        self._h.mode[0] = AXIS_IDLE
        self._h.remaining[0] = 0.0

    def step(self, dt: float) -> None:
        if dt <= 0:
            return
        start = self.position
        advance(self._h, self._lo, self._hi, dt, self._accel)
        self.travelled += abs(self.position - start)
