"""The envelope agent: the safe speed of the envelope solver's tables for the measured wind,
with a look-ahead to the curves and line speeds ahead (docs/baselines.md, docs/envelope.md).

Tables.  ``configs/agents/envelope/env_agent.yaml`` (JSON text, which YAML reads; a folder of its
own so the rule-table listing of ``configs/agents/*.yaml`` does not see it) holds the envelope (largest safe train speed
against the mean wind) that :mod:`hsr_gym.envelope` computed for the environment's own vehicle
and criterion with the solver config ``configs/envelopes/env_agent.yaml`` (turbulent wind over
irregular track, 10 seeds, the maximum over the seeds), on a grid of track class × axle load ×
curve (curvature, cant) × mean wind, with the solver's model fingerprint and config.  One
command makes it (the solver's cache makes a rerun instant)::

    python -m hsr_gym.agents.envelope_agent build --config env_agent \\
        --out configs/agents/envelope/env_agent.yaml [--workers 2]

Conservative interpolation (:meth:`EnvelopeTable.safe_speed_ms`).  On every axis the query's
neighbouring nodes are the node itself when the query sits on one, else the two nodes that
bracket it; the safe speed is the **minimum** over every combination of neighbours, so it is
the node's value at a node and never above any neighbouring node's value.  The curve axis is a
set of curvature columns (straight track is κ = 0), each with its own cants: the neighbours are
the bracketing columns and, in each, the cants bracketing the query's.  Outside the grid:
a wind above the largest node or a curvature above the sharpest column gives 0 (stop: no
table value); a track class, an axle load or a cant outside a column's range is clamped to
the nearest node (the environment's draws lie inside the grid, see docs/baselines.md).

Policy (:class:`EnvelopeAgent`).  Per sub-environment, from the observation
(docs/environment.md):

* the wind estimate U = ``wind_factor`` × max(m60, g3 / ``gust_factor``)
  + ``trend_gain`` × max(0, m10 − (1 + ``trend_deadband``) m60) + ``wind_margin_ms`` (m10, m60 the
  anemometer's 10 s and 60 s means, g3 its 3 s gust), taken as the mean wind of the table.  The
  anemometer's turbulence is not the car's (docs/environment.md), so the 10 s mean enters only as
  a rising wind beyond what turbulence explains (defaults 1.1, 1.2, 3, 0.17, 0 m/s);
* with ``direction="measured"`` (the default) the table is read, per candidate train speed, at the
  perpendicular wind that unloads the car as U blowing from the measured direction does
  (:class:`DirectionEquivalence`), over the direction ± ``direction_margin_deg`` (20°) widened at
  each preview point by the heading change to it; ``direction="worst"`` reads it at U;
* the allowed speed at the train (d = 0) and at every preview distance d_i (500, 1000, 2000 m):
  A_i = min(line speed at d_i, table(κ_i, cant_i, U or U_eq, track class, axle load)), where a table
  value of 0 (no safe speed: unsafe even at a standstill, or beyond the grid) is replaced by
  ``crawl_kmh`` (default 40 km/h): measured on the worst column (R 1800 m / 170 mm) at
  100-110 km/h wind, the risk at 0, 20 and 40 km/h is the same to 0.01, so a stop is no safer
  than a crawl, and a crawl leaves the place (docs/baselines.md, "How the margins were chosen");
* the commanded speed v = min_i sqrt(A_i² + 2 a D_i) — the speed from which braking at
  a reaches A_i within D_i, where D_i is the previous preview distance d_(i-1) (0 for the
  train's position and the first preview: the restriction seen at d_i may begin anywhere
  beyond d_(i-1); :meth:`EnvelopeAgent.effective_distances_m`) — with a = ``brake_ms2`` (default the environment's ATP braking rate, ``atp_brake_fraction`` ×
  ``service_brake_ms2`` of configs/envs/default.yaml, 0.49 m/s²) reaches A_i at d_i — as the
  action 2 v / V − 1 (V the line speed here).

The agent is stateless: ``predict`` returns ``state`` as given.
"""
from __future__ import annotations

import argparse
import json
import math
import sys
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Mapping, Sequence

import numpy as np
import yaml

from hsr_gym.envs.core import AXLE_SCALE, CANT_SCALE, KAPPA_SCALE, V_SCALE, WIND_SCALE, observation_table
from hsr_gym.errors import ConfigError
from hsr_gym.params._validate import check_real, load_yaml
from hsr_gym.params.paths import bundled, search_path

from .baselines import _as_batch, _shape_action, speed_to_action

KMH = 1.0 / 3.6
TABLE_FORMAT = "hsr_gym envelope-agent table 1"
DEFAULT_TABLE = "env_agent"
DEFAULT_CONFIG = "env_agent"
BUILD_COMMAND = ("python -m hsr_gym.agents.envelope_agent build --config env_agent "
                 "--out configs/agents/envelope/env_agent.yaml")
