"""Observation, reward and info of the crosswind environment, vectorised over slots.

:class:`EnvCore` sits between :class:`~hsr_gym.envs.batch.BatchPhysics`
and the two Gymnasium classes (:class:`~hsr_gym.envs.crosswind.CrosswindSpeedEnv`,
a core of one slot, and :class:`~hsr_gym.envs.vector.CrosswindSpeedVectorEnv`).
Everything here works on arrays over the slots, so both classes share one
implementation and give the same numbers.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field, replace
from functools import partial

import numpy as np

from ..constants import GRAVITY, KMH
from ..errors import ConfigError
from ..physics.route import LEFT_RAIL, NO_OUTER_RAIL, RAIL_SPACING_M, RIGHT_RAIL
from .config import ENV_VERSIONS, EnvConfig, REWARD_TERMS, REWARD_TERMS_V1, load_config
from .batch import BatchPhysics

V_SCALE = 100.0           #: speed scaling [m/s] (360 km/h → 1)
KAPPA_SCALE = 1000.0      #: curvature scaling [m] (R = 1000 m → 1)
CANT_SCALE = 0.18         #: cant scaling [m] (Table 7.4 exceptional limit → 1)
WIND_SCALE = 50.0         #: wind scaling [m/s]
AXLE_SCALE = 20.0         #: axle-load scaling [t]
TIME_SCALE_S = 600.0      #: v0 elapsed-time scaling [s] (the registered limit: 600 intervals of 1 s)
KAPPA_CLIP_V0 = 5.0       #: v0 curvature bound (R = 200 m)
KAPPA_CLIP_V1 = 7.0       #: v1 curvature bound: routes allow R >= 150 m, κ · 1000 m <= 6.67


_BLAS = None


def blas_single_thread():
    """Context in which BLAS runs on one thread (threadpoolctl): the environment's matrix products
    are small, and a multi-threaded BLAS on them costs more in synchronisation than it gains
    (measured: reset 64 → 26 ms, step 0.83 → 0.58 ms); the vector environment parallelises
    over sub-environments instead (``threads``)."""
    global _BLAS
    if _BLAS is None:
        from threadpoolctl import ThreadpoolController
        _BLAS = ThreadpoolController()
    return _BLAS.limit(limits=1, user_api="blas")


def observation_table(n_preview: int, preview_m=None, version: int = 0) -> list[tuple]:
    """(name, unit, scaling, low, high) of every observation entry, in order (``version`` 1: the
    curvature bound ±7 and the elapsed time over the episode limit)."""
    kc = KAPPA_CLIP_V1 if version >= 1 else KAPPA_CLIP_V0
    ts = "max_episode_steps × interval" if version >= 1 else f"{TIME_SCALE_S:g} s"
    pv = [f"{d:g} m" for d in preview_m] if preview_m is not None else [f"preview {j}" for j in range(n_preview)]
    rows = [("speed", "m/s", f"v / {V_SCALE:g}", 0.0, 1.5),
            ("commanded_speed", "m/s", f"v_cmd / {V_SCALE:g}", 0.0, 1.5),
            ("line_speed", "m/s", f"V_line / {V_SCALE:g}", 0.0, 1.5)]
    rows += [(f"line_speed_ahead_{p}", "m/s", f"V_line(x + d) / {V_SCALE:g}", 0.0, 1.5) for p in pv]
    rows += [("curvature", "1/m", f"κ · {KAPPA_SCALE:g} m (+ left), clipped", -kc, kc)]
    rows += [(f"curvature_ahead_{p}", "1/m", f"κ(x + d) · {KAPPA_SCALE:g} m, clipped", -kc, kc) for p in pv]
    rows += [("cant", "m", f"relative cant (+ raises the outer rail) / {CANT_SCALE:g} m", -1.2, 1.2)]
    rows += [(f"cant_ahead_{p}", "m", f"cant(x + d) / {CANT_SCALE:g} m", -1.2, 1.2) for p in pv]
    rows += [("wind_mean_10s", "m/s", f"anemometer 10 s mean / {WIND_SCALE:g}, clipped", 0.0, 2.0),
             ("wind_mean_60s", "m/s", f"anemometer 60 s mean / {WIND_SCALE:g}, clipped", 0.0, 2.0),
             ("wind_gust_3s", "m/s", f"largest 3 s mean in the last 60 s / {WIND_SCALE:g}, clipped", 0.0, 2.0),
             ("wind_dir_sin", "-", "sin θ, θ = measured direction from the track heading, clockwise "
              "(+1: blowing towards the right)", -1.0, 1.0),
             ("wind_dir_cos", "-", "cos θ (+1: a tailwind)", -1.0, 1.0),
             ("peak_dQ_Q0", "-", "largest ΔQ/Q0 of the last interval, clipped", -1.0, 1.5),
             ("peak_nR", "-", "largest n_R of the last interval, clipped", 0.0, 1.5),
             ("acceleration", "m/s²", "a / 1 m/s², clipped", -2.0, 2.0),
             ("track_class", "-", "FRA class / 6", 0.0, 1.0),
             ("axle_load", "t", f"axle load / {AXLE_SCALE:g} t", 0.0, 1.5),
             ("route_done", "-", "position / route length, clipped (the last step passes the end)", 0.0, 1.0),
             ("time_elapsed", "s", f"episode time / {ts}, clipped", 0.0, 1.5)]
    return rows


@dataclass
class StepOut:
    obs: np.ndarray
    reward: np.ndarray
    cost: np.ndarray
    terminated: np.ndarray
    info: dict
    drawn: dict = field(default_factory=dict)   #: slot -> episode drawn ahead (EnvCore.step's ``prefetch``)


class EnvCore:
    """``n`` slots of the environment: physics, scaling, reward, info."""

    def __init__(self, config, n: int, max_episode_steps: int | None = None, threads: int = 1, version: int = 0):
        if version not in ENV_VERSIONS:
            raise ConfigError("version", version, "one of " + ", ".join(map(str, ENV_VERSIONS)))
        self.version = int(version)
        self.reward_terms = REWARD_TERMS_V1 if self.version >= 1 else REWARD_TERMS
        self.cfg: EnvConfig = load_config(config, version=self.version)
        self.n = n
        self.max_episode_steps = max_episode_steps
        self.cfg = self._with_horizon(self.cfg)
        self._check_v1_reward(self.cfg)
        self.phys = BatchPhysics(self.cfg, n, threads)
        rows = observation_table(len(self.cfg.preview_m), self.cfg.preview_m, self.version)
        self.obs_names = [r[0] for r in rows]
        self.obs_low = np.array([r[3] for r in rows], np.float32)
        self.obs_high = np.array([r[4] for r in rows], np.float32)
        self.preview = np.asarray(self.cfg.preview_m, float)
        self.steps = np.zeros(n, np.int64)
        self.travel_time = np.zeros(n)
        self.episode_info: list[dict] = [{} for _ in range(n)]
        self.length = np.full(n, np.inf)
        self.axle_t = np.zeros(n)
        self.track_class = np.zeros(n)
        self.anem = np.zeros((n, 1, 4))
        self.anem_n = np.ones(n, np.int64)
        self._here = None       #: route state at the train and the preview points (n, 1 + P, 5), per step

    # ------------------------------------------------------------------ scenario
    def _with_horizon(self, cfg: EnvConfig) -> EnvConfig:
        """v1: the wind record (mean process and anemometer tables) covers the longest episode the
        limit allows, max_episode_steps × interval (the scenario's ``record_s`` is the minimum)."""
        T = self.max_episode_steps
        if self.version >= 1 and T is not None and T * cfg.control_interval_s > cfg.wind.record_s:
            cfg = replace(cfg, wind=replace(cfg.wind, record_s=float(T * cfg.control_interval_s)))
        return cfg

    def _check_v1_reward(self, cfg: EnvConfig) -> None:
        """v1's two reward properties need time > 0 (a slower risk-free run returns strictly less) and
        overturn > max_episode_steps · max(progress, time) (one overturn costs more than the largest
        delay an episode can have: docs/environment.md "Rewards")."""
        if self.version < 1:
            return
        w = cfg.reward
        if not w.time > 0.0:
            raise ConfigError("reward.time", w.time, "> 0 in v1 (time counts: the return is minus the delay)",
                              cfg.source)
        T = self.max_episode_steps
        if T is not None:
            bound = T * max(w.progress, w.time)
            if not w.overturn > bound:
                raise ConfigError("reward.overturn", w.overturn,
                                  f"> max_episode_steps · max(progress, time) = {T} · {max(w.progress, w.time):g} "
                                  f"= {bound:g} in v1 (one overturn must cost more than the largest delay)",
                                  cfg.source)

    def time_scale_s(self) -> float:
        """The ``time_elapsed`` scaling [s]: v0 600 s; v1 the episode limit max_episode_steps × interval."""
        if self.version >= 1 and self.max_episode_steps is not None:
            return float(self.max_episode_steps * self.cfg.control_interval_s)
        return TIME_SCALE_S

    def set_scenario(self, config) -> None:
        """Pin a new scenario (``reset(options={"scenario": ...})``): same observation layout and steps."""
        new = self._with_horizon(load_config(config, version=self.version))
        self._check_v1_reward(new)
        old = self.cfg
        for f in ("control_interval_s", "dt_s", "vehicle", "track"):
            if getattr(new, f) != getattr(old, f):
                raise ConfigError(f"options.scenario.{f}", getattr(new, f),
                                  f"{getattr(old, f)!r}, as in the scenario the environment was made with "
                                  "(make a new environment to change it)")
        if len(new.preview_m) != len(old.preview_m):
            raise ConfigError("options.scenario.observation.preview_m", list(new.preview_m),
                              f"{len(old.preview_m)} preview distances (the observation space is fixed)")
        self.cfg = new
        self.phys.set_config(new)
        self.preview = np.asarray(new.preview_m, float)

    # ------------------------------------------------------------------ reset / step
    def reset_slot(self, i: int, rng: np.random.Generator, episode=None) -> None:
        """Start slot ``i``'s next episode: drawn from ``rng``, or ``episode`` when already drawn from it."""
        with blas_single_thread():
            ep = self.phys.new_episode(rng) if episode is None else episode
            self.phys.reset_slot(i, ep)
        self._started(i, ep)

    def _started(self, i: int, ep) -> None:
        """The core's part of starting episode ``ep`` in slot ``i`` (the physics has started it)."""
        self._here = None
        self.steps[i] = 0
        self.travel_time[i] = 0.0
        self.length[i] = ep.length_m
        self.axle_t[i] = self.axle_load_t(i)
        self.track_class[i] = ep.track_class
        na = ep.anemometer.shape[0]
        if na > self.anem.shape[1]:
            grown = np.zeros((self.n, na, 4))
            grown[:, :self.anem.shape[1]] = self.anem
            self.anem = grown
        self.anem[i, :na], self.anem_n[i] = ep.anemometer, na
        self.episode_info[i] = {"route": ep.route.name, "route_length_m": ep.length_m,
                                "track_class": ep.track_class, "axle_load_t": float(self.axle_t[i]),
                                "wind": ep.storm}

    RESET_INFO_KEYS = ("route", "route_length_m", "track_class", "axle_load_t", "wind", "speed_kmh", "position_m",
                       "travel_time_s")

    def reset_info(self, mask: np.ndarray) -> dict:
        """The reset info of every slot (arrays over the slots; ``route`` and ``wind`` object arrays):
        :data:`RESET_INFO_KEYS`, the same keys for the single and the vector environment."""
        n = self.n
        route = np.empty(n, object)
        wind = np.empty(n, object)
        for i in range(n):
            route[i] = self.episode_info[i].get("route")
            wind[i] = self.episode_info[i].get("wind")
        return {"route": route, "route_length_m": self.length.copy(), "track_class": self.track_class.copy(),
                "axle_load_t": self.axle_t.copy(), "wind": wind, "speed_kmh": self.phys.v / KMH,
                "position_m": self.phys.x.copy(), "travel_time_s": self.travel_time.copy()}

    def axle_load_t(self, i: int) -> float:
        ep = self.phys.episodes[i]
        if ep.axle_load_t is not None:
            return float(ep.axle_load_t)
        return float(self.phys.Q0[i].reshape(4, 2).sum(axis=1).mean() / GRAVITY / 1000.0)

    @staticmethod
    def check_actions(a: np.ndarray) -> None:
        """Refuse a NaN or infinite action (before anything changes)."""
        if not np.all(np.isfinite(a)):
            bad = a[~np.isfinite(a)][0]
            raise ConfigError("action", float(bad), "a finite number in [-1, 1] (commanded speed, mapped "
                              "linearly to [0, line speed])")

    def action_to_speed(self, action: np.ndarray) -> np.ndarray:
        """Actions (n,) in [-1, 1] → commanded speeds in [0, line speed at the current position]."""
        a = np.asarray(action, dtype=np.float64).reshape(self.n)
        self.check_actions(a)
        a = np.minimum(np.maximum(a, -1.0), 1.0)
        return 0.5 * (a + 1.0) * self.here()[:, 0, 3]

    def here(self) -> np.ndarray:
        """Route state (κ, ρ, heading, line speed, permitted speed) at the train (column 0) and at the
        preview distances ahead, (n, 1 + P, 5); computed once per step."""
        if self._here is None:
            x = self.phys.x[:, None]
            self._here = self.phys.route_state(np.concatenate([x, x + self.preview[None, :]], axis=1))
        return self._here

    def step(self, action: np.ndarray, active: np.ndarray | None = None, resets=(), prefetch=()) -> StepOut:
        """One interval of the ``active`` slots (default all).  ``resets``: (slot, generator) pairs of
        inactive slots that start their next episode in this step (the vector env's autoresets), drawn on
        the physics' worker threads beside the kernels: the result is that of :meth:`reset_slot` on each
        first, then the step.  ``prefetch``: (slot, generator) pairs whose next episode is drawn there too
        but not started: in the result's ``drawn``, for a later ``reset_slot(slot, generator, episode)``."""
        ph = self.phys
        act = np.ones(self.n, bool) if active is None else np.asarray(active, bool)
        vcmd = self.action_to_speed(action)
        v_line = self.here()[:, 0, 3]
        draws = [(int(i), partial(ph.new_episode, rng), True) for i, rng in resets]
        draws += [(int(i), partial(ph.new_episode, rng), False) for i, rng in prefetch]
        if resets:
            x_before = ph.x.copy()
        with blas_single_thread():
            res = ph.step(vcmd, act, draws)
        if resets:
            idx = np.array([d[0] for d in draws if d[2]])
            for i in idx:
                self._started(i, ph.episodes[i])
            # the commanded and line speeds of the restarted slots at their new start, as if reset first
            xq = x_before
            xq[idx] = ph.x[idx]
            self._here = ph.route_state(np.concatenate([xq[:, None], xq[:, None] + self.preview[None, :]], axis=1))
            vcmd = self.action_to_speed(action)
            v_line = self._here[:, 0, 3]
        self._here = None
        cfg = self.cfg
        ci = cfg.control_interval_s
        col = 0 if cfg.criterion == "dQ_Q0" else 3
        peak = res.risk[:, col]
        excess = np.maximum(peak - cfg.limit, 0.0)
        overturned_now = res.overturned
        cost = ((peak > cfg.limit) | overturned_now).astype(np.float64)
        w = cfg.reward
        progress = res.distance / (np.maximum(v_line, 1e-6) * ci)
        if self.version >= 1:       # at most 1 per interval: the return is then exactly minus the delay
            progress = np.minimum(progress, 1.0)
        terms = {"progress": w.progress * progress,
                 "risk": -w.risk * np.where(np.isfinite(excess), excess, 1.0) / cfg.limit,
                 "excursion": -w.excursion * cost,
                 "comfort": -w.comfort * res.jerk / w.jerk_ref_ms3,
                 "overturn": -w.overturn * overturned_now.astype(np.float64)}
        if self.version >= 1:
            terms["time"] = np.full(self.n, -w.time)
        reward = sum(terms[k] for k in self.reward_terms)
        terminated = overturned_now | (res.x >= self.length)
        self.steps += act
        self.travel_time += np.where(act, ci, 0.0)
        info = self._info(res, terms, cost, vcmd)
        drawn = {d[0]: ep for d, ep in zip(draws, res.episodes) if not d[2]}
        return StepOut(self.observe(), reward, cost, terminated, info, drawn)

    def _info(self, res, terms, cost, vcmd) -> dict:
        r = res.risk
        yq = np.where(np.isfinite(r[:, 4]), r[:, 4], 0.0)
        pr = np.where(np.isfinite(r[:, 5]), r[:, 5], 0.0)
        risk = {"dQ_Q0": r[:, 0], "dQ_Q0_left": r[:, 1], "dQ_Q0_right": r[:, 2],
                "nR": np.where(np.isfinite(r[:, 3]), r[:, 3], 1.0),
                "YQ_2m": yq, "prudhomme_ratio": pr, "lifted": r[:, 6] > 0.5, "overturned": res.overturned}
        here = self.here()[:, 0]
        # the outer rail at the train's position (κ > 0 turns left: the right rail is outer)
        outer = np.where(here[:, 0] > 0.0, RIGHT_RAIL, np.where(here[:, 0] < 0.0, LEFT_RAIL, NO_OUTER_RAIL))
        return {"cost": cost, "risk": risk, "rewards": terms, "speed_kmh": res.v * 3.6,
                "commanded_kmh": vcmd * 3.6, "line_speed_kmh": here[:, 3] * 3.6, "outer_rail": outer,
                "position_m": res.x.copy(), "wind_mean_ms": res.wind_mean_ms, "wind_at_car_ms": res.wind_ms,
                "wind_gust_at_car_ms": res.gust_ms, "overturned": res.overturned.copy(),
                "travel_time_s": self.travel_time.copy()}

    # ------------------------------------------------------------------ observation
    def observe(self) -> np.ndarray:
        """The observations (n, D) float32: :meth:`observe_unclipped` clipped to the observation bounds."""
        return np.minimum(np.maximum(self.observe_unclipped(), self.obs_low), self.obs_high).astype(np.float32)

    def observe_unclipped(self) -> np.ndarray:
        """The observation entries (n, D) float64 before clipping to the bounds of
        :func:`observation_table` (what the tests check the scaling with)."""
        ph = self.phys
        x = ph.x
        here = self.here()
        line = here[:, :, 3] / V_SCALE
        kap = here[:, :, 0]
        rho = here[:, :, 1]
        cant_signed = -RAIL_SPACING_M * np.sin(rho)
        cant_rel = cant_signed * np.where(kap < 0.0, -1.0, 1.0) / CANT_SCALE
        anem = self._anemometer()
        th = here[:, 0, 2] - anem[:, 3]
        lengths = self.length
        axle = self.axle_t / AXLE_SCALE
        tc = self.track_class / 6.0
        lr = ph.last_risk
        parts = [ph.v[:, None] / V_SCALE, ph.vcmd[:, None] / V_SCALE, line, kap * KAPPA_SCALE, cant_rel,
                 anem[:, :3] / WIND_SCALE, np.sin(th)[:, None], np.cos(th)[:, None],
                 np.where(np.isfinite(lr[:, 0]), lr[:, 0], 1.5)[:, None],
                 np.where(np.isfinite(lr[:, 3]), lr[:, 3], 1.5)[:, None],
                 ph.a[:, None], tc[:, None], axle[:, None], (x / lengths)[:, None],
                 (ph.t / self.time_scale_s())[:, None]]
        return np.concatenate(parts, axis=1)

    def _anemometer(self) -> np.ndarray:
        """The reading at the current control time; beyond the record the last one is held, the rule
        the physics follows for the mean wind (the wind process table holds its last value)."""
        ph = self.phys
        ci = self.cfg.control_interval_s
        k = np.minimum(np.rint(ph.t / ci).astype(np.int64), self.anem_n - 1)
        return self.anem[np.arange(self.n), k]

    # ------------------------------------------------------------------ render
    def render_view(self, i: int, history: dict | None = None):
        from .render import RenderView
        ph = self.phys
        ep = ph.episodes[i]
        if "plan" not in self.episode_info[i]:
            xs = np.linspace(0.0, ep.length_m, 600)
            X, Y, _ = ep.route.plan(xs)
            self.episode_info[i]["plan"] = (np.asarray(X, float), np.asarray(Y, float))
        X, Y = self.episode_info[i]["plan"]
        x = float(min(max(ph.x[i], 0.0), ep.length_m))
        tx, ty, th = ep.route.plan(x)
        U, phi, u, v = ph.wind_now(i)
        here = self.here()
        kap, rho = float(here[i, 0, 0]), float(here[i, 0, 1])
        col = 0 if self.cfg.criterion == "dQ_Q0" else 3
        risk = float(ph.last_risk[i, col])
        hist = history or {}
        return RenderView(plan_x_m=X, plan_y_m=Y, route_length_m=float(ep.length_m), position_m=x,
                          train_x_m=float(tx), train_y_m=float(ty), train_heading_rad=float(th),
                          wind_to_rad=phi, wind_speed_ms=float(np.hypot(U + u, v)),
                          wind_mean_ms=U, speed_ms=float(ph.v[i]), commanded_ms=float(ph.vcmd[i]),
                          line_speed_ms=float(here[i, 0, 3]),
                          risk_value=max(risk, 0.0) if math.isfinite(risk) else 1.5, risk_limit=self.cfg.limit,
                          risk_name=self.cfg.criterion, time_s=float(ph.t[i]),
                          cost=float(risk > self.cfg.limit or ph.overturned[i]), overturned=bool(ph.overturned[i]),
                          curvature_1_m=kap, cant_m=abs(RAIL_SPACING_M * math.sin(rho)),
                          speed_history_ms=hist.get("v"), line_speed_history_ms=hist.get("vl"),
                          position_history_m=hist.get("x"))


__all__ = ["EnvCore", "observation_table", "blas_single_thread", "V_SCALE"]
