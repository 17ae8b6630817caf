"""Evaluation harness: score any policy on a fixed suite of environment scenarios.

:func:`evaluate` runs a policy — any object with a Stable-Baselines3-style
``predict(obs, state=None, episode_start=None, deterministic=True) -> (action, state)``,
or a zero-argument callable that builds one — for N episodes of every scenario of a suite
(default ``configs/eval/default.yaml``) on the native vector environment
(``gymnasium.make_vec(..., vectorization_mode="vector_entry_point")``), and
:func:`write_results` writes ``metrics.json``, ``episodes.csv`` and ``comparison.png``;
:func:`write_runs` writes several runs (one folder each, the same bytes) with the
``comparison.md`` / ``comparison.png`` of all of them (``hsr-gym evaluate --agent A --agent B``).
This module does not import :mod:`hsr_gym.agents`; ``hsr-gym evaluate`` (the command in
:mod:`hsr_gym.agents.commands`) resolves agent names and calls it.

Episodes.  Episode j of scenario s is the first episode of a sub-environment seeded with
:func:`episode_seed` (seed, s, j) — the same episodes for every agent, whatever the worker
count.  The episodes of a scenario run in fixed blocks of at most :data:`BLOCK` (one vector
environment per block, one sub-environment per episode); a block ends when all its
episodes have ended (a sub-environment that ends early auto-resets and runs on, ignored).
Blocks are the unit of work of ``workers`` processes; results are merged in the order
(scenario, episode), so ``metrics.json`` is byte-identical across runs and worker counts.

Metrics (docs/baselines.md, *Metrics*), per scenario and over all episodes (``overall``):

* ``mean_travel_time_s``, ``p95_travel_time_s`` — the environment's ``travel_time_s`` at
  the end of the episode (whole control intervals), over the episodes that did not
  overturn; an episode cut by the time limit counts with its elapsed time (a lower bound);
* ``mean_delay_s`` — the mean over the same episodes of travel time minus the episode's
  minimum running time (:func:`minimum_running_times`: the environment's own train
  dynamics commanded to the line speed, under the ATP and traction limits, no wind
  restriction), so a line-speed policy has a delay of exactly 0;
* ``excursion_rate_per_km`` — intervals with an excursion (``info["cost"]`` = 1: the
  criterion above its limit, or an overturn) per km run (all episodes);
* ``overturns`` — episodes that ended with an overturn;
* ``mean_reward`` — the mean episode return (sum of the rewards);
* ``peak_risk`` — the largest interval peak of the criterion (``info["risk"]``);
* ``episodes``; also ``finished``, ``truncated``, ``episodes_with_excursion``,
  ``excursion_intervals``, ``distance_km``.
"""
from __future__ import annotations

import copy
import csv
import hashlib
import io
import json
import math
import os
import re
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Callable, Mapping, Sequence

import numpy as np

from .errors import ConfigError
from .io import atomic_output_dir, json_text

ENV_ID = "hsr_gym/CrosswindSpeed-v1"
BLOCK = 32                  #: most episodes of one block (one vector environment); fixed, so results do not
                            #: depend on the worker count
MAX_EPISODES = 10_000       #: most episodes per scenario
MAX_WORKERS = 64
SUITE_KEYS = ("name", "description", "scenarios")
METRIC_KEYS = ("mean_travel_time_s", "p95_travel_time_s", "mean_delay_s", "excursion_rate_per_km", "overturns",
               "mean_reward", "peak_risk", "episodes", "finished", "truncated", "episodes_with_excursion",
               "excursion_intervals", "distance_km")
#: episodes.csv columns, in order
EPISODE_COLUMNS = ("scenario", "episode", "seed", "outcome", "travel_time_s", "min_running_time_s", "delay_s",
                   "min_running_time_continuous_s", "steps", "distance_km", "excursion_intervals", "overturned",
                   "return", "peak_risk", "route_length_m", "track_class", "axle_load_t", "max_wind_mean_ms",
                   "max_gust_at_car_ms", "all_finite")
_NAME_RE = re.compile(r"^[A-Za-z0-9][A-Za-z0-9_.-]*$")


# =========================================================================== suite


@dataclass(frozen=True)
class SuiteScenario:
    """One scenario of a suite: a mapping merged over the default environment config."""

    name: str
    description: str
    mapping: dict


@dataclass(frozen=True)
class Suite:
    name: str
    description: str
    scenarios: tuple[SuiteScenario, ...]
    source: str | None = field(default=None, compare=False)

    @property
    def sha256(self) -> str:
        """Hash of the suite's content (name, scenarios), independent of where the file lies."""
        text = json.dumps({"name": self.name, "scenarios": [[s.name, s.mapping] for s in self.scenarios]},
                          sort_keys=True, separators=(",", ":"), default=str)
        return hashlib.sha256(text.encode()).hexdigest()


