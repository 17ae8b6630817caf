"""Full-fidelity FE track (dissertation §5.2, eqs 5.3–5.13): layout and assembly of the model.

Layout.  The track is cut into *sections*, one per sleeper, spaced ``a`` =
sleeper spacing (0.6 m).  Each sleeper bay of each rail is ``n_e`` =
``rail_elements_per_bay`` rail elements of length ``a/n_e`` (default 2: one cubic element
per bay leaves out the element's own bending under the wheel, up to P l³/(192 EI), and
makes the rail 1.3 % too stiff at mid-span; docs/fe_solver.md, Mesh).  Section i (at
``x_i = i a`` in model coordinates) holds ``17 + 12 (n_e − 1)`` DOFs
(:func:`section_dofs`), in this order::

    0–5    left rail node  (side 0, y = +b_r) at the sleeper:  u, v, w, α, β, γ   (eq 5.3)
    6–11   right rail node (side 1, y = −b_r) at the sleeper:  u, v, w, α, β, γ
    12–14  sleeper (rigid, 250 kg):              y, roll φ, z
    15–16  ballast pyramid masses (eq 5.10) under the left and right rail seat: z
    17 + 12 (r − 1) + 6 side + (0–5)   rail node r = 1 .. n_e − 1 of the bay after the sleeper,
                                        at x_i + r a/n_e (no support)

``b_r`` = half the rail-centre distance (``rail.contact_base_m``/2 = 0.75 m).
The rails are 3-D Euler–Bernoulli elements (:mod:`hsr_gym.fe.beam`) between
neighbouring rail nodes (rail node j at ``j a/n_e``).  Discrete spring–dashpots (each a relative
displacement ``Δ = Σ c_j u_j``, adding ``k cᵀc`` to K and ``c cᵀc`` to C):

* pad, vertical: rail w − (sleeper z + y_seat φ)         k_pad, c_pad (Table 5.1)
* pad, lateral:  rail v − sleeper y                       pad.k/c_lateral
* pad, rotational (rail torsion): rail α − sleeper φ      k_pad b_f²/12 (foot width b_f)
* ballast: sleeper seat z − ballast mass z               K_bal (eq 5.11), C_bal
* subgrade: ballast mass z − ground (or girder)           K_f (Zhai 2004), C_sub
* ballast shear K_int, C_int between neighbouring ballast masses along each
  rail and across (left–right under one sleeper), Zhai et al. 2004
* ballast lateral: sleeper y − ground (or girder)         2 × ballast.k/c_lateral

The rails get Rayleigh damping eq 5.9, C = c1 M + c2 K element by element,
with c1, c2 chosen for a damping ratio ζ at two frequencies
(:func:`~hsr_gym.fe.assembly.rayleigh_coefficients`); the text's c2 = 4e7 s is impossible (docs/model.md §Decisions D6).

Boundary conditions: every rail DOF of the first and last section is fixed
(clamped rail ends); the last section has no bay after it, so its in-bay rail node DOFs
are unused and fixed too.  The model is a window; docs/fe_solver.md shows that the
wheel loads do not depend on its length beyond 60 m.

Track self-weight is left out (a constant static deflection that does not
interact with anything linear); the wheel loads are applied in full.
"""
from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import scipy.sparse as sp

from ..params._validate import check_choice, check_int, check_keys, check_real, load_yaml
from ..params.paths import bundled
from ..params.track import TrackParams
from ..params.vehicle import LATERAL_LAWS
from .assembly import Assembler, rayleigh_coefficients
from .beam import NODE_DOFS, element_mass, element_stiffness, lateral_row, vertical_row
from .bridge import GirderLayout

SECTION_DOFS = 17            #: DOFs of a section with one rail element per bay (:func:`section_dofs`)
RAIL = (0, 6)                 #: offset of the left / right rail node in a section
SL_Y, SL_ROLL, SL_Z = 12, 13, 14
BAL = (15, 16)
INBAY = 17                   #: first in-bay rail node DOF of a section (``rail_elements_per_bay`` ≥ 2)


def section_dofs(elements_per_bay: int) -> int:
    """DOFs of one section: sleeper rail nodes, sleeper, ballast (17) and the 12 DOFs of each of the
    ``elements_per_bay − 1`` in-bay node pairs."""
    return SECTION_DOFS + 12 * (elements_per_bay - 1)


