"""Creep-force lateral contact of the coupled FE solver (docs/fe_solver.md, Creep contact).

The FE solver's ``creep`` law is the fast model's (docs/model.md §Wheel–rail contact, "Creep
contact"), not a second implementation of it:

* the **linear creep forces** Fx, Fy and the spin moment Mz of every wheel are the fast creep
  model's own output rows (:func:`hsr_gym.physics.fast_model.build_fast_model` with
  ``lateral="creep"``, rows ``O_FX``, ``O_FY``, ``O_MZ``: position part ``Cq``, velocity part
  ``Cv1``/V, inputs ``Du`` (rail lateral input, curvature), static values ``out0``), read by
  :func:`creep_law` on the 31 vehicle DOFs and, in place of the fast model's co-moving lateral
  track mass under wheel w, the FE rail's lateral displacement (and material velocity) at the
  contact point;
* the **saturation** factor s(β)/β is the fast engine's kernel
  (:func:`hsr_gym.physics._kernels._sat_factor_nb`, private there and imported as it is), with the
  friction μ and linear limit u1 of the track set;
* the **normal force** follows the tread slope δ0 as in the fast model: the vertical compression
  is δ = δ_z + σ δ0 y_rel (tensionless Hertz C_H δ^1.5, the FE's vertical law) and the lateral
  force gets −σ δ0 Q; the **gravitational stiffness** kg = Q0 ε/b and the **flange** spring
  kF beyond the flangeway clearance c_f are read from the same fast model (its Y rows, its
  ``k_contact_lateral``) — :func:`creep_law` checks that its decomposition reproduces the fast
  model's Y rows exactly.

Per wheel (σ = +1 left, −1 right; y_rel = −g_y, the FE's lateral gap g_y = rail − contact):

    Q  = C_H max(δ, 0)^1.5,                       δ = g_z + σ δ0 y_rel
    Y  = s Fy − σ δ0 Q − kg y_rel [− kF (y_rel − σ c_f) while σ y_rel > c_f]
    Fx, Mz (wheelset yaw) = s Fx, s Mz,           s = s(β)/β, β = |(Fx, Fy)|/(μ Q)

and all four are zero while the wheel is lifted (δ ≤ 0).  Y is the total lateral force of the
rail on the wheel, the fast model's Y output.  Fx and Mz act on the vehicle only (the wheelset's
yaw: −σ b Fx + Mz), Q and Y at the contact point on vehicle and rail as the spring law's forces.

The step's problem (:func:`creep_solve`) has 32 unknowns F = (Q 0..7, Y 0..7, Fx 0..7, Mz 0..7);
the gaps g = ĝ − A_g F and the linear-law forces L = L̂ + Λ F are affine in F (the vehicle and
track are linear; the creepages use the Newmark velocities of the step, ż = a1 (z − z_n) − a4 ż_n
− a5 z̈_n), so the creep terms are in the Newton Jacobian: J = I − ∂Φ/∂F with the wheel law's
local derivatives by central differences (:func:`creep_wheel`), Newton with backtracking.
"""
from __future__ import annotations

from typing import NamedTuple

import numpy as np

from .._jit import njit
from ..physics import fast_model as fm
# the fast engine's saturation kernel (private in hsr_gym.physics._kernels; imported, not copied)
from ..physics._kernels import _sat_factor_nb
from ..physics.vehicle import N_DOF
from .contact import FAILED, FALLBACK, NEWTON, fixed_point_residual, lu_solve

N_CREEP = 32          #: unknowns of the creep contact problem: Q, Y, Fx, Mz of the 8 wheels
N_Z = N_DOF + 8       #: kinematic state the creep rows read: 31 vehicle DOFs, rail lateral at the 8 wheels