def load_suite(suite: Any = None) -> Suite:
    """A suite: None (``configs/eval/default.yaml``), a bundled name of ``configs/eval/``, a YAML path or a
    mapping ``{name, description, scenarios: [env scenario mappings, each with a name]}``.  Every scenario
    is parsed as an environment config here: an unknown or bad key → ConfigError naming
    ``scenarios[i].<field>``."""
    from .envs.config import load_config
    from .params._validate import check_keys, load_yaml
    from .params.paths import bundled, known_names
    if suite is None or isinstance(suite, (str, Path)):
        name = "default" if suite is None else str(suite)
        allowed = "a bundled suite (" + ", ".join(known_names("eval")) + ") or an existing YAML file"
        try:
            p = bundled("eval", name)
        except ConfigError:                 # an unknown bare name: the field is the suite
            raise ConfigError("suite", name, allowed) from None
        if not p.is_file():
            raise ConfigError("suite", name, allowed)
        d, src = load_yaml(p), str(p)
    elif isinstance(suite, Mapping):
        d, src = dict(suite), None
    else:
        raise ConfigError("suite", type(suite).__name__, "None, a suite name, a YAML path or a mapping")
    check_keys("", d, ("name", "scenarios"), ("description",), source=src)
    if not isinstance(d["name"], str) or not _NAME_RE.match(d["name"]):
        raise ConfigError("name", d["name"], "a name of letters, digits, '_', '-', '.'", src)
    sc = d["scenarios"]
    if not isinstance(sc, list) or not sc:
        raise ConfigError("scenarios", sc, "a non-empty list of environment scenario mappings", src)
    out, seen = [], set()
    for i, m in enumerate(sc):
        f = f"scenarios[{i}]"
        if not isinstance(m, Mapping):
            raise ConfigError(f, m, "an environment scenario mapping (docs/environment.md, Scenarios) with a name",
                              src)
        name = m.get("name")
        if not isinstance(name, str) or not _NAME_RE.match(name):
            raise ConfigError(f"{f}.name", name, "a name of letters, digits, '_', '-', '.'", src)
        if name in seen:
            raise ConfigError(f"{f}.name", name, "a name not used by another scenario of the suite", src)
        seen.add(name)
        try:
            load_config(dict(m), src)
        except ConfigError as e:
            raise ConfigError(f"{f}.{e.field}", e.value, e.allowed, src) from None
        desc = m.get("description", "")
        out.append(SuiteScenario(name, desc if isinstance(desc, str) else str(desc), copy.deepcopy(dict(m))))
    desc = d.get("description", "")
    return Suite(d["name"], desc if isinstance(desc, str) else str(desc), tuple(out), src)


def episode_seed(seed: int, scenario_index: int, episode: int) -> int:
    """Seed of episode ``episode`` of scenario ``scenario_index`` (a 63-bit integer from
    ``SeedSequence(seed, spawn_key=(scenario_index, episode))``): independent of the episode
    count, the block and the worker that runs it."""
    w = np.random.SeedSequence(int(seed), spawn_key=(int(scenario_index), int(episode))).generate_state(2, np.uint32)
    return int((int(w[0]) << 31) ^ int(w[1])) & (2 ** 63 - 1)


# =========================================================================== minimum running time