TABLE_HEADER = ("# The envelope agent's safe-speed table (agents/envelope_agent.py; docs/baselines.md).  Generated,\n"
                f"# do not edit: {BUILD_COMMAND}\n# JSON text (YAML reads it).\n")
#: queries within this of a node sit on it (the observation is float32)
NODE_TOL = {"kappa": 1.0e-7, "cant_mm": 0.05, "wind_ms": 1.0e-4, "track_class": 1.0e-3, "axle_t": 1.0e-3}

# defaults (docs/baselines.md, "The envelope agent": how they were chosen)
DEFAULT_WIND_FACTOR = 1.1
DEFAULT_WIND_MARGIN_MS = 0.0
DEFAULT_GUST_FACTOR = 1.2
DEFAULT_TREND_GAIN = 3.0
#: 2 σ of (m10 − m60) / m60 measured in steady turbulence (docs/baselines.md)
DEFAULT_TREND_DEADBAND = 0.17
DEFAULT_CRAWL_KMH = 40.0
DEFAULT_DIRECTION = "measured"
DEFAULT_DIRECTION_MARGIN_DEG = 20.0
DIRECTIONS = ("measured", "worst")
#: candidate train speeds of the direction equivalence [km/h] (its speed bins)
CANDIDATE_SPEEDS_KMH = np.arange(0.0, 320.0 + 1e-9, 10.0)
#: direction samples across each direction range
N_DIRECTION_SAMPLES = 9


def _env_dynamics_defaults() -> dict:
    """The environment's default dynamics block and preview distances (configs/envs/default.yaml)."""
    d = load_yaml(bundled("envs", "default"))
    return {"brake_ms2": float(d["dynamics"]["service_brake_ms2"]) * float(d["dynamics"]["atp_brake_fraction"]),
            "preview_m": tuple(float(x) for x in d["observation"]["preview_m"])}


# =========================================================================== table


def _brackets(nodes: np.ndarray, q: np.ndarray, tol: float) -> tuple[np.ndarray, np.ndarray]:
    """(lo, hi) node indices per query: the node itself (lo == hi) on a node or beyond an end
    (clamped), else the two bracketing nodes."""
    n = len(nodes)
    j = np.searchsorted(nodes, q, side="right") - 1          # nodes[j] <= q < nodes[j+1]
    j = np.clip(j, 0, n - 1)
    lo = j.copy()
    hi = np.minimum(j + 1, n - 1)
    below = q <= nodes[0] + tol
    lo[below] = 0
    hi[below] = 0
    on_lo = np.abs(q - nodes[lo]) <= tol
    hi = np.where(on_lo, lo, hi)
    on_hi = np.abs(q - nodes[hi]) <= tol
    lo = np.where(on_hi, hi, lo)
    above = q >= nodes[-1] - tol
    lo[above] = n - 1
    hi[above] = n - 1
    return lo, hi


