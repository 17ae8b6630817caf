"""Agents by name: ``make_agent("constant:0.8")``, ``make_agent("wind-alarm:shinkansen")``.

A spec is ``NAME`` or ``NAME:ARG``; a bare path to a rule-table YAML is a wind-alarm
agent.  :data:`FACTORIES` maps each name to a factory ``(arg: str | None) -> agent``;
adding an agent kind is adding an entry.

========================  ===================================================================
``constant[:F]``          :class:`~hsr_gym.agents.baselines.ConstantAgent`, F × line speed (default 1)
``wind-alarm[:TABLE]``    :class:`~hsr_gym.agents.baselines.WindAlarmAgent` with a bundled table of
                          ``configs/agents/`` (default ``shinkansen``) or a YAML path
``envelope[:TABLE]``      :class:`~hsr_gym.agents.envelope_agent.EnvelopeAgent` with the solver's table
                          ``configs/agents/envelope/env_agent.yaml`` (default) or another table (name or path)
``ppo:PATH``, ``sac:PATH``  a Stable-Baselines3 model zip (``model.save``), loaded on the CPU as an
                          :class:`SB3Agent`: the ``VecNormalize`` statistics saved beside it
                          (``NAME.vecnormalize.pkl``, or the zoo's ``vecnormalize.pkl``) normalise the
                          observation, then its own ``predict`` drives it (needs ``pip install hsr_gym[rl]``);
                          a model trained with ``normalize`` whose statistics are missing, or a model
                          for another observation shape, is refused (ConfigError)
========================  ===================================================================
"""
from __future__ import annotations

import zipfile
from pathlib import Path
from typing import Callable

from hsr_gym.errors import ConfigError

from .baselines import ConstantAgent, WindAlarmAgent, load_rule_table, rule_table_names

DEFAULT_WIND_ALARM_TABLE = "shinkansen"


def _constant(arg: str | None):
    if arg is None:
        return ConstantAgent(1.0)
    try:
        f = float(arg)
    except ValueError:
        raise ConfigError("agent", f"constant:{arg}", "constant[:FRACTION], FRACTION a number in [0, 1] "
                          "(the fraction of the line speed), e.g. constant:0.8") from None
    return ConstantAgent(f)


def _wind_alarm(arg: str | None):
    return WindAlarmAgent(load_rule_table(arg or DEFAULT_WIND_ALARM_TABLE))


def _envelope(arg: str | None):
    from .envelope_agent import DEFAULT_TABLE, EnvelopeAgent, load_table   # lazily: `python -m` runs that module
    return EnvelopeAgent(load_table(arg or DEFAULT_TABLE))


class SB3Agent:
    """A Stable-Baselines3 model with the observation normalisation it was trained with.

    ``predict`` normalises the observation with the saved ``VecNormalize`` statistics as
    ``VecNormalize.normalize_obs`` does with ``training=False`` — clip((obs − mean) / sqrt(var + ε),
    ±``clip_obs``), the statistics frozen, rewards not touched — and calls the model's own ``predict``.
    ``vecnormalize`` None (or one with ``norm_obs`` false): the observation goes to the model as it is.
    The statistics are kept as plain arrays (``obs_mean``, ``obs_var``), so the agent deep-copies and
    pickles as the harness needs."""

    def __init__(self, model, vecnormalize=None, name: str | None = None):
        import numpy as np
        self.model = model
        self.obs_mean = self.obs_var = None
        if vecnormalize is not None and getattr(vecnormalize, "norm_obs", True):
            self.obs_mean = np.array(vecnormalize.obs_rms.mean, dtype=np.float64)
            self.obs_var = np.array(vecnormalize.obs_rms.var, dtype=np.float64)
            self.clip_obs = float(vecnormalize.clip_obs)
            self.epsilon = float(vecnormalize.epsilon)
        self.observation_space = model.observation_space
        self.action_space = model.action_space
        self.name = name or type(model).__name__.lower()

    def normalize_obs(self, obs):
        import numpy as np
        if self.obs_mean is None:
            return np.asarray(obs, dtype=np.float32)
        o = np.asarray(obs, dtype=np.float64)
        return np.clip((o - self.obs_mean) / np.sqrt(self.obs_var + self.epsilon), -self.clip_obs,
                       self.clip_obs).astype(np.float32)

    def predict(self, observation, state=None, episode_start=None, deterministic: bool = True):
        return self.model.predict(self.normalize_obs(observation), state=state, episode_start=episode_start,
                                  deterministic=deterministic)


def _expected_obs_shape() -> tuple[int, ...]:
    """The observation shape of the default environment (``hsr_gym/CrosswindSpeed-v1``)."""
    from hsr_gym.envs.config import load_config
    from hsr_gym.envs.core import observation_table
    cfg = load_config(None)
    return (len(observation_table(len(cfg.preview_m), cfg.preview_m, 1)),)


def _vecnormalize_file(p: Path) -> Path | None:
    """The statistics beside the model ``X/NAME.zip``: ``X/NAME.vecnormalize.pkl`` (``hsr-gym train``) or
    ``X/vecnormalize.pkl`` (the RL Zoo's layout); None if neither exists."""
    for c in (p.with_name(p.stem + ".vecnormalize.pkl"), p.with_name("vecnormalize.pkl")):
        if c.is_file():
            return c
    return None


