"""``hsr-gym demo``: the baselines and the shipped policy on one storm episode, a short suite run, a report.

::

    hsr-gym demo --out runs/demo [--policy PATH | --no-policy] [--seed S] [--overwrite]

What it does (docs/demo.md):

1. **Agents**: the line speed (``constant:1.0``), every wind-alarm rule table of
   ``configs/agents/`` (``wind-alarm:NAME``), the envelope agent (``envelope``, reading the shipped
   table ``configs/agents/envelope/env_agent.yaml``, which is computed already) and the shipped
   policy (``ppo:PATH``, :data:`DEFAULT_POLICY` unless ``--policy``), all made by
   :func:`hsr_gym.agents.make_agent`.  When the default policy file is not there, or
   Stable-Baselines3 is not installed (the ``rl`` extra), the demo runs without it and says so on
   stdout and in the report; an explicit ``--policy`` that is missing or not a policy zip is bad
   input (ConfigError, exit status 2, nothing written).
2. **One storm episode** (``--scenario``, default ``configs/envs/storm.yaml``: a storm front in every
   episode): every agent drives the same episode — episode 0 of the one-scenario suite made of the
   scenario, seed ``--seed``, so ``hsr-gym evaluate --suite <that suite> --episodes 1 --seed S``
   scores the same episode — side by side in one native vector environment (one sub-environment
   per agent, all seeded alike).  Per control interval it records the speed, the commanded and
   line speed, the envelope table's safe speed at the train for the true mean wind, the wind, the
   anemometer, the criterion's peak and the excursion flag (``episode.csv``); per agent the
   harness's episode metrics (travel and minimum running time, delay, excursion intervals, return,
   peak risk; ``episode.json``), computed as :mod:`hsr_gym.evaluation` computes them.
3. **A short suite run**: every agent on ``--suite-episodes`` episodes of each scenario of the
   evaluation suite (:func:`hsr_gym.evaluation.evaluate`, written by
   :func:`hsr_gym.evaluation.write_runs_into` into ``suite/``, as ``hsr-gym evaluate --agent A
   --agent B ...`` writes them).
4. **An animation** (``animation.gif``, Pillow): the environment's ``rgb_array`` frames of the
   shipped policy on the storm episode (of the envelope agent when there is no policy), at most
   ``--gif-frames`` frames evenly spread over the episode, ``--gif-fps`` frames a second.
5. ``report.md`` with the figures (``speed_profiles.png``, ``risk_traces.png``,
   ``suite/comparison.png``), the episode table, the suite table and the animation.

Everything is written into a temporary folder beside ``--out`` and renamed into place at the end
(:func:`hsr_gym.io.atomic_output_dir`).  With the defaults: under a minute on a quiet 2-core machine
once the numba kernels are compiled, about 3 minutes right after a fresh install (docs/demo.md, *Time*).
"""
from __future__ import annotations

import argparse
import copy
import csv
import io
import math
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Sequence

import numpy as np

from . import evaluation as ev
from .errors import ConfigError
from .io import add_progress_flags, atomic_output_dir, check_output_dir, json_text, progress_wanted

DEFAULT_SCENARIO = "storm"
DEFAULT_SUITE = "default"
DEFAULT_SEED = 0
DEFAULT_SUITE_EPISODES = 3
DEFAULT_GIF_FRAMES = 90
DEFAULT_GIF_FPS = 8.0
GIF_SIZE = (480, 360)         #: the animation's frames (width, height) [px], scaled from the 640 x 480 render
POLICY_LABEL = "ppo"          #: the shipped policy's label in the tables and figures

HELP = "the baselines and the shipped policy on a storm episode and a short suite run: report.md, figures, GIF"
DESCRIPTION = ("Run the line speed (constant:1.0), every wind-alarm rule table, the envelope agent (the shipped "
               "envelope table) and the shipped PPO policy (agents/policies/ppo_crosswind.zip inside the package, "
               "or --policy PATH; without the file or without stable-baselines3 the demo runs without it and says "
               "so) on one storm episode, "
               "side by side with the same seed, and on a short run of the evaluation suite; write DIR/report.md "
               "with each agent's speed profile against the envelope speed and the wind, the risk traces, the "
               "comparison tables and an animation (DIR/animation.gif) of the policy (of the envelope agent "
               "without a policy). DIR is written all at once at the end. Under a minute on a quiet 2-core machine "
               "once the numba kernels are compiled, about 3 minutes the first time (docs/demo.md).")
FLAGS = {"agent": "--policy", "policy": "--policy", "seed": "--seed", "scenario": "--scenario",
         "suite": "--suite", "episodes": "--suite-episodes", "gif_frames": "--gif-frames", "gif_fps": "--gif-fps"}


def default_policy_path() -> Path:
    """The shipped policy: ``policies/ppo_crosswind.zip`` of the package :mod:`hsr_gym.agents`."""
    from . import agents
    return Path(agents.__file__).resolve().parent / "policies" / "ppo_crosswind.zip"


