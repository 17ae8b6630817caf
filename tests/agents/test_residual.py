"""The residual policy over the envelope agent (hsr_gym.agents.residual): the action composition
(closed form), a zero correction is the envelope agent exactly (invariant, on the environment), the
advice in the observation and in the terminal observations, the training config and the reload
as a residual agent, bad input."""
from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
import yaml

from hsr_gym.errors import ConfigError

sb3 = pytest.importorskip("stable_baselines3")
pytest.importorskip("torch")

from hsr_gym.agents import make_agent                                   # noqa: E402
from hsr_gym.agents import residual as res                               # noqa: E402
from hsr_gym.agents import train as tr                                  # noqa: E402
from hsr_gym.envs.sb3 import CrosswindSB3VecEnv                          # noqa: E402

ROOT = Path(__file__).resolve().parents[2]
ENV_ID = "hsr_gym/CrosswindSpeed-v1"
SHORT = {"route": {"generator": {"length_m": [1200, 1500]}}, "wind": {"process": {"base_kmh": [50, 70]}}}


def test_compose_closed_form():
    adv = np.array([-1.0, -0.2, 0.5, 0.9], np.float32)
    ap = np.array([0.3, -0.5, 0.8, 2.0])                                  # the last beyond the action space
    got = res.compose(adv, ap, 0.5)
    want = np.clip(adv + 0.5 * np.clip(ap, -1, 1), -1, 1)
    assert got.shape == (4, 1) and got.dtype == np.float32
    assert np.allclose(got[:, 0], want, atol=1e-7)
    assert np.array_equal(res.compose(adv, np.zeros(4), 1.0)[:, 0], adv)


def test_zero_correction_drives_exactly_as_the_envelope_agent():
    """Invariant: with a_p = 0 the wrapped environment runs the envelope agent's episode, step for step
    (the same observations and rewards as the envelope agent driving the same seeded environment), and
    the appended entry is the envelope agent's action for the observation (terminal ones included)."""
    env_a = CrosswindSB3VecEnv(3, config=SHORT)
    env_a.seed(11)
    w = res.EnvelopeResidualWrapper(env_a, scale=1.0)
    env_b = CrosswindSB3VecEnv(3, config=SHORT)
    env_b.seed(11)
    agent = make_agent("envelope")
    assert w.observation_space.shape == (env_b.observation_space.shape[0] + 1,)
    oa, ob = w.reset(), env_b.reset()
    ended = 0
    for _ in range(80):
        assert np.array_equal(oa[:, :-1], ob)
        a_env = agent.predict(ob)[0]
        assert np.array_equal(oa[:, -1], a_env[:, 0])
        oa, ra, da, ia = w.step(np.zeros((3, 1), np.float32))
        ob, rb, db, ib = env_b.step(a_env)
        assert np.array_equal(ra, rb) and np.array_equal(da, db)
        for i in np.flatnonzero(da):
            ended += 1
            t_a, t_b = ia[i]["terminal_observation"], ib[i]["terminal_observation"]
            assert t_a.shape == (t_b.shape[0] + 1,) and np.array_equal(t_a[:-1], t_b)
            assert t_a[-1] == agent.predict(t_b)[0][0]
    assert ended > 0                                                      # terminal observations were checked
    w.close()
    env_b.close()


def _residual_config(tmp_path: Path, **wrapper_kw) -> Path:
    d = yaml.safe_load((ROOT / "configs" / "train" / "ppo.yaml").read_text())
    h = d[ENV_ID]
    h.update(n_envs=4, n_steps=32, batch_size=64, n_epochs=1, n_timesteps=256, env_kwargs={"config": SHORT},
             vec_env_wrapper=[{res.WRAPPER_NAME: wrapper_kw}])
    p = tmp_path / "ppo_res.yaml"
    p.write_text(yaml.safe_dump(d))
    return p


def test_trained_residual_model_reloads_as_a_residual_agent(tmp_path):
    """A model trained through the wrapper records it; ``ppo:PATH`` gives a ResidualAgent on the raw
    observation whose action is the composition of the advice and the model's own action on the
    normalised [observation, advice]."""
    cfg = tr.load_train_config(_residual_config(tmp_path, scale=0.5))
    assert cfg.residual == {"scale": 0.5, "table": "env_agent"}
    r = tr.train(_residual_config(tmp_path, scale=0.5), tmp_path / "run", seed=0, eval_freq=0, checkpoint_freq=0)
    agent = make_agent(f"ppo:{r.model_path}")
    assert isinstance(agent, res.ResidualAgent) and agent.scale == 0.5
    env = CrosswindSB3VecEnv(2, config=SHORT)
    env.seed(3)
    obs = env.reset()
    a, _ = agent.predict(obs)
    adv = make_agent("envelope").predict(obs)[0][:, 0]
    ap, _ = agent.inner.predict(res.with_advice(obs, adv))
    assert np.allclose(a, res.compose(adv, ap, 0.5))
    assert agent.predict(obs[0])[0].shape == (1,)
    env.close()


@pytest.mark.parametrize("kw, field", [({"scale": 0.0}, "scale"), ({"scale": 3}, "scale"),
                                       ({"table": "no-such-table"}, "table"), ({"gain": 1}, "gain")])
def test_bad_wrapper_settings_name_the_field(tmp_path, kw, field):
    with pytest.raises(ConfigError) as e:
        tr.load_train_config(_residual_config(tmp_path, **kw))
    assert e.value.field == f"{ENV_ID}.vec_env_wrapper.{field}"


def test_an_unknown_or_repeated_wrapper_is_refused(tmp_path):
    p = _residual_config(tmp_path)
    d = yaml.safe_load(p.read_text())
    d[ENV_ID]["vec_env_wrapper"] = ["some.module.Wrapper"]
    p.write_text(yaml.safe_dump(d))
    with pytest.raises(ConfigError) as e:
        tr.load_train_config(p)
    assert e.value.field == f"{ENV_ID}.vec_env_wrapper"
    d[ENV_ID]["vec_env_wrapper"] = [res.WRAPPER_NAME, res.WRAPPER_NAME]
    p.write_text(yaml.safe_dump(d))
    with pytest.raises(ConfigError) as e:
        tr.load_train_config(p)
    assert e.value.field == f"{ENV_ID}.vec_env_wrapper"


def test_the_shipped_policy_loads_for_evaluation_and_with_plain_sb3():
    """The shipped policy (agents/policies/ppo_crosswind.zip) loads through ``ppo:PATH`` with its
    statistics and through plain ``PPO.load``; its observation space is the environment's, with the
    advice entry when its training record names the residual wrapper."""
    from hsr_gym.demo import default_policy_path
    p = default_policy_path()
    m = sb3.PPO.load(p, device="cpu")
    agent = make_agent(f"ppo:{p}")
    env = CrosswindSB3VecEnv(2)
    n = env.observation_space.shape[0]
    meta = getattr(m, tr.MODEL_META)
    assert m.observation_space.shape == ((n + 1,) if meta.get("residual") else (n,))
    assert isinstance(agent, res.ResidualAgent) == bool(meta.get("residual"))
    env.seed(0)
    a, _ = agent.predict(env.reset())
    assert a.shape == (2, 1) and np.all(np.abs(a) <= 1.0)
    env.close()