@dataclass(frozen=True)
class FESettings:
    """Solver settings (``configs/fe/*.yaml``); see that file for the meaning and sources."""

    name: str = "default"
    dt_s: float = 1e-4
    newmark_beta: float = 0.25
    newmark_gamma: float = 0.5
    window_bays: int = 200
    rail_damping_ratio: float = 0.01
    rail_damping_f1_hz: float = 10.0
    rail_damping_f2_hz: float = 1000.0
    rail_poisson: float = 0.3
    rail_foot_width_m: float = 0.15
    sleeper_length_m: float = 2.6
    contact_tol_N: float = 1e-6
    contact_max_iter: int = 50
    rail_elements_per_bay: int = 2
    #: lateral wheel–rail law of the FE solver: None (the vehicle set's ``contact.lateral``), "spring" or
    #: "creep" (docs/fe_solver.md, Creep contact); :class:`~hsr_gym.fe.coupled.CoupledFE`'s ``contact`` overrides it
    contact: str | None = None

    def __post_init__(self):
        check_real("dt_s", self.dt_s, 1e-6, 1e-2)
        check_real("newmark_beta", self.newmark_beta, 0.0, 0.5, lo_open=True)
        check_real("newmark_gamma", self.newmark_gamma, 0.5, 1.0)
        check_int("window_bays", self.window_bays, 20, 5000)
        check_real("rail_damping_ratio", self.rail_damping_ratio, 0.0, 0.5)
        check_real("rail_damping_f1_hz", self.rail_damping_f1_hz, 0.0, 1e5, lo_open=True)
        check_real("rail_damping_f2_hz", self.rail_damping_f2_hz, self.rail_damping_f1_hz, 1e6, lo_open=True)
        check_real("rail_poisson", self.rail_poisson, 0.0, 0.5, hi_open=True)
        check_real("rail_foot_width_m", self.rail_foot_width_m, 0.0, 0.5)
        check_real("sleeper_length_m", self.sleeper_length_m, 0.5, 5.0)
        check_real("contact_tol_N", self.contact_tol_N, 0.0, 1e3, lo_open=True)
        check_int("contact_max_iter", self.contact_max_iter, 1, 1000)
        check_int("rail_elements_per_bay", self.rail_elements_per_bay, 1, 16)
        if self.contact is not None:
            check_choice("contact", self.contact, LATERAL_LAWS)


def load_fe_settings(name_or_path: str | Path = "default") -> FESettings:
    """Read :class:`FESettings` from ``configs/fe/<name>.yaml`` (or a path)."""
    p = bundled("fe", str(name_or_path))
    d = load_yaml(p)
    names = [f for f in FESettings.__dataclass_fields__]
    check_keys("", d, [], names, source=str(p))
    return FESettings(**d)


@dataclass
class TrackModel:
    """Assembled FE track (and bridge): sparse M, C, K over all DOFs, which are fixed, and indices.

    Coordinates are model coordinates: section i at ``node_x[i] = i·a`` [m]; rail node j at
    ``j·element_m`` (``element_m = a / elements_per_bay``).
    """

    track: TrackParams
    settings: FESettings
    M: sp.csr_matrix
    C: sp.csr_matrix
    K: sp.csr_matrix
    fixed: np.ndarray              #: bool (n,), DOFs held at zero
    node_x: np.ndarray             #: (n_sections,) [m]
    spacing_m: float
    rail_y_m: float                #: b_r
    n_sections: int
    girder: GirderLayout | None = None   #: the girder's layout when a bridge is present
    info: dict = field(default_factory=dict)
    elements_per_bay: int = 1            #: rail elements per sleeper bay

    @property
    def n_dof(self) -> int:
        return self.M.shape[0]

    @property
    def section_dofs(self) -> int:
        """DOFs per section (the moving window shifts the state by this many)."""
        return section_dofs(self.elements_per_bay)

    @property
    def element_m(self) -> float:
        """Rail element length [m]."""
        return self.spacing_m / self.elements_per_bay

    @property
    def n_rail_nodes(self) -> int:
        """Rail nodes per rail: ``(n_sections − 1) elements_per_bay + 1``."""
        return (self.n_sections - 1) * self.elements_per_bay + 1

    def rail_dof(self, side: int, node, name: str):
        """Global index of rail DOF ``name`` (u, v, w, alpha, beta, gamma) of ``side`` at rail node ``node``
        (node j at ``j·element_m``; j = i·elements_per_bay is the node at sleeper i)."""
        return rail_node_dof(self.elements_per_bay, side, node, NODE_DOFS.index(name))

    def free_matrices(self):
        """(M, C, K, free_index) restricted to the free DOFs."""
        free = np.flatnonzero(~self.fixed)
        return (self.M[free][:, free].tocsr(), self.C[free][:, free].tocsr(),
                self.K[free][:, free].tocsr(), free)

    def rail_shape(self, side: int, x_m: float, direction: str):
        """(dof indices (4,), coefficients (4,)) interpolating the rail at model position ``x_m``
        with the Hermite functions (eq 5.4): vertical w or lateral v of rail ``side``."""
        a = self.element_m
        e_idx = int(np.clip(np.floor(x_m / a), 0, self.n_rail_nodes - 2))
        e = x_m - e_idx * a
        if direction == "vertical":
            idx = [self.rail_dof(side, e_idx, "w"), self.rail_dof(side, e_idx, "beta"),
                   self.rail_dof(side, e_idx + 1, "w"), self.rail_dof(side, e_idx + 1, "beta")]
            return np.array(idx), vertical_row(e, a)
        idx = [self.rail_dof(side, e_idx, "v"), self.rail_dof(side, e_idx, "gamma"),
               self.rail_dof(side, e_idx + 1, "v"), self.rail_dof(side, e_idx + 1, "gamma")]
        return np.array(idx), lateral_row(e, a)