# =========================================================================== arguments


def add_arguments(p: argparse.ArgumentParser) -> None:
    """The flags of ``hsr-gym demo`` (registered in :data:`hsr_gym.cli.COMMANDS`)."""
    p.add_argument("--out", required=True, metavar="DIR",
                   help="output folder (new or empty; written all at once at the end)")
    pol = p.add_mutually_exclusive_group()
    pol.add_argument("--policy", default=None, metavar="PATH",
                     help="a Stable-Baselines3 PPO zip (default: the shipped agents/policies/ppo_crosswind.zip, "
                          "skipped with a note when it is not there)")
    pol.add_argument("--no-policy", action="store_true", help="run the baselines only")
    p.add_argument("--seed", type=int, default=DEFAULT_SEED, metavar="S",
                   help="seed of the storm episode and of the suite run")
    p.add_argument("--overwrite", action="store_true", help="replace a non-empty --out folder whole")
    p.add_argument("--scenario", default=DEFAULT_SCENARIO, metavar="NAME|PATH",
                   help="environment scenario of the episode: a name of configs/envs/ or a YAML path")
    p.add_argument("--suite", default=DEFAULT_SUITE, metavar="NAME|PATH",
                   help="evaluation suite of the short run: a name of configs/eval/ or a YAML path")
    p.add_argument("--suite-episodes", type=int, default=DEFAULT_SUITE_EPISODES, metavar="N",
                   help="episodes per scenario of the short suite run (0: no suite run)")
    p.add_argument("--gif-frames", type=int, default=DEFAULT_GIF_FRAMES, metavar="N",
                   help="most frames of the animation, evenly spread over the episode (0: no animation)")
    p.add_argument("--gif-fps", type=float, default=DEFAULT_GIF_FPS, metavar="FPS",
                   help="frames per second of the animation")
    add_progress_flags(p, "progress bars")


def cmd(args: argparse.Namespace) -> int:
    """Run ``hsr-gym demo`` for parsed ``args``; returns 0 (bad input raises ConfigError)."""
    res = run_demo(args.out, policy=args.policy, use_policy=not args.no_policy, seed=args.seed,
                   scenario=args.scenario, suite=args.suite, suite_episodes=args.suite_episodes,
                   gif_frames=args.gif_frames, gif_fps=args.gif_fps, overwrite=args.overwrite,
                   progress=progress_wanted(args.progress), log=print)
    print(f"wrote {Path(args.out) / 'report.md'} ({res.wall_s:.0f} s)")
    return 0


# =========================================================================== the episode


@dataclass
class AgentRun:
    """One agent of the demo: its label, spec and policy object, and its episode's trace and metrics."""

    label: str
    spec: str
    agent: Any
    trace: dict = field(default_factory=dict)      #: per control interval: name -> list
    metrics: dict = field(default_factory=dict)    #: the harness's episode row (evaluation.EPISODE_COLUMNS)


TRACE_COLUMNS = ("step", "time_s", "position_m", "speed_kmh", "commanded_kmh", "line_speed_kmh", "envelope_kmh",
                 "wind_mean_ms", "wind_at_car_ms", "gust_at_car_ms", "anemometer_mean_10s_ms",
                 "anemometer_gust_3s_ms", "risk", "cost", "overturned")


def _load_mapping(kind: str, ref: Any, field_name: str) -> dict:
    """An environment scenario (``kind`` "envs") as a mapping: a bundled name, a YAML path or a mapping."""
    from .params._validate import load_yaml
    from .params.paths import bundled, known_names
    if isinstance(ref, dict):
        return copy.deepcopy(ref)
    allowed = f"a bundled name of configs/{kind}/ (" + ", ".join(known_names(kind)) + ") or an existing YAML file"
    try:
        p = bundled(kind, str(ref))
        if not p.is_file():
            raise ConfigError(field_name, str(ref), allowed)
        d = load_yaml(p)
    except ConfigError as e:
        raise ConfigError(field_name, str(ref), e.allowed if e.field == "<file>" else allowed) from None
    if not isinstance(d, dict):
        raise ConfigError(field_name, str(ref), "a YAML mapping (an environment scenario)")
    return d


def episode_suite(scenario: Any = DEFAULT_SCENARIO) -> ev.Suite:
    """The one-scenario suite whose episode 0 is the demo's episode (the scenario under its own name)."""
    m = _load_mapping("envs", scenario, "scenario")
    name = m.get("name") if isinstance(m.get("name"), str) else "scenario"
    m["name"] = name if ev._NAME_RE.match(name) else "scenario"
    try:
        return ev.load_suite({"name": "demo", "description": "the demo's episode", "scenarios": [m]})
    except ConfigError as e:
        f = e.field.split(".", 1)[1] if e.field.startswith("scenarios[0].") else e.field
        raise ConfigError(f"scenario.{f}", e.value, e.allowed) from None