@dataclass
class EnvelopeTable:
    """Safe speeds [m/s] on the grid track class × axle load × curve × mean wind (module docstring)."""

    track_classes: np.ndarray            #: FRA classes, increasing
    axle_loads_t: np.ndarray             #: increasing [t]
    curve_kappa: np.ndarray              #: per curve, 1/R (0: straight) [1/m]
    curve_cant_mm: np.ndarray            #: per curve [mm]
    winds_ms: np.ndarray                 #: mean wind nodes, increasing [m/s]
    speeds_ms: np.ndarray                #: (n_class, n_axle, n_curve, n_wind) [m/s]
    meta: dict = field(default_factory=dict)
    path: str | None = None

    def __post_init__(self):
        kap = np.unique(self.curve_kappa)
        self.columns = []                 # (kappa, cants increasing, curve indices)
        for k in kap:
            idx = np.flatnonzero(self.curve_kappa == k)
            idx = idx[np.argsort(self.curve_cant_mm[idx])]
            self.columns.append((float(k), self.curve_cant_mm[idx].astype(float), idx))
        self.column_kappa = np.array([c[0] for c in self.columns])

    # ---------------------------------------------------------------- lookup
    def _curve_neighbours(self, kappa: np.ndarray, cant: np.ndarray) -> tuple[list[np.ndarray], np.ndarray]:
        """Curve indices of the neighbouring nodes (a list of up to 4 index arrays) and a mask of
        queries sharper than the sharpest column."""
        jlo, jhi = _brackets(self.column_kappa, kappa, NODE_TOL["kappa"])
        out = []
        for jj in (jlo, jhi):
            for side in (0, 1):
                ci = np.empty(kappa.shape, dtype=np.int64)
                for j, (_, cants, idx) in enumerate(self.columns):
                    m = jj == j
                    if not m.any():
                        continue
                    klo, khi = _brackets(cants, cant[m], NODE_TOL["cant_mm"])
                    ci[m] = idx[klo if side == 0 else khi]
                out.append(ci)
        sharper = kappa > self.column_kappa[-1] + NODE_TOL["kappa"]
        return out, sharper

    def safe_speed_ms(self, kappa, cant_mm, wind_ms, track_class, axle_t) -> np.ndarray:
        """The conservative table speed [m/s] at each query (arrays broadcast together): the
        minimum over the neighbouring nodes on every axis (module docstring).  The minimum over
        the curve, class and axle-load neighbours is taken once per node of the wind axis on the
        broadcast shape of those four inputs, then per query over its wind neighbours (the same
        minimum: it is taken over the same set of nodes), so many winds at one place cost little."""
        kappa, cant, tc, ax = (np.asarray(a, dtype=np.float64) for a in
                               np.broadcast_arrays(np.abs(kappa), cant_mm, track_class, axle_t))
        wind = np.asarray(wind_ms, dtype=np.float64)
        bshape = kappa.shape
        shape = np.broadcast_shapes(bshape, wind.shape)
        kappa, cant, tc, ax = (a.reshape(-1) for a in (kappa, cant, tc, ax))
        curves, sharper = self._curve_neighbours(kappa, np.maximum(cant, 0.0))
        clo, chi = _brackets(self.track_classes.astype(float), tc, NODE_TOL["track_class"])
        alo, ahi = _brackets(self.axle_loads_t, ax, NODE_TOL["axle_t"])
        S = self.speeds_ms
        nw = self.winds_ms.size
        sub = np.full((kappa.size, nw), np.inf)
        for c in (clo, chi):
            for a in (alo, ahi):
                for cu in curves:
                    sub = np.minimum(sub, S[c, a, cu, :])
        sub[sharper] = 0.0
        sub = np.broadcast_to(sub.reshape(bshape + (nw,)), shape + (nw,)).reshape(-1, nw)
        w = np.broadcast_to(wind, shape).reshape(-1)
        wlo, whi = _brackets(self.winds_ms, w, NODE_TOL["wind_ms"])
        rows = np.arange(w.size)
        v = np.minimum(sub[rows, wlo], sub[rows, whi])
        v[w > self.winds_ms[-1] + NODE_TOL["wind_ms"]] = 0.0
        return v.reshape(shape)

    # ---------------------------------------------------------------- io
    @classmethod
    def from_dict(cls, d: Any, source: str | None = None) -> "EnvelopeTable":
        if not isinstance(d, Mapping) or d.get("format") != TABLE_FORMAT:
            raise ConfigError("format", d.get("format") if isinstance(d, Mapping) else type(d).__name__,
                              f"{TABLE_FORMAT!r} (a table written by `{BUILD_COMMAND}`)", source)
        for k in ("grid", "speeds_kmh", "model_fingerprint", "config", "config_name"):
            if k not in d:
                raise ConfigError(k, "<missing>", "present (a table written by the build command)", source)
        g = d["grid"]
        try:
            tcs = np.array(g["track_class"], dtype=float)
            axl = np.array(g["axle_load_t"], dtype=float)
            kap = np.array([0.0 if c["radius_m"] is None else 1.0 / float(c["radius_m"]) for c in g["curves"]])
            cant = np.array([float(c["cant_mm"]) for c in g["curves"]])
            winds = np.array(g["wind_kmh"], dtype=float) * KMH
            sp = np.array(d["speeds_kmh"], dtype=float) * KMH
        except (KeyError, TypeError, ValueError) as e:
            raise ConfigError("grid", str(e), "track_class, axle_load_t, curves [{radius_m|null, cant_mm}], "
                              "wind_kmh lists and speeds_kmh of their shape", source) from None
        if sp.shape != (len(tcs), len(axl), len(kap), len(winds)) or not np.all(np.isfinite(sp)) or np.any(sp < 0):
            raise ConfigError("speeds_kmh", f"array of shape {sp.shape}",
                              f"finite speeds >= 0 of shape {(len(tcs), len(axl), len(kap), len(winds))}", source)
        for name, a in (("grid.track_class", tcs), ("grid.axle_load_t", axl), ("grid.wind_kmh", winds)):
            if len(a) == 0 or np.any(np.diff(a) <= 0):
                raise ConfigError(name, a.tolist(), "a non-empty, strictly increasing list", source)
        meta = {k: d[k] for k in d if k not in ("grid", "speeds_kmh")}
        return cls(tcs, axl, kap, cant, winds, sp, meta, source)


