"""Throughput of the crosswind environment (part of ``hsr-gym benchmark``).

Figures, all measured in this process side by side (warm: after a warm-up
that compiles the kernels and fills the engine's lift-off caches):

* ``single_env_steps_per_s`` — ``gymnasium.make("hsr_gym/CrosswindSpeed-v1")``
  (with its TimeLimit / order-enforcing wrappers), random actions, every
  step and every reset in the timed stretch counted (total steps / total time);
* ``vector_env_steps_per_s`` — the native vector env of ``vector_num_envs``
  sub-environments (``make_vec(..., vectorization_mode="vector_entry_point")``),
  random actions, autoresets included; ``vector_threads`` threads;
* ``vector_env_steps_per_s_storm_line_speed`` — the same in the ``storm``
  scenario at line speed (every episode a storm, frequent wheel lift-off and
  overturns: the worst case for the lift-off path and for resets);
* ``reset_ms`` — median of warm resets of the default scenario (new route,
  track stretch, wind process, anemometer, static equilibrium);
  ``reset_first_ms`` — the first reset of a process, which also builds the
  track and turbulence databases of the classes it meets;
* ``vector_stage_ms`` — where a vector step's time goes, per step, summed over
  the threads (thread work, not wall time): the speed controller with the
  inputs and aerodynamic loads (``inputs``), the engine, the risk criteria,
  the autoresets' episode draws on the worker threads (``draws``) and their
  start in the slots after the kernels (``starts``); ``vector_cpu_ms`` — the
  process's CPU time per step (every thread), which on a shared machine says
  more than the wall time about what a change saved;
* ``cartpole_steps_per_s`` — Gymnasium's CartPole-v1 in the same run, a
  yardstick of the machine's speed at the moment of measuring.

:func:`run_memory_benchmark` (``hsr-gym benchmark --only memory``, minutes:
not in the default run) gives the long-run memory figure: the resident set
size of this process after 100 k and after 1 M environment steps of the
64-env vector environment with random actions (autoresets included), and
its growth between the two (target ≤ 5 %: what an episode, a cache or the
info leaves behind must not accumulate).

Each control interval is ``control_interval_s`` (1 s) of the full 31-DOF model
at 5 ms.  Targets (issue 3): single ≥ 2,000 steps/s, vector (64) ≥ 10,000
env-steps/s, reset ≤ 50 ms.
"""
from __future__ import annotations

import gc
import math
import os
import time

import numpy as np


def _single(steps: int, seed: int) -> tuple[float, float]:
    import gymnasium as gym
    env = gym.make("hsr_gym/CrosswindSpeed-v1")
    env.reset(seed=seed)
    rng = np.random.default_rng(seed)
    A = rng.uniform(-1, 1, (steps + 300, 1)).astype(np.float32)
    for k in range(300):                       # warm-up
        _, _, te, tr, _ = env.step(A[k])
        if te or tr:
            env.reset()
    t0 = time.perf_counter()
    n_reset = 0
    for k in range(300, 300 + steps):
        _, _, te, tr, _ = env.step(A[k])
        if te or tr:
            env.reset()
            n_reset += 1
    el = time.perf_counter() - t0
    env.close()
    return steps / el, n_reset