def run_episode(runs: Sequence[AgentRun], suite: ev.Suite, seed: int, table=None, progress: bool = False) -> dict:
    """Every agent of ``runs`` on episode 0 of ``suite`` (seed ``seed``), one sub-environment each of
    one vector environment; fills each run's ``trace`` and ``metrics``; returns the episode's
    description (route, track class, axle load, storm, minimum running time)."""
    import gymnasium as gym

    import hsr_gym  # noqa: F401  (registers the environments)
    from .envs.core import CANT_SCALE, KAPPA_SCALE, WIND_SCALE, observation_table
    sc = suite.scenarios[0]
    s = ev.episode_seed(seed, 0, 0)
    n = len(runs)
    env = gym.make_vec(ev.ENV_ID, num_envs=n, vectorization_mode="vector_entry_point", config=sc.mapping)
    try:
        cfg = env.unwrapped.config
        crit = cfg.criterion
        names = [r[0] for r in observation_table(len(cfg.preview_m))]
        ix = {k: names.index(k) for k in ("curvature", "cant", "wind_mean_10s", "wind_gust_3s")}
        for r in runs:
            ev._check_agent(r.agent, 1, env.single_observation_space)
        obs, info0 = env.reset(seed=[s] * n)
        t_min, t_cont = ev._min_times_of(env, 100_000)
        tc = float(info0["track_class"][0])
        axle = float(info0["axle_load_t"][0])
        states: list = [None] * n
        tally = ev.EpisodeTally(obs, crit, cfg.control_interval_s)
        done = tally.done
        for r in runs:
            r.trace = {k: [] for k in TRACE_COLUMNS}
        bar = None
        limit = env.unwrapped.max_episode_steps or 100_000
        if progress:
            from tqdm import tqdm
            bar = tqdm(total=limit, desc=f"storm episode, {n} agents", unit="interval")
        steps = 0
        start = np.ones(n, bool)
        try:
            while not done.all():
                act = np.zeros((n, 1), np.float32)
                for i, r in enumerate(runs):
                    if done[i]:
                        continue
                    a, states[i] = r.agent.predict(obs[i:i + 1], state=states[i], episode_start=start[i:i + 1],
                                                   deterministic=True)
                    a = np.asarray(a, dtype=np.float32)
                    if a.size != 1:
                        raise ConfigError("agent", f"{r.spec}: predict returned an action of shape {a.shape}",
                                          "actions of shape (1, 1) for a batch of 1 observation")
                    act[i, 0] = a.reshape(-1)[0]
                start[:] = False
                obs, rew, term, trunc, info = env.step(act)
                steps += 1
                live = ~done
                cost = np.asarray(info["cost"], dtype=np.float64)
                pk = np.asarray(info["risk"][crit], dtype=np.float64)
                kap = np.abs(obs[:, ix["curvature"]].astype(np.float64)) / KAPPA_SCALE
                cant = np.maximum(obs[:, ix["cant"]].astype(np.float64), 0.0) * CANT_SCALE * 1000.0
                line = np.asarray(info["line_speed_kmh"], dtype=np.float64)
                wm = np.asarray(info["wind_mean_ms"], dtype=np.float64)
                if table is not None:
                    envl = np.minimum(table.safe_speed_ms(kap, cant, wm, np.full(n, tc), np.full(n, axle)) * 3.6,
                                      line)
                else:
                    envl = np.full(n, np.nan)
                for i in np.flatnonzero(live):
                    t = runs[i].trace
                    t["step"].append(steps)
                    t["time_s"].append(float(info["travel_time_s"][i]))
                    t["position_m"].append(float(info["position_m"][i]))
                    t["speed_kmh"].append(float(info["speed_kmh"][i]))
                    t["commanded_kmh"].append(float(info["commanded_kmh"][i]))
                    t["line_speed_kmh"].append(float(line[i]))
                    t["envelope_kmh"].append(float(envl[i]))
                    t["wind_mean_ms"].append(float(wm[i]))
                    t["wind_at_car_ms"].append(float(info["wind_at_car_ms"][i]))
                    t["gust_at_car_ms"].append(float(info["wind_gust_at_car_ms"][i]))
                    t["anemometer_mean_10s_ms"].append(float(obs[i, ix["wind_mean_10s"]]) * WIND_SCALE)
                    t["anemometer_gust_3s_ms"].append(float(obs[i, ix["wind_gust_3s"]]) * WIND_SCALE)
                    t["risk"].append(float(pk[i]))
                    t["cost"].append(float(cost[i]))
                    t["overturned"].append(bool(info["overturned"][i]))
                tally.step(obs, rew, term, trunc, info)
                if bar is not None:
                    bar.update(1)
                if steps > limit + 2:     # pragma: no cover - the time limit ends every episode
                    raise RuntimeError("an episode did not end within the time limit")
        finally:
            if bar is not None:
                bar.close()
        L = float(info0["route_length_m"][0])
        for i, r in enumerate(runs):
            r.metrics = {"scenario": sc.name, "episode": 0, "seed": s, **tally.row(i, info0, t_min, t_cont)}
        eps = ev._episodes_of(env)
        return {"scenario": sc.name, "episode_seed": s, "seed": seed, "route": str(info0["route"][0]),
                "route_length_m": L, "track_class": int(tc), "axle_load_t": axle,
                "storm": dict(eps[0].storm), "min_running_time_s": float(t_min[0]), "criterion": crit,
                "limit": float(cfg.limit), "control_interval_s": float(cfg.control_interval_s),
                "max_episode_steps": int(limit)}
    finally:
        env.close()


