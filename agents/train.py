"""``hsr-gym train``: Stable-Baselines3 training on the batched crosswind environment (needs ``[rl]``).

::

    hsr-gym train --config configs/train/ppo.yaml --out runs/ppo --seed 0
    hsr-gym train --config configs/train/ppo.yaml --out runs/ppo-more --resume runs/ppo/checkpoints/step_000500000.zip

**Configs** are RL Zoo hyper-parameter files (:func:`load_train_config`): one mapping keyed by the
environment id (``hsr_gym/CrosswindSpeed-v1`` or ``hsr_gym/CrosswindSpeedStorm-v1``) with the zoo's
keys ``n_envs``, ``n_timesteps``, ``policy``, ``policy_kwargs``, ``normalize``, ``env_kwargs``
(``config``: an environment scenario; or, ``hsr-gym train`` only, ``suite``: the scenarios of an
evaluation suite, one group of sub-environments each, :func:`MixtureVecEnv`), ``vec_env_wrapper`` and
``callback`` (only the Lagrangian
pair of :mod:`hsr_gym.agents.lagrangian`), and the algorithm's own constructor arguments, with the
zoo's schedules (``lin_3e-4``: linear from 3e-4 to 0).  The same file runs with
``python -m rl_zoo3.train --algo ppo --env hsr_gym/CrosswindSpeed-v1 --gym-packages hsr_gym -conf FILE``
(except with ``env_kwargs.suite``).  ``--config`` also takes a bundled name of ``configs/train/``.

**Environment stack**: :class:`~hsr_gym.envs.sb3.CrosswindSB3VecEnv` (``n_envs`` sub-environments,
one batched physics pass per step) → :class:`EpisodeStatsVecEnv` (per-episode cost, delay,
overturn) → ``VecMonitor`` → the Lagrangian cost wrapper (if any) → ``VecNormalize`` (if
``normalize``; saved beside the model as ``<stem>.vecnormalize.pkl``).

**Seeds** (:func:`train_env_seed`, :func:`eval_env_seed`): training sub-environment i starts its
random stream from ``train_env_seed(seed, t0) + i`` (t0: the step a resumed run starts from), an
integer below 2**31 + 4096; the held-out evaluation of :class:`HeldOutEvalCallback` seeds its
sub-environment j with ``eval_env_seed(seed) + j`` (the same episodes at every evaluation), in [2**40, 2**40 + 2**31 + 4096).  The
evaluation suite's episodes (:func:`hsr_gym.evaluation.episode_seed`) are 63-bit hashes; those of
the default suite for seeds 0-9 all lie above 2**41 (tested), so the three sets are disjoint.

**Output** (``--out DIR``; a non-empty DIR is refused unless ``--overwrite``, which empties it when
training starts; bad input fails before DIR is touched): ``config.yaml`` (the config as run),
``model.zip`` (+ ``model.vecnormalize.pkl``), ``best/model.zip`` (the best held-out evaluation),
``checkpoints/step_N.zip`` (+ ``.vecnormalize.pkl``, ``.state.json``), ``training_curve.csv``
(:data:`CURVE_COLUMNS`, one row a rollout), ``progress.csv`` (SB3's logger), ``eval/evaluations.npz``,
``tb/`` (TensorBoard, when installed) and last ``train.json`` (written when the run has finished).
Every model, statistics and CSV file is written to a temporary name and renamed into place.
"""
from __future__ import annotations

import argparse
import copy
import csv
import importlib.util
import inspect
import io
import json
import math
import os
import shutil
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from hsr_gym.errors import ConfigError
from hsr_gym.io import add_progress_flags, progress_wanted

ENV_IDS = ("hsr_gym/CrosswindSpeed-v1", "hsr_gym/CrosswindSpeedStorm-v1")
ALGOS = ("ppo", "sac")
#: the zoo's keys that are not constructor arguments of the algorithm
ZOO_KEYS = ("n_envs", "n_timesteps", "policy", "policy_kwargs", "normalize", "env_kwargs", "vec_env_wrapper",
            "callback")
#: constructor arguments a config may not set (the command sets them)
_RESERVED = {"self", "policy", "env", "tensorboard_log", "verbose", "seed", "device", "_init_setup_model",
             "policy_kwargs", "rollout_buffer_class", "rollout_buffer_kwargs", "replay_buffer_class",
             "replay_buffer_kwargs", "action_noise"}
SCHEDULE_KEYS = ("learning_rate", "clip_range", "clip_range_vf")
POLICY_KWARGS = ("net_arch", "log_std_init", "ortho_init", "n_critics", "share_features_extractor")
NORMALIZE_KEYS = ("norm_obs", "norm_reward", "clip_obs", "clip_reward", "epsilon")
ENV_KWARGS = ("config", "suite")     #: suite: hsr-gym train only (the zoo passes env_kwargs to gym.make)
MAX_ENVS = 4096
CURVE_COLUMNS = ("timesteps", "episodes", "return", "cost", "delay_s", "overturns", "lambda")
VECNORM_SUFFIX = ".vecnormalize.pkl"
LAG_WRAPPER = "hsr_gym.agents.lagrangian.LagrangianCostWrapper"
RESIDUAL_WRAPPER = "hsr_gym.agents.residual.EnvelopeResidualWrapper"
MODEL_META = "hsr_gym_train"        #: the model attribute (saved in the zip's data) that records how it was trained
TRAIN_SEED_KEY = 9_001
EVAL_SEED_BASE = 2 ** 40
DEFAULT_EVAL_FREQ = 50_000
DEFAULT_EVAL_EPISODES = 16
DEFAULT_CHECKPOINT_FREQ = 100_000


# =========================================================================== config


@dataclass
class TrainConfig:
    """A parsed training config (:func:`load_train_config`)."""

    env_id: str
    algo: str
    n_envs: int
    n_timesteps: int
    policy: str
    policy_kwargs: dict
    normalize: dict | None            #: VecNormalize keyword arguments (None: no normalisation)
    env_config: Any                   #: env_kwargs.config (None: the id's scenario), or a list of scenario
                                      #: mappings (env_kwargs.suite: the scenarios of an evaluation suite)
    algo_kwargs: dict                 #: constructor arguments, schedules still as written
    lagrangian: dict | None           #: the cost wrapper's keyword arguments (None: no Lagrangian)
    raw: dict = field(repr=False)     #: the file's mapping for the env id (as written)
    source: str | None = None
    residual: dict | None = None      #: the envelope-residual wrapper's keyword arguments (None: none)
    wrapper_order: list = field(default_factory=list)   #: the vec_env_wrapper classes in the file's order

    def algo_class(self):
        import stable_baselines3 as sb3
        return getattr(sb3, self.algo.upper())

    def constructor_kwargs(self) -> dict:
        """The algorithm's keyword arguments with the zoo's schedules turned into SB3 schedules."""
        from stable_baselines3.common.utils import LinearSchedule
        out = dict(self.algo_kwargs)
        for k in SCHEDULE_KEYS:
            v = out.get(k)
            if isinstance(v, str):
                out[k] = LinearSchedule(_schedule_value(k, v, self.source), 0.0, 1.0)
        if self.policy_kwargs:
            out["policy_kwargs"] = copy.deepcopy(self.policy_kwargs)
        return out