class CreepLaw(NamedTuple):
    """The fast model's creep law, read for the FE (:func:`creep_law`)."""

    P: np.ndarray       #: (24, 39) linear forces (Fx 0..7, Fy 0..7, Mz 0..7) per unit of z = (q, rail y at wheels)
    Vr: np.ndarray      #: (24, 39) the same per unit of ż, times V (the velocity terms are ∝ 1/V)
    Pu: np.ndarray      #: (24, 9) per unit of the rail lateral inputs r_y (8) and the curvature κ
    F0: np.ndarray      #: (24,) static values (the spin of the inclined tread)
    G: np.ndarray       #: (16, 31) generalised forces on the vehicle per unit Fx (8), then Mz (8)
    sg: np.ndarray      #: (8,) side sign σ
    prm: np.ndarray     #: [δ0, kg, kF, c_f, μ, u1]


def creep_law(vp, tp) -> CreepLaw:
    """Read the creep law of vehicle ``vp`` on track ``tp`` from the fast creep model (module docstring).

    Raises ``ValueError`` if the fast model's rows do not have the structure read here (a creep
    row on a vertical track mass or another wheel's lateral one, Fx/Mz on the track, a Y row that
    is not Fy − σ δ0 Q − kg y_rel) — the guard that keeps the two solvers on one law.
    """
    m = fm.build_fast_model(vp, tp, lateral="creep")
    w8 = np.arange(8)
    rows = np.r_[fm.O_FX + w8, fm.O_FY + w8, fm.O_MZ + w8]
    lat = N_DOF + 8 + w8                                   # the co-moving lateral track masses
    cols = np.r_[np.arange(N_DOF), lat]
    rest = np.setdiff1d(np.arange(fm.N_TOTAL), cols)
    ucols = np.r_[fm.I_RAIL_Y + w8, fm.I_CURVATURE]
    urest = np.setdiff1d(np.arange(fm.N_INPUTS), ucols)
    P, Vr, Pu = m.Cq[rows][:, cols], m.Cv1[rows][:, cols], m.Du[rows][:, ucols]
    if (np.any(m.Cq[rows][:, rest]) or np.any(m.Cv1[rows][:, rest]) or np.any(m.Du[rows][:, urest])
            or np.any(m.Bc[N_DOF:, :8]) or np.any(m.Bc[N_DOF:, 16:])):
        raise ValueError("the fast creep model's rows do not have the structure the FE reads")
    for X in (P, Vr, Pu):                                  # wheel w's rows see only its own rail
        blk = X[:, N_DOF:] if X.shape[1] == N_Z else X[:, :8]
        for k in range(3):
            if np.any(blk[8 * k:8 * k + 8] * (1.0 - np.eye(8))):
                raise ValueError("a creep row of the fast model sees another wheel's rail")
    wr = vp.wheel_rail
    d0 = wr.contact_angle_rad
    sg = np.array([fm.wheel_side_sign(w) for w in range(8)], float)
    # Y_lin = Fy_lin − σ δ0 Q_lin − kg y_rel: kg from the lateral-track column (y_rel has −1 there)
    resid = m.Cq[fm.O_Y + w8] - m.Cq[fm.O_FY + w8] + (sg * d0)[:, None] * m.Cq[fm.O_Q + w8]
    kg = resid[w8, lat]
    Ly = np.zeros((8, fm.N_TOTAL))
    for w in range(8):
        Ly[w] = fm._contact_rows(vp, w, fm.N_TOTAL)[3]
    if not np.allclose(resid, -kg[:, None] * Ly, rtol=0.0, atol=1e-9 * np.max(np.abs(kg))) or np.ptp(kg) > 0:
        raise ValueError("the fast creep model's Y rows are not Fy − σ δ0 Q − kg y_rel")
    G = np.vstack([m.Bc[:N_DOF, :8].T, m.Bc[:N_DOF, 16:24].T])
    c = tp.contact
    prm = np.array([d0, float(kg[0]), float(m.k_contact_lateral), wr.flange_clearance_m, c.friction,
                    c.creep_linear_limit])
    return CreepLaw(np.ascontiguousarray(P), np.ascontiguousarray(Vr), np.ascontiguousarray(Pu),
                    m.out0[rows].copy(), np.ascontiguousarray(G), sg, prm)