def render_episode(run: AgentRun, suite: ev.Suite, seed: int, max_frames: int, progress: bool = False) \
        -> tuple[list[np.ndarray], float]:
    """The ``rgb_array`` frames of ``run``'s agent on episode 0 of ``suite`` (a single environment, seeded
    as the vector run's sub-environment, so the same episode): at most ``max_frames``, evenly spread
    over the episode (the last interval always included); returns (frames, the travel time [s])."""
    import gymnasium as gym

    import hsr_gym  # noqa: F401
    n_steps = max(len(run.trace.get("step", [])), 1)
    every = max(1, math.ceil(n_steps / max(max_frames, 1)))
    env = gym.make(ev.ENV_ID, config=suite.scenarios[0].mapping, render_mode="rgb_array")
    frames: list[np.ndarray] = []
    bar = None
    if progress:
        from tqdm import tqdm
        bar = tqdm(total=min(n_steps, math.ceil(n_steps / every)), desc=f"animation of {run.label}", unit="frame")
    try:
        agent = copy.deepcopy(run.agent)
        obs, _ = env.reset(seed=ev.episode_seed(seed, 0, 0))
        state, start, k, travel = None, np.ones(1, bool), 0, 0.0
        while True:
            a, state = agent.predict(obs[None, :], state=state, episode_start=start, deterministic=True)
            start = np.zeros(1, bool)
            obs, _, term, trunc, info = env.step(np.asarray(a, dtype=np.float32).reshape(1))
            k += 1
            end = bool(term or trunc)
            if (k % every == 0 or end) and len(frames) < max_frames:
                frames.append(env.render())
                if bar is not None:
                    bar.update(1)
            if end:
                travel = float(info["travel_time_s"])
                break
    finally:
        if bar is not None:
            bar.close()
        env.close()
    return frames, travel


def write_gif(frames: Sequence[np.ndarray], path: Path, fps: float, size: tuple[int, int] = GIF_SIZE) -> None:
    """An animated GIF of ``frames`` (RGB uint8) scaled to ``size``, ``fps`` frames a second, looping."""
    from PIL import Image
    imgs = []
    for f in frames:
        im = Image.fromarray(np.asarray(f, dtype=np.uint8)).resize(size, Image.LANCZOS)
        imgs.append(im.convert("P", palette=Image.ADAPTIVE, colors=128))
    ms = max(20, int(round(1000.0 / fps)))
    durations = [ms] * len(imgs)
    durations[-1] = max(ms, 2000)            # hold the last frame
    imgs[0].save(path, save_all=True, append_images=imgs[1:], duration=durations, loop=0, optimize=False)


# =========================================================================== figures


def _plt():
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    return plt


def plot_speed_profiles(runs: Sequence[AgentRun], episode: dict, path: Path) -> None:
    """One panel per agent: speed, commanded speed, line speed and the envelope table's speed for the
    true mean wind against position; the mean wind and the gust at the car on the right axis;
    excursion intervals shaded."""
    plt = _plt()
    n = len(runs)
    fig, axes = plt.subplots(n, 1, figsize=(10, 1.9 * n + 0.8), sharex=True, squeeze=False)
    L = episode["route_length_m"] / 1000.0
    for ax, r in zip(axes[:, 0], runs):
        t = r.trace
        x = np.asarray(t["position_m"]) / 1000.0
        ax.plot(x, t["line_speed_kmh"], color="#d62728", ls="--", lw=1.0, label="line speed")
        ax.plot(x, t["envelope_kmh"], color="#2ca02c", lw=1.2, label="envelope (true mean wind)")
        ax.plot(x, t["commanded_kmh"], color="#9467bd", lw=0.8, alpha=0.7, label="commanded")
        ax.plot(x, t["speed_kmh"], color="#1f77b4", lw=1.6, label="speed")
        for xi, c in zip(x, t["cost"]):
            if c > 0:
                ax.axvspan(xi - 0.04, xi + 0.04, color="#ff9f1c", alpha=0.5, lw=0)
        if r.metrics.get("overturned"):
            ax.plot([x[-1]], [t["speed_kmh"][-1]], "kx", ms=9, mew=2, label="overturned")
        ax.set_ylim(0, 1.1 * max(max(t["line_speed_kmh"]), 50.0))
        ax.set_ylabel("km/h")
        m = r.metrics
        ax.set_title(f"{r.label}: {m['outcome']}, {m['travel_time_s']:.0f} s, "
                     f"{m['excursion_intervals']} excursion intervals", fontsize=9, loc="left")
        ax.grid(alpha=0.3)
        aw = ax.twinx()
        aw.plot(x, t["wind_mean_ms"], color="#555555", lw=1.0, label="mean wind")
        aw.plot(x, t["gust_at_car_ms"], color="#aaaaaa", lw=0.6, label="gust at the car")
        aw.set_ylim(0, max(45.0, 1.1 * max(t["gust_at_car_ms"])))
        aw.set_ylabel("wind m/s", fontsize=8)
    h1, l1 = axes[0, 0].get_legend_handles_labels()
    h2, l2 = aw.get_legend_handles_labels()
    fig.legend(h1 + h2, l1 + l2, loc="upper center", ncol=4, fontsize=8, frameon=False)
    axes[-1, 0].set_xlim(0, L)
    axes[-1, 0].set_xlabel("position [km]")
    fig.tight_layout(rect=(0, 0, 1, 1 - 0.5 / (1.9 * n + 0.8)))
    fig.savefig(path, dpi=90)
    plt.close(fig)


