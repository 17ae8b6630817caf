"""Episodes of the crosswind environment: draws, the mean-wind process, the anemometer, tables.

:func:`build_episode` draws one episode from an :class:`~hsr_gym.envs.config.EnvConfig`
with one generator (the environment's ``np_random``), and returns an
:class:`Episode`: the route, track class and axle load drawn, and every
time- or position-dependent input tabulated on uniform grids so that the
batched kernels (:mod:`hsr_gym.envs._kernels`) only interpolate:

* route table (0.5 m): curvature κ, track roll ρ, heading, line speed and the
  ATP permitted speed (braking curve to every lower line speed ahead);
* irregularity: left/right vertical and lateral rail inputs (eqs 4.16–4.17)
  of the FRA class drawn (or, with ``irregularity.family: ore``, of the ORE
  B176 level drawn) — where the train reads that track's *track database*
  (one long periodic record per class or level and band at 0.25 m,
  synthesised once per process from a fixed seed, like a real line whose
  irregularity does not change between runs): a random row offset;
* wind: the mean wind U(t) and the compass direction it blows towards at
  1 s steps, and where the train reads the *turbulence database* (one long
  periodic Kaimal record at U_ref synthesised once per process): a random
  row offset and a random sign of the across-wind component; the input
  kernel scales the database's u, v, w by U(t)/U_ref;
* anemometer readings at every control time (10 s and 60 s means, 3 s gust,
  direction), with noise, from an independent stretch of the turbulence.

The generator is split with ``SeedSequence.spawn`` into one stream per
component, so a change in one component's draws leaves the others alone.
The databases make a reset cheap (a few ms instead of ≈ 25 ms of synthesis)
and are the same in every process and for every sub-environment, so the
same seed gives the same episode everywhere.
"""
from __future__ import annotations

import math
from collections import OrderedDict
from dataclasses import dataclass

import numpy as np
from scipy import signal
from scipy.ndimage import maximum_filter1d

from ..params._validate import check_choice
from ..params.irregularity import ORE_LEVELS
from ..physics.irregularity import IrregularitySpec, synthesize_irregularity
from ..physics.route import KMH, Route
from ..physics.wind import turbulence
from .config import IRREGULARITY_DX_M, EnvConfig, WindProcess  # noqa: F401  (the database spacing [m])

ROUTE_DX_M = 0.5        #: route table spacing [m]
WIND_DT_S = 0.01        #: wind table step [s] (the turbulence band reaches 20 Hz)
PROCESS_DT_S = 1.0      #: mean-wind process step [s]
HISTORY_S = 60.0        #: anemometer history before the episode starts [s]
N_STREAMS = 7
#: ``track_class`` reported (observation, info) for ORE B176 track: the top of the FRA scale -- both ORE
#: levels are high-speed track, smoother in profile and alignment than FRA class 6 (docs/environment.md)
ORE_TRACK_CLASS = 6


@dataclass
class Episode:
    route: Route
    track_class: int
    axle_load_t: float | None
    v0_ms: float
    # route table
    rt: np.ndarray            #: (n, 5) κ [1/m], ρ [rad], heading [rad], line speed, ATP permitted speed [m/s]
    rt_x0: float
    # irregularity: a stretch of a track database, read from row irr_off at route position irr_x0
    irr_key: tuple            #: (FRA class or "ore-<level>", wavelength_min_m, wavelength_max_m, database seed)
    irr_off: int
    irr_x0: float
    # wind: the mean process at 1 s from t = 0, and where the train reads the turbulence database
    wp: np.ndarray            #: (n, 2) mean wind U [m/s], direction it blows towards (plan) [rad] at t = k s
    turb_key: tuple | None    #: key of the turbulence database (None: no turbulence)
    turb_off: int             #: database row the train reads at t = 0
    v_sign: float             #: sign of the across-wind component (±1)
    # anemometer readings at control times k·Δt (k = 0 .. n_ctrl): mean10, mean60, gust3 [m/s], direction [rad]
    anemometer: np.ndarray
    storm: dict               #: what was drawn for the wind (for info / evaluation)

    @property
    def length_m(self) -> float:
        return self.route.length

    @property
    def line_ms(self) -> np.ndarray:
        return self.rt[:, 3]

    @property
    def vperm_ms(self) -> np.ndarray:
        return self.rt[:, 4]


