"""A Stable-Baselines3 ``VecEnv`` over the native batched environment (needs the ``[rl]`` extra).

SB3 cannot consume a Gymnasium ``VectorEnv`` (SB3 issues 1608, 1745), and
``make_vec_env`` over N single environments loses the batched physics.
:class:`CrosswindSB3VecEnv` drives the same :class:`~hsr_gym.envs.core.EnvCore`
as the Gymnasium classes with SB3's conventions: a done sub-environment is
reset within the same ``step`` (its last observation in
``info["terminal_observation"]``, ``info["TimeLimit.truncated"]`` on a time
limit), seeds from ``VecEnv.seed`` (sub-environment i gets seed + i), and a
list of per-environment info dicts (``cost``, ``dQ_Q0``, ``nR``, ``speed_kmh``,
``position_m``, ``overturned``).  ``version`` is the environment version
(1, the default: ``hsr_gym/CrosswindSpeed-v1``'s reward and observation; 0:
v0's); ``close()`` shuts the physics' worker threads down.

With ``threads`` > 1 the next episodes of the sub-environments nearest their end
are drawn ahead, one per step on the worker threads beside the kernels (at most
:data:`PREFETCH_PER_ENVS` per 64 sub-environments wait), so that a reset within
``step`` only starts an episode already drawn; every sub-environment draws its
episodes from its own generator in the same order either way, so the results do
not depend on it (nor on ``threads``).

    from stable_baselines3 import PPO
    from stable_baselines3.common.vec_env import VecMonitor
    from hsr_gym.envs.sb3 import CrosswindSB3VecEnv
    venv = VecMonitor(CrosswindSB3VecEnv(16))
    PPO("MlpPolicy", venv).learn(100_000)
"""
from __future__ import annotations

from typing import Any

import numpy as np
from gymnasium import spaces
from gymnasium.utils import seeding
from stable_baselines3.common.vec_env.base_vec_env import VecEnv

from ..errors import ConfigError
from .core import EnvCore

INFO_KEYS = ("cost", "speed_kmh", "position_m", "overturned", "travel_time_s")
PREFETCH_PER_ENVS = 8     #: episodes drawn ahead and waiting, at most, per 64 sub-environments (≈ 1 MB each)


class CrosswindSB3VecEnv(VecEnv):
    """``num_envs`` crosswind environments as one SB3 ``VecEnv`` (see the module docstring)."""

    def __init__(self, num_envs: int = 8, config: Any = None, max_episode_steps: int = 600, threads: int | None = None,
                 version: int = 1):
        import os
        if isinstance(num_envs, bool) or not isinstance(num_envs, (int, np.integer)) or not 1 <= num_envs <= 4096:
            raise ConfigError("num_envs", num_envs, "an integer in [1, 4096]")
        if isinstance(max_episode_steps, bool) or not isinstance(max_episode_steps, (int, np.integer)) \
                or max_episode_steps < 1:
            raise ConfigError("max_episode_steps", max_episode_steps, "an integer >= 1")
        threads = min(2, os.cpu_count() or 1) if threads is None else threads
        self._core = EnvCore(config, int(num_envs), int(max_episode_steps), int(threads), version)
        self.max_episode_steps = int(max_episode_steps)
        self.render_mode = None
        self._rngs = None
        self._actions = None
        self._next: dict = {}     #: slot -> its next episode, drawn ahead from its generator
        self._prefetch_cap = 0 if self._core.phys.threads == 1 else max(1, PREFETCH_PER_ENVS * int(num_envs) // 64)
        obs_space = spaces.Box(self._core.obs_low, self._core.obs_high, dtype=np.float32)
        super().__init__(int(num_envs), obs_space, spaces.Box(-1.0, 1.0, (1,), np.float32))

    # ------------------------------------------------------------------ VecEnv API
    def reset(self):
        n = self.num_envs
        if self._rngs is None or any(s is not None for s in self._seeds):
            self._rngs = [seeding.np_random(s)[0] for s in self._seeds]
            self._next.clear()
        for i in range(n):
            self._core.reset_slot(i, self._rngs[i], self._next.pop(i, None))
            self.reset_infos[i] = dict(self._core.episode_info[i])
        self._reset_seeds()
        self._reset_options()
        return self._core.observe()

    def seed(self, seed: int | None = None):
        if seed is None:
            seed = int(np.random.SeedSequence().entropy % (2 ** 31))   # fresh seeds, as SB3 does
        self._seeds = [int(seed) + i for i in range(self.num_envs)]
        return self._seeds

    def step_async(self, actions: np.ndarray) -> None:
        self._actions = np.asarray(actions, dtype=np.float64).reshape(self.num_envs)

    def step_wait(self):
        core = self._core
        out = core.step(self._actions, prefetch=self._prefetch())
        self._next.update(out.drawn)
        truncated = (core.steps >= self.max_episode_steps) & ~out.terminated
        dones = out.terminated | truncated
        r = out.info["risk"]
        cols = [out.cost.tolist(), r["dQ_Q0"].tolist(), r["nR"].tolist()]
        cols += [np.asarray(out.info[k], float).tolist() for k in INFO_KEYS if k != "cost"]
        keys = ("cost", "dQ_Q0", "nR") + tuple(k for k in INFO_KEYS if k != "cost")
        infos = [dict(zip(keys, row)) for row in zip(*cols)]
        obs = out.obs
        if dones.any():
            for i in np.flatnonzero(dones):
                infos[i]["terminal_observation"] = obs[i].copy()
                infos[i]["TimeLimit.truncated"] = bool(truncated[i])
                core.reset_slot(i, self._rngs[i], self._next.pop(i, None))
                self.reset_infos[i] = dict(core.episode_info[i])
            obs = core.observe()
        return obs, out.reward.astype(np.float32), dones, infos

    def _prefetch(self) -> list:
        """The (slot, generator) pair to draw ahead in this step: the sub-environment nearest its end (by
        steps and by distance) without a drawn episode waiting, while fewer than the cap wait."""
        if len(self._next) >= self._prefetch_cap:
            return []
        core = self._core
        near = np.maximum(core.steps / self.max_episode_steps, core.phys.x / core.length)
        if self._next:
            near[list(self._next)] = -np.inf
        i = int(np.argmax(near))
        return [] if near[i] == -np.inf else [(i, self._rngs[i])]

    def close(self) -> None:
        """Shut the physics' worker thread pool down."""
        self._core.phys.close()

    def get_attr(self, attr_name: str, indices=None):
        idx = self._get_indices(indices)
        if attr_name in ("render_mode",):
            return [None for _ in idx]
        if hasattr(self, attr_name):
            return [getattr(self, attr_name) for _ in idx]
        raise AttributeError(attr_name)

    def set_attr(self, attr_name: str, value: Any, indices=None) -> None:
        raise AttributeError(f"CrosswindSB3VecEnv has no settable per-environment attribute {attr_name!r}")

    def env_method(self, method_name: str, *method_args, indices=None, **method_kwargs):
        raise AttributeError(f"CrosswindSB3VecEnv has no per-environment method {method_name!r}")

    def env_is_wrapped(self, wrapper_class, indices=None):
        return [False for _ in self._get_indices(indices)]