def plot_risk_traces(runs: Sequence[AgentRun], episode: dict, path: Path) -> None:
    """Top: the mean wind U(t) of the episode and the anemometer's readings; bottom: every agent's
    interval peak of the criterion against time, with the limit."""
    plt = _plt()
    fig, (aw, ar) = plt.subplots(2, 1, figsize=(10, 6.4), sharex=True, gridspec_kw={"height_ratios": [1, 2]})
    longest = max(runs, key=lambda r: len(r.trace["time_s"]))
    t = longest.trace
    aw.plot(t["time_s"], t["wind_mean_ms"], color="#333333", lw=1.4, label="mean wind U(t)")
    aw.plot(t["time_s"], t["anemometer_mean_10s_ms"], color="#1f77b4", lw=0.9, label="anemometer 10 s mean")
    aw.plot(t["time_s"], t["anemometer_gust_3s_ms"], color="#ff7f0e", lw=0.9, label="anemometer 3 s gust")
    aw.set_ylabel("wind [m/s]")
    aw.legend(fontsize=8, ncol=3, loc="upper left")
    aw.grid(alpha=0.3)
    st = episode.get("storm", {})
    aw.set_title(f"{episode['scenario']} episode (seed {episode['seed']}): "
                 + (f"storm front from {st.get('storm_start_s', 0):.0f} s, peak {st.get('storm_peak_kmh', 0):.0f} km/h"
                    if st.get("storm") else "no storm front"), fontsize=9, loc="left")
    cmap = plt.get_cmap("tab10")
    for j, r in enumerate(runs):
        tr = r.trace
        ar.plot(tr["time_s"], tr["risk"], color=cmap(j % 10), lw=1.1, label=r.label)
        if r.metrics.get("overturned"):
            ar.plot([tr["time_s"][-1]], [min(tr["risk"][-1], 1.45)], "x", color=cmap(j % 10), ms=9, mew=2)
    ar.axhline(episode["limit"], color="#d62728", ls="--", lw=1.0, label=f"limit {episode['limit']:g}")
    ar.set_ylim(0, 1.5)
    ar.set_ylabel(f"interval peak {episode['criterion']}")
    ar.set_xlabel("time [s]")
    ar.legend(fontsize=8, ncol=3, loc="upper left")
    ar.grid(alpha=0.3)
    fig.tight_layout()
    fig.savefig(path, dpi=90)
    plt.close(fig)


# =========================================================================== report


def _f(v: Any, fmt: str) -> str:
    if v is None or (isinstance(v, float) and not math.isfinite(v)):
        return "–"
    return format(v, fmt)


#: the episode table: (header, key of the episode row, format)
EPISODE_TABLE = (("outcome", "outcome", "s"), ("travel time [s]", "travel_time_s", ".0f"),
                 ("delay [s]", "delay_s", ".0f"), ("excursion intervals", "excursion_intervals", "d"),
                 ("peak risk", "peak_risk", ".3f"), ("return (v1)", "return", ".1f"),
                 ("mean speed [km/h]", "mean_speed_kmh", ".1f"))
#: the suite table (overall metrics): (header, key of metrics.json's overall, format)
SUITE_TABLE = (("mean travel [s]", "mean_travel_time_s", ".1f"), ("mean delay [s]", "mean_delay_s", ".1f"),
               ("excursions/km", "excursion_rate_per_km", ".4f"), ("overturns", "overturns", "d"),
               ("episodes w/ excursion", "episodes_with_excursion", "d"), ("truncated", "truncated", "d"),
               ("mean reward", "mean_reward", ".1f"), ("peak risk", "peak_risk", ".3f"), ("episodes", "episodes", "d"))


