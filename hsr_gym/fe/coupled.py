"""Coupled vehicle–track(–bridge) FE solver (dissertation eqs 5.14, 5.24–5.26).

The 31-DOF vehicle (:func:`hsr_gym.physics.vehicle.vehicle_matrices`, linear
about its static equilibrium on rigid rails, with the contact-preload
geometric stiffness as in the fast model) runs over the FE track of
:mod:`hsr_gym.fe.track_fe` (optionally on the bridge of
:mod:`hsr_gym.fe.bridge`).  Both are linear; they are coupled only through
the 16 wheel–rail contact forces, which are treated as external forces of
each subsystem and solved for in every step:

* vertical: tensionless Hertz F = C_H max(δ, 0)^1.5 (docs/model.md §Decisions D4, Table 5.1),
  δ = δ0 + (z_rail + r_z) − z_wheel, δ0 = (Q0/C_H)^(2/3) the static compression,
  z_rail the rail displacement at the contact point (Hermite interpolation of
  the rail element, eq 5.4), r_z the vertical irregularity/defect input (eq 5.2);
* lateral, one of two laws (``contact``: the vehicle set's ``contact.lateral``, or
  :attr:`FESettings.contact`, or the constructor's ``contact``; the bundled sets: spring):
  ``spring`` — linear spring Y = k_y (y_rail + r_y − y_wheel), k_y =
  ``lateral_factor`` × the linearised Hertz stiffness at Q0 (eq 5.1) — the
  fast model's law; zero while the wheel is lifted, and re-anchored where it
  lands (as the fast engine does); ``creep`` — the fast model's creep-force law
  (Kalker's linear creep forces with saturation at μQ, the inclined tread,
  gravitational stiffness, flange spring; :mod:`hsr_gym.fe.creep_contact`), with
  32 contact unknowns (Q, Y, Fx, Mz of the 8 wheels) and the creepages from the
  step's Newmark velocities, in the Newton Jacobian; it runs in the reference loop
  (docs/fe_solver.md, Creep contact).

Newmark average acceleration (β = 1/4, γ = 1/2, eq 5.25) for both
subsystems; the effective matrices are factorised once
(:class:`hsr_gym.fe.newmark.BandedSPD` for the track, a dense inverse for the
vehicle).  Per step: one track solve with the contact forces left out (the
predictor), the 16×16 contact problem ``f = Φ(ĝ − A f)`` solved by Newton
(A = track compliance at the contact points, from precomputed nodal
influence columns K_eff⁻¹ e_i, plus the vehicle's K_eff⁻¹ at the wheels),
then one track solve with the contact forces distributed back to the rail
nodes with the same Hermite functions (consistent loads).  Lift-off is
exact: a wheel with δ ≤ 0 carries exactly zero force.  Where the plain Newton
does not converge (a wheel near lift-off carrying a lateral spring force), a
robust fallback re-solves the step (:func:`hsr_gym.fe.contact.contact_fallback`).
The contact geometry and solve are written once (:mod:`hsr_gym.fe.contact`) and
used by both time loops and the static solve.  A run stops at the first step with
all four wheels of one side unloaded (overturning, the test of
:func:`hsr_gym.physics.risk.overturned`) and flags it (``FEResult.overturned``,
``t_overturned_s``).

The time loop is :func:`hsr_gym.fe._fast.fe_steps` (``CoupledFE.engine = "numba"``,
compiled when numba is installed, ≈ 80 µs per step on the 120 m window at one rail element per
bay and ≈ 1.5× that at the default two (docs/fe_solver.md, Performance); without numba
the same source runs as Python, for tests) or the numpy/scipy reference loop below
(``engine = "numpy"``, the default without numba or with ``HSR_GYM_NO_NUMBA=1``); the
two agree to rounding (tests/fe/test_fast.py).

Moving window (no bridge): the track model is a fixed-length window; when the
car centre has moved one sleeper bay beyond the window centre the whole state
is shifted back by one section (17 DOFs and 12 per in-bay rail node pair), the rear section is dropped and a
section at rest is added in front (the structure is periodic, so the
factorised matrix is unchanged).  With a bridge the model is stationary and
must contain the whole run.

Curves, cant and wind: exactly the fast model's load terms — the
:class:`hsr_gym.excitation.Excitation` inputs (rail inputs with cant twist
and curve offset, track-frame specific force and angular accelerations,
aerodynamic loads), applied to the vehicle through the fast model's input
matrix; the track is straight elements along the (unrolled) curve.
"""
from __future__ import annotations

import time
from dataclasses import dataclass, field

import numpy as np

from .._jit import HAVE_NUMBA
from ..constants import N_WHEELS
from ..errors import ConfigError, SimulationError
from ..excitation import Excitation
from ..params._validate import check_choice, check_int, check_real
from ..params.track import TrackParams
from ..params.vehicle import LATERAL_LAWS, VehicleParams
from ..physics import fast_model as fm
from ..physics.contact import linear_hertz_stiffness, static_compression
from ..physics.irregularity import Corrugation, Defects, Joint
from ..physics.risk import overturned
from ..physics.route import Route
from ..physics.vehicle import (N_DOF, axle_positions, bodies, contact_geometric_stiffness, dof_names,
                               point_kinematics, vehicle_matrices)
from . import _fast
from .contact import FAILED, FALLBACK, contact_shape, contact_solve, contact_work
from .creep_contact import creep_law, creep_solve, creep_wheel
from .newmark import BandedSPD, newmark_coefficients
from .track_fe import FESettings, build_track_model


#: factorise each track block as two chains and a separator (:class:`~hsr_gym.fe.newmark.BandedSPD` ``split``),
#: so the compiled loop runs four substitution chains side by side instead of two (docs/fe_solver.md, Performance)
SPLIT_BLOCKS = True