def table_path(name_or_path: str | Path) -> Path:
    """The table file: a name on the config search path (``configs/agents/envelope/NAME.yaml``) or a path."""
    s = str(name_or_path)
    if s.endswith((".json", ".yaml", ".yml")) or "/" in s:
        return Path(s)
    for d in search_path():
        p = d / "agents" / "envelope" / f"{s}.yaml"
        if p.is_file():
            return p
    return Path(s)


def table_names() -> list[str]:
    """The envelope tables on the config search path."""
    return sorted({q.stem for d in search_path() for q in (d / "agents" / "envelope").glob("*.yaml")})


def load_table(name_or_path: str | Path = DEFAULT_TABLE) -> EnvelopeTable:
    """An envelope table by bundled name (default ``env_agent``) or path (JSON text, read as YAML)."""
    p = table_path(name_or_path)
    if not p.is_file():
        raise ConfigError("agent.table", str(name_or_path), "a bundled envelope table (" +
                          ", ".join(table_names()) + ") or an existing JSON file written by the build command")
    try:
        d = yaml.load(p.read_text(), Loader=getattr(yaml, "CSafeLoader", yaml.SafeLoader))
    except (yaml.YAMLError, UnicodeDecodeError) as e:
        raise ConfigError("agent.table", str(p), f"an envelope table file ({type(e).__name__})") from None
    return EnvelopeTable.from_dict(d, str(p))


# =========================================================================== wind direction


class DirectionEquivalence:
    """The perpendicular wind that unloads the car as the measured wind does (docs/baselines.md,
    "Wind direction").

    The tables hold the envelope for a wind blowing at 90° to the track (the worse of the two
    sides).  A wind of mean U blowing towards θ (from the direction of travel, clockwise, the
    observation's convention) at train speed v loads the car with the steady aerodynamic loads
    F_y, F_z, M_x of the vehicle's coefficient table (:func:`hsr_gym.physics.wind.aero_loads_track`,
    no turbulence), whose rigid-body unloading of the lighter side is

        W(v, U, θ) = ½ (|M_x − h_c F_y| / b0 + F_z)

    (:func:`hsr_gym.physics.quasi_static.rigid_unloading`'s wind terms; h_c the car body's CG
    height, b0 the half contact base).  The equivalent perpendicular wind U_eq solves
    W(v, U_eq, 90°) = W(v, U, θ) (bisection; W rises with U at 90°), so the table is read at U_eq.
    ``ratio`` holds ρ = U_eq / U on a grid of v (0–90 m/s), U (1–45 m/s) and θ (0–180°; W is
    symmetric in ±θ).  At a standstill W ∝ U² C(θ) and ρ = sqrt(W(0, U, θ) / W(0, U, 90°)) exactly.
    Lookups take the largest ρ of the grid cell that holds the query (conservative)."""

    V_GRID = np.arange(0.0, 92.0, 2.0)
    U_GRID = np.arange(1.0, 46.0, 1.0)
    TH_GRID_DEG = np.arange(0.0, 180.0 + 1e-9, 2.5)

    def __init__(self, vehicle: str = "hsr_reference", wind_params: str = "default"):
        from hsr_gym.params.vehicle import load_vehicle
        from hsr_gym.params.wind import load_wind
        from hsr_gym.physics.wind import aero_loads_track
        veh = load_vehicle(vehicle)
        wind = load_wind(wind_params)
        hc = veh.geometry.car_body_cg_height_m
        b0 = veh.geometry.contact_semi_base_m

        def unloading(V, U, th):
            fy, fz, mx = aero_loads_track(V, U, 0.0, 0.0, 0.0, th, veh.aerodynamics, wind, hc)
            return 0.5 * (np.abs(mx - hc * fy) / b0 + fz)

        V, U, T = np.meshgrid(self.V_GRID, self.U_GRID, np.radians(self.TH_GRID_DEG), indexing="ij")
        target = unloading(V, U, T)
        perp = 0.5 * math.pi
        if np.any(np.diff(unloading(V[..., 0], U[..., 0], perp), axis=1) <= 0.0):
            raise ConfigError("vehicle.aerodynamics", vehicle, "coefficients whose unloading at 90° rises with the "
                              "wind speed (the equivalence needs it)")
        lo, hi = np.zeros_like(U), np.full_like(U, 4.0 * self.U_GRID[-1])
        for _ in range(48):                               # bisection to < 1e-12 of 180 m/s
            mid = 0.5 * (lo + hi)
            below = unloading(V, mid, perp) < target
            lo, hi = np.where(below, mid, lo), np.where(below, hi, mid)
        self.ratio = 0.5 * (lo + hi) / U                  # (nV, nU, nθ)
        r = self.ratio
        #: the largest ρ over the 8 corners of each grid cell (nV − 1, nU − 1, nθ − 1)
        self.cell_max = np.max([r[i:r.shape[0] - 1 + i, j:r.shape[1] - 1 + j, k:r.shape[2] - 1 + k]
                                for i in (0, 1) for j in (0, 1) for k in (0, 1)], axis=0)
        self.vehicle, self.wind_params = vehicle, wind_params

    def ratio_at(self, v_ms, u_ms, theta_deg) -> np.ndarray:
        """ρ at each query (arrays broadcast): the largest over the grid cell around it (``cell_max``);
        v and U beyond the grid take its last cell, θ is folded into [0°, 180°]."""
        th = np.abs((np.asarray(theta_deg, float) + 180.0) % 360.0 - 180.0)
        ix = [np.clip(np.floor((np.asarray(x, float) - g[0]) / (g[1] - g[0])).astype(np.intp), 0, g.size - 2)
              for g, x in ((self.V_GRID, v_ms), (self.U_GRID, u_ms), (self.TH_GRID_DEG, th))]
        return self.cell_max[ix[0], ix[1], ix[2]]


