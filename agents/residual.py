"""A residual policy over the envelope agent: the policy learns a correction to the envelope
agent's command instead of the command itself (residual policy learning: Silver et al. 2018,
"Residual Policy Learning", arXiv:1812.06298; Johannink et al. 2019, "Residual Reinforcement
Learning for Robot Control", ICRA).

With the envelope agent's action a_e = 2 v_e / V − 1 for the raw observation o (its speed v_e,
the line speed V; :class:`hsr_gym.agents.envelope_agent.EnvelopeAgent`, stateless), the policy

* observes [o, a_e] (the observation with the advice appended: one entry more), and
* acts with a_p in [−1, 1]; the environment gets clip(a_e + ``scale`` · a_p, −1, 1).

At a_p = 0 the policy is the envelope agent; ``scale`` = 1 lets it reach any speed from a stop
to the line speed (a correction of up to ± the line speed).  The physics and the reward are the
environment's own: only the action's origin moves.

Two pieces, so the same YAML runs under ``hsr-gym train`` and the RL Zoo:

* :class:`EnvelopeResidualWrapper` — an SB3 ``VecEnvWrapper`` for training; place it below
  ``VecNormalize`` (the zoo's ``vec_env_wrapper`` key does); the terminal observations in the infos
  get their advice appended too (SB3 bootstraps truncated episodes from them);
* :class:`ResidualAgent` — the trained model as an agent for the evaluation harness and the demo
  (``hsr-gym evaluate --agent ppo:PATH`` builds it when the model's training record names the
  wrapper): the same advice and the same action composition, on raw observations.

Config (docs/training.md)::

    vec_env_wrapper:
      - hsr_gym.agents.residual.EnvelopeResidualWrapper: {scale: 1.0, table: env_agent}
"""
from __future__ import annotations

import math
import numpy as np
from stable_baselines3.common.vec_env import VecEnvWrapper

from hsr_gym.errors import ConfigError

from .lagrangian import merge_kwargs

WRAPPER_NAME = "hsr_gym.agents.residual.EnvelopeResidualWrapper"
#: the wrapper's keyword arguments and their defaults
WRAPPER_DEFAULTS = {"scale": 1.0, "table": "env_agent"}


def check_wrapper_kwargs(kwargs, field: str = "vec_env_wrapper") -> dict:
    """The wrapper's keyword arguments, checked (unknown key or bad value → ConfigError naming ``field.key``)."""
    out = merge_kwargs(kwargs, WRAPPER_DEFAULTS, field)
    v = out["scale"]
    if isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(v) or not 0 < v <= 2:
        raise ConfigError(f"{field}.scale", v, "a number in (0, 2]")
    out["scale"] = float(v)
    if not isinstance(out["table"], str) or not out["table"]:
        raise ConfigError(f"{field}.table", out["table"], "an envelope table name of configs/agents/envelope/ or a path")
    from .envelope_agent import table_names, table_path
    if not table_path(out["table"]).is_file():
        raise ConfigError(f"{field}.table", out["table"], "an envelope table: " + ", ".join(table_names())
                          + " (configs/agents/envelope/) or an existing file")
    return out


def make_advisor(table: str = WRAPPER_DEFAULTS["table"]):
    """The envelope agent (default margins) that gives the advice."""
    from .envelope_agent import EnvelopeAgent, load_table
    return EnvelopeAgent(load_table(table))


def advice(advisor, obs: np.ndarray) -> np.ndarray:
    """The advisor's actions (n,) float32 for a batch of raw observations (n, d)."""
    a, _ = advisor.predict(np.asarray(obs), deterministic=True)
    return np.asarray(a, dtype=np.float32).reshape(-1)


def with_advice(obs: np.ndarray, adv: np.ndarray) -> np.ndarray:
    """[obs, advice]: (n, d + 1) float32."""
    return np.concatenate([np.asarray(obs, dtype=np.float32), np.asarray(adv, dtype=np.float32)[:, None]], axis=1)


def compose(adv: np.ndarray, a_policy: np.ndarray, scale: float) -> np.ndarray:
    """clip(a_e + scale · a_p, −1, 1): (n, 1) float32 (the policy's action is clipped to [−1, 1] first)."""
    ap = np.clip(np.asarray(a_policy, dtype=np.float64).reshape(-1), -1.0, 1.0)
    return np.clip(np.asarray(adv, dtype=np.float64) + scale * ap, -1.0, 1.0).astype(np.float32)[:, None]


def advice_space(space):
    """The observation space with the advice entry in [−1, 1] appended."""
    import gymnasium as gym
    return gym.spaces.Box(np.append(space.low, np.float32(-1.0)).astype(np.float32),
                          np.append(space.high, np.float32(1.0)).astype(np.float32), dtype=np.float32)


class EnvelopeResidualWrapper(VecEnvWrapper):
    """Observation [o, a_e], action clip(a_e + scale · a_p, −1, 1) (module docstring)."""

    def __init__(self, venv, scale: float = WRAPPER_DEFAULTS["scale"], table: str = WRAPPER_DEFAULTS["table"]):
        k = check_wrapper_kwargs({"scale": scale, "table": table})
        super().__init__(venv, observation_space=advice_space(venv.observation_space))
        self.scale = k["scale"]
        self.table = k["table"]
        self.advisor = make_advisor(self.table)
        self._adv = np.zeros(self.num_envs, np.float32)

    def reset(self):
        obs = self.venv.reset()
        self._adv = advice(self.advisor, obs)
        return with_advice(obs, self._adv)

    def step_async(self, actions):
        self.venv.step_async(compose(self._adv, actions, self.scale))

    def step_wait(self):
        obs, rew, dones, infos = self.venv.step_wait()
        for i in np.flatnonzero(dones):
            t = infos[i].get("terminal_observation")
            if t is not None:
                t = np.asarray(t)[None, :]
                infos[i]["terminal_observation"] = with_advice(t, advice(self.advisor, t))[0]
        self._adv = advice(self.advisor, obs)
        return with_advice(obs, self._adv), rew, dones, infos


class ResidualAgent:
    """A policy trained with :class:`EnvelopeResidualWrapper`, as an agent on raw observations:
    ``predict`` appends the envelope agent's advice, asks ``inner`` (an agent on the extended
    observation, e.g. :class:`hsr_gym.agents.registry.SB3Agent`) and composes the action."""

    def __init__(self, inner, scale: float = WRAPPER_DEFAULTS["scale"], table: str = WRAPPER_DEFAULTS["table"],
                 name: str | None = None):
        k = check_wrapper_kwargs({"scale": scale, "table": table}, "residual")
        self.inner = inner
        self.scale = k["scale"]
        self.table = k["table"]
        self.advisor = make_advisor(self.table)
        self.name = name or f"residual:{getattr(inner, 'name', type(inner).__name__)}"

    def predict(self, observation, state=None, episode_start=None, deterministic: bool = True):
        o = np.asarray(observation, dtype=np.float32)
        single = o.ndim == 1
        b = o[None, :] if single else o
        adv = advice(self.advisor, b)
        ap, state = self.inner.predict(with_advice(b, adv), state=state, episode_start=episode_start,
                                       deterministic=deterministic)
        a = compose(adv, ap, self.scale)
        return (a[0] if single else a), state

    def __repr__(self) -> str:
        return f"ResidualAgent(inner={self.inner!r}, scale={self.scale:g}, table={self.table!r})"


__all__ = ["ResidualAgent", "EnvelopeResidualWrapper", "check_wrapper_kwargs", "compose", "advice", "with_advice",
           "advice_space", "make_advisor", "WRAPPER_NAME", "WRAPPER_DEFAULTS"]