def _mean_speed_kmh(m: dict) -> float:
    return m["distance_km"] / m["travel_time_s"] * 3600.0 if m["travel_time_s"] > 0 else math.nan


def episode_table(runs: Sequence[AgentRun]) -> str:
    lines = ["| agent | " + " | ".join(h for h, _, _ in EPISODE_TABLE) + " |", "|" + "---|" * (1 + len(EPISODE_TABLE))]
    for r in runs:
        m = dict(r.metrics, mean_speed_kmh=_mean_speed_kmh(r.metrics))
        lines.append(f"| `{r.label}` | " + " | ".join(_f(m[k], f) for _, k, f in EPISODE_TABLE) + " |")
    return "\n".join(lines)


def suite_table(labels: Sequence[str], metrics: Sequence[dict]) -> str:
    lines = ["| agent | " + " | ".join(h for h, _, _ in SUITE_TABLE) + " |", "|" + "---|" * (1 + len(SUITE_TABLE))]
    for lab, m in zip(labels, metrics):
        o = m["overall"]
        lines.append(f"| `{lab}` | " + " | ".join(_f(o[k], f) for _, k, f in SUITE_TABLE) + " |")
    return "\n".join(lines)


def trace_csv(runs: Sequence[AgentRun]) -> str:
    buf = io.StringIO()
    w = csv.writer(buf, lineterminator="\n")
    w.writerow(("agent",) + TRACE_COLUMNS)
    for r in runs:
        t = r.trace
        for j in range(len(t["step"])):
            w.writerow([r.label] + [int(t[c][j]) if isinstance(t[c][j], bool) else
                                    ("" if isinstance(t[c][j], float) and not math.isfinite(t[c][j]) else t[c][j])
                                    for c in TRACE_COLUMNS])
    return buf.getvalue()


def report_text(*, runs, episode, policy_note, animated, gif_frames, suite_labels, suite_metrics, suite_names,
                suite_name, suite_episodes, seed, timings, command) -> str:
    st = episode["storm"]
    storm = (f"a storm front from {st['storm_start_s']:.0f} s (rise {st['storm_rise_s']:.0f} s, hold "
             f"{st['storm_hold_s']:.0f} s) to a peak mean of {st['storm_peak_kmh']:.0f} km/h"
             if st.get("storm") else "no storm front")
    out = [
        "# hsr_gym demo",
        "",
        f"Made by `{command}` (hsr_gym {_version()}).  Every number below is in `episode.json` and "
        "`suite/<agent>/metrics.json`; the per-interval traces are in `episode.csv`.",
        "",
        f"**Policy.** {policy_note}",
        "",
        "## One storm episode, every agent",
        "",
        f"Scenario `{episode['scenario']}`, seed {seed} (episode seed {episode['episode_seed']}: episode 0 of the "
        f"one-scenario suite of this scenario): route `{episode['route']}`, "
        f"{episode['route_length_m'] / 1000:.2f} km, FRA class {episode['track_class']}, axle load "
        f"{episode['axle_load_t']:.2f} t, {storm}.  Every agent drives this same episode (one sub-environment each "
        f"of one vector environment, all seeded alike).  Minimum running time (line speed all along): "
        f"{episode['min_running_time_s']:.0f} s; delay = travel time − minimum running time (– when the train "
        f"overturned); an excursion interval is one whose peak {episode['criterion']} exceeds "
        f"{episode['limit']:g} (or an overturn); the return is the environment's v1 reward summed.",
        "",
        episode_table(runs),
        "",
        "![speed profiles](speed_profiles.png)",
        "",
        "*Each agent's speed (blue), commanded speed (violet), line speed (red, dashed) and the envelope table's "
        "safe speed at the train for the true mean wind (green; `configs/agents/envelope/env_agent.yaml`, the "
        "table the envelope agent reads from its wind estimate), against position; right axis: the mean wind "
        "and the largest gust at the car per interval; orange bands: excursion intervals; ×: overturned.*",
        "",
        "![risk traces](risk_traces.png)",
        "",
        "*Top: the mean wind U(t) of the episode and the wayside anemometer's readings the agents see. "
        f"Bottom: each agent's interval peak of {episode['criterion']} against time, and the limit.*",
        "",
    ]
    if animated:
        out += ["## Animation", "",
                f"![animation of {animated}](animation.gif)", "",
                f"*`{animated}` on the episode above: the environment's `rgb_array` frames, {gif_frames} frames "
                "evenly spread over the episode (docs/rendering.md explains a frame).*", ""]
    if suite_metrics:
        m0 = suite_metrics[0]
        out += ["## Short run of the evaluation suite", "",
                f"Suite `{suite_name}` ({len(m0['scenarios'])} scenarios), {suite_episodes} episode(s) a scenario, "
                f"seed {seed}: {m0['overall']['episodes']} episodes per agent, the same for every agent "
                "(`hsr-gym evaluate`'s harness and metrics, docs/baselines.md).  Too few episodes to rank the "
                "agents; the full comparison is `hsr-gym evaluate --agent ... --episodes 20` (docs/baselines.md).",
                "",
                suite_table(suite_labels, suite_metrics), "",
                "![suite comparison](suite/comparison.png)", "",
                "*Per scenario and overall: mean delay, p95 travel time, excursions per km, overturns.  Per-scenario "
                "table: `suite/comparison.md`; per agent: " + ", ".join(f"`suite/{n}/`" for n in suite_names) + ".*",
                ""]
    else:
        out += ["## Short run of the evaluation suite", "", "Not run (`--suite-episodes 0`).", ""]
    out += ["## Time", "", "| part | wall time [s] |", "|---|---|"]
    out += [f"| {k} | {v:.1f} |" for k, v in timings.items()]
    out += ["", "The same command with the same seed gives the same tables, figures and animation (the wall times "
            "above vary).", ""]
    return "\n".join(out)