def rail_node_dof(elements_per_bay: int, side: int, node, local: int):
    """Global DOF index of local DOF ``local`` (0–5: u, v, w, α, β, γ) of rail node ``node`` of ``side``."""
    sec, r = np.divmod(np.asarray(node), elements_per_bay)
    off = np.where(r == 0, RAIL[side], INBAY + 12 * (r - 1) + 6 * side)
    return section_dofs(elements_per_bay) * sec + off + local


def chord_rotation(dphi: float) -> np.ndarray:
    """12×12 map from the two nodes' tangent-frame DOFs to the chord frame of an element whose chord
    turns by ``dphi`` [rad] between its nodes (a polygon of a curve, z the rotation axis): the chord is
    at +dphi/2 from node 1's tangent and −dphi/2 from node 2's; translations (u, v, w) and rotations
    (α, β, γ) of each node turn alike, u' = u cos ψ + v sin ψ, v' = −u sin ψ + v cos ψ."""
    T = np.zeros((12, 12))
    for n, psi in enumerate((0.5 * dphi, -0.5 * dphi)):
        c, s_ = np.cos(psi), np.sin(psi)
        R = np.array([[c, s_, 0.0], [-s_, c, 0.0], [0.0, 0.0, 1.0]])
        T[6 * n:6 * n + 3, 6 * n:6 * n + 3] = R
        T[6 * n + 3:6 * n + 6, 6 * n + 3:6 * n + 6] = R
    return T


def rail_seat_static_stiffness(tp: TrackParams) -> float:
    """Static vertical stiffness of one rail seat: pad, ballast (eq 5.11), subgrade in series [N/m]."""
    sl, bal = tp.sleeper, tp.ballast
    ks = [tp.pad.k_vertical_N_m, bal.pyramid_stiffness_N_m(sl), tp.subgrade.stiffness_N_m(sl, bal)]
    return 1.0 / sum(1.0 / k for k in ks)