def _rng_streams(rng: np.random.Generator) -> list[np.random.Generator]:
    seed = int(rng.integers(0, 2 ** 63 - 1))
    return [np.random.default_rng(s) for s in np.random.SeedSequence(seed).spawn(N_STREAMS)]


def mean_wind_process(p: WindProcess, rng: np.random.Generator, t: np.ndarray, route_time_s: float):
    """Mean wind U(t) [m/s] and the compass direction it blows towards φ(t) [rad] on the grid ``t`` [s].

    See :class:`~hsr_gym.envs.config.WindProcess` for the model.  Returns
    (U, phi, info) with the drawn storm/gust parameters in ``info``.
    """
    n = t.size
    dt = float(t[1] - t[0]) if n > 1 else 1.0
    base = float(p.base_kmh.sample(rng)) * KMH
    phi0 = math.radians(float(p.direction_deg.sample(rng)))
    storm = rng.random() < p.storm_probability
    info = {"base_kmh": base / KMH, "direction_deg": math.degrees(phi0) % 360.0, "storm": bool(storm)}
    U = np.full(n, base)
    phi = np.full(n, phi0)
    # storm front: half-cosine rise, hold, half-cosine decay, veering
    peak = float(p.storm_peak_kmh.sample(rng)) * KMH
    rise, hold, decay = (float(d.sample(rng)) for d in (p.storm_rise_s, p.storm_hold_s, p.storm_decay_s))
    t0 = float(p.storm_start_fraction.sample(rng)) * route_time_s
    veer = math.radians(float(p.storm_veer_deg.sample(rng)))
    if storm:
        dU = max(peak - base, 0.0)
        s = np.zeros(n)
        r = (t >= t0) & (t < t0 + rise)
        s[r] = 0.5 * (1.0 - np.cos(np.pi * (t[r] - t0) / rise))
        s[(t >= t0 + rise) & (t < t0 + rise + hold)] = 1.0
        d = (t >= t0 + rise + hold) & (t < t0 + rise + hold + decay)
        s[d] = 0.5 * (1.0 + np.cos(np.pi * (t[d] - t0 - rise - hold) / decay))
        U = U + dU * s
        phi = phi + veer * s
        info.update(storm_peak_kmh=peak / KMH, storm_start_s=t0, storm_rise_s=rise, storm_hold_s=hold,
                    storm_decay_s=decay)
    # slow drift (Ornstein–Uhlenbeck, exact discretisation), relative on the speed, absolute on the direction
    a = math.exp(-dt / p.drift_time_s)
    e = rng.standard_normal((2, n))
    sig = np.array([p.drift_sigma, math.radians(p.direction_sigma_deg)])[:, None]
    # x_0 ~ N(0, σ²) (stationary start), x_k = a x_{k-1} + sqrt(1 - a²) σ e_k
    drive = e * sig * math.sqrt(1.0 - a * a)
    drive[:, 0] = e[:, 0] * sig[:, 0]
    drift, ddir = signal.lfilter([1.0], [1.0, -a], drive, axis=1)
    U = U * np.maximum(1.0 + drift, 0.0)
    phi = phi + ddir
    # gust bursts: Poisson arrivals, haversine bumps
    n_g = int(rng.poisson(p.gust_rate_per_min * (t[-1] - t[0]) / 60.0)) if p.gust_rate_per_min > 0 else 0
    tg = rng.uniform(t[0], t[-1], n_g)
    ag = rng.uniform(*p.gust_amplitude, n_g)
    dg = rng.uniform(*p.gust_duration_s, n_g)
    g = np.zeros(n)
    for tk, ak, dk in zip(tg, ag, dg):
        m = (t >= tk) & (t < tk + dk)
        g[m] += ak * 0.5 * (1.0 - np.cos(2.0 * np.pi * (t[m] - tk) / dk))
    U = np.minimum(U * (1.0 + g), p.max_kmh * KMH)
    info["n_gusts"] = n_g
    return U, phi, info


_DATABASES: OrderedDict = OrderedDict()
DATABASES_KEPT = 16                 #: databases the process keeps (least recently used dropped beyond)
IRREGULARITY_DATABASE_M = 65536.0   #: length of each class's periodic track database [m] (2^18 samples)
TURBULENCE_DATABASE_S = 10485.76    #: length of the periodic turbulence database [s] (2^20 samples)