@njit
def creep_wheel(gz, gy, fx, fy, mz, Q, sg, prm, CH, out, rel=False):
    """Wheel law (module docstring): from the vertical gap ``gz``, the lateral gap ``gy`` (rail −
    contact), the linear-law creep forces ``fx``, ``fy`` and moment ``mz`` and the wheel load ``Q``
    (the unknown: saturation and the normal force's lateral component) into ``out`` = (Q, Y, Fx, Mz)
    of the law; returns False (all zero) when the wheel is lifted.  ``rel``: the wheel's
    position-dependent lateral terms (gravitational stiffness, flange spring — the part of Y that does
    not vanish with Q) released for this step (:func:`creep_solve`'s fallback)."""
    d0, kg, kF, cf, mu, u1 = prm[0], prm[1], prm[2], prm[3], prm[4], prm[5]
    yrel = -gy
    d = gz + sg * d0 * yrel
    if d <= 0.0:
        out[0] = 0.0
        out[1] = 0.0
        out[2] = 0.0
        out[3] = 0.0
        return False
    ql = Q if Q > 0.0 else 0.0
    s = _sat_factor_nb(ql, fx, fy, mu, u1)
    y = s * fy - sg * d0 * ql
    if not rel:
        y -= kg * yrel
        if sg * yrel > cf:
            y -= kF * (yrel - sg * cf)
    out[0] = CH * d * np.sqrt(d)
    out[1] = y
    out[2] = s * fx
    out[3] = s * mz
    return True


@njit
def _creep_phi(g_hat, Ag, L_hat, Lam, F, sg, prm, CH, g, L, phi, R, loc, rel, closed):
    """Gaps g = ĝ − A_g F, linear forces L = L̂ + Λ F, the law Φ into ``phi``, R = F − Φ; returns max|R|."""
    for j in range(16):
        s = g_hat[j]
        for l in range(N_CREEP):
            s -= Ag[j, l] * F[l]
        g[j] = s
    for j in range(24):
        s = L_hat[j]
        for l in range(N_CREEP):
            s += Lam[j, l] * F[l]
        L[j] = s
    for w in range(8):
        closed[w] = creep_wheel(g[w], g[8 + w], L[w], L[8 + w], L[16 + w], F[w], sg[w], prm, CH, loc, rel[w])
        for k in range(4):
            phi[8 * k + w] = loc[k]
    return fixed_point_residual(F, phi, R, N_CREEP)


@njit
def _creep_jacobian(Ag, Lam, F, sg, prm, CH, g, L, J, rel):
    """J = I − ∂Φ/∂F: the wheel law's local derivatives (central differences in its six arguments)
    chained with the affine maps of the gaps and the linear forces."""
    n = N_CREEP
    for j in range(n):
        for l in range(n):
            J[j, l] = 1.0 if j == l else 0.0
    x = np.empty(6)
    xp = np.empty(6)
    op = np.empty(4)
    om = np.empty(4)
    dl = np.empty((4, 6))
    for w in range(8):
        x[0], x[1], x[2], x[3], x[4], x[5] = g[w], g[8 + w], L[w], L[8 + w], L[16 + w], F[w]
        for i in range(6):
            h = (1e-9 + 1e-7 * abs(x[i])) if i < 2 else (1e-6 * (1.0 + abs(x[i])))
            for k in range(6):
                xp[k] = x[k]
            xp[i] = x[i] + h
            creep_wheel(xp[0], xp[1], xp[2], xp[3], xp[4], xp[5], sg[w], prm, CH, op, rel[w])
            xp[i] = x[i] - h
            creep_wheel(xp[0], xp[1], xp[2], xp[3], xp[4], xp[5], sg[w], prm, CH, om, rel[w])
            for k in range(4):
                dl[k, i] = (op[k] - om[k]) / (2.0 * h)
        for k in range(4):
            r = 8 * k + w
            for l in range(n):
                d = -dl[k, 0] * Ag[w, l] - dl[k, 1] * Ag[8 + w, l] + dl[k, 2] * Lam[w, l] \
                    + dl[k, 3] * Lam[8 + w, l] + dl[k, 4] * Lam[16 + w, l]
                J[r, l] -= d
            J[r, w] -= dl[k, 5]


