"""PPO-Lagrangian on ``info["cost"]``: a cost wrapper and a multiplier callback around plain SB3 PPO.

The constrained problem: maximise the return J_r subject to J_c ≤ ``cost_limit``, J_c the mean
episode cost (the number of intervals with an excursion, ``info["cost"]`` summed over the
episode).  Its Lagrangian relaxation trains on the shaped reward

    r' = r − λ c          (c = info["cost"] of the step)

and moves the multiplier by projected gradient ascent on the dual, once per rollout:

    λ ← max(0, λ + ``lr_lambda`` · (J_c − ``cost_limit``))

with J_c the mean cost of the episodes that ended during the rollout (λ is kept when no episode
ended).  λ rises while the policy's episodes cost more than the limit and falls back to 0 when
they cost less, so a user sets the limit (excursion intervals per episode) instead of tuning a
fixed penalty weight.

Two pieces, so the same YAML runs under ``hsr-gym train`` and the RL Zoo:

* :class:`LagrangianCostWrapper` — a ``VecEnvWrapper`` that returns r − λ c, keeps λ, and counts the
  cost of each episode; place it below ``VecNormalize`` (the zoo's ``vec_env_wrapper`` key does);
* :class:`LagrangianCallback` — an SB3 callback that finds the wrapper in the training env, updates λ
  at the end of every rollout and logs ``lagrangian/lambda``, ``lagrangian/episode_cost`` and
  ``lagrangian/cost_limit``.

Config (docs/training.md)::

    vec_env_wrapper:
      - hsr_gym.agents.lagrangian.LagrangianCostWrapper: {cost_limit: 0.05, lr_lambda: 5.0, lambda_init: 0.0}
    callback: hsr_gym.agents.lagrangian.LagrangianCallback
"""
from __future__ import annotations

import math

import numpy as np
from stable_baselines3.common.callbacks import BaseCallback
from stable_baselines3.common.vec_env import VecEnvWrapper

from hsr_gym.errors import ConfigError

WRAPPER_NAME = "hsr_gym.agents.lagrangian.LagrangianCostWrapper"
CALLBACK_NAME = "hsr_gym.agents.lagrangian.LagrangianCallback"
#: the wrapper's keyword arguments and their defaults
WRAPPER_DEFAULTS = {"cost_limit": 0.05, "lr_lambda": 5.0, "lambda_init": 0.0, "lambda_max": 1000.0}


def merge_kwargs(kwargs, defaults: dict, field: str) -> dict:
    """A zoo wrapper's keyword mapping over its ``defaults`` (None: none); not a mapping or an unknown
    key → ConfigError naming ``field`` / ``field.key``.  The values are the caller's to check."""
    if kwargs is None:
        kwargs = {}
    if not isinstance(kwargs, dict):
        raise ConfigError(field, kwargs, "a mapping of " + ", ".join(defaults))
    for k, v in kwargs.items():
        if k not in defaults:
            raise ConfigError(f"{field}.{k}", v, "one of " + ", ".join(defaults))
    return {**defaults, **kwargs}


def check_wrapper_kwargs(kwargs, field: str = "vec_env_wrapper") -> dict:
    """The wrapper's keyword arguments, checked (unknown key or bad value → ConfigError naming ``field.key``)."""
    out = merge_kwargs(kwargs, WRAPPER_DEFAULTS, field)
    for k, v in out.items():
        if isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(v) or v < 0:
            raise ConfigError(f"{field}.{k}", v, "a finite number >= 0")
        out[k] = float(v)
    if out["lambda_init"] > out["lambda_max"]:
        raise ConfigError(f"{field}.lambda_init", out["lambda_init"], f"<= lambda_max ({out['lambda_max']:g})")
    return out


class LagrangianCostWrapper(VecEnvWrapper):
    """Reward r − λ · info["cost"]; λ is set by :class:`LagrangianCallback` (module docstring).

    ``episode_costs`` collects the cost of every episode that ends (the callback empties it once per
    rollout); ``lam`` is the current multiplier.
    """

    def __init__(self, venv, cost_limit: float = WRAPPER_DEFAULTS["cost_limit"],
                 lr_lambda: float = WRAPPER_DEFAULTS["lr_lambda"], lambda_init: float = WRAPPER_DEFAULTS["lambda_init"],
                 lambda_max: float = WRAPPER_DEFAULTS["lambda_max"]):
        super().__init__(venv)
        k = check_wrapper_kwargs({"cost_limit": cost_limit, "lr_lambda": lr_lambda, "lambda_init": lambda_init,
                                  "lambda_max": lambda_max})
        self.cost_limit = k["cost_limit"]
        self.lr_lambda = k["lr_lambda"]
        self.lambda_max = k["lambda_max"]
        self.lam = k["lambda_init"]
        self._ep_cost = np.zeros(self.num_envs)
        self.episode_costs: list[float] = []

    def reset(self):
        self._ep_cost[:] = 0.0
        return self.venv.reset()

    def step_wait(self):
        obs, rew, dones, infos = self.venv.step_wait()
        cost = np.array([float(i.get("cost", 0.0)) for i in infos])
        self._ep_cost += cost
        for i in np.flatnonzero(dones):
            self.episode_costs.append(float(self._ep_cost[i]))
            self._ep_cost[i] = 0.0
        return obs, (np.asarray(rew, dtype=np.float64) - self.lam * cost).astype(np.float32), dones, infos

    def update_lambda(self) -> float | None:
        """λ ← clip(λ + lr (J_c − limit), 0, lambda_max) from the episodes ended since the last call; returns J_c
        (None, λ kept, when none ended)."""
        if not self.episode_costs:
            return None
        jc = float(np.mean(self.episode_costs))
        self.episode_costs = []
        self.lam = float(min(max(0.0, self.lam + self.lr_lambda * (jc - self.cost_limit)), self.lambda_max))
        return jc

    def state(self) -> dict:
        """What a checkpoint keeps (``hsr-gym train --resume`` restores it)."""
        return {"lambda": self.lam, "cost_limit": self.cost_limit, "lr_lambda": self.lr_lambda,
                "lambda_max": self.lambda_max}


def find_wrapper(venv) -> LagrangianCostWrapper | None:
    """The :class:`LagrangianCostWrapper` in a chain of ``VecEnvWrapper`` s (None if there is none)."""
    v = venv
    while v is not None:
        if isinstance(v, LagrangianCostWrapper):
            return v
        v = getattr(v, "venv", None)
    return None


class LagrangianCallback(BaseCallback):
    """Updates the wrapper's λ at the end of every rollout (module docstring) and logs it."""

    def __init__(self, verbose: int = 0):
        super().__init__(verbose)
        self.wrapper: LagrangianCostWrapper | None = None
        self.last_cost: float | None = None

    def _on_training_start(self) -> None:
        self.wrapper = find_wrapper(self.training_env)
        if self.wrapper is None:
            raise ConfigError("callback", CALLBACK_NAME, f"used together with vec_env_wrapper {WRAPPER_NAME}")

    def _on_step(self) -> bool:
        return True

    def _on_rollout_end(self) -> None:
        jc = self.wrapper.update_lambda()
        if jc is not None:
            self.last_cost = jc
            self.logger.record("lagrangian/episode_cost", jc)
        self.logger.record("lagrangian/lambda", self.wrapper.lam)
        self.logger.record("lagrangian/cost_limit", self.wrapper.cost_limit)


__all__ = ["LagrangianCostWrapper", "LagrangianCallback", "find_wrapper", "check_wrapper_kwargs", "WRAPPER_NAME",
           "CALLBACK_NAME", "WRAPPER_DEFAULTS"]