def minimum_running_times(rt: np.ndarray, rt_x0: np.ndarray, rt_n: np.ndarray, route_dx_m: float,
                          length_m: np.ndarray, v0_ms: np.ndarray, dynamics, control_interval_s: float,
                          n_knots: int, h_knot_s: float, max_intervals: int = 100_000) -> tuple[np.ndarray, np.ndarray]:
    """Minimum running time of each route: the environment's speed controller
    (``hsr_gym.envs._kernels.speed_knots``, the kernel every step runs) commanded to the line
    speed at the start of every control interval (the action +1), from the episode's initial
    speed, under the ATP permitted speed (route table column 4) and the traction, power and
    jerk limits, with no wind restriction.

    Inputs per route b (batched): the route table ``rt[b]`` (rows (κ, ρ, heading, line speed,
    permitted speed) on the grid ``rt_x0[b] + i route_dx_m``, ``rt_n[b]`` rows), the length and
    the initial speed.  Returns (the time in whole control intervals until the car-body centre
    passes the end — the environment's clock, the one ``travel_time_s`` counts —, the
    continuous crossing time within the last knot) [s]; NaN where the end is not reached in
    ``max_intervals``.
    """
    from .envs._kernels import speed_knots
    rt = np.ascontiguousarray(rt, dtype=np.float64)
    m = rt.shape[0]
    x0 = np.ascontiguousarray(rt_x0, dtype=np.float64).reshape(m)
    nrow = np.ascontiguousarray(rt_n, dtype=np.int64).reshape(m)
    L = np.asarray(length_m, dtype=np.float64).reshape(m)
    x = np.zeros(m)
    v = np.array(v0_ms, dtype=np.float64).reshape(m)
    a = np.zeros(m)
    nk = int(n_knots)
    kv, ka, kx = np.zeros((m, nk + 1)), np.zeros((m, nk + 1)), np.zeros((m, nk + 1))
    t_int = np.full(m, np.nan)
    t_cont = np.full(m, np.nan)
    c = dynamics
    rows = np.arange(m)
    for k in range(int(max_intervals)):
        live = np.isnan(t_int)
        if not live.any():
            break
        # the line speed at the train, interpolated as the environment's route lookup does
        u = np.minimum(np.maximum((x - x0) / route_dx_m, 0.0), (nrow - 1).astype(np.float64))
        i = np.minimum(u.astype(np.intp), nrow - 2)
        w = u - i
        vcmd = rt[rows, i, 3] * (1.0 - w) + rt[rows, i + 1, 3] * w
        speed_knots(v, a, x, vcmd, rt, x0, float(route_dx_m), nrow, nk, float(h_knot_s), c.max_accel_ms2,
                    c.power_per_mass_W_kg, c.resistance_a_ms2, c.resistance_b_1_s, c.resistance_c_1_m,
                    c.service_brake_ms2, c.jerk_limit_ms3, c.tracking_time_s, kv, ka, kx)
        crossed = live & (kx[:, -1] >= L)
        for b in np.flatnonzero(crossed):
            t_int[b] = (k + 1) * control_interval_s
            j = int(np.argmax(kx[b, 1:] >= L[b]))           # the knot within which x passes L
            xj, vj, aj = kx[b, j], kv[b, j], ka[b, j]
            d = L[b] - xj
            if d <= 0.0:
                tau = 0.0
            elif abs(aj) * h_knot_s < 1e-12 * max(vj, 1e-12):
                tau = d / vj
            else:   # xj + vj τ + aj τ²/2 = L, the root in (0, h]
                disc = max(vj * vj + 2.0 * aj * d, 0.0)
                tau = 2.0 * d / (vj + math.sqrt(disc))
            t_cont[b] = k * control_interval_s + j * h_knot_s + tau
        x, v, a = kx[:, -1].copy(), kv[:, -1].copy(), ka[:, -1].copy()
    return t_int, t_cont


def _episodes_of(env) -> list:
    """The episodes the vector environment's sub-environments run now (route, route table, initial
    speed) — the one place the harness reads the environment's internals."""
    ph = env.unwrapped._core.phys
    return [ph.episodes[i] for i in range(env.num_envs)]


def _min_times_of(env, max_intervals: int) -> tuple[np.ndarray, np.ndarray]:
    from .envs.episode import ROUTE_DX_M
    eps = _episodes_of(env)
    ph = env.unwrapped._core.phys
    cfg = env.unwrapped.config
    rows = max(e.rt.shape[0] for e in eps)
    rt = np.zeros((len(eps), rows, 5))
    for b, e in enumerate(eps):
        rt[b, :e.rt.shape[0]] = e.rt
    return minimum_running_times(rt, np.array([e.rt_x0 for e in eps]), np.array([e.rt.shape[0] for e in eps]),
                                 ROUTE_DX_M, np.array([e.length_m for e in eps]), np.array([e.v0_ms for e in eps]),
                                 cfg.dynamics, cfg.control_interval_s, ph.n_knots, ph.h_knot, max_intervals)


# =========================================================================== running


@dataclass(frozen=True)
class Block:
    """A unit of work: episodes of one scenario run side by side in one vector environment, the
    sub-environment of each seeded with its seed (``reset(seed=[...])``)."""

    scenario_index: int
    scenario: str
    mapping: dict
    source: str | None
    episodes: tuple[int, ...]
    seeds: tuple[int, ...]


def _finite(info: Mapping, live: np.ndarray) -> np.ndarray:
    """Per slot: every float value of ``info`` finite (the live slots matter)."""
    ok = np.ones(live.shape[0], bool)
    for k, v in info.items():
        if k.startswith("_"):
            continue
        if isinstance(v, Mapping):
            ok &= _finite(v, live)
            continue
        a = np.asarray(v)
        if a.dtype.kind in "fc" and a.shape[:1] == live.shape:
            ok &= np.isfinite(a.reshape(a.shape[0], -1)).all(axis=1)
    return ok