def _version() -> str:
    from . import __version__
    return __version__


# =========================================================================== the whole demo


@dataclass
class DemoResult:
    runs: list
    episode: dict
    suite_results: list
    policy: str | None
    animated: str | None
    wall_s: float
    timings: dict


def _have_sb3() -> bool:
    import importlib.util
    return importlib.util.find_spec("stable_baselines3") is not None


def _agent_specs() -> list[tuple[str, str]]:
    from .agents.baselines import rule_table_names
    specs = [("constant:1.0", "constant:1.0")]
    specs += [(f"wind-alarm:{n}", f"wind-alarm:{n}") for n in rule_table_names()]
    specs += [("envelope", "envelope")]
    return specs


def run_demo(out_dir, *, policy: str | None = None, use_policy: bool = True, seed: int = DEFAULT_SEED,
             scenario: Any = DEFAULT_SCENARIO, suite: Any = DEFAULT_SUITE,
             suite_episodes: int = DEFAULT_SUITE_EPISODES, gif_frames: int = DEFAULT_GIF_FRAMES,
             gif_fps: float = DEFAULT_GIF_FPS, overwrite: bool = False, progress: bool = False,
             log=None) -> DemoResult:
    """The demo (module docstring) into ``out_dir``; every input is checked before anything runs."""
    from .agents import make_agent
    from .agents.envelope_agent import load_table
    from .params._validate import check_int, check_real
    say = log or (lambda *a, **k: None)
    t_all = time.perf_counter()
    check_output_dir(out_dir, overwrite)
    check_int("seed", seed, 0, 2 ** 63 - 1)
    check_int("episodes", suite_episodes, 0, ev.MAX_EPISODES)
    check_int("gif_frames", gif_frames, 0, 2000)
    check_real("gif_fps", gif_fps, 0.0, 100.0, lo_open=True)
    ep_suite = episode_suite(scenario)
    eval_suite = ev.load_suite(suite) if suite_episodes > 0 else None
    timings: dict[str, float] = {}

    t0 = time.perf_counter()
    runs = [AgentRun(lab, spec, make_agent(spec)) for lab, spec in _agent_specs()]
    table = load_table()
    policy_path = None
    if policy is not None:
        runs.append(AgentRun(POLICY_LABEL, f"ppo:{policy}", make_agent(f"ppo:{policy}")))
        policy_path = str(policy)
        policy_note = f"the PPO policy `{policy}` (`ppo:{policy}`)."
    elif use_policy and default_policy_path().is_file() and not _have_sb3():
        policy_note = ("**no policy**: the shipped PPO policy `agents/policies/ppo_crosswind.zip` needs "
                       "Stable-Baselines3, which is not installed (`pip install hsr_gym[rl]`), so the demo ran "
                       "the baselines only and animates the envelope agent.")
        say("note: the shipped policy needs stable-baselines3 (pip install hsr_gym[rl]): running the baselines "
            "only; the animation shows the envelope agent")
    elif use_policy and default_policy_path().is_file():
        p = default_policy_path()
        runs.append(AgentRun(POLICY_LABEL, f"ppo:{p}", make_agent(f"ppo:{p}")))
        policy_path = str(p)
        policy_note = "the shipped PPO policy `agents/policies/ppo_crosswind.zip` (package `hsr_gym.agents`)."
    elif use_policy:
        policy_note = ("**no trained policy**: the shipped `agents/policies/ppo_crosswind.zip` is not in this "
                       f"installation ({default_policy_path()}), so the demo ran the baselines only and animates "
                       "the envelope agent.  Train one (docs/environment.md, *Training with Stable-Baselines3*) "
                       "or pass `--policy PATH`.")
        say("note: no trained policy (agents/policies/ppo_crosswind.zip is not installed): running the baselines "
            "only; the animation shows the envelope agent")
    else:
        policy_note = "none (`--no-policy`): the baselines only; the animation shows the envelope agent."
    timings["load agents and the envelope table"] = time.perf_counter() - t0
    say(f"demo: {len(runs)} agents ({', '.join(r.label for r in runs)}); scenario {ep_suite.scenarios[0].name}, "
        f"seed {seed}")

    t0 = time.perf_counter()
    say("[1/3] the storm episode, every agent side by side")
    episode = run_episode(runs, ep_suite, seed, table, progress)
    timings["storm episode (all agents)"] = time.perf_counter() - t0

    suite_results = []
    if eval_suite is not None:
        t0 = time.perf_counter()
        say(f"[2/3] the suite '{eval_suite.name}', {suite_episodes} episode(s) a scenario, per agent")
        for r in runs:
            suite_results.append(ev.evaluate(copy.deepcopy(r.agent), suite=eval_suite, episodes=suite_episodes,
                                             seed=seed, agent_name=r.label, progress=progress))
        timings["suite run"] = time.perf_counter() - t0

    animated = None
    frames: list = []
    if gif_frames > 0:
        t0 = time.perf_counter()
        anim = next((r for r in runs if r.label == POLICY_LABEL), None) or next(r for r in runs
                                                                              if r.label == "envelope")
        say(f"[3/3] the animation of {anim.label}")
        frames, travel = render_episode(anim, ep_suite, seed, gif_frames, progress)
        if abs(travel - anim.metrics["travel_time_s"]) > 1e-9:    # pragma: no cover - the envs are tested equal
            raise RuntimeError(f"the rendered episode of {anim.label} ended at {travel} s, the vector run's at "
                               f"{anim.metrics['travel_time_s']} s")
        animated = anim.label
        timings["animation (render)"] = time.perf_counter() - t0

    t0 = time.perf_counter()
    names = ev.run_folder_names([r.label for r in runs])
    with atomic_output_dir(out_dir, overwrite) as tmp:
        plot_speed_profiles(runs, episode, tmp / "speed_profiles.png")
        plot_risk_traces(runs, episode, tmp / "risk_traces.png")
        (tmp / "episode.csv").write_text(trace_csv(runs), encoding="utf-8")
        if frames:
            write_gif(frames, tmp / "animation.gif", gif_fps)
        if suite_results:
            (tmp / "suite").mkdir()
            ev.write_runs_into(suite_results, tmp / "suite", names)
        timings["figures and files"] = time.perf_counter() - t0
        wall = time.perf_counter() - t_all
        timings["total"] = wall
        cmd = _command_line(out_dir, policy, use_policy, seed, scenario, suite, suite_episodes, gif_frames, gif_fps)
        (tmp / "episode.json").write_text(json_text({
            "command": cmd, "hsr_gym_version": _version(), "policy": policy_path, "animated": animated,
            "gif_frames": len(frames), "gif_fps": gif_fps, "episode": episode,
            "agents": [{"label": r.label, "spec": r.spec, **r.metrics} for r in runs],
            "suite": None if not suite_results else {
                "name": eval_suite.name, "episodes_per_scenario": suite_episodes, "seed": seed,
                "folders": dict(zip([r.label for r in runs], names))},
            "timings_s": timings}), encoding="utf-8")
        (tmp / "report.md").write_text(report_text(
            runs=runs, episode=episode, policy_note=policy_note, animated=animated, gif_frames=len(frames),
            suite_labels=[r.label for r in runs], suite_metrics=[r.metrics for r in suite_results],
            suite_names=names, suite_name=eval_suite.name if eval_suite else None, suite_episodes=suite_episodes,
            seed=seed, timings=timings, command=cmd), encoding="utf-8")
    say(episode_table(runs))
    return DemoResult(runs, episode, suite_results, policy_path, animated, wall, timings)