def _database(key: tuple, build):
    """The database ``key`` from the process cache, built by ``build()`` on first use.  At most
    ``DATABASES_KEPT`` are kept (4 MB per track class and band, 12 MB per turbulence record), the least
    recently used dropped first: a process that meets many bands, seeds or reference speeds (scenario
    switches) does not grow for ever, and a dropped database is rebuilt identically when needed again."""
    db = _DATABASES.get(key)
    if db is None:
        db = _DATABASES[key] = build()
        while len(_DATABASES) > DATABASES_KEPT:
            _DATABASES.popitem(last=False)
    else:
        _DATABASES.move_to_end(key)
    return db


def _periodic_rows(a: np.ndarray, start: int, n: int) -> np.ndarray:
    """Rows start, start + 1, ... (n of them) of the periodic table ``a`` (wrapping), by slices."""
    m = a.shape[0]
    start %= m
    if start + n <= m:
        return a[start:start + n]
    parts, k = [a[start:]], m - start
    while k < n:
        parts.append(a[:min(m, n - k)])
        k += parts[-1].shape[0]
    return np.concatenate(parts)


def irregularity_database(track_class, wl_min: float, wl_max: float, seed: int):
    """The periodic rail-input record (n, 4) float32 of a track and band, built once per process.

    ``track_class`` is an FRA class (1..6) or an ORE B176 level ``"ore-low"`` / ``"ore-high"``.
    Synthesised by :func:`hsr_gym.physics.irregularity.synthesize_irregularity`
    (eqs 4.11, 4.14–4.17) over ``IRREGULARITY_DATABASE_M`` with the generator
    ``default_rng([seed, track_class])`` (FRA) or ``default_rng([seed, 100 + i])`` (ORE level i:
    0 low, 1 high): the same in every process."""
    if isinstance(track_class, str):
        level = check_choice("irregularity.level", track_class.removeprefix("ore-"), ORE_LEVELS)
        key = ("irr", track_class, float(wl_min), float(wl_max), int(seed))
        spec_kw = {"family": "ore", "level": level}
        entropy = [int(seed), 100 + ORE_LEVELS.index(level)]
    else:
        key = ("irr", int(track_class), float(wl_min), float(wl_max), int(seed))
        spec_kw = {"family": "fra", "track_class": int(track_class)}
        entropy = [int(seed), int(track_class)]

    def build():
        spec = IrregularitySpec(**spec_kw, wavelength_min_m=wl_min, wavelength_max_m=wl_max)
        n = int(round(IRREGULARITY_DATABASE_M / IRREGULARITY_DX_M))
        rec = synthesize_irregularity(spec, (n - 1) * IRREGULARITY_DX_M, IRREGULARITY_DX_M,
                                      np.random.default_rng(entropy))
        rails = np.ascontiguousarray(np.asarray(rec._rails).T[:n], dtype=np.float32)
        return rails, rails.shape[0]
    return _database(key, build)


def turbulence_database(params_name: str, wind_params, U_ref: float, seed: int) -> np.ndarray:
    """The periodic Kaimal turbulence record (n, 3) float32 (u, v, w) at mean speed ``U_ref``, built once per
    process by :func:`hsr_gym.physics.wind.turbulence` with ``default_rng([seed, 1])``."""
    def build():
        rec = turbulence(U_ref, TURBULENCE_DATABASE_S - WIND_DT_S, WIND_DT_S, np.random.default_rng([int(seed), 1]),
                         wind_params)
        n = int(round(rec.period_s / WIND_DT_S))
        return np.ascontiguousarray(np.stack([rec.u_ms, rec.v_ms, rec.w_ms], axis=1)[:n], dtype=np.float32)
    return _database(("wind", params_name, float(U_ref), int(seed)), build)


def permitted_speed(line_ms: np.ndarray, dx: float, decel: float) -> np.ndarray:
    """ATP permitted speed on a grid: min over x' ≥ x of sqrt(V(x')² + 2 a (x' − x)) (a braking curve
    to every lower line speed ahead), by a reverse cumulative minimum of V² + 2 a x'."""
    x = np.arange(line_ms.size) * dx
    m = np.minimum.accumulate((line_ms ** 2 + 2.0 * decel * x)[::-1])[::-1]
    return np.minimum(line_ms, np.sqrt(np.maximum(m - 2.0 * decel * x, 0.0)))