def build_track_model(tp: TrackParams, n_bays: int | None = None, settings: FESettings | None = None,
                      *, bridge=None, bridge_start_m: float | None = None,
                      n_girder_elements: int | None = None, curve_radius_m: float | None = None) -> TrackModel:
    """Assemble the FE track of ``n_bays`` sleeper bays (``n_bays + 1`` sections).

    ``curve_radius_m`` (a check of the straight-element track, docs/fe_solver.md, Curved track):
    the rails follow a circular curve of that radius as a polygon of straight elements (chords),
    every rail node's DOFs in its own tangent frame (sleepers radial); each element's matrices are
    rotated about z by ±l/(2R) from its chord to its two nodes (:func:`chord_rotation`), which
    couples lateral bending with the axial DOFs and vertical bending with torsion.  Both rails
    keep the centre-line element length.  A constant-radius polygon is periodic in the node
    frames, so the moving window still applies.  Default: None, the straight (unrolled) track.

    With ``bridge`` (:class:`hsr_gym.params.bridge.BridgeParams`) a girder of
    ``bridge.girder.span_m`` starting at model position ``bridge_start_m`` [m] carries
    the ballast: the subgrade springs and the lateral ballast springs of the sections
    over the span attach to the girder (eqs 5.17–5.23, interpolated with the girder's
    Hermite functions) instead of the ground (:mod:`hsr_gym.fe.bridge`).
    """
    s = settings or FESettings()
    n_bays = s.window_bays if n_bays is None else check_int("n_bays", n_bays, 4, 100000)
    ns = n_bays + 1
    a = tp.sleeper.spacing_m
    br = 0.5 * tp.rail.contact_base_m
    ys = (+br, -br)
    ne = s.rail_elements_per_bay
    sd = section_dofs(ne)
    n = sd * ns
    n_nodes = (ns - 1) * ne + 1
    girder = None
    if bridge is not None:
        L = bridge.girder.span_m
        x0 = check_real("bridge_start_m", bridge_start_m if bridge_start_m is not None else np.nan,
                        a, (ns - 1) * a - L - a)
        girder = GirderLayout.make(bridge, x0, n, n_girder_elements)
        n += girder.n_dof
    A = Assembler()
    r = tp.rail
    G = r.youngs_modulus_Pa / (2 * (1 + s.rail_poisson))
    el = a / ne
    Ke = element_stiffness(r.youngs_modulus_Pa, G, r.area_m2, r.I_vertical_m4, r.I_lateral_m4, r.J_torsion_m4, el)
    Me = element_mass(r.mass_kg_m, (r.I_vertical_m4 + r.I_lateral_m4) / r.area_m2, el)
    if curve_radius_m is not None:
        T = chord_rotation(el / check_real("curve_radius_m", curve_radius_m, 10.0, lo_open=True))
        Ke, Me = T.T @ Ke @ T, T.T @ Me @ T
    c1, c2 = rayleigh_coefficients(s.rail_damping_ratio, s.rail_damping_f1_hz, s.rail_damping_f2_hz)
    Ce = c1 * Me + c2 * Ke
    six = np.arange(6)
    for j in range(n_nodes - 1):
        for side in (0, 1):
            idx = np.r_[rail_node_dof(ne, side, j, six), rail_node_dof(ne, side, j + 1, six)]
            A.element(idx, Me, Ce, Ke)
    sl, bal, sub, pad = tp.sleeper, tp.ballast, tp.subgrade, tp.pad
    m_bal = bal.pyramid_mass_kg(sl)
    k_bal = bal.pyramid_stiffness_N_m(sl)
    k_f = sub.stiffness_N_m(sl, bal)
    k_rot = pad.k_vertical_N_m * s.rail_foot_width_m ** 2 / 12
    c_rot = pad.c_vertical_Ns_m * s.rail_foot_width_m ** 2 / 12
    J_sl = sl.mass_kg * s.sleeper_length_m ** 2 / 12
    for i in range(ns):
        o = sd * i
        x = i * a
        A.mass(o + SL_Y, sl.mass_kg)
        A.mass(o + SL_Z, sl.mass_kg)
        A.mass(o + SL_ROLL, J_sl)
        on_girder = girder is not None and girder.covers(x)
        for side in (0, 1):
            rn = o + RAIL[side]
            y = ys[side]
            A.spring([rn + 2, o + SL_Z, o + SL_ROLL], [1, -1, -y], pad.k_vertical_N_m, pad.c_vertical_Ns_m)
            A.spring([rn + 1, o + SL_Y], [1, -1], pad.k_lateral_N_m, pad.c_lateral_Ns_m)
            A.spring([rn + 3, o + SL_ROLL], [1, -1], k_rot, c_rot)
            b = o + BAL[side]
            A.mass(b, m_bal)
            A.spring([o + SL_Z, o + SL_ROLL, b], [1, y, -1], k_bal, bal.damping_Ns_m)
            if on_girder:
                gi, gc = girder.vertical_shape(x, y)
                A.spring(np.r_[b, gi], np.r_[1.0, -gc], k_f, sub.damping_Ns_m)
            else:
                A.spring([b], [1.0], k_f, sub.damping_Ns_m)
            if i + 1 < ns:
                A.spring([b, b + sd], [1, -1], bal.shear_stiffness_N_m, bal.shear_damping_Ns_m)
        A.spring([o + BAL[0], o + BAL[1]], [1, -1], bal.shear_stiffness_N_m, bal.shear_damping_Ns_m)
        if on_girder:
            gi, gc = girder.lateral_shape(x)
            A.spring(np.r_[o + SL_Y, gi], np.r_[1.0, -gc], 2 * bal.k_lateral_N_m, 2 * bal.c_lateral_Ns_m)
        else:
            A.spring([o + SL_Y], [1.0], 2 * bal.k_lateral_N_m, 2 * bal.c_lateral_Ns_m)
    fixed = np.zeros(n, bool)
    for j in (0, n_nodes - 1):
        for side in (0, 1):
            fixed[rail_node_dof(ne, side, j, six)] = True
    fixed[sd * (ns - 1) + INBAY:sd * ns] = True          # the last section has no bay after it
    if girder is not None:
        girder.assemble(A, fixed)
    M, C, K = A.build(n)
    info = {"m_ballast_kg": m_bal, "k_ballast_N_m": k_bal, "k_subgrade_N_m": k_f, "k_pad_rot_Nm_rad": k_rot,
            "J_sleeper_kg_m2": J_sl, "rayleigh_c1_1_s": c1, "rayleigh_c2_s": c2, "rail_element_m": el}
    info["curve_radius_m"] = curve_radius_m
    return TrackModel(tp, s, M, C, K, fixed, np.arange(ns) * a, a, br, ns, girder, info, ne)