def _make_agent(agent):
    """A fresh agent for one block: ``agent()`` for a factory, else a deep copy (so a block never sees
    another block's state and the result does not depend on which blocks a process ran before)."""
    if not hasattr(agent, "predict") and callable(agent):
        return agent()
    return copy.deepcopy(agent)


def _check_agent(agent, n: int, obs_space) -> None:
    if not hasattr(agent, "predict"):
        raise ConfigError("agent", type(agent).__name__, "an object with predict(obs, state, episode_start, "
                          "deterministic) or a callable returning one")
    space = getattr(agent, "observation_space", None)
    shape = getattr(space, "shape", None)
    if shape is not None and tuple(shape) != tuple(obs_space.shape):
        raise ConfigError("agent", f"a policy for observations of shape {tuple(shape)}",
                          f"a policy for this environment's observations, shape {tuple(obs_space.shape)}")


def episode_end(info: Mapping, b: int, terminated: bool, control_interval_s: float) -> dict:
    """How sub-environment ``b``'s episode ended, from the step ``info`` of the vector env that ended it:
    travel time, overturned, outcome (``overturned`` / ``finished`` / ``truncated``), control intervals
    run and position.  The one record of an episode's end for the harness and the demo."""
    over = bool(info["overturned"][b])
    t = float(info["travel_time_s"][b])
    return {"travel_time_s": t, "overturned": over,
            "outcome": "overturned" if over else ("finished" if terminated else "truncated"),
            "steps": int(round(t / control_interval_s)), "position_m": float(info["position_m"][b])}


class EpisodeTally:
    """The per-episode sums and maxima of n sub-environments side by side (one episode each), and each
    episode's row of ``episodes.csv``: the one bookkeeping of the harness and the demo."""

    def __init__(self, obs: np.ndarray, criterion: str, control_interval_s: float):
        n = obs.shape[0]
        self.criterion, self.dt = criterion, float(control_interval_s)
        self.ret = np.zeros(n)
        self.exc = np.zeros(n, np.int64)
        self.peak = np.full(n, -np.inf)
        self.wmax = np.zeros(n)
        self.gmax = np.zeros(n)
        self.finite = np.isfinite(obs).all(axis=1)
        self.done = np.zeros(n, bool)
        self.final: list[dict | None] = [None] * n

    def step(self, obs, rew, term, trunc, info) -> np.ndarray:
        """Count one vector step for the live slots; returns the slots whose episode ended in it."""
        live = ~self.done
        self.ret += np.where(live, rew, 0.0)
        self.exc += (live & (np.asarray(info["cost"], dtype=np.float64) > 0.0)).astype(np.int64)
        pk = np.asarray(info["risk"][self.criterion], dtype=np.float64)
        self.peak = np.where(live, np.maximum(self.peak, pk), self.peak)
        self.wmax = np.where(live, np.maximum(self.wmax, info["wind_mean_ms"]), self.wmax)
        self.gmax = np.where(live, np.maximum(self.gmax, info["wind_gust_at_car_ms"]), self.gmax)
        self.finite &= ~live | (np.isfinite(obs).all(axis=1) & np.isfinite(rew) & _finite(info, live))
        ended = np.flatnonzero((term | trunc) & live)
        for b in ended:
            self.final[b] = episode_end(info, b, bool(term[b]), self.dt)
        self.done[ended] = True
        return ended

    def row(self, b: int, info0: Mapping, t_min: np.ndarray, t_cont: np.ndarray) -> dict:
        """Slot ``b``'s episode as a row (``info0`` the reset info, t_min / t_cont the minimum running times)."""
        f = self.final[b]
        L = float(info0["route_length_m"][b])
        return {"outcome": f["outcome"], "travel_time_s": f["travel_time_s"], "min_running_time_s": float(t_min[b]),
                "delay_s": f["travel_time_s"] - float(t_min[b]) if not f["overturned"] else math.nan,
                "min_running_time_continuous_s": float(t_cont[b]), "steps": f["steps"],
                "distance_km": min(max(f["position_m"], 0.0), L) / 1000.0, "excursion_intervals": int(self.exc[b]),
                "overturned": f["overturned"], "return": float(self.ret[b]), "peak_risk": float(self.peak[b]),
                "route_length_m": L, "track_class": int(info0["track_class"][b]),
                "axle_load_t": float(info0["axle_load_t"][b]), "max_wind_mean_ms": float(self.wmax[b]),
                "max_gust_at_car_ms": float(self.gmax[b]), "all_finite": bool(self.finite[b])}


