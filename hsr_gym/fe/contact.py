"""Wheel–rail contact of the coupled FE solver: one implementation for both time loops.

Plain loops decorated with :func:`hsr_gym._jit.njit`: compiled with numba, the same source
as ordinary Python without it (or with ``HSR_GYM_NO_NUMBA=1``).  Used by the compiled loop
(:func:`hsr_gym.fe._fast.fe_steps`) and by the reference loop and the static solve of
:class:`hsr_gym.fe.coupled.CoupledFE` (docs/fe_solver.md, Contact).

The 16 contact unknowns are the 8 vertical then the 8 lateral wheel–rail forces, wheel
``w = 2·axle + side``.  With the contact compliance ``A`` (16×16: track at the contact
points plus vehicle) and the predicted gap ``ĝ`` the step's problem is ``f = Φ(ĝ − A f)``:
tensionless Hertz ``C_H max(δ, 0)^1.5`` vertically, the lateral spring ``k_y y`` while its
wheel is closed.
"""
from __future__ import annotations

from typing import NamedTuple

import numpy as np

from .._jit import njit
from .beam import hermite_row

N_CONTACT = 16     #: contact unknowns: 8 vertical, then 8 lateral forces

# status of contact_solve
NEWTON, FALLBACK, FAILED = 0, 1, 2


class ContactWork(NamedTuple):
    """Work arrays of :func:`contact_solve` (allocated once per run by :func:`contact_work`)."""

    g: np.ndarray          #: (16,) gaps ĝ − A f
    dphi: np.ndarray       #: (16,) Φ'
    R: np.ndarray          #: (16,) residual f − Φ
    J: np.ndarray          #: (16, 16) Newton matrix I + Φ' A
    df: np.ndarray         #: (16,) Newton step
    piv: np.ndarray        #: (16,) int64 pivots
    closed: np.ndarray     #: (8,) bool, wheel in contact
    no_release: np.ndarray  #: (8,) bool, all False (the plain Newton releases no lateral spring)
    f_start: np.ndarray    #: (16,) forces at the start of the step


def contact_work() -> ContactWork:
    """Fresh :class:`ContactWork`."""
    n = N_CONTACT
    return ContactWork(np.empty(n), np.empty(n), np.empty(n), np.empty((n, n)), np.empty(n),
                       np.empty(n, np.int64), np.empty(8, np.bool_), np.zeros(8, np.bool_), np.empty(n))


@njit
def contact_shape(xw, element_m, node_lo, node_hi, col_of, ci, cc):
    """Rail interpolation at the 8 wheel positions ``xw`` [m, model coordinates] on rail elements of
    length ``element_m`` [m] (rail node j at j·element_m).

    Fills ``ci`` (16, 4) with the columns (into the influence set D, ``col_of[side, node, k]``,
    k = w, β, v, γ) and ``cc`` (16, 4) with the Hermite coefficients (eq 5.4) of the 8 vertical
    then the 8 lateral contact displacements.  Returns False (``ci``/``cc`` incomplete) when a
    wheel lies outside the elements between rail nodes ``node_lo`` and ``node_hi``.
    """
    for w in range(8):
        e = int(np.floor(xw[w] / element_m))
        if e < node_lo or e + 1 > node_hi:
            return False
        loc = xw[w] - e * element_m
        side = w % 2
        ci[w, 0] = col_of[side, e, 0]
        ci[w, 1] = col_of[side, e, 1]
        ci[w, 2] = col_of[side, e + 1, 0]
        ci[w, 3] = col_of[side, e + 1, 1]
        ci[8 + w, 0] = col_of[side, e, 2]
        ci[8 + w, 1] = col_of[side, e, 3]
        ci[8 + w, 2] = col_of[side, e + 1, 2]
        ci[8 + w, 3] = col_of[side, e + 1, 3]
        hermite_row(loc, element_m, -1.0, cc[w])
        hermite_row(loc, element_m, 1.0, cc[8 + w])
    return True


@njit
def contact_compliance(ci, cc, WD, Hv, Wt, A):
    """Track compliance at the contact points ``Wt = S WD Sᵀ`` (S: rows ``cc`` on columns ``ci`` of the
    nodal compliance ``WD``) and the contact matrix ``A = Wt + Hv`` (Hv: the vehicle's), both (16, 16)."""
    for j in range(16):
        for l in range(16):
            s = 0.0
            for p in range(4):
                wp = 0.0
                row = ci[j, p]
                for r in range(4):
                    wp += WD[row, ci[l, r]] * cc[l, r]
                s += cc[j, p] * wp
            Wt[j, l] = s
            A[j, l] = s + Hv[j, l]


@njit
def lu_solve(J, r, piv, out):
    """Solve J out = r (n ≤ 16) by Gaussian elimination with partial pivoting (J, r overwritten)."""
    n = r.shape[0]
    for k in range(n):
        p = k
        amax = abs(J[k, k])
        for i in range(k + 1, n):
            if abs(J[i, k]) > amax:
                amax = abs(J[i, k])
                p = i
        piv[k] = p
        if p != k:
            for c in range(n):
                tmp = J[k, c]
                J[k, c] = J[p, c]
                J[p, c] = tmp
            tmp = r[k]
            r[k] = r[p]
            r[p] = tmp
        inv = 1.0 / J[k, k]
        for i in range(k + 1, n):
            lik = J[i, k] * inv
            if lik != 0.0:
                for c in range(k + 1, n):
                    J[i, c] -= lik * J[k, c]
                r[i] -= lik * r[k]
    for i in range(n - 1, -1, -1):
        s = r[i]
        for c in range(i + 1, n):
            s -= J[i, c] * out[c]
        out[i] = s / J[i, i]