def _schedule_value(key: str, v: str, src) -> float:
    kind, _, num = v.partition("_")
    try:
        x = float(num)
    except ValueError:
        x = math.nan
    if kind != "lin" or not math.isfinite(x) or x <= 0:
        raise ConfigError(key, v, "a number > 0 or a linear schedule 'lin_X' (X > 0: from X down to 0)", src)
    return x


def require_sb3() -> None:
    """ConfigError (one line) when Stable-Baselines3 or torch is missing."""
    missing = [m for m in ("stable_baselines3", "torch") if importlib.util.find_spec(m) is None]
    if missing:
        raise ConfigError("rl", ", ".join(missing) + " not installed",
                          "stable-baselines3 and torch installed: pip install 'hsr_gym[rl]'")


def infer_algo(path: str | os.PathLike) -> str | None:
    """The algorithm a config file's name implies: ``ppo.yaml``, ``ppo_lagrangian.yaml`` → ppo (None: none)."""
    stem = Path(path).stem.lower()
    head = stem.replace("-", "_").split("_")[0]
    return head if head in ALGOS else None


def _is_int(v) -> bool:
    return (isinstance(v, (int, np.integer)) and not isinstance(v, bool)) or \
        (isinstance(v, float) and math.isfinite(v) and v == int(v))


def _class_items(value, field_name: str, allowed: tuple[str, ...], src) -> list[tuple[str, Any]]:
    """A zoo ``vec_env_wrapper`` / ``callback`` value: a class name or a list of them, each optionally
    with keyword arguments ({name: {kwargs}}); each one of ``allowed``, none twice."""
    items = value if isinstance(value, list) else [value]
    if not items:
        raise ConfigError(field_name, value, " and/or ".join(allowed), src)
    out = []
    for item in items:
        if isinstance(item, str):
            name, kwargs = item, {}
        elif isinstance(item, dict) and len(item) == 1:
            name, kwargs = next(iter(item.items()))
        else:
            raise ConfigError(field_name, value, "a class name or {name: {kwargs}}, of " + ", ".join(allowed),
                              src)
        if name not in allowed:
            raise ConfigError(field_name, name, " or ".join(allowed) + " (those hsr-gym train runs)", src)
        if name in [n for n, _ in out]:
            raise ConfigError(field_name, name, "each wrapper once", src)
        out.append((name, kwargs))
    return out


def _class_entry(value, field_name: str, allowed_name: str, src):
    """A zoo ``callback`` value: the one allowed class, with optional kwargs."""
    items = value if isinstance(value, list) else [value]
    if len(items) != 1:
        raise ConfigError(field_name, value, f"{allowed_name} (one entry)", src)
    return _class_items(items, field_name, (allowed_name,), src)[0][1]


