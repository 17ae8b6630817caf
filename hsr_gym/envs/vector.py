"""Native vector version of ``hsr_gym/CrosswindSpeed-v1`` (and v0; one batched physics call per step).

``gymnasium.make_vec("hsr_gym/CrosswindSpeed-v1", num_envs=64,
vectorization_mode="vector_entry_point")`` builds :class:`CrosswindSpeedVectorEnv`:
all sub-environments advance together through
:class:`~hsr_gym.envs.batch.BatchPhysics` (one engine call per vehicle
variant), like Gymnasium's ``CartPoleVectorEnv`` next to ``CartPoleEnv``.

* Autoreset: ``AutoresetMode.NEXT_STEP`` — the step after a sub-environment
  terminates or truncates resets it (its action is ignored, reward 0, both
  flags False, ``info`` holds the reset info under the usual ``_key`` masks,
  combined with the stepped sub-environments' values: a key both carry, e.g.
  ``speed_kmh``, has the reset value where resetting and the step's value
  elsewhere, and its mask is the union).  The resetting sub-environments' new
  episodes are drawn on the physics' worker threads while the others are
  stepped, and started after them: the same results as resetting first
  (tested bit for bit, values under False masks included).
* Seeding: ``reset(seed=s)`` seeds sub-environment i with ``s + i`` (a list
  of seeds is taken as is), exactly as N single environments reset with
  those seeds, and every later episode of sub-environment i draws from its
  own generator — so the vector env reproduces N single environments.
* Truncation at ``max_episode_steps`` (passed by ``make_vec`` from the
  registration, 600).
"""
from __future__ import annotations

import os
from typing import Any

import gymnasium as gym
import numpy as np
from gymnasium import spaces
from gymnasium.utils import seeding
from gymnasium.vector import AutoresetMode, VectorEnv
from gymnasium.vector.utils import batch_space

from ..errors import ConfigError
from .core import EnvCore
from .crosswind import RENDER_FPS