_EQUIVALENCES: dict = {}


def _equivalence(vehicle: str, wind_params: str) -> DirectionEquivalence:
    """One :class:`DirectionEquivalence` per (vehicle, wind parameters) per process."""
    key = (vehicle, wind_params)
    if key not in _EQUIVALENCES:
        _EQUIVALENCES[key] = DirectionEquivalence(vehicle, wind_params)
    return _EQUIVALENCES[key]


# =========================================================================== agent


@dataclass(frozen=True)
class _Layout:
    obs_dim: int
    speed: int
    line: int
    line_ahead: tuple
    kappa: int
    kappa_ahead: tuple
    cant: int
    cant_ahead: tuple
    m10: int
    m60: int
    g3: int
    track_class: int
    axle: int
    dir_sin: int
    dir_cos: int

    @classmethod
    def for_dim(cls, obs_dim: int) -> "_Layout":
        n = (int(obs_dim) - 17) // 3
        if not 1 <= n <= 8 or 17 + 3 * n != obs_dim:
            raise ConfigError("obs", f"{obs_dim} entries", "an observation of hsr_gym/CrosswindSpeed-v0: 17 + 3 "
                              "entries per preview distance (1 to 8), e.g. 26 with the default three")
        names = [r[0] for r in observation_table(n)]
        ix = names.index
        return cls(int(obs_dim), ix("speed"), ix("line_speed"),
                   tuple(ix(f"line_speed_ahead_preview {j}") for j in range(n)), ix("curvature"),
                   tuple(ix(f"curvature_ahead_preview {j}") for j in range(n)), ix("cant"),
                   tuple(ix(f"cant_ahead_preview {j}") for j in range(n)), ix("wind_mean_10s"),
                   ix("wind_mean_60s"), ix("wind_gust_3s"), ix("track_class"), ix("axle_load"), ix("wind_dir_sin"),
                   ix("wind_dir_cos"))