def route_table_grid(cfg: EnvConfig, length_m: float, vehicle_half_length_m: float,
                     max_preview_m: float | None = None) -> tuple[float, int]:
    """(x0, rows) of the route table of a route of ``length_m``: from behind the rear axle at the
    start to the farthest preview point at the end."""
    margin = vehicle_half_length_m + 10.0
    preview = max(cfg.preview_m) if max_preview_m is None else max_preview_m
    x0 = -ROUTE_DX_M * math.ceil(margin / ROUTE_DX_M)
    return x0, int(math.ceil((length_m + margin + preview - x0) / ROUTE_DX_M)) + 1


def build_episode(cfg: EnvConfig, rng: np.random.Generator, *, vehicle_half_length_m: float,
                  wind_params, max_preview_m: float | None = None) -> Episode:
    """Draw one episode (see the module docstring)."""
    r_route, r_track, r_wind, r_irr, r_turb, r_anem, r_init = _rng_streams(rng)
    route = cfg.route.draw(r_route)
    if cfg.irregularity_family == "ore":
        tc = ORE_TRACK_CLASS
        irr_track = "ore-" + str(cfg.irregularity_level.sample(r_track))
    else:
        tc = int(cfg.track_class.sample(r_track))
        irr_track = tc
    axle = None if cfg.axle_load_t is None else float(cfg.axle_load_t.sample(r_track))
    L = route.length
    margin = vehicle_half_length_m + 10.0
    # route table
    x0, n_r = route_table_grid(cfg, L, vehicle_half_length_m, max_preview_m)
    xr = x0 + ROUTE_DX_M * np.arange(n_r)
    kap = np.asarray(route.curvature(xr), dtype=float)
    rho = np.asarray(route.roll_angle(xr), dtype=float)
    # heading = ∫ κ dx (exact for the piecewise-linear κ of clothoids and arcs), from its value at x0
    _, _, h0 = route.plan(float(xr[0]))
    heading = float(h0) + np.concatenate([[0.0], np.cumsum(0.5 * (kap[1:] + kap[:-1]) * ROUTE_DX_M)])
    line = np.asarray(route.line_speed(xr), dtype=float)
    vperm = permitted_speed(line, ROUTE_DX_M, cfg.dynamics.service_brake_ms2 * cfg.dynamics.atp_brake_fraction)
    rt = np.ascontiguousarray(np.stack([kap, rho, heading, line, vperm], axis=1))
    # irregularity: a stretch of the class's database record, starting at a random offset
    irr_key = (irr_track, cfg.wavelength_min_m, cfg.wavelength_max_m, cfg.database_seed)
    _, n_db = irregularity_database(*irr_key)
    irr_off = int(r_irr.integers(n_db))
    # wind: mean process on a 1 s grid from -HISTORY_S, turbulence at the train and at the anemometer
    T_rec = cfg.wind.record_s
    v_line0 = float(route.line_speed(0.0))
    route_time = L / max(float(np.min(rt[:, 3])), 1.0)        # at line speed
    t_proc = np.arange(-HISTORY_S, T_rec + PROCESS_DT_S, PROCESS_DT_S)
    U_p, phi_p, storm = mean_wind_process(cfg.wind.process, r_wind, t_proc, min(route_time, T_rec))
    U_ref = cfg.wind.reference_kmh * KMH
    turb_key, v_sign, train_off = None, 0.0, 0
    if cfg.wind.turbulent:
        turb_key = (cfg.wind.params_name, float(U_ref), int(cfg.database_seed))
        db = turbulence_database(cfg.wind.params_name, wind_params, U_ref, cfg.database_seed)
        n_w = db.shape[0]
        w_off = int(r_turb.integers(n_w))
        v_sign = 1.0 if r_turb.random() < 0.5 else -1.0
        lag = int(round(cfg.anemometer.decorrelation_s / WIND_DT_S))
        train_off = (w_off + lag) % n_w

        def turb(tq):
            """Turbulence at times tq [s], multiples of WIND_DT_S (anemometer clock: the train sees
            t + decorrelation_s): rows of the database, no interpolation."""
            i = (np.rint(tq / WIND_DT_S).astype(np.int64) + w_off) % n_w
            r = db[i]
            return r[:, 0], v_sign * r[:, 1], r[:, 2]
    else:
        def turb(tq):
            z = np.zeros_like(tq)
            return z, z, z
    k0 = int(round(HISTORY_S / PROCESS_DT_S))
    wp = np.ascontiguousarray(np.stack([U_p[k0:], phi_p[k0:]], axis=1))
    anem = anemometer_readings(cfg, r_anem, t_proc, U_p, phi_p, turb, U_ref)
    v0 = float(cfg.initial_speed_fraction.sample(r_init)) * v_line0
    return Episode(route, tc, axle, v0, rt, x0, irr_key, irr_off, -margin, wp, turb_key, train_off, v_sign, anem,
                   storm)