def load_train_config(path: str | os.PathLike | dict, algo: str | None = None,
                      n_timesteps: int | None = None) -> TrainConfig:
    """Parse an RL Zoo hyper-parameter file (module docstring); every bad key or value → ConfigError naming it
    (``<env id>.<key>``), before anything is built.  ``algo`` (ppo, sac; default: from the file name);
    ``n_timesteps`` overrides the file's."""
    from hsr_gym.params._validate import load_yaml
    if isinstance(path, dict):
        d, src = copy.deepcopy(path), None
        algo_guess = None
    else:
        from hsr_gym.params.paths import bundled, known_names
        p = Path(path)
        if not p.is_file():
            try:
                p = bundled("train", os.fspath(path))
            except ConfigError:
                p = Path(path)
        if not p.is_file():
            raise ConfigError("config", os.fspath(path), "an existing training config YAML or a bundled name of "
                              "configs/train/ (" + ", ".join(known_names("train")) + ")")
        d, src = load_yaml(p), os.fspath(p)
        algo_guess = infer_algo(p)
    a = algo if algo is not None else algo_guess
    if a not in ALGOS:
        raise ConfigError("algo", a if a is not None else algo_guess,
                          "one of " + ", ".join(ALGOS) + " (--algo, or a config file named <algo>[_...].yaml)", src)
    if not isinstance(d, dict) or len(d) != 1:
        raise ConfigError("config", list(d) if isinstance(d, dict) else type(d).__name__,
                          "one mapping keyed by the environment id: " + " or ".join(ENV_IDS), src)
    env_id, h = next(iter(d.items()))
    if env_id not in ENV_IDS:
        raise ConfigError("env id", env_id, "one of " + ", ".join(ENV_IDS), src)
    if not isinstance(h, dict):
        raise ConfigError(env_id, h, "a mapping of hyper-parameters", src)
    require_sb3()
    import stable_baselines3 as sb3
    cls = getattr(sb3, a.upper())
    ctor = [k for k in inspect.signature(cls.__init__).parameters if k not in _RESERVED]
    allowed = list(ZOO_KEYS) + ctor
    for k in h:
        if k not in allowed:
            raise ConfigError(f"{env_id}.{k}", h[k], f"a key of the RL Zoo format for {a}: " + ", ".join(allowed), src)
    f = lambda k: f"{env_id}.{k}"  # noqa: E731
    if "n_timesteps" not in h and n_timesteps is None:
        raise ConfigError(f("n_timesteps"), None, "an integer >= 1 (the zoo requires it)", src)
    nt = h.get("n_timesteps") if n_timesteps is None else n_timesteps
    if not _is_int(nt) or nt < 1:
        raise ConfigError(f("n_timesteps") if n_timesteps is None else "n_timesteps", nt, "an integer >= 1", src)
    ne = h.get("n_envs", 1)
    if not _is_int(ne) or not 1 <= ne <= MAX_ENVS:
        raise ConfigError(f("n_envs"), ne, f"an integer in [1, {MAX_ENVS}]", src)
    pol = h.get("policy", "MlpPolicy")
    if pol != "MlpPolicy":
        raise ConfigError(f("policy"), pol, "MlpPolicy (the observation is a flat vector)", src)
    pk = h.get("policy_kwargs") or {}
    if not isinstance(pk, dict):
        raise ConfigError(f("policy_kwargs"), pk, "a mapping of " + ", ".join(POLICY_KWARGS), src)
    for k in pk:
        if k not in POLICY_KWARGS:
            raise ConfigError(f"{env_id}.policy_kwargs.{k}", pk[k], "one of " + ", ".join(POLICY_KWARGS), src)
    norm = h.get("normalize", False)
    if isinstance(norm, bool):
        nk = {"norm_obs": True, "norm_reward": True} if norm else None
    elif isinstance(norm, dict):
        for k in norm:
            if k not in NORMALIZE_KEYS:
                raise ConfigError(f"{env_id}.normalize.{k}", norm[k], "one of " + ", ".join(NORMALIZE_KEYS), src)
        nk = {"norm_obs": True, "norm_reward": True, **norm}
    else:
        raise ConfigError(f("normalize"), norm, "true, false or a mapping of " + ", ".join(NORMALIZE_KEYS), src)
    if nk is not None and "gamma" in h:
        nk["gamma"] = h["gamma"]        # as the zoo does: the return VecNormalize scales by uses the algorithm's γ
    ek = h.get("env_kwargs") or {}
    if not isinstance(ek, dict):
        raise ConfigError(f("env_kwargs"), ek, "a mapping of " + ", ".join(ENV_KWARGS), src)
    for k in ek:
        if k not in ENV_KWARGS:
            raise ConfigError(f"{env_id}.env_kwargs.{k}", ek[k], "one of " + ", ".join(ENV_KWARGS), src)
    env_config = ek.get("config")
    if env_config is None and env_id.endswith("Storm-v1"):
        env_config = "storm"
    from hsr_gym.envs.config import load_config
    if "suite" in ek:
        if "config" in ek:
            raise ConfigError(f"{env_id}.env_kwargs.suite", ek["suite"], "either env_kwargs.config or env_kwargs.suite",
                              src)
        from hsr_gym.evaluation import load_suite
        try:
            suite = load_suite(ek["suite"])
        except ConfigError as e:
            raise ConfigError(f"{env_id}.env_kwargs.suite" + (f".{e.field}" if e.field != "suite" else ""), e.value,
                              e.allowed, src) from None
        env_config = [copy.deepcopy(sc.mapping) for sc in suite.scenarios]
        if int(h.get("n_envs", 1)) < len(env_config):
            raise ConfigError(f("n_envs"), h.get("n_envs", 1), f">= the suite's {len(env_config)} scenarios "
                              "(one group of sub-environments each)", src)
    else:
        try:
            load_config(env_config)
        except ConfigError as e:
            raise ConfigError(f"{env_id}.env_kwargs.config.{e.field}", e.value, e.allowed, src) from None
    lag = residual = None
    wrappers = []
    if "vec_env_wrapper" in h:
        from . import residual as _res
        from .lagrangian import WRAPPER_NAME as LAG_NAME
        wrappers = _class_items(h["vec_env_wrapper"], f("vec_env_wrapper"), (LAG_NAME, _res.WRAPPER_NAME), src)
    names = [n for n, _ in wrappers]
    if any(n.endswith("LagrangianCostWrapper") for n in names) or "callback" in h:
        from .lagrangian import CALLBACK_NAME, WRAPPER_NAME, check_wrapper_kwargs
        if a != "ppo":
            raise ConfigError(f("vec_env_wrapper"), h.get("vec_env_wrapper"), "only with ppo (PPO-Lagrangian)", src)
        if WRAPPER_NAME not in names or "callback" not in h:
            raise ConfigError(f("callback" if "callback" not in h else "vec_env_wrapper"), None,
                              f"both vec_env_wrapper {WRAPPER_NAME} and callback {CALLBACK_NAME}", src)
        ck = _class_entry(h["callback"], f("callback"), CALLBACK_NAME, src)
        if ck:
            raise ConfigError(f("callback"), ck, f"{CALLBACK_NAME} without keyword arguments", src)
        try:
            lag = check_wrapper_kwargs(dict(wrappers)[WRAPPER_NAME], f("vec_env_wrapper"))
        except ConfigError as e:
            raise ConfigError(e.field, e.value, e.allowed, src) from None
    if any(n.endswith("EnvelopeResidualWrapper") for n in names):
        from . import residual as _res
        try:
            residual = _res.check_wrapper_kwargs(dict(wrappers)[_res.WRAPPER_NAME], f("vec_env_wrapper"))
        except ConfigError as e:
            raise ConfigError(e.field, e.value, e.allowed, src) from None
    algo_kwargs = {k: v for k, v in h.items() if k not in ZOO_KEYS}
    for k in SCHEDULE_KEYS:
        v = algo_kwargs.get(k)
        if v is None:
            continue
        if isinstance(v, str):
            _schedule_value(f(k), v, src)
        elif isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(v) or \
                (v <= 0 and k != "clip_range_vf"):
            raise ConfigError(f(k), v, "a number > 0 or a linear schedule 'lin_X'", src)
    for k in ("n_steps", "batch_size", "n_epochs", "buffer_size", "learning_starts", "gradient_steps"):
        if k in algo_kwargs and (not _is_int(algo_kwargs[k]) or (algo_kwargs[k] < (0 if k == "learning_starts" else 1)
                                                               and not (k == "gradient_steps" and algo_kwargs[k] == -1))):
            raise ConfigError(f(k), algo_kwargs[k], "an integer >= 1", src)
        if k in algo_kwargs:
            algo_kwargs[k] = int(algo_kwargs[k])
    if "gamma" in algo_kwargs:
        g = algo_kwargs["gamma"]
        if isinstance(g, bool) or not isinstance(g, (int, float)) or not 0 < g <= 1:
            raise ConfigError(f("gamma"), g, "a number in (0, 1]", src)
    return TrainConfig(env_id, a, int(ne), int(nt), pol, copy.deepcopy(pk), nk, env_config, algo_kwargs, lag,
                       copy.deepcopy(h), src, residual, [n for n in names])


# =========================================================================== seeds


def train_env_seed(seed: int, start_timestep: int = 0) -> int:
    """Base seed of the training sub-environments (sub-environment i: + i), below 2**31."""
    w = np.random.SeedSequence(int(seed), spawn_key=(TRAIN_SEED_KEY, int(start_timestep))).generate_state(1, np.uint32)
    return int(w[0]) & (2 ** 31 - 1)