class EnvelopeAgent:
    """Command the envelope table's speed for the measured wind, with a braking look-ahead.

    Parameters
    ----------
    table : an :class:`EnvelopeTable` (:func:`load_table`).
    wind_factor : multiplies the measured wind [-], >= 1.
    wind_margin_ms : added to the wind estimate [m/s], >= 0.
    gust_factor : the 3 s gust divided by it is a mean-wind estimate, >= 1.
    trend_gain : × max(0, m10 − (1 + trend_deadband) m60) added to the estimate (a rising wind), >= 0.
    trend_deadband : the rise of the 10 s mean over the 60 s mean, relative to the 60 s mean, that
        turbulence alone explains (default 0.17, 2 σ in steady turbulence), 0-1.
    crawl_kmh : commanded where the table has no safe speed (0), 0-100 km/h (0: a stop).
    direction : ``"measured"`` (default): read the table at the perpendicular wind equivalent to the
        measured one at each candidate train speed (:class:`DirectionEquivalence`); ``"worst"``: at
        the measured speed as if it blew at 90° (the first versions' rule).
    direction_margin_deg : the measured direction ± this (vane noise, the veer of the wind at the
        car, the anemometer's 10 s mean) is searched for the worst, 0-180°; at a preview point the
        range is widened by the heading change to it (:meth:`direction_ranges_deg`).
    brake_ms2 : the deceleration of the look-ahead [m/s²] (default: the environment's ATP braking rate).
    preview_m : the observation's preview distances [m] (default: configs/envs/default.yaml's).
    """

    kind = "envelope"

    def __init__(self, table: EnvelopeTable, *, wind_factor: float = DEFAULT_WIND_FACTOR,
                 wind_margin_ms: float = DEFAULT_WIND_MARGIN_MS,
                 gust_factor: float = DEFAULT_GUST_FACTOR, trend_gain: float = DEFAULT_TREND_GAIN,
                 trend_deadband: float = DEFAULT_TREND_DEADBAND,
                 crawl_kmh: float = DEFAULT_CRAWL_KMH, direction: str = DEFAULT_DIRECTION,
                 direction_margin_deg: float = DEFAULT_DIRECTION_MARGIN_DEG,
                 brake_ms2: float | None = None, preview_m: Sequence[float] | None = None):
        if not isinstance(table, EnvelopeTable):
            raise ConfigError("agent.table", type(table).__name__, "an EnvelopeTable (load_table)")
        self.table = table
        self.wind_factor = check_real("agent.wind_factor", wind_factor, 1.0, 5.0)
        self.wind_margin_ms = check_real("agent.wind_margin_ms", wind_margin_ms, 0.0, 50.0)
        self.gust_factor = check_real("agent.gust_factor", gust_factor, 1.0, 5.0)
        self.trend_gain = check_real("agent.trend_gain", trend_gain, 0.0, 100.0)
        self.trend_deadband = check_real("agent.trend_deadband", trend_deadband, 0.0, 1.0)
        self.crawl_kmh = check_real("agent.crawl_kmh", crawl_kmh, 0.0, 100.0)
        if direction not in DIRECTIONS:
            raise ConfigError("agent.direction", direction, " or ".join(DIRECTIONS))
        self.direction = direction
        self.direction_margin_deg = check_real("agent.direction_margin_deg", direction_margin_deg, 0.0, 180.0)
        cfg = table.meta.get("config", {}) if isinstance(table.meta, dict) else {}
        self.equivalence = (_equivalence(str(cfg.get("vehicle", "hsr_reference")), str(cfg.get("wind", {}).get(
            "params", "default"))) if direction == "measured" else None)
        dflt = _env_dynamics_defaults()
        self.brake_ms2 = check_real("agent.brake_ms2", dflt["brake_ms2"] if brake_ms2 is None else brake_ms2,
                                    0.0, 5.0, lo_open=True)
        pv = dflt["preview_m"] if preview_m is None else preview_m
        try:
            self.preview_m = tuple(check_real(f"agent.preview_m[{i}]", x, 0.0, 1.0e5, lo_open=True)
                                   for i, x in enumerate(pv))
        except TypeError:
            raise ConfigError("agent.preview_m", pv, "a list of preview distances [m]") from None
        self.name = "envelope"
        self._layout: _Layout | None = None
        #: the commanded speed [km/h] and the wind estimate [m/s] of the last call, for inspection
        self.last_speed_kmh: np.ndarray | None = None
        self.last_wind_ms: np.ndarray | None = None

    def wind_estimate_ms(self, m10, m60, g3) -> np.ndarray:
        """The mean wind the table is read at (module docstring)."""
        m10, m60, g3 = (np.asarray(a, dtype=np.float64) for a in (m10, m60, g3))
        return (self.wind_factor * np.maximum(m60, g3 / self.gust_factor)
                + self.trend_gain * np.maximum(0.0, m10 - (1.0 + self.trend_deadband) * m60) + self.wind_margin_ms)

    def effective_distances_m(self) -> np.ndarray:
        """The distance each allowed speed is braked for: 0 for the train's position, and for the
        preview at d_i the previous preview distance d_(i-1) (0 for the first): the restriction the
        point at d_i shows may begin anywhere beyond d_(i-1), where the previous point still showed
        none.  With the true distances a restriction first seen at d_i would be taken as d_i away
        until it passes d_(i-1), and the command would then drop by more than braking at a allows."""
        d = (0.0,) + tuple(sorted(self.preview_m))
        return np.array((0.0,) + d[:-1])

    def lookahead_speed_ms(self, allowed_ms: np.ndarray, dist_m: np.ndarray) -> np.ndarray:
        """min over the points of sqrt(A_i² + 2 a d_i): allowed_ms (n, k) at distances dist_m (k,)."""
        return np.sqrt(np.asarray(allowed_ms) ** 2 + 2.0 * self.brake_ms2 * np.asarray(dist_m)[None, :]).min(axis=1)

    def direction_ranges_deg(self, kappa_signed: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """(lo, hi), each (n, k): the offsets [°] from the measured direction searched at the train
        (column 0) and at each preview point d_i: ± the margin, widened by the heading change from
        the train to d_i, which lies between d_i × the smallest and d_i × the largest signed
        curvature seen up to d_i (κ > 0 turns left, which turns a wind of fixed compass direction
        clockwise relative to the track: θ grows by the heading change).  ``kappa_signed`` [1/m]."""
        d = np.array((0.0,) + tuple(self.preview_m))[None, :]
        kmin = np.minimum.accumulate(np.minimum(kappa_signed, 0.0), axis=1)
        kmax = np.maximum.accumulate(np.maximum(kappa_signed, 0.0), axis=1)
        return -self.direction_margin_deg + np.degrees(d * kmin), self.direction_margin_deg + np.degrees(d * kmax)

    def direction_safe_speed_ms(self, kappa_signed, cant, u_ms, theta_deg, track_class, axle_t) -> np.ndarray:
        """(n, k) allowed speeds [m/s] (0: none) for the measured mean wind ``u_ms`` (n,) blowing towards
        ``theta_deg`` (n,): per speed bin [c_m, c_m+1] of CANDIDATE_SPEEDS_KMH, the table at the largest
        equivalent perpendicular wind over the bin's ends and the direction range; the bin allows
        min(table speed, c_m+1) when the table speed reaches c_m; the largest of these."""
        c = CANDIDATE_SPEEDS_KMH * KMH
        lo, hi = self.direction_ranges_deg(kappa_signed)                              # (n, k)
        f = np.linspace(0.0, 1.0, N_DIRECTION_SAMPLES)
        th = theta_deg[:, None, None] + lo[:, :, None] + (hi - lo)[:, :, None] * f
        rho = self.equivalence.ratio_at(c[None, None, :, None], u_ms[:, None, None, None], th[:, :, None, :])
        rho = rho.max(axis=3)                                                        # (n, k, n_c)
        ueq = u_ms[:, None, None] * np.maximum(rho[:, :, :-1], rho[:, :, 1:])        # (n, k, n_bins)
        S = self.table.safe_speed_ms(np.abs(kappa_signed)[:, :, None], cant[:, :, None], ueq, track_class[:, None, None],
                                     axle_t[:, None, None])
        ok = S >= c[None, None, :-1] - 1e-9
        return np.where(ok, np.minimum(S, c[None, None, 1:]), 0.0).max(axis=2)

    def predict(self, obs, state=None, episode_start=None, deterministic: bool = True):
        """(action, state): ``(1,)`` for one observation, ``(n, 1)`` for a batch; ``state`` is returned as given."""
        b, single = _as_batch(obs)
        if self._layout is None or self._layout.obs_dim != b.shape[1]:
            self._layout = _Layout.for_dim(b.shape[1])
        L = self._layout
        if len(L.line_ahead) != len(self.preview_m):
            raise ConfigError("agent.preview_m", list(self.preview_m), f"{len(L.line_ahead)} distances: one per "
                              "preview entry of the observation")
        u = self.wind_estimate_ms(b[:, L.m10] * WIND_SCALE, b[:, L.m60] * WIND_SCALE, b[:, L.g3] * WIND_SCALE)
        cols_line = (L.line,) + L.line_ahead
        line = b[:, cols_line] * V_SCALE                                  # (n, 1 + k)
        kap = np.abs(b[:, (L.kappa,) + L.kappa_ahead]) / KAPPA_SCALE
        cant = np.maximum(b[:, (L.cant,) + L.cant_ahead], 0.0) * CANT_SCALE * 1000.0
        tc = np.rint(b[:, L.track_class] * 6.0 * 1000.0) / 1000.0
        ax = b[:, L.axle] * AXLE_SCALE
        n, k = line.shape
        if self.equivalence is None:
            S = self.table.safe_speed_ms(kap, cant, np.repeat(u[:, None], k, 1), np.repeat(tc[:, None], k, 1),
                                         np.repeat(ax[:, None], k, 1))
        else:
            theta = np.degrees(np.arctan2(b[:, L.dir_sin], b[:, L.dir_cos]))
            kap_signed = b[:, (L.kappa,) + L.kappa_ahead] / KAPPA_SCALE
            S = self.direction_safe_speed_ms(kap_signed, cant, u, theta, tc, ax)
        S = np.where(S > 0.0, S, self.crawl_kmh * KMH)                  # no safe speed: the least-risk crawl
        allowed = np.minimum(line, S)
        v = self.lookahead_speed_ms(allowed, self.effective_distances_m())
        v = np.minimum(v, line[:, 0])
        self.last_speed_kmh = v / KMH
        self.last_wind_ms = u
        return _shape_action(speed_to_action(v, line[:, 0]), single), state

    def __repr__(self) -> str:
        return (f"EnvelopeAgent(table={self.table.path!r}, wind_factor={self.wind_factor:g}, wind_margin_ms={self.wind_margin_ms:g}, "
                f"gust_factor={self.gust_factor:g}, trend_gain={self.trend_gain:g}, "
                f"trend_deadband={self.trend_deadband:g}, crawl_kmh={self.crawl_kmh:g}, "
                f"direction={self.direction!r}, direction_margin_deg={self.direction_margin_deg:g}, "
                f"brake_ms2={self.brake_ms2:g})")


# =========================================================================== build


def export_table(result: Any, config_name: str, command: str = BUILD_COMMAND) -> dict:
    """The agent's table (a JSON-able dict) from an :class:`hsr_gym.envelope.EnvelopeResult`: the
    turbulent (or the single dynamic) model's envelope rows on the grid, with the solver's config
    and model fingerprint.  A point unsafe at the lowest speed is 0; ``safe_to_max`` is the range's top."""
    rows = [r for r in result.envelope if r["track_class"] != "smooth"]
    models = sorted({r["wind_model"] for r in rows})
    if len(models) != 1:
        raise ConfigError("wind.model", models, "exactly one dynamic wind model (turbulent, gust or steady)")
    cfg = result.config
    tcs = sorted({int(r["track_class"]) for r in rows})
    axl = sorted({round(float(r["axle_load_t"]), 6) for r in rows})
    curves = []
    for c in cfg["curves"]:
        if c == "straight" or (isinstance(c, Mapping) and c.get("straight")):
            curves.append({"radius_m": None, "cant_mm": 0.0})
        else:
            curves.append({"radius_m": float(c["radius_m"]), "cant_mm": float(c["cant_mm"])})
    winds = [float(w) for w in cfg["wind"]["speeds_kmh"]]
    top = float(cfg["search"]["speed_range_kmh"][1])
    sp = np.full((len(tcs), len(axl), len(curves), len(winds)), np.nan)
    for r in rows:
        rad = r["radius_m"]
        rad = None if rad is None or (isinstance(rad, float) and math.isinf(rad)) else float(rad)
        ci = next(i for i, c in enumerate(curves) if c["radius_m"] == rad and
                  (rad is None or abs(c["cant_mm"] - float(r["cant_mm"])) < 1e-9))
        st = r["status"]
        v = 0.0 if st == "unsafe_at_min_speed" else top if st == "safe_to_max" else float(r["max_speed_kmh"])
        sp[tcs.index(int(r["track_class"])), axl.index(round(float(r["axle_load_t"]), 6)), ci,
           winds.index(float(r["wind_kmh"]))] = v
    if np.isnan(sp).any():
        raise ConfigError("envelope", "incomplete", "a row for every grid node")
    return {"format": TABLE_FORMAT, "command": command, "config_name": config_name, "wind_model": models[0],
            "statistic": rows[0]["statistic"], "criterion": rows[0]["criterion"], "limit": rows[0]["limit"],
            "scope": rows[0]["scope"], "direction": rows[0]["direction"],
            "model_fingerprint": result.fingerprint, "config": cfg,
            "grid": {"track_class": tcs, "axle_load_t": axl, "curves": curves, "wind_kmh": winds},
            "speeds_kmh": [[[[round(float(x), 4) for x in w] for w in c] for c in a] for a in sp]}


def build(config: str = DEFAULT_CONFIG, out: str | Path | None = None, workers: int = 1,
          progress: bool = False) -> dict:
    """Solve the config (through the solver's cache) and write the agent's table to ``out``."""
    from hsr_gym import envelope
    cfg = envelope.load_config(config)
    t0 = time.perf_counter()
    res = envelope.solve(cfg, workers=workers, progress=progress)
    d = export_table(res, config)
    if out is not None:
        Path(out).write_text(TABLE_HEADER + json.dumps(d, indent=1) + "\n")
    d["_stats"] = {"wall_s": time.perf_counter() - t0, **{k: v for k, v in res.stats.items() if k != "round_s"}}
    return d


def main(argv: Sequence[str] | None = None) -> int:
    p = argparse.ArgumentParser(prog="python -m hsr_gym.agents.envelope_agent",
                                description="Build the envelope agent's table from an envelope config.")
    sub = p.add_subparsers(dest="cmd", required=True)
    b = sub.add_parser("build", help="solve the config (cached) and write the table JSON")
    b.add_argument("--config", default=DEFAULT_CONFIG)
    b.add_argument("--out", required=True)
    b.add_argument("--workers", type=int, default=1)
    b.add_argument("--progress", action="store_true")
    a = p.parse_args(argv)
    try:
        d = build(a.config, a.out, a.workers, a.progress)
    except ConfigError as e:
        print(f"hsr-gym: error: {e}", file=sys.stderr)
        return 2
    st = d["_stats"]
    print(f"wrote {a.out}: {len(d['grid']['track_class'])} classes x {len(d['grid']['axle_load_t'])} axle loads x "
          f"{len(d['grid']['curves'])} curves x {len(d['grid']['wind_kmh'])} winds; solve "
          f"{'cached' if st.get('cached') else 'computed'}, {st['wall_s']:.1f} s")
    return 0


__all__ = ["EnvelopeAgent", "EnvelopeTable", "load_table", "table_names", "export_table", "build",
           "DEFAULT_TABLE", "DEFAULT_CONFIG", "BUILD_COMMAND", "TABLE_FORMAT"]

if __name__ == "__main__":
    sys.exit(main())