@dataclass
class FEResult:
    """Time histories of a coupled FE run (sampled every ``record_every`` steps).

    Wheel order w = 2·axle + side (side 0 left, axle 0 leading), as the fast model's Q0..Q7, Y0..Y7.
    """

    t_s: np.ndarray            #: (T,)
    x_m: np.ndarray            #: (T,) car-body centre position along the route
    q: np.ndarray              #: (T, 31) vehicle DOFs (perturbation from static on rigid rails) [m, rad]
    Q_N: np.ndarray            #: (T, 8) total vertical wheel loads (≥ 0)
    Y_N: np.ndarray            #: (T, 8) lateral contact force, rail on wheel, +y
    rail_z_m: np.ndarray       #: (T, 8) vertical rail displacement under each wheel (up +)
    rail_y_m: np.ndarray       #: (T, 8) lateral rail displacement under each wheel (left +)
    midspan_m: np.ndarray | None   #: (T,) girder vertical displacement at mid-span (bridge runs)
    Q0_N: float                #: static wheel load
    timing: dict = field(default_factory=dict)
    dof_names: list = field(default_factory=dof_names)
    #: the run stopped because all four wheels of one side were unloaded (Q = 0, docs/model.md §Decisions D9), at
    #: ``t_overturned_s`` (the last record; 0.0: no static equilibrium on the rails at the start)
    overturned: bool = False
    t_overturned_s: float | None = None
    #: side that lifted (0 left, 1 right, as ``physics.route.LEFT_RAIL``/``RIGHT_RAIL``); −1: none
    overturn_side: int = -1
    #: creep law only (else None): (T, 8) lateral position of each contact point relative to its rail
    #: y_rel [m] (σ y_rel > c_f: flange contact), and (T, 16) the saturated creep forces Fx (8) and spin
    #: moments Mz (8) of the wheels [N, N m] (docs/fe_solver.md, Creep contact)
    yrel_m: np.ndarray | None = None
    creep_FxMz: np.ndarray | None = None

    def outputs(self) -> np.ndarray:
        """(T, 47) array in the fast model's OUTPUT_NAMES order: 31 DOFs, Q0..Q7, Y0..Y7."""
        return np.hstack([self.q, self.Q_N, self.Y_N])


def _overturn_side(Q) -> int:
    """Side (0 left, 1 right) whose four wheels all carry Q ≤ 0 in the wheel loads ``Q`` (8,),
    else −1: the overturn test of :func:`hsr_gym.physics.risk.overturned`."""
    return int(overturned(np.asarray(Q, float)[None, :N_WHEELS]).side[0])


def _record(rec, j, t, xc, q, f, r, mid):
    """Write row ``j`` of the records (:class:`hsr_gym.fe._fast.Records`) in the reference loop."""
    rec.t[j], rec.x[j], rec.q[j] = t, xc, q
    rec.Q[j], rec.Y[j] = f[:8], f[8:]
    rec.rz[j], rec.ry[j] = r[:8], r[8:]
    if mid is not None:
        rec.mid[j] = mid