@njit
def _creep_newton(g_hat, Ag, L_hat, Lam, F, sg, prm, CH, tol, n_iter, phi, rel, release):
    """Newton with backtracking on max|R| from ``F`` (overwritten) for at most ``n_iter`` iterations;
    with ``release`` a wheel whose contact state changes during the iteration gets ``rel`` set.
    Returns the final max|R| (``phi``: the law at the final F)."""
    n = N_CREEP
    g = np.empty(16)
    L = np.empty(24)
    R = np.empty(n)
    Rn = np.empty(n)
    phin = np.empty(n)
    gn = np.empty(16)
    Ln = np.empty(24)
    Fn = np.empty(n)
    dF = np.empty(n)
    loc = np.empty(4)
    J = np.empty((n, n))
    piv = np.empty(n, np.int64)
    closed = np.empty(8, np.bool_)
    cln = np.empty(8, np.bool_)
    prev = np.empty(8, np.bool_)
    r0 = _creep_phi(g_hat, Ag, L_hat, Lam, F, sg, prm, CH, g, L, phi, R, loc, rel, closed)
    for w in range(8):
        prev[w] = closed[w]
    for it in range(n_iter):
        if release:
            tog = False
            for w in range(8):
                if closed[w] != prev[w] and not rel[w]:
                    rel[w] = True
                    tog = True
                prev[w] = closed[w]
            if tog:
                r0 = _creep_phi(g_hat, Ag, L_hat, Lam, F, sg, prm, CH, g, L, phi, R, loc, rel, closed)
        if r0 <= tol:
            return r0
        _creep_jacobian(Ag, Lam, F, sg, prm, CH, g, L, J, rel)
        for j in range(n):
            Rn[j] = R[j]
        lu_solve(J, Rn, piv, dF)
        t = 1.0
        while True:
            for j in range(n):
                Fn[j] = F[j] - t * dF[j]
            rn = _creep_phi(g_hat, Ag, L_hat, Lam, Fn, sg, prm, CH, gn, Ln, phin, Rn, loc, rel, cln)
            if rn < (1.0 - 0.25 * t) * r0 or t < 1.0 / 64:
                break
            t *= 0.5
        for j in range(n):
            F[j] = Fn[j]
            R[j] = Rn[j]
            phi[j] = phin[j]
        for j in range(16):
            g[j] = gn[j]
        for j in range(24):
            L[j] = Ln[j]
        for w in range(8):
            closed[w] = cln[w]
        r0 = rn
    return r0


@njit
def creep_solve(g_hat, Ag, L_hat, Lam, F, sg, prm, CH, tol, max_iter, phi, rel, fst):
    """Solve the creep contact problem F = Φ(F) (module docstring) from the previous step's ``F``
    (overwritten): Newton with backtracking on max|R| for at most ``max_iter`` iterations until
    max|R| ≤ ``tol`` [N]; where it does not converge (a wheel at lift-off in flange contact: the flange
    and gravitational terms of Y do not vanish with Q, so the law may have no solution, as the spring
    law's, :func:`hsr_gym.fe.contact.contact_fallback`), again from the previous forces for
    ``4 max_iter`` iterations with those terms released for this step on every wheel whose contact
    state changes during the iteration (``rel`` (8,)).  Returns NEWTON, FALLBACK or FAILED (then
    ``fst[0]`` = the residual [N]); ``phi`` holds the forces (exactly zero on a lifted wheel)."""
    n = N_CREEP
    F0 = np.empty(n)
    for j in range(n):
        F0[j] = F[j]
    for w in range(8):
        rel[w] = False
    if _creep_newton(g_hat, Ag, L_hat, Lam, F, sg, prm, CH, tol, max_iter, phi, rel, False) <= tol:
        return NEWTON
    for j in range(n):
        F[j] = F0[j]
    r = _creep_newton(g_hat, Ag, L_hat, Lam, F, sg, prm, CH, tol, 4 * max_iter, phi, rel, True)
    if r <= tol:
        return FALLBACK
    fst[0] = r
    return FAILED


__all__ = ["N_CREEP", "CreepLaw", "creep_law", "creep_wheel", "creep_solve"]
