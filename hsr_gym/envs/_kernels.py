"""Batched kernels of the environment's task: the train's speed controller.

:func:`speed_knots` gives the speed, acceleration and position at the knots of one
control interval (piecewise-constant acceleration per knot, jerk-limited, within the
traction, braking and ATP limits) and :func:`samples` the speed and position at the
physics steps.  The physics of a step lives below ``envs/``: the fast model's inputs in
:func:`hsr_gym.excitation_kernel.build_inputs` and the risk criteria in
:func:`hsr_gym.physics.risk_kernel.risk_chunk`.  :func:`controller_inputs` runs the
controller, the samples and the inputs of a range of slots in one call (what
:class:`~hsr_gym.envs.batch.BatchPhysics` runs per range: one release of the GIL
instead of one per stage, and no numpy between them).

Written as plain loops and compiled by :func:`hsr_gym._jit.njit` (numba, ``pip install
hsr_gym[fast]``); without numba, or with ``HSR_GYM_NO_NUMBA=1``, the same source runs as Python.
"""
from __future__ import annotations

from .._jit import njit
from ..excitation_kernel import build_inputs, locate


@njit
def speed_knots(v, a, x, vcmd, rt, vp_x0, vp_dx, vp_n, n_knots, h, a_max, p_over_m, res_a, res_b,
                res_c, brake, jerk, tau, kv, ka, kx):
    """Speed, acceleration and position at the knots of one interval, per slot.

    Inputs per slot b: v[b], a[b], x[b] at the start; the commanded speed
    vcmd[b]; the route table rt[b] whose column 4 is the permitted speed (ATP braking
    curve) on the uniform grid vp_x0[b] + i vp_dx, vp_n[b] rows.  Constants: knot length h [s],
    a_max [m/s²] (adhesion/traction limit), p_over_m [W/kg] (traction power
    per train mass), running resistance per mass res_a + res_b v + res_c v²
    [m/s²], service brake [m/s²], jerk limit [m/s³], tracking time constant
    tau [s].  Acceleration is constant over a knot; outputs kv, ka, kx have
    n_knots + 1 columns (column 0 = the start; ka[:, k] is the acceleration
    over knot k, ka[:, n_knots] repeats the last).
    """
    nb = v.shape[0]
    for b in range(nb):
        vb, ab, xb = v[b], a[b], x[b]
        kv[b, 0], kx[b, 0] = vb, xb
        for k in range(n_knots):
            i, w = locate(vp_x0[b], vp_dx, vp_n[b], xb)
            vp = rt[b, i, 4] * (1.0 - w) + rt[b, i + 1, 4] * w
            target = vcmd[b] if vcmd[b] < vp else vp
            res = res_a + res_b * vb + res_c * vb * vb
            if vb <= 0.0:
                res = 0.0
            trac = p_over_m / vb if vb > 1e-6 else a_max
            if trac > a_max:
                trac = a_max
            hi = trac - res
            lo = -brake - res
            ad = (target - vb) / tau
            if ad > hi:
                ad = hi
            if ad < lo:
                ad = lo
            da = ad - ab
            dj = jerk * h
            if da > dj:
                da = dj
            if da < -dj:
                da = -dj
            an = ab + da
            v_end = vb + an * h
            # stops within the knot (or, commanded to stand, creeps below 1 cm/s): exactly at its
            # end, then holds (holding brake)
            stop = v_end <= 0.0 or (target <= 0.0 and v_end < 0.01)
            if stop:
                an = -vb / h
            xb = xb + vb * h + 0.5 * an * h * h
            vb = 0.0 if stop else v_end
            ab = an
            ka[b, k] = an
            kv[b, k + 1], kx[b, k + 1] = vb, xb
        ka[b, n_knots] = ab


@njit
def samples(kv, ka, kx, h, n_sub, xs, vs):
    """Speed and position at the physics steps: n_sub steps per knot, step h / n_sub."""
    nb, nk1 = kv.shape
    dt = h / n_sub
    for b in range(nb):
        j = 0
        for k in range(nk1 - 1):
            for s in range(1, n_sub + 1):
                tau = s * dt
                vs[b, j] = kv[b, k] + ka[b, k] * tau
                if vs[b, j] < 0.0:
                    vs[b, j] = 0.0
                xs[b, j] = kx[b, k] + kv[b, k] * tau + 0.5 * ka[b, k] * tau * tau
                j += 1


@njit
def controller_inputs(v, a, x, t, vcmd, frozen, rt, rt_x0, rt_dx, rt_n, n_knots, h, a_max, p_over_m, res_a, res_b,
                      res_c, brake, jerk, tau, n_sub, dt, kv, ka, kx, xs, vs, ts, axles, b0, idb, ik, ioff, irr_x0,
                      irr_dx, wp, wp_dt, wp_n, tdb, tk, toff, tsign, tscale, t_dt, state, active, aero, U, wind,
                      wstat):
    """One interval of a range of slots up to the engine: :func:`speed_knots` (arguments up to ``tau``),
    the knots of the ``frozen`` slots held at (v, 0, x) (overturned or inactive: they stay where they
    are), :func:`samples` (``n_sub`` steps of ``dt`` per knot) into xs, vs, the times ts[b, k] =
    t[b] + (k + 1) dt, then :func:`hsr_gym.excitation_kernel.build_inputs` on them (arguments from
    ``axles``; the route table is ``rt``)."""
    speed_knots(v, a, x, vcmd, rt, rt_x0, rt_dx, rt_n, n_knots, h, a_max, p_over_m, res_a, res_b, res_c, brake,
                jerk, tau, kv, ka, kx)
    nb, nk1 = kv.shape
    for b in range(nb):
        if frozen[b]:
            for k in range(nk1):
                kv[b, k] = v[b]
                ka[b, k] = 0.0
                kx[b, k] = x[b]
    samples(kv, ka, kx, h, n_sub, xs, vs)
    T = ts.shape[1]
    for b in range(nb):
        for k in range(T):
            ts[b, k] = t[b] + dt * (k + 1)
    build_inputs(ts, xs, vs, axles, b0, idb, ik, ioff, irr_x0, irr_dx, rt, rt_x0, rt_dx, rt_n, wp, wp_dt, wp_n,
                 tdb, tk, toff, tsign, tscale, t_dt, dt, state, active, aero, U, wind, wstat)


__all__ = ["speed_knots", "samples", "controller_inputs"]