class CoupledFE:
    """31-DOF vehicle on the FE track (moving window) or on track over a bridge (stationary model).

    Parameters
    ----------
    vehicle, track : parameter sets (``load_vehicle``, ``load_track``)
    settings : :class:`~hsr_gym.fe.track_fe.FESettings` (dt, Newmark, window length, damping)
    bridge : :class:`~hsr_gym.params.bridge.BridgeParams` or None
    bridge_start_m : route position of the first bearing [m] (bridge runs)
    approach_m : track length modelled before and after the bridge [m]
    curve_radius_m : None (default: straight elements along the unrolled curve), or the radius of a
        polygon of the rails in plan (:func:`~hsr_gym.fe.track_fe.build_track_model`): the check of
        the straight-element track on curves (docs/fe_solver.md, Curved track)
    contact : lateral wheel–rail law, "spring" or "creep"; None: ``settings.contact``, else the vehicle
        set's ``contact.lateral`` (the bundled sets: "spring").  "creep" is the fast model's creep law
        (:mod:`hsr_gym.fe.creep_contact`; docs/fe_solver.md, Creep contact), run by the reference loop.
    """

    def __init__(self, vehicle: VehicleParams, track: TrackParams, settings: FESettings | None = None, *,
                 bridge=None, bridge_start_m: float = 0.0, approach_m: float = 40.0,
                 curve_radius_m: float | None = None, contact: str | None = None):
        self.vp, self.tp = vehicle, track
        self.s = s = settings or FESettings()
        law = contact if contact is not None else (s.contact if s.contact is not None else vehicle.wheel_rail.lateral)
        #: the lateral contact law of this solver ("spring" or "creep")
        self.contact = check_choice("contact", law, LATERAL_LAWS)
        self.nc = newmark_coefficients(s.dt_s, s.newmark_beta, s.newmark_gamma)
        a = track.sleeper.spacing_m
        self.axles = axle_positions(vehicle)
        half_len = float(np.max(np.abs(self.axles)))
        self.bridge = bridge
        #: time-loop engine: "numba", the loop of :mod:`hsr_gym.fe._fast` (compiled with numba; without
        #: numba, or with HSR_GYM_NO_NUMBA=1, the same source runs as plain Python, ~10³× slower), or
        #: "numpy", the vectorised reference loop (the default without numba); both give the same
        #: results to rounding.
        self.engine = "numba" if HAVE_NUMBA else "numpy"
        self._fd = None
        if bridge is None:
            self.moving = True
            n_bays = s.window_bays
            span_needed = 2 * half_len + 4 * a + 20 * a
            if n_bays * a < span_needed:
                raise ConfigError("window_bays", n_bays, f">= {int(np.ceil(span_needed / a))} (window must hold the "
                                  "vehicle with 10 bays to spare at each end)")
            self.model = build_track_model(track, n_bays, s, curve_radius_m=curve_radius_m)
            self.origin0 = 0.0
        else:
            self.moving = False
            approach = check_real("approach_m", approach_m, half_len + 3 * a, 1e4)
            start = check_real("bridge_start_m", bridge_start_m)
            n_bays = int(np.ceil((2 * approach + bridge.girder.span_m) / a))
            self.origin0 = start - approach
            self.model = build_track_model(track, n_bays, s, bridge=bridge, bridge_start_m=approach,
                                           curve_radius_m=curve_radius_m)
        self._setup()

    # ------------------------------------------------------------------ set-up
    def _setup(self):
        c, vp, tp, mdl = self.nc, self.vp, self.tp, self.model
        t0 = time.perf_counter()
        M, C, K, free = mdl.free_matrices()
        self.free = free
        Keff = (K + c.a0 * M + c.a1 * C).tocsr()
        self.solver = BandedSPD(Keff, split=SPLIT_BLOCKS)   # each block as two chains + separator (fe/newmark.py)
        o = self.solver.order
        self.Mo, self.Co, self.Ko = (X[o][:, o].tocsr() for X in (M, C, K))
        nf = free.size
        # ordered position of every global DOF (−1: fixed)
        pos = -np.ones(mdl.n_dof, int)
        pos[free[o]] = np.arange(nf)
        self.pos = pos
        # rail nodal DOFs (w, beta, v, gamma) of both rails: the influence set D
        ns, nn, el = mdl.n_sections, mdl.n_rail_nodes, mdl.element_m
        names = ("w", "beta", "v", "gamma")
        glob = np.stack([np.stack([mdl.rail_dof(side, np.arange(nn), nm) for nm in names], axis=-1)
                         for side in (0, 1)])                   # (2, rail nodes, 4)
        ordp = pos[glob]                                        # ordered positions (−1 fixed)
        if self.moving:
            # the wheels stay within ± (half vehicle + 2 bays) of the window centre
            a = mdl.spacing_m
            half_len = float(np.max(np.abs(self.axles)))
            self.centre_m = 0.5 * (ns - 1) * a
            lo = int(np.floor((self.centre_m - half_len - 2 * a) / el + 1e-9))
            hi = int(np.ceil((self.centre_m + half_len + 3 * a) / el - 1e-9))
            nodes = np.arange(max(lo, 1), min(hi, nn - 2) + 1)
        else:
            nodes = np.arange(1, nn - 1)
        self.node_lo, self.node_hi = int(nodes[0]), int(nodes[-1])
        sel = ordp[:, nodes, :]                                 # (2, nn, 4)
        if np.any(sel < 0):  # pragma: no cover - inner nodes are free
            raise SimulationError("internal: a rail DOF under the vehicle is fixed")
        self.col_of = -np.ones((2, nn, 4), np.int64)
        self.col_of[:, nodes, :] = np.arange(sel.size).reshape(sel.shape)
        D = sel.ravel()
        self.D = D
        E = np.zeros((nf, D.size))
        E[D, np.arange(D.size)] = 1.0
        X = self.solver.solve_ordered(E)
        self.WD = np.ascontiguousarray(X[D])                    # nodal compliance of K_eff at D
        del X, E
        # vehicle
        vm = vehicle_matrices(vp)
        self.Mv, self.Cv = vm.M, vm.C
        self.Kv = vm.K + contact_geometric_stiffness(vp)
        self.Kv_eff_inv = np.linalg.inv(self.Kv + c.a0 * self.Mv + c.a1 * self.Cv)
        bs = bodies(vp)
        g = vp.geometry
        Tz, Ty = np.zeros((8, N_DOF)), np.zeros((8, N_DOF))
        for w in range(8):
            axle, side = divmod(w, 2)
            T = point_kinematics(bs[3 + axle], np.array([0.0, (1 if side == 0 else -1) * g.contact_semi_base_m,
                                                          -g.wheel_radius_m]), N_DOF)
            Tz[w], Ty[w] = T[2], T[1]
        self.Tc = np.vstack([Tz, Ty])                           # (16, 31) contact-point displacements
        self.Hv = self.Tc @ self.Kv_eff_inv @ self.Tc.T          # vehicle compliance at the contacts
        self.Q0 = vp.static_wheel_load_N
        self.CH = tp.contact.hertz_coefficient_N_m1_5
        self.delta0 = static_compression(self.Q0, self.CH)
        kH = linear_hertz_stiffness(self.Q0, tp.contact.wheel_youngs_modulus_Pa, tp.contact.poisson,
                                    g.wheel_radius_m, tp.rail.head_radius_m)
        self.kY = tp.contact.lateral_factor * kH
        fmod = fm.build_fast_model(vp, tp, lateral="spring")
        self.Bv = fmod.Bf[:N_DOF, fm.I_ACC_Y:fm.I_WIND_MX + 1].copy()   # the fast model's vehicle load terms
        self.creep = None
        if self.contact == "creep":
            law = self.creep = creep_law(vp, tp)
            KG = self.Kv_eff_inv @ law.G.T                      # vehicle response to Fx, Mz (31, 16)
            #: gaps per unit F = (Q, Y, Fx, Mz): [A | Hc]; vehicle DOFs per unit F (Newmark step)
            self.Hc = np.ascontiguousarray(self.Tc @ KG)
            self.Bq = np.ascontiguousarray(np.hstack([self.Kv_eff_inv @ self.Tc.T, KG]))
        if HAVE_NUMBA and self.creep is None:
            self._fd = _fast.FastData(self)
        self.setup_s = time.perf_counter() - t0

    # ------------------------------------------------------------------ contact geometry
    def _shape(self, x_model: np.ndarray):
        """Column indices (16, 4) into D and coefficients (16, 4) of the 8 vertical then 8 lateral
        contact displacements at model positions ``x_model`` (8,) of the wheels
        (:func:`~hsr_gym.fe.contact.contact_shape`)."""
        a = self.model.element_m
        x_model = np.ascontiguousarray(x_model, float)
        ci = np.empty((16, 4), np.int64)
        cc = np.empty((16, 4))
        if not contact_shape(x_model, float(a), self.node_lo, self.node_hi, self.col_of, ci, cc):
            raise SimulationError(f"a wheel left the modelled track (model positions {x_model.min():.2f}.."
                                  f"{x_model.max():.2f} m, usable {self.node_lo * a:.2f}..{self.node_hi * a:.2f} m)")
        return ci, cc

    # ------------------------------------------------------------------ static state
    def _static(self, x_model, rz, ry, fext, kappa=0.0):
        """Static equilibrium of vehicle + track with the tensionless contact.

        Active-set iteration on the set of lifted wheels, as the fast engine's
        ``initial_state``: for a fixed set, Newton on (q, f) with the lifted wheels at
        f = 0 (vertical and lateral) and the others bilateral (Hertz extended oddly to
        δ < 0), started from the solution with the Hertz law linearised at Q0; then
        wheels in tension are lifted and lifted wheels that penetrate are closed, until
        the set no longer changes.  The result is checked against the tensionless law.

        Returns (q, f, u, Ks, Sd, overturned): ``overturned`` when the equilibrium needs
        all four wheels of one side lifted (no static equilibrium on the rails).  Creep law
        (``kappa``: the curvature): f has 32 entries (Q, Y, Fx, Mz), the spring law's equilibrium
        refined by :meth:`_static_creep`.
        """
        mdl = self.model
        M, C, K, free = mdl.free_matrices()
        Ks = BandedSPD(K)
        o = self.solver.order
        ci, cc = self._shape(x_model)
        nf = free.size
        Sd = self._S_dense(ci, cc, nf)                  # (16, nf) in ordered numbering
        # static compliance at the contacts: S K⁻¹ Sᵀ (K⁻¹ in original free numbering)
        St = np.zeros((nf, 16))
        St[o] = Sd.T
        Xs = Ks.solve(St)
        Ws = Sd @ Xs[o]
        g0 = np.concatenate([self.delta0 + rz, ry])
        f0 = np.concatenate([np.full(8, self.Q0), np.zeros(8)])
        lifted = np.zeros(8, bool)
        seen = set()
        overturned = False
        q = np.zeros(N_DOF)
        f = f0.copy()
        for _ in range(4 * N_WHEELS + 1):
            if lifted[0::2].all() or lifted[1::2].all():
                overturned = True
                break
            try:
                q, f = self._static_fixed_set(lifted, g0, Ws, f0, fext)
            except (np.linalg.LinAlgError, SimulationError):
                overturned = True
                break
            seen.add(tuple(lifted))
            g = g0 - Ws @ f - self.Tc @ q
            tension = ~lifted & (f[:8] < 0.0)
            touch = lifted & (g[:8] > 0.0)
            if not (tension.any() or touch.any()):
                break
            new = lifted.copy()
            new[tension] = True
            new[touch] = False
            if tuple(new) in seen:      # a cycle of the block update: change the worst wheel only
                new = lifted.copy()
                score = np.where(tension, -f[:8] / self.CH, 0.0) + np.where(touch, g[:8], 0.0)
                w = int(np.argmax(np.where(tension | touch, np.abs(score), -1.0)))
                new[w] = not new[w]
                if tuple(new) in seen:  # pragma: no cover - not met on the test cases
                    raise SimulationError("static equilibrium of vehicle and track not found "
                                          "(lifted-wheel set cycles)")
            lifted = new
        else:  # pragma: no cover
            raise SimulationError("static equilibrium of vehicle and track not found (lifted-wheel set)")
        if overturned:                                  # the lifted wheels carry nothing
            f = np.where(np.concatenate([lifted, lifted]), 0.0, f)
        else:
            # check: the tensionless law and the vehicle's equilibrium hold
            g = g0 - Ws @ f - self.Tc @ q
            dp = np.maximum(g[:8], 0.0)
            closed = g[:8] > 0
            phi = np.concatenate([self.CH * dp ** 1.5, np.where(closed, self.kY * g[8:], 0.0)])
            R1 = self.Kv @ q - self.Tc.T @ (f - f0) - fext
            if np.max(np.abs(f - phi)) > 1e-3 or np.max(np.abs(R1)) > 1e-3 or np.any(f[:8] < 0):
                raise SimulationError("static equilibrium of vehicle and track not found "
                                      f"(check residual {max(np.max(np.abs(f - phi)), np.max(np.abs(R1))):.3g} N)")
            f = phi                                     # exactly zero on the lifted wheels
            if self.creep is not None:                  # the creep law's equilibrium, from the spring's
                q, f = self._static_creep(q, f, g0, Ws, f0, fext, ry, kappa)
        if self.creep is not None and overturned:
            f = np.concatenate([f, np.zeros(16)])
        u = -(Xs @ f[:16])                              # original free numbering
        return q, f, u[o], Ks, Sd, overturned

    def _static_creep(self, q, f, g0, Ws, f0, fext, ry, kappa):
        """(q, F) of the static equilibrium with the creep law (F = Q, Y, Fx, Mz of the 8 wheels;
        :mod:`~hsr_gym.fe.creep_contact`), the velocities zero: Newton with backtracking (Jacobian by
        central differences) from the spring law's equilibrium (q, f).  As the fast engine's
        ``initial_state``, the equilibrium is that of the LINEAR creep law (tensionless, with the
        flange springs): the saturation is left to the dynamics, so both solvers start alike."""
        law, CH, Tc, Kv = self.creep, float(self.CH), self.Tc, self.Kv
        lin = law.prm.copy()
        lin[4] = 1e12                                   # μ → ∞: no saturation in the starting state
        n = N_DOF
        uin = np.r_[ry, kappa]
        out = np.empty(4)

        def resid(x, prm=lin):
            qq, F = x[:n], x[n:]
            ff, cc_ = F[:16], F[16:]
            wf = Ws @ ff
            g = g0 - wf - Tc @ qq
            L = law.P @ np.r_[qq, -wf[8:]] + law.Pu @ uin + law.F0
            phi = np.empty(32)
            for w in range(8):
                creep_wheel(g[w], g[8 + w], L[w], L[8 + w], L[16 + w], F[w], law.sg[w], prm, CH, out)
                phi[[w, 8 + w, 16 + w, 24 + w]] = out
            return np.concatenate([Kv @ qq - Tc.T @ (ff - f0) - law.G.T @ cc_ - fext, F - phi])

        x = np.concatenate([q, f, np.zeros(16)])
        R = resid(x)
        r0 = np.max(np.abs(R))
        h = np.r_[np.full(n, 1e-9), np.full(32, 1e-3)]
        for _ in range(100):
            if r0 < 1e-6:
                break
            J = np.empty((x.size, x.size))
            for i in range(x.size):
                e = np.zeros(x.size)
                e[i] = h[i]
                J[:, i] = (resid(x + e) - resid(x - e)) / (2 * h[i])
            dx = np.linalg.solve(J, -R)
            t = 1.0
            while True:
                xn = x + t * dx
                Rn = resid(xn)
                rn = np.max(np.abs(Rn))
                if rn < (1 - 0.5 * t) * r0 or t < 1e-3:
                    break
                t *= 0.5
            x, R, r0 = xn, Rn, rn
        if r0 > 1e-3:               # rounding floor of the 63 equations (forces of order 1e5 N)
            raise SimulationError(f"static equilibrium of vehicle and track with the creep contact not found "
                                  f"(residual {r0:.3g} N)")
        # the contact forces of that state under the saturated law (what the dynamics start from)
        F = x[n:] - resid(x, law.prm)[n:]
        return x[:n], F

    def _static_fixed_set(self, lifted, g0, Ws, f0, fext):
        """(q, f) of the static equilibrium with the wheels ``lifted`` (8,) open and the others
        bilateral: linear start (Hertz linearised at Q0), then Newton with backtracking."""
        CH, kY, Tc, Kv = self.CH, self.kY, self.Tc, self.Kv
        kH = 1.5 * CH * np.sqrt(self.delta0)
        cl = np.concatenate([~lifted, ~lifted])        # rows with a contact law (closed wheels)
        kk = np.where(cl, np.r_[np.full(8, kH), np.full(8, kY)], 0.0)
        # linear: f = c + k (g0 − Ws f − Tc q) on the closed rows (c = Q0 − kH δ0 vertical), f = 0 else
        c0 = np.where(cl, np.r_[np.full(8, self.Q0 - kH * self.delta0), np.zeros(8)], 0.0)
        n = N_DOF
        J = np.block([[Kv, -Tc.T], [kk[:, None] * Tc, np.eye(16) + kk[:, None] * Ws]])
        rhs = np.concatenate([fext - Tc.T @ f0, c0 + kk * g0])
        x = np.linalg.solve(J, rhs)
        q, f = x[:n].copy(), x[n:].copy()

        def resid(q, f):
            g = g0 - Ws @ f - Tc @ q
            d = g[:8]
            ad = np.abs(d)
            phi = np.concatenate([CH * np.sign(d) * ad ** 1.5, kY * g[8:]])
            dphi = np.concatenate([1.5 * CH * np.sqrt(ad), np.full(8, kY)])
            phi, dphi = np.where(cl, phi, 0.0), np.where(cl, dphi, 0.0)
            R = np.concatenate([Kv @ q - Tc.T @ (f - f0) - fext, f - phi])
            return R, dphi

        R, dphi = resid(q, f)
        r0 = np.max(np.abs(R))
        for _ in range(100):
            if r0 < 1e-6:
                return q, f
            J = np.block([[Kv, -Tc.T], [dphi[:, None] * Tc, np.eye(16) + dphi[:, None] * Ws]])
            dx = np.linalg.solve(J, -R)
            t = 1.0
            while True:
                qn, fn = q + t * dx[:n], f + t * dx[n:]
                Rn, dn = resid(qn, fn)
                rn = np.max(np.abs(Rn))
                if rn < (1 - 0.5 * t) * r0 or t < 1e-3:
                    break
                t *= 0.5
            q, f, R, dphi, r0 = qn, fn, Rn, dn, rn
        if r0 < 1e-3:               # rounding floor of the 47 equations (forces of order 1e5 N)
            return q, f
        raise SimulationError("static equilibrium of vehicle and track not found (Newton)")

    def _S_dense(self, ci, cc, nf):
        """Dense (16, nf) contact-shape matrix in the ordered numbering (static solve only)."""
        S = np.zeros((16, nf))
        for j in range(16):
            np.add.at(S[j], self.D[ci[j]], cc[j])
        return S

    # ------------------------------------------------------------------ run
    def run(self, speed_ms: float, duration_s: float, *, x_start_m: float = 0.0, irregularity=None,
            defects=None, route: Route | None = None, wind_params=None, mean_wind_ms=0.0, wind=None,
            x_offset_m: float = 0.0, record_every: int = 1, chunk: int = 2000) -> FEResult:
        """Run at constant ``speed_ms`` [m/s] for ``duration_s`` [s] from car-centre route position ``x_start_m`` [m].

        ``irregularity`` (:class:`~hsr_gym.physics.irregularity.TrackIrregularity`), ``defects``
        (``Defects``/``Joint``/``Corrugation``), ``route`` (default: straight), wind as in
        :class:`~hsr_gym.excitation.Excitation`.  Starts from the static equilibrium at
        ``x_start_m`` (the track given the velocity field of the steadily moving static
        deflection).  Deterministic: the same inputs give identical arrays.
        """
        v = check_real("speed_ms", speed_ms, 0.0, 200.0)
        T = check_real("duration_s", duration_s, 0.0, 1e5, lo_open=True)
        every = check_int("record_every", record_every, 1, 10 ** 6)
        x0 = check_real("x_start_m", x_start_m)
        c, mdl = self.nc, self.model
        dt = c.dt
        n_steps = int(round(T / dt))
        if route is None:
            route = Route.straight(max(x0 + v * T + 100.0, 1000.0), max(v, 1.0))
        if defects is not None and not isinstance(defects, Defects):
            defects = Defects((defects,) if isinstance(defects, (Joint, Corrugation)) else tuple(defects))
        ex = Excitation(self.vp, route, irregularity=irregularity, defects=defects, wind_params=wind_params,
                        mean_wind_ms=mean_wind_ms, wind=wind, x_offset_m=x_offset_m)
        origin = (x0 - self.centre_m) if self.moving else self.origin0
        if not self.moving:
            last = x0 + v * T
            el = mdl.element_m
            lo, hi = self.origin0 + self.node_lo * el, self.origin0 + self.node_hi * el
            if x0 + self.axles.min() < lo or last + self.axles.max() > hi:
                raise ConfigError("x_start_m/duration_s", (x0, T), f"a run whose wheels stay on the modelled "
                                  f"track [{lo:.1f}, {hi:.1f}] m")
        # inputs at t = 0 (and 1 step for the track's initial velocity)
        U0 = ex.inputs(np.array([0.0]), np.array([x0]), np.array([v]), dt)[0]
        ex.reset()
        rz0, ry0 = U0[fm.I_RAIL_Z:fm.I_RAIL_Z + 8], U0[fm.I_RAIL_Y:fm.I_RAIL_Y + 8]
        kap0 = float(U0[fm.I_CURVATURE])
        fext0 = self.Bv @ U0[fm.I_ACC_Y:fm.I_WIND_MX + 1]
        xw = x0 + np.repeat(self.axles, 2)
        q, f, u, Ks, _, over0 = self._static(xw - origin, rz0, ry0, fext0, kap0)
        # track velocity of the moving static deflection: (u_s(x + v dt) − u_s(x)) / dt
        if v > 0 and not over0:
            _, f1, u1, _, _, _ = self._static(xw + v * dt - origin, rz0, ry0, fext0, kap0)
            ut = (u1 - u) / dt
        else:
            ut = np.zeros_like(u)
        # consistent initial accelerations: track M a = −C v − K u + S^T(−f); vehicle at rest
        ci, cc = self._shape(xw - origin)
        Mf = BandedSPD(self.Mo)
        load = np.zeros_like(u)
        np.add.at(load, self.D[ci], -cc * f[:16, None])
        ua = Mf.solve(load - self.Co @ ut - self.Ko @ u)
        qd = np.zeros(N_DOF)
        gen = self.Tc.T @ (f[:16] - np.r_[np.full(8, self.Q0), np.zeros(8)])
        if self.creep is not None:                     # the creep law's wheelset yaw moments (Fx, Mz)
            gen = gen + self.creep.G.T @ f[16:]
        qa = np.linalg.solve(self.Mv, fext0 + gen - self.Kv @ q)
        # records (one spare row: an overturn between two recorded steps is recorded too)
        n_rec = n_steps // every + 2
        has_mid = mdl.girder is not None
        rec = _fast.Records(np.empty(n_rec), np.empty(n_rec), np.empty((n_rec, N_DOF)),
                            *(np.empty((n_rec, N_WHEELS)) for _ in range(4)), np.empty(n_rec if has_mid else 1))
        mid_pos = self.pos[mdl.girder.midspan_w_dof] if has_mid else -1
        crec = None
        if self.creep is not None:             # creep law: y_rel and (Fx, Mz) records
            crec = (np.empty((n_rec, N_WHEELS)), np.empty((n_rec, 16)))
            crec[0][0] = self.Tc[8:] @ q - np.einsum("jk,jk->j", cc[8:], u[self.D[ci[8:]]]) - ry0
            crec[1][0] = f[16:]
        self._crec = crec
        tim = {"excitation": 0.0, "predictor": 0.0, "contact": 0.0, "correct": 0.0, "window": 0.0}

        def result(n_written, wall, steps, n_shift, n_fb, engine, t_over):
            sl = slice(0, n_written)
            timing = dict(tim, wall_s=wall, setup_s=self.setup_s, steps=steps, window_shifts=n_shift,
                          us_per_step=1e6 * wall / max(steps, 1),
                          sim_s_per_wall_s=steps * dt / wall if wall > 0 else np.inf, engine=engine,
                          contact_fallback_steps=n_fb)
            side = _overturn_side(rec.Q[n_written - 1]) if t_over is not None else -1
            cr = {} if crec is None else {"yrel_m": crec[0][sl], "creep_FxMz": crec[1][sl]}
            return FEResult(rec.t[sl], rec.x[sl], rec.q[sl], rec.Q[sl], rec.Y[sl], rec.rz[sl], rec.ry[sl],
                            rec.mid[sl] if has_mid else None, self.Q0, timing,
                            overturned=t_over is not None, t_overturned_s=t_over, overturn_side=side, **cr)

        r_now = np.einsum("jk,jk->j", cc, u[self.D[ci]])
        _record(rec, 0, 0.0, x0, q, f[:16], r_now, u[mid_pos] if has_mid else None)
        if over0:                      # no static equilibrium on the rails: overturned at t = 0
            return result(1, 0.0, 0, 0, 0, self.engine, 0.0)
        if self._use_compiled():
            wall, n_shift, n_fb, n_written, k_over = self._loop_compiled(ex, n_steps, every, chunk, x0, v, origin,
                                                                         u, ut, ua, q, qd, qa, f, rec, tim)
        else:
            wall, n_shift, n_fb, n_written, k_over = self._loop_numpy(ex, n_steps, every, chunk, x0, v, origin,
                                                                      u, ut, ua, q, qd, qa, f, rec, tim, mid_pos)
        steps = n_steps if k_over is None else k_over
        return result(n_written, wall, steps, n_shift, n_fb, self.engine, None if k_over is None else k_over * dt)

    # ------------------------------------------------------------------ time loops
    def _use_compiled(self) -> bool:
        """The compiled loop runs the spring law; the creep law runs in the reference loop (its contact
        kernels compiled, docs/fe_solver.md, Creep contact), whatever ``engine`` says."""
        if self.engine not in ("numba", "numpy"):
            raise ConfigError("engine", self.engine, "'numba' or 'numpy'")
        return self.engine == "numba" and self.creep is None

    def _fast_data(self):
        if self._fd is None:
            self._fd = _fast.FastData(self)
        return self._fd

    def _chunk_inputs(self, ex, k, m, x0, v, curvature=False):
        """Vehicle loads Fv (m, 31) and rail inputs (m, 16: vertical, lateral) of steps k+1 .. k+m
        (and, with ``curvature``, the curvature κ (m,) at the car centre: the creep law's creepages)."""
        dt = self.nc.dt
        tt = (k + 1 + np.arange(m)) * dt
        Uc = ex.inputs(tt, x0 + v * tt, np.full(m, v), dt)
        Fv = np.ascontiguousarray(Uc[:, fm.I_ACC_Y:fm.I_WIND_MX + 1] @ self.Bv.T)
        rin = np.ascontiguousarray(np.hstack([Uc[:, fm.I_RAIL_Z:fm.I_RAIL_Z + 8], Uc[:, fm.I_RAIL_Y:fm.I_RAIL_Y + 8]]))
        if curvature:
            return Fv, rin, np.ascontiguousarray(Uc[:, fm.I_CURVATURE])
        return Fv, rin

    def _fail(self, status, fst):
        """Raise the SimulationError of a failed step (status of :func:`hsr_gym.fe._fast.fe_steps`)."""
        if status == _fast.LEFT_TRACK:
            a = self.model.element_m
            raise SimulationError(f"a wheel left the modelled track (model positions {fst[0]:.2f}.."
                                  f"{fst[1]:.2f} m, usable {self.node_lo * a:.2f}..{self.node_hi * a:.2f} m)")
        if status == _fast.NO_CONVERGENCE:
            raise SimulationError(f"contact iteration did not converge (residual {fst[0]:.3g} N, "
                                  f"t = {fst[2]:.6g} s)")
        raise SimulationError(f"non-finite state at t = {fst[2]:.6g} s")

    def _loop_numpy(self, ex, n_steps, every, chunk, x0, v, origin, u, ut, ua, q, qd, qa, f, rec, tim, mid_pos):
        """The reference time loop (scipy sparse products, LAPACK banded solves); fills ``rec``.

        Returns (wall [s], window shifts, fallback contact solves, records written, overturn step or None)."""
        import scipy.sparse as sp
        c, dt = self.nc, self.nc.dt
        WD, D, Hv, Tc, Kvi = self.WD, self.D, self.Hv, self.Tc, self.Kv_eff_inv
        a0, a1, a2, a3, a4, a5 = c.a0, c.a1, c.a2, c.a3, c.a4, c.a5
        gam = c.gamma
        a_sp = self.model.spacing_m
        MC = sp.hstack([self.Mo, self.Co]).tocsr()
        solve = self.solver.solve_ordered
        Mv, Cv = self.Mv, self.Cv
        CH, kY, tol, max_iter = float(self.CH), float(self.kY), float(self.s.contact_tol_N), int(self.s.contact_max_iter)
        f0v = np.r_[np.full(8, self.Q0), np.zeros(8)]
        Hf0 = Hv @ f0v
        off = np.zeros(8)
        phi, rel, fst, wk = np.empty(16), np.zeros(8, bool), np.zeros(3), contact_work()
        law = self.creep
        if law is not None:
            # creep law (docs/fe_solver.md, Creep contact): the linear forces L = PV z − Vr (a1 z_n + a4 ż_n
            # + a5 z̈_n)/V + Pu (r_y, κ) + F0 of z = (q, rail y at the wheels), PV = P + (a1/V) Vr
            Vn = max(v, 1e-3)
            PV = law.P + (c.a1 / Vn) * law.Vr
            VrV = law.Vr / Vn
            Lam_v = PV[:, :N_DOF] @ self.Bq                  # vehicle part of Λ (constant over the run)
            Bq0 = self.Bq[:, :16] @ f0v
            Ag = np.zeros((16, 32))
            Lam = np.empty((24, 32))
            phi = np.empty(32)
            prm, sg = law.prm, law.sg
        n_shift = n_fb = 0
        n_written = 1
        k_over = None
        t_start = time.perf_counter()
        k = 0
        while k < n_steps and k_over is None:
            te = time.perf_counter()
            m = min(chunk, n_steps - k)
            if law is None:
                Fv, rin_c = self._chunk_inputs(ex, k, m, x0, v)
            else:
                Fv, rin_c, kap_c = self._chunk_inputs(ex, k, m, x0, v, curvature=True)
            tim["excitation"] += time.perf_counter() - te
            for i in range(m):
                k += 1
                t = k * dt
                xc = x0 + v * t
                t1 = time.perf_counter()
                ci, cc = self._shape(xc + np.repeat(self.axles, 2) - origin)
                rhs = MC @ np.concatenate([a0 * u + a2 * ut + a3 * ua, a1 * u + a4 * ut + a5 * ua])
                uh = solve(rhs)
                qh = Kvi @ (Fv[i] + Mv @ (a0 * q + a2 * qd + a3 * qa) + Cv @ (a1 * q + a4 * qd + a5 * qa))
                t2 = time.perf_counter()
                Dci = D[ci]
                r_hat = np.einsum("jk,jk->j", cc, uh[Dci])
                cif = ci.ravel()
                ccf = cc.ravel()
                Wt = ((ccf[:, None] * WD[cif][:, cif]) * ccf[None, :]).reshape(16, 4, 16, 4).sum(axis=(1, 3))
                A = np.ascontiguousarray(Wt + Hv)
                c_hat = Tc @ qh
                rin = rin_c[i].copy()
                rin[8:] += off
                g_hat = r_hat + rin - c_hat + Hf0
                g_hat[:8] += self.delta0
                if law is None:
                    status = contact_solve(g_hat, A, f, CH, kY, tol, max_iter, rel, phi, fst, wk)
                    if status == FAILED:
                        fst[2] = t
                        self._fail(_fast.NO_CONVERGENCE, fst)
                    n_fb += status == FALLBACK
                else:
                    # z at the step's start, the rail taken at the new contact points (its material velocity)
                    cl = cc[8:]
                    zn = np.r_[q, np.einsum("jk,jk->j", cl, u[Dci[8:]])]
                    zdn = np.r_[qd, np.einsum("jk,jk->j", cl, ut[Dci[8:]])]
                    zan = np.r_[qa, np.einsum("jk,jk->j", cl, ua[Dci[8:]])]
                    z0 = np.r_[qh - Bq0, r_hat[8:]]
                    L_hat = (PV @ z0 - VrV @ (c.a1 * zn + c.a4 * zdn + c.a5 * zan)
                             + law.Pu @ np.r_[rin[8:], kap_c[i]] + law.F0)
                    Lam[:] = Lam_v
                    Lam[:, :16] -= PV[:, N_DOF:] @ Wt[8:]
                    Ag[:, :16] = A
                    Ag[:, 16:] = self.Hc
                    status = creep_solve(g_hat, Ag, L_hat, Lam, f, sg, prm, CH, tol, max_iter, phi, rel, fst)
                    if status == FAILED:
                        fst[2] = t
                        self._fail(_fast.NO_CONVERGENCE, fst)
                    n_fb += status == FALLBACK
                f = phi.copy()
                t3 = time.perf_counter()
                load = np.zeros_like(rhs)
                np.add.at(load, Dci, -cc * f[:16, None])
                un = solve(rhs + load)
                if law is None:
                    qn = qh + Kvi @ (Tc.T @ (f - f0v))
                else:
                    qn = qh - Bq0 + self.Bq @ f
                uan = a0 * (un - u) - a2 * ut - a3 * ua
                ut = ut + dt * ((1 - gam) * ua + gam * uan)
                u, ua = un, uan
                qan = a0 * (qn - q) - a2 * qd - a3 * qa
                qd = qd + dt * ((1 - gam) * qa + gam * qan)
                q, qa = qn, qan
                r_now = r_hat - Wt @ f[:16]
                # lateral anchor follows a lifted wheel (it lands without a lateral jerk), and is
                # re-anchored where the fallback released the lateral spring (spring law only)
                now_lift = (f[:8] <= 0) | rel
                if law is None and np.any(now_lift):
                    cw = Tc[8:] @ q
                    off = np.where(now_lift, cw - r_now[8:] - rin[8:] + off, off)
                t4 = time.perf_counter()
                tim["predictor"] += t2 - t1
                tim["contact"] += t3 - t2
                tim["correct"] += t4 - t3
                if not (np.isfinite(f).all() and np.isfinite(q).all()):
                    fst[2] = t
                    self._fail(_fast.NON_FINITE, fst)
                if self.moving and xc - origin > self.centre_m + a_sp:
                    t5 = time.perf_counter()
                    u, ut, ua = (self._shift(z) for z in (u, ut, ua))
                    origin += a_sp
                    n_shift += 1
                    tim["window"] += time.perf_counter() - t5
                over = _overturn_side(f[:8]) >= 0
                if k % every == 0 or over:
                    j = k // every + (k % every != 0)
                    _record(rec, j, t, xc, q, f[:16], r_now, u[mid_pos] if mid_pos >= 0 else None)
                    if law is not None:
                        self._crec[0][j] = Tc[8:] @ q - r_now[8:] - rin[8:]
                        self._crec[1][j] = f[16:]
                    n_written = j + 1
                if over:               # all four wheels of one side unloaded — stop here
                    k_over = k
                    break
        return time.perf_counter() - t_start, n_shift, n_fb, n_written, k_over

    def _loop_compiled(self, ex, n_steps, every, chunk, x0, v, origin, u, ut, ua, q, qd, qa, f, rec, tim):
        """The time loop in the kernel :func:`hsr_gym.fe._fast.fe_steps` (compiled with numba, else the
        same source as Python); fills ``rec``.  Returns as :meth:`_loop_numpy`."""
        fd = self._fast_data()
        s = self.s
        par = _fast.StepParams(fd.coef, float(self.CH), float(self.kY), float(self.delta0), float(s.contact_tol_N),
                               int(s.contact_max_iter), float(x0), float(v), int(every))
        ist = np.zeros(4, np.int64)          # window shifts, fallback steps, records written, overturn step
        ist[2] = 1
        state = _fast.LoopState(*(np.ascontiguousarray(z[fd.idx]) for z in (u, ut, ua)),
                                *(np.array(z, float) for z in (q, qd, qa, f)), np.zeros(8), np.array([origin], float),
                                ist, np.zeros(3), np.zeros(8, np.int64), contact_work())
        kern = 0.0
        cyc_total = 0

        def step(k, m, rin, Fv):
            return _fast.fe_steps(k, m, rin, Fv, fd.track, fd.vehicle, par, state, rec)

        step(0, 0, np.zeros((1, 16)), np.zeros((1, N_DOF)))   # compiles (or loads the cache) outside the timing
        t_start = time.perf_counter()
        k = 0
        while k < n_steps:
            te = time.perf_counter()
            m = min(chunk, n_steps - k)
            Fv, rin = self._chunk_inputs(ex, k, m, x0, v)
            tk = time.perf_counter()
            tim["excitation"] += tk - te
            cs = _fast.cycles_now()
            status = step(k, m, rin, Fv)
            cyc_total += _fast.cycles_now() - cs
            kern += time.perf_counter() - tk
            if status == _fast.OVERTURNED:
                break
            if status != _fast.OK:
                self._fail(status, state.fst)
            k += m
        wall = time.perf_counter() - t_start
        sec_per_cycle = kern / cyc_total if cyc_total > 0 else 0.0
        self._last_cycles = (state.cyc, sec_per_cycle)
        for name, cnt in zip(("predictor", "contact", "correct", "window"), state.cyc):
            tim[name] = float(cnt) * sec_per_cycle
        k_over = int(ist[3]) if ist[3] > 0 else None
        return wall, int(ist[0]), int(ist[1]), int(ist[2]), k_over

    def _shift(self, z: np.ndarray) -> np.ndarray:
        """Shift a state vector (ordered free numbering) back by one section: DOF j takes the value
        of DOF j + ``section_dofs`` (one bay ahead); the new front bay starts at rest; fixed DOFs stay 0."""
        if not hasattr(self, "_shift_src"):
            pos, n = self.pos, self.model.n_dof
            src_glob = np.arange(n) + self.model.section_dofs
            src = np.where(src_glob < n, pos[np.minimum(src_glob, n - 1)], -1)
            dst = pos
            ok = (dst >= 0) & (src >= 0)
            self._shift_dst, self._shift_src = dst[ok], src[ok]
        out = np.zeros_like(z)
        out[self._shift_dst] = z[self._shift_src]
        return out