def _command_line(out_dir, policy, use_policy, seed, scenario, suite, suite_episodes, gif_frames, gif_fps) -> str:
    parts = ["hsr-gym demo", f"--out {out_dir}"]
    if policy is not None:
        parts.append(f"--policy {policy}")
    elif not use_policy:
        parts.append("--no-policy")
    parts.append(f"--seed {seed}")
    if scenario != DEFAULT_SCENARIO:
        parts.append(f"--scenario {scenario}")
    if suite != DEFAULT_SUITE:
        parts.append(f"--suite {suite}")
    if suite_episodes != DEFAULT_SUITE_EPISODES:
        parts.append(f"--suite-episodes {suite_episodes}")
    if gif_frames != DEFAULT_GIF_FRAMES:
        parts.append(f"--gif-frames {gif_frames}")
    if gif_fps != DEFAULT_GIF_FPS:
        parts.append(f"--gif-fps {gif_fps:g}")
    return " ".join(parts)


__all__ = ["run_demo", "DemoResult", "AgentRun", "episode_suite", "run_episode", "render_episode", "write_gif",
           "plot_speed_profiles", "plot_risk_traces", "episode_table", "suite_table", "default_policy_path",
           "add_arguments", "cmd", "HELP", "DESCRIPTION", "FLAGS"]