def _vector(num_envs: int, steps: int, seed: int, config=None, policy: str = "random", threads=None) -> dict:
    import gymnasium as gym
    env = gym.make_vec("hsr_gym/CrosswindSpeed-v1", num_envs=num_envs, vectorization_mode="vector_entry_point",
                       config=config, threads=threads)
    env.reset(seed=seed)
    rng = np.random.default_rng(seed)

    def act():
        if policy == "random":
            return rng.uniform(-1, 1, (num_envs, 1)).astype(np.float32)
        return np.ones((num_envs, 1), np.float32)
    for _ in range(max(steps // 3, 50)):       # warm-up
        env.step(act())
    ph = env.unwrapped._core.phys
    for k in ph.timing:
        ph.timing[k] = 0.0
    ends = 0
    c0, t0 = time.process_time(), time.perf_counter()
    for _ in range(steps):
        _, _, te, tr, _ = env.step(act())
        ends += int(np.sum(te | tr))
    el, cpu = time.perf_counter() - t0, time.process_time() - c0
    n = max(ph.timing.pop("steps"), 1)
    out = {"env_steps_per_s": num_envs * steps / el, "episode_ends": ends, "threads": ph.threads,
           "stage_ms": {k: 1e3 * v / n for k, v in ph.timing.items()}, "step_ms": 1e3 * el / steps,
           "cpu_ms": 1e3 * cpu / steps}
    env.close()
    return out


def _resets(n: int, seed: int) -> tuple[float, float]:
    from .crosswind import CrosswindSpeedEnv
    from .episode import _DATABASES
    _DATABASES.clear()
    env = CrosswindSpeedEnv()
    t0 = time.perf_counter()
    env.reset(seed=seed)
    first = time.perf_counter() - t0
    for _ in range(5):
        env.reset()
    ts = []
    for _ in range(n):
        t0 = time.perf_counter()
        env.reset()
        ts.append(time.perf_counter() - t0)
    return 1e3 * float(np.median(ts)), 1e3 * first


def _cartpole(steps: int) -> float:
    import gymnasium as gym
    env = gym.make("CartPole-v1")
    env.reset(seed=0)
    t0 = time.perf_counter()
    for _ in range(steps):
        _, _, te, tr, _ = env.step(env.action_space.sample())
        if te or tr:
            env.reset()
    return steps / (time.perf_counter() - t0)


def run_env_benchmark(quick: bool = False, num_envs: int = 64, seed: int = 0) -> dict:
    """The environment figures (see the module docstring)."""
    import hsr_gym  # noqa: F401  -- registers the environments
    from .config import load_config
    s_steps, v_steps = (600, 60) if quick else (3000, 300)
    reset_ms, reset_first_ms = _resets(10 if quick else 40, seed)
    single, single_resets = _single(s_steps, seed)
    vec = _vector(num_envs, v_steps, seed)
    storm = _vector(num_envs, max(v_steps // 2, 30), seed, config="storm", policy="line_speed")
    cfg = load_config()
    return {"single_env_steps_per_s": single, "single_env_resets_in_timing": single_resets,
            "vector_env_steps_per_s": vec["env_steps_per_s"], "vector_num_envs": num_envs,
            "vector_threads": vec["threads"], "vector_step_ms": vec["step_ms"], "vector_cpu_ms": vec["cpu_ms"],
            "vector_episode_ends_in_timing": vec["episode_ends"], "vector_stage_ms": vec["stage_ms"],
            "vector_env_steps_per_s_storm_line_speed": storm["env_steps_per_s"],
            "vector_stage_ms_storm_line_speed": storm["stage_ms"],
            "control_interval_s": cfg.control_interval_s, "dt_s": cfg.dt_s,
            "reset_ms": reset_ms, "reset_first_ms": reset_first_ms,
            "cartpole_steps_per_s": _cartpole(20000 if not quick else 5000),
            "policy": "uniform random actions", "single_steps_timed": s_steps, "vector_steps_timed": v_steps,
            "targets": {"single_env_steps_per_s": 2000.0, "vector_env_steps_per_s": 10000.0, "reset_ms": 50.0}}


def rss_mib() -> float:
    """Resident set size of this process [MiB]: VmRSS of /proc/self/status (Linux); elsewhere the peak
    (``resource.getrusage``), which can only grow — an upper bound on the growth."""
    try:
        with open("/proc/self/status") as f:
            for line in f:
                if line.startswith("VmRSS:"):
                    return int(line.split()[1]) / 1024.0
    except OSError:
        pass
    import resource
    peak = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss
    return peak / 2 ** 20 if os.uname().sysname == "Darwin" else peak / 1024.0


def run_memory_benchmark(quick: bool = False, num_envs: int = 64, seed: int = 0, progress: bool = False,
                         env_steps: tuple[int, int] | None = None) -> dict:
    """RSS after ``memory_env_steps_first`` (100 k) and ``memory_env_steps`` (1 M) environment steps of the
    ``num_envs``-env vector env, random actions (10 k and 100 k with ``quick``, or ``env_steps``);
    ``memory_growth`` is the relative growth between the two (target ≤ 0.05); ``memory_trace`` the RSS
    [MiB] along the run."""
    import gymnasium as gym

    import hsr_gym  # noqa: F401  -- registers the environments
    first, total = env_steps or ((10_000, 100_000) if quick else (100_000, 1_000_000))
    n_first, n_total = math.ceil(first / num_envs), math.ceil(total / num_envs)
    env = gym.make_vec("hsr_gym/CrosswindSpeed-v1", num_envs=num_envs, vectorization_mode="vector_entry_point")
    env.reset(seed=seed)
    rng = np.random.default_rng(seed)
    every = max(n_total // 20, 1)
    trace, rss_first, ends = [], None, 0
    bar = None
    if progress:
        from tqdm import tqdm
        bar = tqdm(total=n_total * num_envs, desc="benchmark memory", unit="env-step", unit_scale=True)
    t0 = time.perf_counter()
    for k in range(1, n_total + 1):
        _, _, te, tr, _ = env.step(rng.uniform(-1.0, 1.0, (num_envs, 1)).astype(np.float32))
        ends += int(np.sum(te | tr))
        if k == n_first or k % every == 0 or k == n_total:
            gc.collect()
            r = rss_mib()
            trace.append([k * num_envs, r])
            if k == n_first:
                rss_first = r
        if bar is not None:
            bar.update(num_envs)
    wall = time.perf_counter() - t0
    if bar is not None:
        bar.close()
    rss_end = trace[-1][1]
    env.close()
    return {"memory_num_envs": num_envs, "memory_env_steps_first": n_first * num_envs,
            "memory_env_steps": n_total * num_envs, "memory_rss_mib_first": rss_first,
            "memory_rss_mib": rss_end, "memory_growth": rss_end / rss_first - 1.0,
            "memory_episode_ends": ends, "memory_wall_s": wall, "memory_trace": trace,
            "memory_policy": "uniform random actions", "memory_target_growth": 0.05}


def format_memory_report(d: dict) -> str:
    g = d["memory_growth"]
    return (f"long run, vector env x{d['memory_num_envs']} ({d['memory_policy']}, {d['memory_episode_ends']} episodes "
            f"ended, {d['memory_wall_s']:.0f} s): RSS {d['memory_rss_mib_first']:.0f} MiB after "
            f"{d['memory_env_steps_first']:,} env-steps, {d['memory_rss_mib']:.0f} MiB after "
            f"{d['memory_env_steps']:,}: growth {100 * g:+.1f} % (target <= 5 %: "
            f"{'meets target' if g <= d['memory_target_growth'] else 'ABOVE TARGET'})")


def format_env_report(d: dict) -> str:
    ok = lambda good: "meets target" if good else "BELOW TARGET"  # noqa: E731
    st = d["vector_stage_ms"]
    return "\n".join([
        f"environment hsr_gym/CrosswindSpeed-v1 ({d['control_interval_s']:g} s control interval, 31-DOF model at "
        f"{d['dt_s'] * 1e3:g} ms; {d['policy']})",
        f"  single env            : {d['single_env_steps_per_s']:.0f} steps/s "
        f"(target >= 2000: {ok(d['single_env_steps_per_s'] >= 2000)})",
        f"  vector env x{d['vector_num_envs']} ({d['vector_threads']} threads): "
        f"{d['vector_env_steps_per_s']:.0f} env-steps/s (target >= 10000: "
        f"{ok(d['vector_env_steps_per_s'] >= 10000)}); {d['vector_step_ms']:.2f} ms per step"
        + (f" ({d['vector_cpu_ms']:.2f} ms CPU)" if "vector_cpu_ms" in d else "")
        + "; thread work per step [ms]: " + ", ".join(f"{k} {v:.2f}" for k, v in st.items()),
        f"  vector, storm at line speed: {d['vector_env_steps_per_s_storm_line_speed']:.0f} env-steps/s",
        f"  reset (default scenario): {d['reset_ms']:.1f} ms warm (target <= 50: {ok(d['reset_ms'] <= 50)}), "
        f"{d['reset_first_ms']:.0f} ms for the first of a process (builds the databases)",
        f"  CartPole-v1 on this machine now: {d['cartpole_steps_per_s']:.0f} steps/s",
    ])