def _run_block(block: Block, agent, threads: int, on_episode: Callable[[], None] | None = None) -> list[dict]:
    """Run one block (its episodes side by side in one vector environment); one row per episode."""
    import gymnasium as gym

    import hsr_gym  # noqa: F401  (registers the environments in a spawned worker)
    n = len(block.episodes)
    env = gym.make_vec(ENV_ID, num_envs=n, vectorization_mode="vector_entry_point",
                       config=block.mapping, threads=threads)
    try:
        pol = _make_agent(agent)
        _check_agent(pol, n, env.single_observation_space)
        cfg = env.unwrapped.config
        crit = cfg.criterion
        steps_limit = env.unwrapped.max_episode_steps
        obs, info0 = env.reset(seed=list(block.seeds))
        t_min, t_cont = _min_times_of(env, 100_000)
        tally = EpisodeTally(obs, crit, cfg.control_interval_s)
        state = None
        episode_start = np.ones(n, bool)
        needs_reset = np.zeros(n, bool)
        steps = 0
        while not tally.done.all():
            action, state = pol.predict(obs, state=state, episode_start=episode_start, deterministic=True)
            a = np.asarray(action, dtype=np.float32)
            if a.size != n:
                raise ConfigError("agent", f"predict returned an action of shape {a.shape}",
                                  f"actions of shape ({n}, 1) for a batch of {n} observations")
            resetting = needs_reset
            obs, r, term, trunc, info = env.step(a.reshape(n, 1))
            steps += 1
            for _ in tally.step(obs, r, term, trunc, info):
                if on_episode is not None:
                    on_episode()
            needs_reset = term | trunc
            episode_start = resetting.copy()
            if steps > (steps_limit or 100_000) + 2:     # pragma: no cover - the time limit ends every episode
                raise RuntimeError("an episode did not end within the time limit")
        return [{"scenario": block.scenario, "scenario_index": block.scenario_index, "episode": block.episodes[b],
                 "seed": block.seeds[b], **tally.row(b, info0, t_min, t_cont), "_slot_steps": steps * n}
                for b in range(n)]
    finally:
        env.close()


def _worker(args):
    block, agent, threads = args
    return _run_block(block, agent, threads)


def _blocks(suite: Suite, episodes: int, seed: int) -> list[Block]:
    out = []
    for s, sc in enumerate(suite.scenarios):
        for j0 in range(0, episodes, BLOCK):
            eps = tuple(range(j0, min(j0 + BLOCK, episodes)))
            out.append(Block(s, sc.name, sc.mapping, suite.source, eps, tuple(episode_seed(seed, s, j) for j in eps)))
    return out