def irregularity_stretch(ep: Episode, n_rows: int) -> np.ndarray:
    """The rail inputs (n_rows, 4) the episode's train meets, from route position ``ep.irr_x0`` on at
    IRREGULARITY_DX_M (left/right vertical, left/right lateral; eqs 4.16–4.17)."""
    rails, _ = irregularity_database(*ep.irr_key)
    return _periodic_rows(rails, ep.irr_off, n_rows)


def anemometer_readings(cfg: EnvConfig, rng: np.random.Generator, t_proc, U_p, phi_p, turb, U_ref: float
                        ) -> np.ndarray:
    """Readings of the wayside anemometer at the control times k·Δt_c, k = 0 .. ⌊record/Δt_c⌋.

    The station samples at ``sample_hz`` the horizontal wind |(U + u, v)|
    and its direction φ + atan2(v, U + u), with a per-episode gain error
    (N(0, gain_sigma)), white noise (σ noise_ms) on each sample and on the
    vane (σ direction_noise_deg).  Its turbulence is the record at t (the
    train sees t + decorrelation_s): an independent stretch when that lag is
    much longer than the integral time scale (≈ 10 s here).  ``turb(t)``
    gives (u, v, w) at the anemometer's times t [s].  Readings:
    mean over the last 10 s and 60 s, the 3 s gust (largest 3 s running mean
    in the last 60 s, WMO), and the vector-mean direction over the last 10 s.
    """
    a = cfg.anemometer
    fs = a.sample_hz
    ts = np.arange(-HISTORY_S, cfg.wind.record_s + 1e-9, 1.0 / fs)
    U = np.interp(ts, t_proc, U_p)
    phi = np.interp(ts, t_proc, phi_p)
    u, v, _ = turb(ts)
    sc = U / U_ref
    along, across = U + u * sc, v * sc
    gain = 1.0 + a.gain_sigma * rng.standard_normal()
    speed = np.maximum(gain * np.hypot(along, across) + a.noise_ms * rng.standard_normal(ts.size), 0.0)
    direc = phi + np.arctan2(across, along) + math.radians(a.direction_noise_deg) * rng.standard_normal(ts.size)
    c = np.concatenate([[0.0], np.cumsum(speed)])
    cs = np.concatenate([[0.0], np.cumsum(np.cos(direc))])
    sn = np.concatenate([[0.0], np.cumsum(np.sin(direc))])
    n3 = max(int(round(3.0 * fs)), 1)
    run3 = (c[n3:] - c[:-n3]) / n3                 # 3 s running mean ending at sample i + n3 - 1
    n_ctrl = int(math.floor(cfg.wind.record_s / cfg.control_interval_s + 1e-9))
    n10, n60 = int(round(10.0 * fs)), int(round(60.0 * fs))
    k = np.arange(n_ctrl + 1)
    # samples [.. i): those taken at or before the control time (ts[j] <= t_k; the last one is at most
    # record_s, so i <= ts.size even where record_s is not a whole number of sample periods)
    i = np.minimum(np.floor((k * cfg.control_interval_s + HISTORY_S) * fs + 1e-6).astype(np.intp) + 1, ts.size)
    out = np.empty((n_ctrl + 1, 4))
    out[:, 0] = (c[i] - c[i - n10]) / n10
    out[:, 1] = (c[i] - c[i - n60]) / n60
    # 3 s windows inside the last 60 s: the largest of run3[j .. j + W - 1], j = i - n60, by a running maximum
    # (origin -(W // 2): the window starts at the output's index; max is exact, as over the windows one by one)
    W = n60 - n3 + 1
    out[:, 2] = maximum_filter1d(run3, W, origin=-(W // 2))[i - n60]
    out[:, 3] = np.arctan2(sn[i] - sn[i - n10], cs[i] - cs[i - n10])
    return out