@njit
def fixed_point_residual(f, phi, R, n):
    """R = f − Φ over the first ``n`` unknowns; returns max|R| (the contact solves' convergence measure)."""
    res = 0.0
    for j in range(n):
        R[j] = f[j] - phi[j]
        if abs(R[j]) > res:
            res = abs(R[j])
    return res


@njit
def contact_phi(g_hat, A, f, rel, CH, kY, g, phi, dphi, R, closed):
    """Φ(ĝ − A f) and Φ' into ``phi``, ``dphi``, the residual ``R = f − Φ``, the contact state ``closed``
    (8,), with the lateral springs of the wheels ``rel`` (8,) released; returns max|R|."""
    for j in range(16):
        s = 0.0
        for l in range(16):
            s += A[j, l] * f[l]
        g[j] = g_hat[j] - s
    for w in range(8):
        d = g[w]
        dp = d if d > 0.0 else 0.0
        sq = np.sqrt(dp)
        phi[w] = CH * dp * sq
        dphi[w] = 1.5 * CH * sq
        closed[w] = d > 0.0
        if d > 0.0 and not rel[w]:
            phi[8 + w] = kY * g[8 + w]
            dphi[8 + w] = kY
        else:
            phi[8 + w] = 0.0
            dphi[8 + w] = 0.0
    return fixed_point_residual(f, phi, R, 16)


@njit
def contact_fallback(g_hat, A, f, CH, kY, tol, max_iter, rel, phi, fst):
    """Robust contact solve from the previous step's forces ``f`` (overwritten), used when the plain
    Newton does not converge (docs/fe_solver.md, Robust contact solve).

    The plain iteration cycles when a wheel close to lift-off carries a lateral spring force:
    closed, the lateral force unloads it; open, that force vanishes and it penetrates again — with
    this law there may be no solution.  Semi-smooth Newton with backtracking on max|R|; a wheel
    whose contact state changes during the iteration has its lateral spring released for this
    step (Y = 0, re-anchored after the step as a landing wheel), which removes the discontinuity.
    Returns True when converged (``phi`` then holds the forces, ``rel`` the released wheels);
    else False with ``fst[0]`` = the residual [N].
    """
    g = np.empty(16)
    dphi = np.empty(16)
    R = np.empty(16)
    fn = np.empty(16)
    phin = np.empty(16)
    dphin = np.empty(16)
    Rn = np.empty(16)
    df = np.empty(16)
    rr = np.empty(16)
    J = np.empty((16, 16))
    piv = np.empty(16, np.int64)
    closed = np.empty(8, np.bool_)
    cln = np.empty(8, np.bool_)
    prev = np.empty(8, np.bool_)
    for w in range(8):
        rel[w] = False
        prev[w] = f[w] > 0.0
    r0 = contact_phi(g_hat, A, f, rel, CH, kY, g, phi, dphi, R, closed)
    for it in range(4 * max_iter):
        tog = False
        for w in range(8):
            if closed[w] != prev[w]:
                tog = True
                rel[w] = True
        if tog:
            r0 = contact_phi(g_hat, A, f, rel, CH, kY, g, phi, dphi, R, closed)
        for w in range(8):
            prev[w] = closed[w]
        if r0 <= tol:
            return True
        for j in range(16):
            rr[j] = R[j]
            for l in range(16):
                J[j, l] = (1.0 if j == l else 0.0) + dphi[j] * A[j, l]
        lu_solve(J, rr, piv, df)
        t = 1.0
        while True:
            for j in range(16):
                fn[j] = f[j] - t * df[j]
            rn = contact_phi(g_hat, A, fn, rel, CH, kY, g, phin, dphin, Rn, cln)
            if rn < (1.0 - 0.25 * t) * r0 or t < 1.0 / 64:
                break
            t *= 0.5
        for j in range(16):
            f[j] = fn[j]
            R[j] = Rn[j]
            phi[j] = phin[j]
            dphi[j] = dphin[j]
        for w in range(8):
            closed[w] = cln[w]
        r0 = rn
    fst[0] = r0
    return False


@njit
def contact_solve(g_hat, A, f, CH, kY, tol, max_iter, rel, phi, fst, wk):
    """The step's contact forces: solve ``f = Φ(ĝ − A f)`` from the previous forces ``f`` (overwritten).

    Plain Newton (no lateral spring released) for at most ``max_iter`` iterations until
    max|R| ≤ ``tol`` [N]; where it does not converge, :func:`contact_fallback` from the previous
    forces.  On success ``phi`` holds the forces (exactly zero on a lifted wheel) and ``rel`` (8,)
    the wheels whose lateral spring the fallback released (all False after the plain Newton).
    Returns NEWTON, FALLBACK or FAILED (then ``fst[0]`` = residual).  ``wk``: :class:`ContactWork`.
    """
    g, dphi, rr, J, df, piv, closed_w, no_release, f_start = wk
    for j in range(16):
        f_start[j] = f[j]
    for w in range(8):
        rel[w] = False
    for it in range(max_iter):
        res = contact_phi(g_hat, A, f, no_release, CH, kY, g, phi, dphi, rr, closed_w)
        if res <= tol:
            return NEWTON
        for j in range(16):
            for l in range(16):
                J[j, l] = (1.0 if j == l else 0.0) + dphi[j] * A[j, l]
        lu_solve(J, rr, piv, df)
        for j in range(16):
            f[j] = f[j] - df[j]
    for j in range(16):                # robust fallback (rare: cycling near lift-off)
        f[j] = f_start[j]
    if contact_fallback(g_hat, A, f, CH, kY, tol, max_iter, rel, phi, fst):
        return FALLBACK
    return FAILED