def run_blocks(blocks: Sequence[Block], agent, *, workers: int = 1, progress: str | None = None) \
        -> tuple[list[dict], int]:
    """Run ``blocks`` (in this process, or spread over ``workers`` spawned processes) with ``agent`` (an
    object with ``predict``, deep-copied per block, or a zero-argument factory called per block); returns
    (one row an episode, in the order of the blocks, the sub-environment steps stepped).  ``progress``:
    the description of a tqdm bar (None: no bar)."""
    from .params._validate import check_int
    check_int("workers", workers, 1, MAX_WORKERS)
    threads = min(2, max(1, (os.cpu_count() or 1) // workers))
    bar = None
    if progress:
        from tqdm import tqdm
        bar = tqdm(total=sum(len(b.episodes) for b in blocks), desc=progress, unit="episode")
    results: list[list[dict]] = [[] for _ in blocks]
    try:
        if workers == 1 or len(blocks) == 1:
            tick = (lambda: bar.update(1)) if bar is not None else None
            for k, b in enumerate(blocks):
                results[k] = _run_block(b, agent, threads, tick)
        else:
            import multiprocessing as mp
            from concurrent.futures import ProcessPoolExecutor, as_completed
            with ProcessPoolExecutor(max_workers=min(workers, len(blocks)),
                                     mp_context=mp.get_context("spawn")) as ex:
                futs = {ex.submit(_worker, (b, agent, threads)): k for k, b in enumerate(blocks)}
                for fut in as_completed(futs):
                    k = futs[fut]
                    results[k] = fut.result()
                    if bar is not None:
                        bar.update(len(blocks[k].episodes))
    finally:
        if bar is not None:
            bar.close()
    slot_steps = sum(rs[0]["_slot_steps"] for rs in results if rs)
    rows = [r for rs in results for r in rs]
    for r in rows:
        del r["_slot_steps"]
    return rows, slot_steps


@dataclass
class EvaluationResult:
    """What :func:`evaluate` gives: ``metrics`` (the content of metrics.json), ``episodes`` (one row an
    episode, in the order (scenario, episode)), the wall time and the slot-steps stepped."""

    metrics: dict
    episodes: list[dict]
    wall_s: float
    slot_steps: int


def evaluate(agent, *, suite: Any = None, episodes: int = 20, seed: int = 0, workers: int = 1,
             agent_name: str | None = None, progress: bool = False) -> EvaluationResult:
    """Run ``agent`` on every scenario of ``suite`` (module docstring).

    ``agent``: an object with ``predict`` (deep-copied for every block) or a picklable zero-argument
    callable returning one (called once per block; use it for ``workers`` > 1 when the agent does not
    pickle).  ``workers`` > 1 runs blocks in that many spawned processes; the results do not depend on it.
    """
    from .params._validate import check_int
    check_int("episodes", episodes, 1, MAX_EPISODES)
    check_int("seed", seed, 0, 2 ** 63 - 1)
    check_int("workers", workers, 1, MAX_WORKERS)
    if not hasattr(agent, "predict") and not callable(agent):
        raise ConfigError("agent", type(agent).__name__, "an object with predict(obs, state, episode_start, "
                          "deterministic) or a callable returning one")
    s = suite if isinstance(suite, Suite) else load_suite(suite)
    blocks = _blocks(s, episodes, seed)
    name = agent_name or getattr(agent, "name", None) or type(agent).__name__
    t0 = time.perf_counter()
    rows, slot_steps = run_blocks(blocks, agent, workers=workers, progress=f"evaluate {name}" if progress else None)
    wall = time.perf_counter() - t0
    rows.sort(key=lambda r: (r["scenario_index"], r["episode"]))
    metrics = {"agent": name, "suite": s.name, "suite_sha256": s.sha256, "episodes_per_scenario": episodes,
               "seed": seed, "env_id": ENV_ID, "overall": summarize(rows),
               "scenarios": [{"name": sc.name, **summarize([r for r in rows if r["scenario_index"] == i])}
                             for i, sc in enumerate(s.scenarios)]}
    from . import __version__
    metrics["hsr_gym_version"] = __version__
    return EvaluationResult(metrics, rows, wall, slot_steps)


def summarize(rows: Sequence[Mapping]) -> dict:
    """The metrics of a set of episode rows (module docstring); None where undefined (e.g. no episode
    that did not overturn)."""
    travel = np.array([r["travel_time_s"] for r in rows if not r["overturned"]], dtype=np.float64)
    delay = np.array([r["delay_s"] for r in rows if not r["overturned"]], dtype=np.float64)
    dist = float(sum(r["distance_km"] for r in rows))
    exc = int(sum(r["excursion_intervals"] for r in rows))
    out = {"mean_travel_time_s": float(np.mean(travel)) if travel.size else None,
           "p95_travel_time_s": float(np.percentile(travel, 95)) if travel.size else None,
           "mean_delay_s": float(np.mean(delay)) if delay.size and np.all(np.isfinite(delay)) else None,
           "excursion_rate_per_km": exc / dist if dist > 0 else None,
           "overturns": int(sum(bool(r["overturned"]) for r in rows)),
           "mean_reward": float(np.mean([r["return"] for r in rows])) if rows else None,
           "peak_risk": float(max(r["peak_risk"] for r in rows)) if rows else None,
           "episodes": len(rows),
           "finished": int(sum(r["outcome"] == "finished" for r in rows)),
           "truncated": int(sum(r["outcome"] == "truncated" for r in rows)),
           "episodes_with_excursion": int(sum(r["excursion_intervals"] > 0 for r in rows)),
           "excursion_intervals": exc,
           "distance_km": dist}
    return out


# =========================================================================== output


def metrics_json(metrics: Mapping) -> str:
    """The text of metrics.json: strict JSON by the package's one writer (:func:`hsr_gym.io.json_text`:
    a non-finite value is ``null`` with a sibling ``"<key>_is_inf"`` / ``"<key>_is_nan"``)."""
    return json_text(dict(metrics))


def episodes_csv(rows: Sequence[Mapping]) -> str:
    """The text of episodes.csv: :data:`EPISODE_COLUMNS`, floats in full precision (repr)."""
    buf = io.StringIO()
    w = csv.writer(buf, lineterminator="\n")
    w.writerow(EPISODE_COLUMNS)
    for r in rows:
        w.writerow(["" if isinstance(r[c], float) and not math.isfinite(r[c]) else
                    (int(r[c]) if isinstance(r[c], bool) else r[c]) for c in EPISODE_COLUMNS])
    return buf.getvalue()


def _write_run_files(result: EvaluationResult, folder: Path, plot: bool = True) -> None:
    """``metrics.json``, ``episodes.csv`` (and ``comparison.png``) of one run into the existing ``folder``."""
    (folder / "metrics.json").write_text(metrics_json(result.metrics), encoding="utf-8")
    (folder / "episodes.csv").write_text(episodes_csv(result.episodes), encoding="utf-8")
    if plot:
        plot_comparison([result.metrics], [result.metrics["agent"]], folder / "comparison.png")


def write_results(result: EvaluationResult, out_dir: str | os.PathLike, *, overwrite: bool = False,
                  plot: bool = True) -> Path:
    """Write ``metrics.json``, ``episodes.csv`` and ``comparison.png`` into ``out_dir`` (written into a
    temporary folder beside it, then renamed into place)."""
    with atomic_output_dir(out_dir, overwrite) as tmp:
        _write_run_files(result, tmp, plot)
    return Path(out_dir)


def run_folder_names(specs: Sequence[str]) -> list[str]:
    """A folder name per agent spec for a multi-agent run: the spec with ``:`` and ``/`` as ``-``, a path
    argument by its file name without the suffix (``ppo:agents/policies/x.zip`` → ``ppo-x``, a bare
    ``tables/my.yaml`` → ``my``), other characters than letters, digits, ``_ . -`` as ``_``; a name
    taken by an earlier spec gets ``-2``, ``-3``, ..."""
    out: list[str] = []
    for spec in specs:
        s = str(spec).strip()
        name, sep, arg = s.partition(":")
        if s.endswith((".yaml", ".yml")) and not sep:
            base = Path(s).stem
        elif sep and ("/" in arg or os.sep in arg or arg.endswith((".zip", ".yaml", ".yml", ".json"))):
            base = f"{name}-{Path(arg).stem}"
        else:
            base = s.replace(":", "-").replace("/", "-")
        base = re.sub(r"[^A-Za-z0-9_.-]", "_", base).strip(".") or "agent"
        cand, k = base, 2
        while cand in out:
            cand, k = f"{base}-{k}", k + 1
        out.append(cand)
    return out


def write_comparison_files(runs: Sequence[Mapping], labels: Sequence[str], folder: str | os.PathLike) -> str:
    """``comparison.md`` (:func:`format_comparison` of :func:`comparison_table`) and ``comparison.png``
    (:func:`plot_comparison`) of ``runs`` into the existing ``folder``; returns the table's text."""
    text = format_comparison(comparison_table(runs, labels))
    folder = Path(folder)
    (folder / "comparison.md").write_text(text + "\n", encoding="utf-8")
    plot_comparison(runs, labels, folder / "comparison.png")
    return text


def write_runs_into(results: Sequence[EvaluationResult], folder: str | os.PathLike,
                    names: Sequence[str] | None = None) -> str:
    """Write several runs (of the same suite, episode count and seed) into the existing ``folder``:
    ``<name>/metrics.json``, ``<name>/episodes.csv``, ``<name>/comparison.png`` per run — the files
    :func:`write_results` writes for that run alone, byte for byte — and ``comparison.md`` and
    ``comparison.png`` of all of them (labelled by each run's agent name).  ``names``: the subfolders
    (default :func:`run_folder_names` of the agent names).  Returns the comparison table's text."""
    folder = Path(folder)
    labels = [str(r.metrics["agent"]) for r in results]
    names = run_folder_names(labels) if names is None else list(names)
    if len(names) != len(results) or len(set(names)) != len(names):
        raise ConfigError("names", names, f"{len(results)} distinct folder names, one per run")
    for r, nm in zip(results, names):
        sub = folder / nm
        sub.mkdir()
        _write_run_files(r, sub)
    return write_comparison_files([r.metrics for r in results], labels, folder)


def write_runs(results: Sequence[EvaluationResult], out_dir: str | os.PathLike, *,
               names: Sequence[str] | None = None, overwrite: bool = False) -> Path:
    """:func:`write_runs_into` a new folder ``out_dir``, all at once (:func:`~hsr_gym.io.atomic_output_dir`)."""
    with atomic_output_dir(out_dir, overwrite) as tmp:
        write_runs_into(results, tmp, names)
    return Path(out_dir)


# =========================================================================== comparison

#: (metric key, axis label) of the comparison figure's panels
PLOT_METRICS = (("mean_delay_s", "mean delay [s]"), ("p95_travel_time_s", "p95 travel time [s]"),
                ("excursion_rate_per_km", "excursions per km"), ("overturns", "overturns"))


def load_metrics(run_dir: str | os.PathLike) -> dict:
    """``DIR/metrics.json`` of an evaluation run."""
    p = Path(run_dir) / "metrics.json"
    if not p.is_file():
        raise ConfigError("compare", os.fspath(run_dir), "a folder written by 'hsr-gym evaluate' (with metrics.json)")
    try:
        d = json.loads(p.read_text(encoding="utf-8"))
    except json.JSONDecodeError as e:
        raise ConfigError("compare", os.fspath(p), f"valid JSON ({e.msg})") from None
    if not isinstance(d, dict) or "overall" not in d or "scenarios" not in d:
        raise ConfigError("compare", os.fspath(p), "metrics.json of 'hsr-gym evaluate' (keys overall, scenarios)")
    return d


def comparison_table(runs: Sequence[Mapping], labels: Sequence[str]) -> list[dict]:
    """One row per (scenario or 'overall', run): the metrics side by side."""
    names = ["overall"] + [s["name"] for s in runs[0]["scenarios"]]
    out = []
    for nm in names:
        for lab, m in zip(labels, runs):
            if nm == "overall":
                d = m["overall"]
            else:
                d = next((s for s in m["scenarios"] if s["name"] == nm), None)
                if d is None:
                    continue
            out.append({"scenario": nm, "run": lab, **{k: d.get(k) for k in METRIC_KEYS}})
    return out


def format_comparison(rows: Sequence[Mapping]) -> str:
    """A Markdown table of :func:`comparison_table` rows."""
    head = ("scenario", "run", "mean travel [s]", "p95 travel [s]", "mean delay [s]", "excursions/km", "overturns",
            "episodes w/ excursion", "mean reward", "peak risk", "episodes")
    keys = ("mean_travel_time_s", "p95_travel_time_s", "mean_delay_s", "excursion_rate_per_km", "overturns",
            "episodes_with_excursion", "mean_reward", "peak_risk", "episodes")
    fmt = {"mean_travel_time_s": ".1f", "p95_travel_time_s": ".1f", "mean_delay_s": ".1f",
           "excursion_rate_per_km": ".4f", "mean_reward": ".1f", "peak_risk": ".3f"}

    def cell(k, v):
        if v is None:
            return "–"
        return format(v, fmt[k]) if k in fmt else str(v)
    lines = ["| " + " | ".join(head) + " |", "|" + "---|" * len(head)]
    for r in rows:
        lines.append("| " + " | ".join([str(r["scenario"]), str(r["run"])] + [cell(k, r[k]) for k in keys]) + " |")
    return "\n".join(lines)


def plot_comparison(runs: Sequence[Mapping], labels: Sequence[str], path: str | os.PathLike) -> None:
    """Grouped bars per scenario (and overall), one bar per run, for :data:`PLOT_METRICS`."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    names = ["overall"] + [s["name"] for s in runs[0]["scenarios"]]
    fig, axes = plt.subplots(len(PLOT_METRICS), 1, figsize=(max(8.0, 1.1 * len(names) + 2), 2.4 * len(PLOT_METRICS)),
                             sharex=True)
    x = np.arange(len(names))
    width = 0.8 / max(len(runs), 1)
    for ax, (key, lab) in zip(np.atleast_1d(axes), PLOT_METRICS):
        for j, (m, run_lab) in enumerate(zip(runs, labels)):
            vals = []
            for nm in names:
                d = m["overall"] if nm == "overall" else next((s for s in m["scenarios"] if s["name"] == nm), {})
                v = d.get(key)
                vals.append(np.nan if v is None else float(v))
            ax.bar(x - 0.4 + width * (j + 0.5), vals, width, label=run_lab)
        ax.set_ylabel(lab)
        ax.grid(axis="y", alpha=0.3)
    axes[0].legend(fontsize=8, ncol=min(len(runs), 4))
    axes[-1].set_xticks(x)
    axes[-1].set_xticklabels(names, rotation=20, ha="right")
    axes[0].set_title(f"{runs[0].get('suite', '')} suite, {runs[0].get('episodes_per_scenario', '?')} episodes a "
                      f"scenario, seed {runs[0].get('seed', '?')}")
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def format_metrics(metrics: Mapping) -> str:
    """The metrics of one run as a Markdown table (scenarios and overall)."""
    return format_comparison(comparison_table([metrics], [metrics["agent"]]))


__all__ = ["evaluate", "EvaluationResult", "Block", "run_blocks", "load_suite", "Suite", "SuiteScenario", "episode_seed",
           "minimum_running_times", "summarize", "write_results", "write_runs", "write_runs_into",
           "write_comparison_files", "run_folder_names", "metrics_json", "episodes_csv", "load_metrics",
           "comparison_table", "format_comparison", "format_metrics", "plot_comparison", "BLOCK", "METRIC_KEYS", "EPISODE_COLUMNS", "ENV_ID"]