class CrosswindSpeedVectorEnv(VectorEnv):
    """``num_envs`` crosswind speed environments in one batch (see :class:`~hsr_gym.envs.crosswind.CrosswindSpeedEnv`)."""

    metadata = {"render_modes": ["rgb_array"], "render_fps": RENDER_FPS, "autoreset_mode": AutoresetMode.NEXT_STEP}

    def __init__(self, num_envs: int = 1, config: Any = None, max_episode_steps: int | None = 600,
                 render_mode: str | None = None, threads: int | None = None, version: int = 0):
        if isinstance(num_envs, bool) or not isinstance(num_envs, (int, np.integer)) or not 1 <= num_envs <= 4096:
            raise ConfigError("num_envs", num_envs, "an integer in [1, 4096]")
        if max_episode_steps is not None and (isinstance(max_episode_steps, bool) or
                                              not isinstance(max_episode_steps, (int, np.integer)) or
                                              max_episode_steps < 1):
            raise ConfigError("max_episode_steps", max_episode_steps, "None or an integer >= 1")
        if render_mode is not None and render_mode not in self.metadata["render_modes"]:
            raise ConfigError("render_mode", render_mode, "None or 'rgb_array'")
        if threads is None:
            threads = min(2, os.cpu_count() or 1)
        if isinstance(threads, bool) or not isinstance(threads, (int, np.integer)) or not 1 <= threads <= 64:
            raise ConfigError("threads", threads, "None (up to 2, as cores allow) or an integer in [1, 64]")
        self.num_envs = int(num_envs)
        self.render_mode = render_mode
        self.max_episode_steps = None if max_episode_steps is None else int(max_episode_steps)
        self.version = version
        self._core = EnvCore(config, self.num_envs, self.max_episode_steps, int(threads), version)
        self._base_cfg = self._core.cfg
        self.single_action_space = spaces.Box(-1.0, 1.0, (1,), np.float32)
        self.single_observation_space = spaces.Box(self._core.obs_low, self._core.obs_high, dtype=np.float32)
        self.action_space = batch_space(self.single_action_space, self.num_envs)
        self.observation_space = batch_space(self.single_observation_space, self.num_envs)
        self._rngs: list[np.random.Generator] | None = None
        self._needs_reset = np.zeros(self.num_envs, bool)
        self._renderer = None

    @property
    def config(self):
        return self._core.cfg

    def _seed(self, seed) -> None:
        n = self.num_envs
        if seed is None:
            seeds = [None] * n
        elif isinstance(seed, (int, np.integer)) and not isinstance(seed, bool):
            seeds = [int(seed) + i for i in range(n)]
        elif isinstance(seed, (list, tuple)) and len(seed) == n:
            seeds = list(seed)
        else:
            raise ConfigError("seed", seed, f"None, an int, or a list of {n} ints")
        self._rngs = [seeding.np_random(s)[0] for s in seeds]
        self._np_random, self._np_random_seed = seeding.np_random(seeds[0])

    def reset(self, *, seed: int | list | None = None, options: dict | None = None):
        if seed is not None or self._rngs is None:
            self._seed(seed)
        if options:
            if not isinstance(options, dict) or set(options) - {"scenario"}:
                raise ConfigError("options", options, "a dict with the only key 'scenario'")
            sc = options.get("scenario", "<unset>")
            if sc != "<unset>":
                self._core.set_scenario(self._base_cfg if sc is None else sc)
        for i in range(self.num_envs):
            self._core.reset_slot(i, self._rngs[i])
        self._needs_reset[:] = False
        return self._core.observe(), self._reset_info(np.ones(self.num_envs, bool))

    def _reset_info(self, mask: np.ndarray) -> dict:
        """The reset info (the single environment's keys, :data:`EnvCore.RESET_INFO_KEYS`) under ``_key`` masks."""
        out = {}
        for k, v in self._core.reset_info(mask).items():
            out[k] = v
            out["_" + k] = mask.copy()
        return out

    def step(self, actions):
        if self._rngs is None:
            raise gym.error.ResetNeeded("call reset() before step()")
        a = np.asarray(actions, dtype=np.float64)
        if a.size != self.num_envs:
            raise ConfigError("actions", f"array of shape {a.shape}", f"shape ({self.num_envs}, 1), in [-1, 1]")
        resetting = self._needs_reset.copy()
        active = ~resetting
        a = np.where(active, a.reshape(self.num_envs), 0.0)     # the actions of resetting sub-envs are ignored
        self._core.check_actions(a)                              # before any sub-environment changes
        # the autoresets: drawn on the worker threads beside the kernels, as if reset before the step
        out = self._core.step(a, active, [(i, self._rngs[i]) for i in np.flatnonzero(resetting)])
        steps = self._core.steps
        terminated = out.terminated & active
        truncated = np.zeros(self.num_envs, bool) if self.max_episode_steps is None else \
            (steps >= self.max_episode_steps) & active
        reward = np.where(active, out.reward, 0.0)
        self._needs_reset = terminated | truncated
        info = _masked(out.info, active)
        if resetting.any():
            _merge_reset_info(info, self._reset_info(resetting), resetting)
        return out.obs, reward, terminated, truncated, info

    def render(self):
        if self.render_mode is None:
            gym.logger.warn("render() called without a render_mode; pass render_mode='rgb_array'")
            return None
        from .render import Renderer
        if self._renderer is None:
            self._renderer = Renderer()
        return tuple(self._renderer.frame(self._core.render_view(i)) for i in range(self.num_envs))

    def close_extras(self, **kwargs):
        if self._renderer is not None:
            self._renderer.close()
            self._renderer = None
        self._core.phys.close()


def _merge_reset_info(info: dict, reset_info: dict, resetting: np.ndarray) -> None:
    """Into a step's ``info``, the reset info of the sub-envs ``resetting`` (an autoreset step): the
    stepped sub-envs keep their values and ``_key`` masks; a key only the reset has is added."""
    for k, v in reset_info.items():
        if k.startswith("_") or k not in info:
            info[k] = info[k] | v if k in info else v
        else:
            info[k] = np.where(resetting, v, info[k])


def _masked(info: dict, mask: np.ndarray) -> dict:
    out = {}
    for k, v in info.items():
        out[k] = _masked(v, mask) if isinstance(v, dict) else np.asarray(v)
        out["_" + k] = mask.copy()
    return out