def _sb3(algo: str) -> Callable[[str | None], object]:
    def make(arg: str | None):
        spec = f"{algo}:{arg}" if arg is not None else algo
        if not arg:
            raise ConfigError("agent", spec, f"{algo}:PATH, PATH a Stable-Baselines3 {algo.upper()} model zip "
                              "(saved with model.save)")
        p = Path(arg)
        if not p.is_file():
            raise ConfigError("agent", spec, f"{algo}:PATH with PATH an existing Stable-Baselines3 model zip")
        if not zipfile.is_zipfile(p):
            raise ConfigError("agent", spec, f"a Stable-Baselines3 {algo.upper()} model zip (this file is not a "
                              "zip archive)")
        with zipfile.ZipFile(p) as z:
            names = set(z.namelist())
        if "data" not in names or "policy.pth" not in names:
            raise ConfigError("agent", spec, f"a Stable-Baselines3 {algo.upper()} model zip (this zip has no "
                              "'data' and 'policy.pth' entries: not saved by model.save)")
        try:
            import stable_baselines3 as sb3
        except ImportError:
            raise ConfigError("agent", spec, "stable-baselines3 installed (pip install hsr_gym[rl])") from None
        cls = getattr(sb3, algo.upper())
        try:
            model = cls.load(str(p), device="cpu")
        except Exception as e:   # a damaged or foreign zip: SB3 raises many kinds (KeyError, ValueError, ...)
            raise ConfigError("agent", spec, f"a Stable-Baselines3 {algo.upper()} model zip (loading failed: "
                              f"{type(e).__name__}: {' '.join(str(e).split())[:200]})") from None
        meta = getattr(model, "hsr_gym_train", None)
        residual = meta.get("residual") if isinstance(meta, dict) else None
        want = _expected_obs_shape()
        if residual:                       # trained on [observation, envelope advice] (agents/residual.py)
            want = (want[0] + 1,)
        have = tuple(getattr(model.observation_space, "shape", None) or ())
        if have != want:
            raise ConfigError("agent", spec, f"a policy for this environment's observations, shape {want} (this "
                              f"model was trained on observations of shape {have})")
        trained_normalized = isinstance(meta, dict) and bool(meta.get("normalize")) and bool(meta.get("norm_obs", True))
        vn_path = _vecnormalize_file(p)
        vn = None
        if vn_path is None and trained_normalized:
            raise ConfigError("agent", spec, f"a model with its normalisation statistics beside it "
                              f"({p.stem}.vecnormalize.pkl is missing; the model was trained with normalize)")
        if vn_path is not None:
            import pickle
            try:
                with open(vn_path, "rb") as f:
                    vn = pickle.load(f)
            except Exception as e:
                raise ConfigError("agent", spec, f"readable VecNormalize statistics in {vn_path.name} ({type(e).__name__})")\
                    from None
            shape = tuple(getattr(getattr(vn, "obs_rms", None), "mean", ()).shape) if hasattr(vn, "obs_rms") else None
            if not hasattr(vn, "normalize_obs") or shape != want:
                raise ConfigError("agent", spec, f"VecNormalize statistics for observations of shape {want} in "
                                  f"{vn_path.name} (they have shape {shape})")
        # the name the comparison tables show: the file's, or its run folder's for a run's model.zip
        label = f"{algo}:{p.parent.name}/{p.name}" if p.name == "model.zip" and p.parent.name else f"{algo}:{p.name}"
        agent = SB3Agent(model, vn, name=label)
        if residual:
            from .residual import ResidualAgent, check_wrapper_kwargs
            try:
                kw = check_wrapper_kwargs(residual, "residual")
            except ConfigError as e:
                raise ConfigError("agent", spec, f"a model whose training record's residual settings are valid "
                                  f"({e.field}: {e.allowed})") from None
            return ResidualAgent(agent, name=label, **kw)
        return agent
    return make


#: name → factory(arg or None) -> an object with predict(obs, state, episode_start, deterministic)
FACTORIES: dict[str, Callable[[str | None], object]] = {
    "constant": _constant,
    "wind-alarm": _wind_alarm,
    "envelope": _envelope,
    "ppo": _sb3("ppo"),
    "sac": _sb3("sac"),
}


def allowed_specs() -> str:
    """What ``make_agent`` accepts, as one line."""
    return ("constant[:FRACTION], wind-alarm[:TABLE] (TABLE: " + ", ".join(rule_table_names()) +
            ", or a YAML path), envelope[:TABLE], ppo:PATH, sac:PATH, or a rule-table YAML path")


def make_agent(spec: str):
    """The agent named by ``spec`` (module docstring); unknown names → ConfigError listing what is allowed."""
    if not isinstance(spec, str) or not spec.strip():
        raise ConfigError("agent", spec, allowed_specs())
    spec = spec.strip()
    if spec.endswith((".yaml", ".yml")) and ":" not in spec.split("/")[0]:
        return WindAlarmAgent(load_rule_table(spec))
    name, sep, arg = spec.partition(":")
    if name not in FACTORIES:
        raise ConfigError("agent", spec, allowed_specs())
    return FACTORIES[name](arg if sep else None)


class AgentFactory:
    """A picklable zero-argument factory of the agent ``spec`` (for worker processes)."""

    def __init__(self, spec: str):
        make_agent(spec)                # fail early, in the caller's process
        self.spec = spec

    def __call__(self):
        return make_agent(self.spec)

    def __repr__(self) -> str:
        return f"AgentFactory({self.spec!r})"


__all__ = ["SB3Agent", "FACTORIES", "make_agent", "allowed_specs", "AgentFactory", "DEFAULT_WIND_ALARM_TABLE"]