def eval_env_seed(seed: int) -> int:
    """Base seed of the held-out evaluation's sub-environments (j: + j), in [2**40, 2**40 + 2**31)."""
    w = np.random.SeedSequence(int(seed), spawn_key=(TRAIN_SEED_KEY + 1,)).generate_state(1, np.uint32)
    return EVAL_SEED_BASE + (int(w[0]) & (2 ** 31 - 1))


# =========================================================================== environments


_EPISODE_STATS = None


def EpisodeStatsVecEnv(venv):  # noqa: N802 - a class factory: SB3 is imported only when it is used
    """Wrap ``venv`` (a :class:`~hsr_gym.envs.sb3.CrosswindSB3VecEnv`) in :class:`_EpisodeStatsVecEnv`."""
    global _EPISODE_STATS
    if _EPISODE_STATS is None:
        from stable_baselines3.common.vec_env import VecEnvWrapper
        _EPISODE_STATS = type("EpisodeStatsVecEnv", (_EpisodeStatsMixin, VecEnvWrapper), {})
    return _EPISODE_STATS(venv)


class _EpisodeStatsMixin:
    """Adds ``info["episode_stats"]`` at the end of every episode: ``cost`` (intervals with an excursion),
    ``delay_s`` (delay against line speed, Σ Δt max(0, 1 − Δx / (V_line Δt)), V_line the line speed at the
    interval's start — the v1 reward's progress + time terms in seconds), ``overturned``, ``return``
    (the environment's reward), ``length``.  Observations and rewards pass unchanged."""

    def __init__(self, venv):
        super().__init__(venv)
        core = venv._core
        self._dt = float(core.cfg.control_interval_s)
        self._iv = core.obs_names.index("line_speed")
        self._scale = 100.0            # the observation's line_speed is V / 100 m/s (docs/environment.md)
        n = self.num_envs
        self._cost, self._delay, self._ret = np.zeros(n), np.zeros(n), np.zeros(n)
        self._len = np.zeros(n, np.int64)
        self._x = np.zeros(n)
        self._v = np.zeros(n)

    def _start(self, obs, idx):
        for i in idx:
            self._x[i] = float(self.venv.reset_infos[i].get("position_m", 0.0))
            self._v[i] = float(obs[i, self._iv]) * self._scale
            self._cost[i] = self._delay[i] = self._ret[i] = 0.0
            self._len[i] = 0

    def reset(self):
        obs = self.venv.reset()
        self._start(obs, range(self.num_envs))
        return obs

    def step_wait(self):
        obs, rew, dones, infos = self.venv.step_wait()
        for i, info in enumerate(infos):
            x = info["position_m"]
            v = self._v[i]
            frac = (x - self._x[i]) / (v * self._dt) if v > 0 else 1.0
            self._delay[i] += self._dt * max(0.0, 1.0 - frac)
            self._cost[i] += info["cost"]
            self._ret[i] += float(rew[i])
            self._len[i] += 1
            if dones[i]:
                info["episode_stats"] = {"cost": float(self._cost[i]), "delay_s": float(self._delay[i]),
                                         "overturned": bool(info["overturned"]), "return": float(self._ret[i]),
                                         "length": int(self._len[i])}
                self._start(obs, (i,))
            else:
                self._x[i] = x
                self._v[i] = float(obs[i, self._iv]) * self._scale
        return obs, rew, dones, infos


_MIXTURE = None


def MixtureVecEnv(parts):  # noqa: N802 - a class factory: SB3 is imported only when it is used
    """One SB3 ``VecEnv`` over several :class:`~hsr_gym.envs.sb3.CrosswindSB3VecEnv` (one scenario each),
    side by side: sub-environment i of the whole is sub-environment i − offset of its part; ``seed(s)``
    seeds sub-environment i with s + i as a single env of ``sum(n)`` would be."""
    global _MIXTURE
    if _MIXTURE is None:
        from stable_baselines3.common.vec_env.base_vec_env import VecEnv
        _MIXTURE = type("MixtureVecEnv", (_MixtureMixin, VecEnv), {})
    return _MIXTURE(parts)


class _MixtureMixin:
    def __init__(self, parts):
        self.parts = list(parts)
        sizes = [p.num_envs for p in self.parts]
        self._off = np.concatenate([[0], np.cumsum(sizes)]).astype(int)
        p0 = self.parts[0]
        for p in self.parts[1:]:
            if p.observation_space != p0.observation_space or \
                    p._core.cfg.control_interval_s != p0._core.cfg.control_interval_s:
                raise ConfigError("env_kwargs.suite", "scenarios with different observation spaces or control "
                                  "intervals", "scenarios that differ in their draws only")
        self._core = p0._core          # EpisodeStatsVecEnv reads the interval and the observation names
        self.render_mode = None
        self._actions = None
        super().__init__(int(self._off[-1]), p0.observation_space, p0.action_space)

    def _sync(self):
        self.reset_infos = [ri for p in self.parts for ri in p.reset_infos]

    def reset(self):
        obs = np.concatenate([p.reset() for p in self.parts])
        self._sync()
        return obs

    def seed(self, seed=None):
        if seed is None:
            seed = int(np.random.SeedSequence().entropy % (2 ** 31))
        for p, o in zip(self.parts, self._off):
            p.seed(int(seed) + int(o))
        return [int(seed) + i for i in range(self.num_envs)]

    def step_async(self, actions):
        self._actions = np.asarray(actions)

    def step_wait(self):
        obs, rew, dones, infos = [], [], [], []
        for p, a, b in zip(self.parts, self._off[:-1], self._off[1:]):
            p.step_async(self._actions[a:b])
            o, r, d, i = p.step_wait()
            obs.append(o), rew.append(r), dones.append(d), infos.extend(i)
        self._sync()
        return np.concatenate(obs), np.concatenate(rew), np.concatenate(dones), infos

    def close(self):
        for p in self.parts:
            p.close()

    def get_attr(self, attr_name, indices=None):
        idx = self._get_indices(indices)
        if attr_name == "render_mode":
            return [None for _ in idx]
        if hasattr(self, attr_name):
            return [getattr(self, attr_name) for _ in idx]
        raise AttributeError(attr_name)

    def set_attr(self, attr_name, value, indices=None):
        raise AttributeError(f"MixtureVecEnv has no settable per-environment attribute {attr_name!r}")

    def env_method(self, method_name, *method_args, indices=None, **method_kwargs):
        raise AttributeError(f"MixtureVecEnv has no per-environment method {method_name!r}")

    def env_is_wrapped(self, wrapper_class, indices=None):
        return [False for _ in self._get_indices(indices)]


def make_vec_env(cfg: TrainConfig, n_envs: int, *, training: bool, lagrangian: dict | None = None,
                 threads: int | None = None):
    """The environment stack of the module docstring (``training=False``: the held-out evaluation's, with
    VecNormalize not updating and not normalising rewards, and the Lagrangian wrapper, if any, at λ = 0)."""
    from stable_baselines3.common.vec_env import VecMonitor, VecNormalize
    from hsr_gym.envs.sb3 import CrosswindSB3VecEnv
    if isinstance(cfg.env_config, list):       # a suite's scenarios: n_envs split as evenly as it goes
        k = len(cfg.env_config)
        if n_envs < k:
            raise ConfigError("eval_episodes" if not training else "n_envs", n_envs,
                              f">= the {k} scenarios of env_kwargs.suite")
        sizes = [n_envs // k + (1 if j < n_envs % k else 0) for j in range(k)]
        base = MixtureVecEnv([CrosswindSB3VecEnv(m, config=copy.deepcopy(c), threads=threads)
                              for m, c in zip(sizes, cfg.env_config)])
    else:
        base = CrosswindSB3VecEnv(int(n_envs), config=copy.deepcopy(cfg.env_config), threads=threads)
    venv = VecMonitor(EpisodeStatsVecEnv(base))
    order = cfg.wrapper_order or ([LAG_WRAPPER] if lagrangian is not None else [])
    for name in order:                          # the vec_env_wrapper list's order, as the zoo applies it
        if name == LAG_WRAPPER and lagrangian is not None:
            from .lagrangian import LagrangianCostWrapper
            # the evaluation's stack has the same layers (SB3's sync_envs_normalization walks both side by side),
            # with λ = 0 held (no callback updates it): it scores the environment's own reward
            venv = LagrangianCostWrapper(venv, **(lagrangian if training else {**lagrangian, "lambda_init": 0.0,
                                                                               "lr_lambda": 0.0}))
        elif name == RESIDUAL_WRAPPER and cfg.residual is not None:
            from .residual import EnvelopeResidualWrapper
            venv = EnvelopeResidualWrapper(venv, **cfg.residual)
    if cfg.normalize is not None:
        kw = dict(cfg.normalize)
        if not training:
            kw["norm_reward"] = False
        venv = VecNormalize(venv, training=training, **kw)
    return venv, base


def find_vecnormalize(venv):
    from stable_baselines3.common.vec_env import VecNormalize
    v = venv
    while v is not None:
        if isinstance(v, VecNormalize):
            return v
        v = getattr(v, "venv", None)
    return None


# =========================================================================== files


def _replace_into(path: Path, write) -> Path:
    """``write(tmp_path)`` then rename to ``path`` (a reader never sees a partial file)."""
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.with_name(f".tmp-{os.getpid()}-{path.name}")
    try:
        write(tmp)
        os.replace(tmp, path)
    finally:
        if tmp.exists():
            tmp.unlink()
    return path


def save_model(model, path: Path, meta: dict) -> None:
    """``model.save`` to ``path`` (a .zip) with ``meta`` stored as the model attribute :data:`MODEL_META`, and the
    VecNormalize statistics (if any) beside it as ``<stem>.vecnormalize.pkl``; both written safely."""
    setattr(model, MODEL_META, dict(meta))
    _replace_into(path, lambda tmp: model.save(tmp, include=[MODEL_META]))
    vn = find_vecnormalize(model.get_env())
    if vn is not None:
        _replace_into(vecnormalize_path(path), lambda tmp: vn.save(tmp))


def vecnormalize_path(model_path: str | os.PathLike) -> Path:
    """Where the normalisation statistics of ``X/NAME.zip`` lie: ``X/NAME.vecnormalize.pkl``."""
    p = Path(model_path)
    return p.with_name(p.stem + VECNORM_SUFFIX)


def curve_csv(rows) -> str:
    buf = io.StringIO()
    w = csv.writer(buf, lineterminator="\n")
    w.writerow(CURVE_COLUMNS)
    for r in rows:
        w.writerow(["" if isinstance(r[c], float) and not math.isfinite(r[c]) else r[c] for c in CURVE_COLUMNS])
    return buf.getvalue()


def _write_text(path: Path, text: str) -> None:
    _replace_into(path, lambda tmp: tmp.write_text(text, encoding="utf-8"))


# =========================================================================== callbacks


def _callbacks():
    from stable_baselines3.common.callbacks import BaseCallback, EvalCallback

    class TrainingLogCallback(BaseCallback):
        """Per-episode cost, delay and overturns (from ``info["episode_stats"]``) → the SB3 logger
        (``episode/cost``, ``episode/delay_s``, ``episode/overturns``, ``episode/return``) and one row of
        :data:`CURVE_COLUMNS` per ``every`` steps (at a rollout's end): means over the episodes that ended
        since the last row (delay over those that did not overturn), overturns counted."""

        def __init__(self, every: int, rows: list | None = None):
            super().__init__(0)
            self.every = int(every)
            self.rows = list(rows or [])
            self._eps: list[dict] = []
            self.total_episodes = int(self.rows[-1]["episodes"]) if self.rows else 0
            self._last = int(self.rows[-1]["timesteps"]) if self.rows else -1

        def _on_step(self) -> bool:
            for info in self.locals.get("infos", ()):
                st = info.get("episode_stats")
                if st is not None:
                    self._eps.append(st)
            return True

        def _on_rollout_end(self) -> None:
            if self._last >= 0 and self.num_timesteps - self._last < self.every:
                return
            self.flush()

        def flush(self) -> None:
            eps, self._eps = self._eps, []
            self._last = self.num_timesteps
            self.total_episodes += len(eps)
            from .lagrangian import find_wrapper
            w = find_wrapper(self.training_env)
            nan = math.nan
            ok = [e["delay_s"] for e in eps if not e["overturned"]]
            row = {"timesteps": int(self.num_timesteps), "episodes": self.total_episodes,
                   "return": float(np.mean([e["return"] for e in eps])) if eps else nan,
                   "cost": float(np.mean([e["cost"] for e in eps])) if eps else nan,
                   "delay_s": float(np.mean(ok)) if ok else nan,
                   "overturns": int(sum(e["overturned"] for e in eps)),
                   "lambda": float(w.lam) if w is not None else 0.0}
            self.rows.append(row)
            for k in ("return", "cost", "delay_s", "overturns"):
                if isinstance(row[k], int) or math.isfinite(row[k]):
                    self.logger.record(f"episode/{k}", row[k])

    class HeldOutEvalCallback(EvalCallback):
        """SB3's ``EvalCallback`` with the evaluation environment re-seeded to the held-out seeds before every
        evaluation (the same episodes each time: one per sub-environment)."""

        def __init__(self, eval_env, base_env, seed_base: int, **kw):
            super().__init__(eval_env, **kw)
            self._base, self._seed_base = base_env, int(seed_base)

        def _on_step(self) -> bool:
            if self.eval_freq > 0 and self.n_calls % self.eval_freq == 0:
                self._base.seed(self._seed_base)
            return super()._on_step()

    class SaveBestCallback(BaseCallback):
        """Called by EvalCallback on a new best mean reward: saves ``best/model.zip`` (+ statistics) safely."""

        def __init__(self, path: Path, meta: dict):
            super().__init__(0)
            self.path, self.meta = path, meta

        def _on_step(self) -> bool:
            save_model(self.model, self.path, {**self.meta, "timesteps": int(self.model.num_timesteps)})
            return True

    class CheckpointCallback(BaseCallback):
        """Every ``every`` steps, when a rollout starts (after the update on the last one, with the curve row of
        that rollout written) and at the end of training: ``checkpoints/step_N.zip`` (+ ``.vecnormalize.pkl``,
        ``.state.json``: the step, the multiplier, the curve so far) and the curve CSV, all written safely."""

        def __init__(self, folder: Path, every: int, meta: dict, log, out: Path):
            super().__init__(0)
            self.folder, self.every, self.meta, self.log, self.out = folder, int(every), meta, log, out
            self._next = None

        def _due(self) -> bool:
            if self._next is None:
                self._next = (self.num_timesteps // self.every + 1) * self.every
            return self.num_timesteps >= self._next

        def _on_rollout_start(self) -> None:
            if self._due():
                self.save()

        def _on_step(self) -> bool:
            return True

        def _on_training_end(self) -> None:
            if self._due():
                self.save()

        def save(self) -> Path:
            from .lagrangian import find_wrapper
            n = int(self.num_timesteps)
            self._next = (n // self.every + 1) * self.every
            p = self.folder / f"step_{n:09d}.zip"
            save_model(self.model, p, {**self.meta, "timesteps": n})
            w = find_wrapper(self.training_env)
            state = {"timesteps": n, "lagrangian": w.state() if w is not None else None, "curve": self.log.rows}
            _write_text(p.with_name(p.stem + ".state.json"), json.dumps(state, indent=1))
            _write_text(self.out / "training_curve.csv", curve_csv(self.log.rows))
            return p

    class ProgressCallback(BaseCallback):
        """A tqdm bar over the training steps."""

        def __init__(self, total: int, initial: int = 0):
            super().__init__(0)
            self.total, self.initial, self.bar = int(total), int(initial), None

        def _on_training_start(self) -> None:
            from tqdm import tqdm
            self.bar = tqdm(total=self.total, initial=self.initial, desc="train", unit="step", unit_scale=True)
            self._seen = self.model.num_timesteps

        def _on_step(self) -> bool:
            self.bar.update(self.model.num_timesteps - self._seen)
            self._seen = self.model.num_timesteps
            return True

        def _on_training_end(self) -> None:
            if self.bar is not None:
                self.bar.close()

    return TrainingLogCallback, HeldOutEvalCallback, SaveBestCallback, CheckpointCallback, ProgressCallback


# =========================================================================== training


@dataclass
class TrainResult:
    out: Path
    model_path: Path
    timesteps: int
    wall_s: float
    steps_per_s: float
    curve: list


def _check_resume(resume, cfg: TrainConfig) -> tuple[Path, dict]:
    p = Path(resume)
    if not p.is_file() or p.suffix != ".zip":
        raise ConfigError("resume", os.fspath(resume), "a checkpoint zip written by hsr-gym train "
                          "(DIR/checkpoints/step_N.zip or DIR/model.zip)")
    st = p.with_name(p.stem + ".state.json")
    state = json.loads(st.read_text(encoding="utf-8")) if st.is_file() else {}
    if cfg.normalize is not None and not vecnormalize_path(p).is_file():
        raise ConfigError("resume", os.fspath(p), f"a checkpoint with its normalisation statistics beside it "
                          f"({vecnormalize_path(p).name} is missing)")
    return p, state


def train(config, out, *, seed: int = 0, algo: str | None = None, n_timesteps: int | None = None,
          resume=None, overwrite: bool = False, progress: bool = False, eval_freq: int = DEFAULT_EVAL_FREQ,
          eval_episodes: int = DEFAULT_EVAL_EPISODES, checkpoint_freq: int = DEFAULT_CHECKPOINT_FREQ,
          torch_threads: int = 1, threads: int | None = None, verbose: int = 0) -> TrainResult:
    """Train as the module docstring says; returns where the model is and the figures of the run.

    Everything is checked (config, seed, resume checkpoint, output folder) and the model is built
    before ``out`` is touched.  ``eval_freq`` / ``checkpoint_freq``: steps between held-out evaluations /
    checkpoints (0: none); ``eval_episodes``: episodes (= sub-environments) of each evaluation."""
    from hsr_gym.io import check_output_dir
    from hsr_gym.params._validate import check_int
    require_sb3()
    check_int("seed", seed, 0, 2 ** 32 - 1)
    check_int("eval_freq", eval_freq, 0, 10 ** 12)
    check_int("eval_episodes", eval_episodes, 1, MAX_ENVS)
    check_int("checkpoint_freq", checkpoint_freq, 0, 10 ** 12)
    check_int("torch_threads", torch_threads, 1, 1024)
    cfg = load_train_config(config, algo, n_timesteps)
    outp = check_output_dir(out, overwrite)
    state: dict = {}
    if resume is not None:
        resume, state = _check_resume(resume, cfg)

    import torch
    from stable_baselines3.common.logger import Logger, make_output_format
    from stable_baselines3.common.vec_env import VecNormalize
    torch.set_num_threads(int(torch_threads))
    TrainingLog, HeldOutEval, SaveBest, Checkpoint, Progress = _callbacks()
    cls = cfg.algo_class()
    venv, base = make_vec_env(cfg, cfg.n_envs, training=True, lagrangian=cfg.lagrangian, threads=threads)
    t0 = 0
    try:
        if resume is None:
            try:
                model = cls(cfg.policy, venv, seed=int(seed), device="cpu", verbose=verbose, **cfg.constructor_kwargs())
            except (TypeError, ValueError, AssertionError) as e:
                raise ConfigError(cfg.env_id, cfg.source or "config", f"arguments {cls.__name__} accepts "
                                  f"({type(e).__name__}: {' '.join(str(e).split())[:200]})") from None
        else:
            try:
                model = cls.load(os.fspath(resume), env=None, device="cpu")
            except Exception as e:
                raise ConfigError("resume", os.fspath(resume), f"a {cls.__name__} checkpoint zip (loading failed: "
                                  f"{type(e).__name__}: {' '.join(str(e).split())[:200]})") from None
            if tuple(model.observation_space.shape) != tuple(venv.observation_space.shape):
                raise ConfigError("resume", os.fspath(resume), f"a checkpoint for observations of shape "
                                  f"{tuple(venv.observation_space.shape)} (it has {tuple(model.observation_space.shape)})")
            vn = find_vecnormalize(venv)
            if vn is not None:
                old = VecNormalize.load(os.fspath(vecnormalize_path(resume)), vn.venv)
                vn.obs_rms, vn.ret_rms = old.obs_rms, old.ret_rms
            model.set_env(venv)
            model.set_random_seed(int(seed))
            model._last_obs = None               # learn() resets the env, with the seeds set below
            t0 = int(model.num_timesteps)
            lag_state = (state or {}).get("lagrangian")
            if lag_state and cfg.lagrangian is not None:
                from .lagrangian import find_wrapper
                find_wrapper(venv).lam = float(lag_state["lambda"])
        total = cfg.n_timesteps
        if t0 >= total:
            raise ConfigError("n_timesteps", total, f"more than the {t0} steps the checkpoint has already trained")
        base.seed(train_env_seed(seed, t0))      # after the constructor: SB3's set_random_seed seeds the env with `seed`

        # ---------------------------------------------------------------- output folder (checked above)
        if outp.exists() and any(outp.iterdir()):
            shutil.rmtree(outp)                  # --overwrite (check_output_dir refused it otherwise)
        outp.mkdir(parents=True, exist_ok=True)
        _write_text(outp / "config.yaml", _config_yaml(cfg, seed, resume))
        formats = [make_output_format("csv", os.fspath(outp))]
        if importlib.util.find_spec("tensorboard") is not None:
            (outp / "tb").mkdir(exist_ok=True)
            formats.append(make_output_format("tensorboard", os.fspath(outp / "tb")))
        model.set_logger(Logger(os.fspath(outp), formats))
        meta = {"env_id": cfg.env_id, "algo": cfg.algo, "seed": int(seed), "normalize": cfg.normalize is not None,
                "norm_obs": bool(cfg.normalize and cfg.normalize.get("norm_obs", True)),
                "observation_shape": list(venv.observation_space.shape), "env_config": cfg.env_config,
                "lagrangian": cfg.lagrangian, "residual": cfg.residual}
        every = int(cfg.algo_kwargs.get("n_steps", 2048)) * cfg.n_envs if cfg.algo == "ppo" else 10_000
        log = TrainingLog(every, (state or {}).get("curve"))
        cbs = [log]
        if cfg.lagrangian is not None:
            from .lagrangian import LagrangianCallback
            cbs.insert(0, LagrangianCallback())
        eval_venv = None
        if eval_freq:
            eval_venv, eval_base = make_vec_env(cfg, eval_episodes, training=False, lagrangian=cfg.lagrangian,
                                                threads=threads)
            cbs.append(HeldOutEval(eval_venv, eval_base, eval_env_seed(seed), n_eval_episodes=eval_episodes,
                                   eval_freq=max(1, eval_freq // cfg.n_envs), log_path=os.fspath(outp / "eval"),
                                   best_model_save_path=None, deterministic=True, verbose=0,
                                   callback_on_new_best=SaveBest(outp / "best" / "model.zip", meta)))
        ckpt = Checkpoint(outp / "checkpoints", checkpoint_freq or 10 ** 15, meta, log, outp)
        cbs.append(ckpt)
        if progress:
            cbs.append(Progress(total, t0))
        from stable_baselines3.common.callbacks import CallbackList
        w0 = time.perf_counter()
        model.learn(total - t0, callback=CallbackList(cbs), reset_num_timesteps=resume is None,
                    tb_log_name="run", progress_bar=False)
        wall = time.perf_counter() - w0
        if log._eps:
            log.flush()
        model_path = outp / "model.zip"
        save_model(model, model_path, {**meta, "timesteps": int(model.num_timesteps)})
        _write_text(outp / "training_curve.csv", curve_csv(log.rows))
        if log.rows:
            from hsr_gym.plots import plot_training_curve
            plot_training_curve(outp / "training_curve.csv", outp / "training_curve.png")
        done = int(model.num_timesteps) - t0
        summary = {"env_id": cfg.env_id, "algo": cfg.algo, "seed": int(seed), "config": cfg.source,
                   "timesteps": int(model.num_timesteps), "resumed_from": os.fspath(resume) if resume else None,
                   "wall_s": wall, "steps_per_s": done / wall if wall > 0 else None,
                   "train_seed_base": train_env_seed(seed, t0), "eval_seed_base": eval_env_seed(seed) if eval_freq else None,
                   "normalize": cfg.normalize, "lagrangian": cfg.lagrangian, "residual": cfg.residual,
                   "final_lambda": _final_lambda(venv), "model": "model.zip",
                   "vecnormalize": ("model" + VECNORM_SUFFIX) if cfg.normalize is not None else None}
        from hsr_gym.io import json_text
        _write_text(outp / "train.json", json_text(summary))
        return TrainResult(outp, model_path, int(model.num_timesteps), wall, done / wall if wall > 0 else math.nan,
                           log.rows)
    finally:
        venv.close()
        if "eval_venv" in locals() and eval_venv is not None:
            eval_venv.close()
        if "model" in locals() and getattr(model, "_logger", None) is not None:
            model.logger.close()                 # its CSV / TensorBoard files (left open, they leak a handle)


def _final_lambda(venv):
    from .lagrangian import find_wrapper
    w = find_wrapper(venv)
    return None if w is None else float(w.lam)


def _config_yaml(cfg: TrainConfig, seed: int, resume) -> str:
    import yaml
    h = copy.deepcopy(cfg.raw)
    h["n_timesteps"] = int(cfg.n_timesteps)
    head = (f"# as run by hsr-gym train (algo {cfg.algo}, seed {seed}"
            + (f", resumed from {os.fspath(resume)}" if resume else "") + f"; from {cfg.source})\n")
    return head + yaml.safe_dump({cfg.env_id: h}, sort_keys=False)


# =========================================================================== benchmark

PPO_TARGET_STEPS_PER_S = 3000.0


def run_ppo_benchmark(quick: bool = False, config: str = "ppo") -> dict:
    """PPO end to end with the default training config (``configs/train/ppo.yaml``: its environment stack,
    network, rollout and update), without evaluation or checkpoints: one rollout + update to warm up (JIT,
    first reset), then a fixed number of rollouts (2 quick, 10 full) timed; ``steps_per_s`` is env steps
    per wall second, collection and gradient updates together.  Also the environment stack alone at a
    constant action (``env_steps_per_s``), in the same process, for the share PPO itself takes."""
    require_sb3()
    import torch
    cfg = load_train_config(config)
    torch.set_num_threads(1)
    venv, base = make_vec_env(cfg, cfg.n_envs, training=True)
    try:
        model = cfg.algo_class()(cfg.policy, venv, seed=0, device="cpu", verbose=0, **cfg.constructor_kwargs())
        base.seed(train_env_seed(0))
        rollout = int(cfg.algo_kwargs.get("n_steps", 2048)) * cfg.n_envs
        model.learn(rollout)
        n_roll = 2 if quick else 10
        t = time.perf_counter()
        model.learn(n_roll * rollout, reset_num_timesteps=False)
        wall = time.perf_counter() - t
        a = np.ones((cfg.n_envs, 1), np.float32)
        venv.reset()
        k = 16 if quick else 64
        t = time.perf_counter()
        for _ in range(k):
            venv.step(a)
        env_wall = time.perf_counter() - t
    finally:
        venv.close()
    return {"config": cfg.source, "n_envs": cfg.n_envs, "rollout_steps": rollout, "steps": n_roll * rollout,
            "wall_s": wall, "steps_per_s": n_roll * rollout / wall, "env_steps_per_s": k * cfg.n_envs / env_wall,
            "target_steps_per_s": PPO_TARGET_STEPS_PER_S, "torch_threads": 1}


def format_ppo_report(d: dict) -> str:
    ok = "meets target" if d["steps_per_s"] >= d["target_steps_per_s"] else "BELOW TARGET"
    return (f"PPO end to end ({Path(d['config']).name}, {d['n_envs']} envs, {d['steps']} steps in "
            f"{d['wall_s']:.1f} s): {d['steps_per_s']:.0f} steps/s (target >= {d['target_steps_per_s']:.0f}: {ok}); "
            f"the env stack alone {d['env_steps_per_s']:.0f} steps/s")


# =========================================================================== command

HELP = "train a Stable-Baselines3 agent (PPO, SAC, PPO-Lagrangian) on the crosswind environment"
DESCRIPTION = ("Train with Stable-Baselines3 on the batched environment (CrosswindSB3VecEnv, VecNormalize saved "
               "beside the model) from an RL Zoo hyper-parameter file keyed by the environment id "
               "(configs/train/: ppo, ppo_lagrangian, ppo_suite, ppo_suite_lagrangian, ppo_suite_residual, sac). Writes DIR/model.zip (+ "
               "model.vecnormalize.pkl), best/, checkpoints/, training_curve.csv (timesteps, return, cost, delay, "
               "overturns), progress.csv, eval/, tb/ (with tensorboard) and train.json last. Needs pip install "
               "'hsr_gym[rl]'. docs/training.md.")
FLAGS = {"config": "--config", "algo": "--algo", "n_timesteps": "--n-timesteps", "seed": "--seed", "out": "--out",
         "resume": "--resume", "eval_freq": "--eval-freq", "eval_episodes": "--eval-episodes",
         "checkpoint_freq": "--checkpoint-freq", "torch_threads": "--torch-threads"}


def _bundled_configs() -> list[str]:
    from hsr_gym.params.paths import known_names
    return known_names("train")


def add_arguments(p: argparse.ArgumentParser) -> None:
    """The flags of ``hsr-gym train`` (registered in :data:`hsr_gym.cli.COMMANDS`)."""
    p.add_argument("--config", required=True, metavar="NAME|FILE.yaml",
                   help="RL Zoo hyper-parameter file keyed by the env id, or a bundled name of configs/train/ "
                        "(" + ", ".join(_bundled_configs()) + ")")
    p.add_argument("--out", required=True, metavar="DIR", help="output folder (new or empty)")
    p.add_argument("--algo", default=None, choices=None, metavar="ALGO",
                   help="ppo or sac (default: from the config's file name, ppo*.yaml -> ppo)")
    p.add_argument("--seed", type=int, default=0, metavar="N", help="seed of the model and of the episodes")
    p.add_argument("--n-timesteps", type=int, default=None, metavar="N", help="override the config's n_timesteps")
    p.add_argument("--resume", default=None, metavar="CKPT.zip",
                   help="continue from a checkpoint (DIR/checkpoints/step_N.zip) up to n_timesteps in all")
    p.add_argument("--eval-freq", type=int, default=DEFAULT_EVAL_FREQ, metavar="STEPS",
                   help="steps between held-out evaluations, 0: none")
    p.add_argument("--eval-episodes", type=int, default=DEFAULT_EVAL_EPISODES, metavar="N",
                   help="episodes (= sub-environments) of each held-out evaluation")
    p.add_argument("--checkpoint-freq", type=int, default=DEFAULT_CHECKPOINT_FREQ, metavar="STEPS",
                   help="steps between checkpoints, 0: only the final model")
    p.add_argument("--torch-threads", type=int, default=1, metavar="N", help="torch CPU threads")
    p.add_argument("--overwrite", action="store_true", help="empty a non-empty --out folder when training starts")
    add_progress_flags(p)


def cmd(args: argparse.Namespace) -> int:
    prog = progress_wanted(args.progress)
    r = train(args.config, args.out, seed=args.seed, algo=args.algo, n_timesteps=args.n_timesteps,
              resume=args.resume, overwrite=args.overwrite, progress=prog, eval_freq=args.eval_freq,
              eval_episodes=args.eval_episodes, checkpoint_freq=args.checkpoint_freq, torch_threads=args.torch_threads)
    last = r.curve[-1] if r.curve else None
    tail = (f"; last rollout: return {last['return']:.1f}, cost {last['cost']:.3f}, delay {last['delay_s']:.1f} s, "
            f"{last['overturns']} overturns") if last else ""
    print(f"trained {r.timesteps} steps in {r.wall_s:.0f} s ({r.steps_per_s:.0f} steps/s){tail}")
    print(f"wrote {r.out}")
    return 0


__all__ = ["load_train_config", "train", "TrainConfig", "TrainResult", "make_vec_env", "EpisodeStatsVecEnv",
           "MixtureVecEnv",
           "train_env_seed", "eval_env_seed", "vecnormalize_path", "save_model", "CURVE_COLUMNS", "ENV_IDS", "ALGOS",
           "MODEL_META", "run_ppo_benchmark", "format_ppo_report", "add_arguments", "cmd", "HELP", "DESCRIPTION", "FLAGS"]
