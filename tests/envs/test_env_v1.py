"""hsr_gym/CrosswindSpeed-v1: the reward where time counts (its two properties) and the fixes of v0's
review (docs/environment.md "Version history"); each fix test fails on the v0 code."""
import time
import warnings

import gymnasium as gym
import numpy as np
import pytest

import hsr_gym  # noqa: F401
from hsr_gym.envs import ENV_IDS, LATEST_ENV_ID, MAX_EPISODE_STEPS
from hsr_gym.envs.config import REWARD_V1, load_config
from hsr_gym.envs.core import KAPPA_SCALE, EnvCore
from hsr_gym.envs.vector import CrosswindSpeedVectorEnv
from hsr_gym.errors import ConfigError

CALM = {"wind": {"turbulent": False, "process": {"base_kmh": 0.0, "storm_probability": 0.0, "gust_rate_per_min": 0.0,
                                                  "drift_sigma": 0.0}},
        "track_class": 6}


def straight(length_m, v_kmh=300):
    return {"route": {"name": "straight", "line_speed_kmh": v_kmh,
                      "segments": [{"type": "straight", "length_m": length_m}]}}


def test_v1_is_registered_and_v0_keeps_its_reward():
    assert {"hsr_gym/CrosswindSpeed-v1", "hsr_gym/CrosswindSpeedStorm-v1"} <= set(ENV_IDS)
    assert LATEST_ENV_ID == "hsr_gym/CrosswindSpeed-v1"
    for eid in ("hsr_gym/CrosswindSpeed-v1", "hsr_gym/CrosswindSpeedStorm-v1"):
        assert gym.spec(eid).max_episode_steps == MAX_EPISODE_STEPS
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", DeprecationWarning)   # gymnasium: "v0 is out of date"
        e0 = gym.make("hsr_gym/CrosswindSpeed-v0")
    e1 = gym.make("hsr_gym/CrosswindSpeed-v1")
    e0.reset(seed=5)
    e1.reset(seed=5)
    _, r0, *_, i0 = e0.step(np.ones(1, np.float32))
    _, r1, *_, i1 = e1.step(np.ones(1, np.float32))
    assert set(i0["rewards"]) == {"progress", "risk", "excursion", "comfort", "overturn"}
    assert set(i1["rewards"]) == set(i0["rewards"]) | {"time"}
    assert e0.unwrapped.config.reward.overturn == 100.0 and e0.unwrapped.config.reward.time == 0.0
    assert e1.unwrapped.config.reward.overturn == REWARD_V1["overturn"] and i1["rewards"]["time"] == -1.0
    # same physics: the v1 reward is v0's minus 1 (progress is below 1 on this step)
    assert i1["rewards"]["progress"] == i0["rewards"]["progress"] <= 1.0
    assert r1 == pytest.approx(r0 - 1.0, abs=1e-12)


def test_slower_risk_free_runs_return_strictly_less_at_gamma_1():
    """Closed form: on a calm straight of L = 6000 m at V = 300 km/h, every interval's progress − time
    is min(Δx/(VΔt), 1) − 1 = −(the interval's delay), so the undiscounted return is
    Σ progress − N + Σ comfort, and a constant fraction f of line speed arrives later for smaller f:
    the returns of f = 0.4, 0.6, 0.8, 1.0 increase strictly (none has an excursion)."""
    fr = np.array([0.4, 0.6, 0.8, 1.0])
    env = CrosswindSpeedVectorEnv(4, config={**CALM, **straight(6000.0)}, version=1)
    env.reset(seed=0)
    a = (2.0 * fr - 1.0)[:, None].astype(np.float32)
    ret, n, prog, comf, done = np.zeros(4), np.zeros(4, int), np.zeros(4), np.zeros(4), np.zeros(4, bool)
    for _ in range(MAX_EPISODE_STEPS):
        _, r, te, tr, info = env.step(a)
        on = ~done
        assert not np.any(info["cost"][on]), "a risk-free comparison"
        ret[on] += r[on]
        n[on] += 1
        prog[on] += info["rewards"]["progress"][on]
        comf[on] += info["rewards"]["comfort"][on]
        assert np.all(info["rewards"]["progress"][on] <= 1.0)
        done |= te | tr
        if done.all():
            break
    assert done.all() and not np.any(tr)
    np.testing.assert_allclose(ret, prog - n + comf, atol=1e-9)
    assert np.all(np.diff(n) < 0)                   # slower arrives later ...
    assert np.all(np.diff(ret) > 0.0)               # ... and returns strictly less
    assert ret[-1] > -3.0                           # at line speed: almost no delay


def test_one_overturn_costs_more_than_the_largest_delay():
    """Bound: per interval 0 <= progress <= w_p and time = −w_t, so a risk-free episode of at most T
    intervals returns at least −T·w_t (standing still throughout: the largest delay), and an episode
    that overturns at step k returns at most k·(w_p − w_t) − W <= T·max(0, w_p − w_t) − W.  W > T ·
    max(w_p, w_t) makes the overturn worse: v1 has W = 1000 > 600 · 1.  Checked on the registered
    configs, and on a run that overturns (76-80 km/h of mean wind at line speed) against T·w_t."""
    for eid in ("hsr_gym/CrosswindSpeed-v1", "hsr_gym/CrosswindSpeedStorm-v1"):
        env = gym.make(eid)
        env.reset(seed=0)
        w, T = env.unwrapped.config.reward, env.spec.max_episode_steps
        assert w.overturn > T * max(w.progress, w.time) and w.time > 0.0
    cfg = {"route": {"name": "short", "line_speed_kmh": 300, "segments": [
        {"type": "straight", "length_m": 600}, {"type": "transition", "length_m": 200},
        {"type": "arc", "radius_m": 5000, "direction": "right", "cant_mm": 120, "length_m": 600}]},
        "wind": {"process": {"base_kmh": [76, 80], "storm_probability": 0.0, "max_kmh": 80}}}
    n = 8
    env = CrosswindSpeedVectorEnv(n, config=cfg, version=1)
    env.reset(seed=2)
    ret, done, over = np.zeros(n), np.zeros(n, bool), np.zeros(n, bool)
    for _ in range(20):
        _, r, te, tr, info = env.step(np.ones((n, 1), np.float32))
        ret[~done] += r[~done]
        over |= info["overturned"] & ~done
        done |= te | tr
    assert over.any()
    w = env.config.reward
    assert np.all(ret[over] < -MAX_EPISODE_STEPS * w.time)


def test_v1_refuses_weights_without_the_two_properties():
    with pytest.raises(ConfigError, match="reward.overturn"):
        CrosswindSpeedVectorEnv(2, config={"reward": {"overturn": 500.0}}, version=1)
    with pytest.raises(ConfigError, match="reward.overturn"):
        CrosswindSpeedVectorEnv(2, max_episode_steps=1200, version=1)     # 1000 <= 1200 · 1
    with pytest.raises(ConfigError, match="reward.time"):
        CrosswindSpeedVectorEnv(2, config={"reward": {"time": 0.0}}, version=1)
    with pytest.raises(ConfigError, match="reward.overturn"):
        gym.make("hsr_gym/CrosswindSpeed-v1", max_episode_steps=1200, time_limit_steps=1200)
    CrosswindSpeedVectorEnv(2, config={"reward": {"overturn": 500.0}}, version=0)   # v0: no such rule


def test_v1_env_checkers_pass_without_warnings():
    from gymnasium.utils.env_checker import check_env
    env = gym.make("hsr_gym/CrosswindSpeed-v1")
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        check_env(env.unwrapped)
    assert [str(w.message) for w in caught] == []


# ----------------------------------------------------------------------------- fixes (fail on v0's code)

@pytest.mark.parametrize("version", [0, 1])
def test_anemometer_holds_its_reading_beyond_a_short_record(version):
    """A storm of 80 km/h (22 m/s) from t = 0 held for the whole episode, wind record 30 s, 45 steps:
    the physics holds the last mean wind beyond the record, so must the anemometer (v0's code wrapped
    to the reading at t = 0, the calm before the front: 26 → 0.7 m/s); v1 also builds the record
    over the whole limit (max_episode_steps · interval)."""
    cfg = {**straight(20000.0, 100), "wind": {"record_s": 30.0, "turbulent": False, "process": {
        "base_kmh": 0.0, "storm_probability": 1.0, "storm_peak_kmh": 80.0, "storm_rise_s": 1.0,
        "storm_hold_s": 3600.0, "storm_start_fraction": 0.0, "gust_rate_per_min": 0.0, "drift_sigma": 0.0}}}
    env = CrosswindSpeedVectorEnv(1, config=cfg, max_episode_steps=60, version=version)
    i10 = env._core.obs_names.index("wind_mean_10s")
    env.reset(seed=1)
    if version == 1:
        assert env.config.wind.record_s >= 60 * env.config.control_interval_s
    for k in range(45):
        obs, _, te, tr, info = env.step(np.full((1, 1), -0.5, np.float32))
        if k >= 12:
            assert info["wind_at_car_ms"][0] > 20.0
            assert obs[0, i10] * 50.0 > 18.0, (k, obs[0, i10] * 50.0)


def test_autoreset_step_keeps_the_stepped_sub_envs_info():
    """Sub-env 0 runs a 500 m straight at line speed and ends; on its autoreset step sub-env 1 (at
    0.2 × line speed) still steps: its speed, position and travel time keep their values and masks
    (v0's code replaced them by the reset info under the resetting mask)."""
    env = CrosswindSpeedVectorEnv(2, config={**CALM, **straight(500.0)}, version=1)
    env.reset(seed=0)
    a = np.array([[1.0], [-0.6]], np.float32)
    for _ in range(30):
        _, _, te, tr, info = env.step(a)
        if te[0]:
            break
    assert te[0] and not te[1]
    _, _, _, _, info = env.step(a)                     # sub-env 0 resets, sub-env 1 steps
    for k in ("speed_kmh", "position_m", "travel_time_s"):
        assert info["_" + k].tolist() == [True, True], k
    assert info["position_m"][0] == 0.0 and info["position_m"][1] > 0.0
    assert info["travel_time_s"][1] > 0.0 and info["_cost"].tolist() == [False, True]


def test_scenario_blocks_merge_recursively():
    cfg = load_config({"route": {"generator": {"length_m": [3000, 4000]}}, "wind": {"process": {"base_kmh": 10}}})
    g = cfg.route.generator
    assert g.length_m.values == (3000, 4000) and g.line_speed_kmh == 300 and g.radius_m == (3000, 9000)
    assert cfg.wind.process.base_kmh.values == (10,) and cfg.wind.process.storm_probability == 0.5
    # a discrete draw and a fixed route replace as a whole
    assert load_config({"track_class": {"choices": [5]}}).track_class.values == (5,)
    assert load_config(straight(2000.0)).route.fixed is not None


def test_time_elapsed_is_scaled_by_the_episode_limit_in_v1():
    cfg = {"reward": {"overturn": 2000.0}}
    for T in (300, 1200):
        env = gym.make("hsr_gym/CrosswindSpeed-v1", config=cfg, max_episode_steps=T, time_limit_steps=T)
        env.reset(seed=0)
        it = env.unwrapped._core.obs_names.index("time_elapsed")
        for _ in range(3):
            obs, *_ = env.step(np.ones(1, np.float32))
        assert obs[it] == pytest.approx(3.0 / T, rel=1e-6)


def test_curvature_observation_covers_the_smallest_radius_in_v1():
    """Routes allow R >= 150 m (κ · 1000 m = 6.67); v0 clipped at 5 (R = 200 m)."""
    r = {"route": {"name": "tight", "line_speed_kmh": 60, "segments": [
        {"type": "straight", "length_m": 100}, {"type": "transition", "length_m": 100},
        {"type": "arc", "radius_m": 150, "direction": "left", "cant_mm": 0, "length_m": 3000}]},
         "observation": {"preview_m": [500]}}
    env = CrosswindSpeedVectorEnv(1, config=r, version=1)
    obs, _ = env.reset(seed=0)
    j = env._core.obs_names.index("curvature_ahead_500 m")
    assert obs[0, j] == pytest.approx(KAPPA_SCALE / 150.0, rel=1e-6)


def test_single_and_vector_reset_infos_have_the_same_keys():
    _, i1 = gym.make("hsr_gym/CrosswindSpeed-v1").reset(seed=0)
    _, iv = CrosswindSpeedVectorEnv(2, version=1).reset(seed=0)
    assert set(i1) == {k for k in iv if not k.startswith("_")}
    assert iv["route"][0] == i1["route"] and iv["route_length_m"][0] == i1["route_length_m"]


def test_human_rendering_honours_render_fps(monkeypatch):
    """Agg backend: frames are drawn off-screen; at render_fps = 2, reset + 3 steps take >= 3/2 s (unpaced,
    four frames take about 0.6-0.8 s here)."""
    import matplotlib
    matplotlib.use("Agg")
    env = gym.make("hsr_gym/CrosswindSpeed-v1", render_mode="human").unwrapped
    env.metadata = {**env.metadata, "render_fps": 2}
    t0 = time.monotonic()
    env.reset(seed=0)
    for _ in range(3):
        env.step(np.ones(1, np.float32))
    assert time.monotonic() - t0 >= 1.5
    env.close()


def test_sb3_adapter_close_stops_its_worker_threads():
    from hsr_gym.envs.sb3 import CrosswindSB3VecEnv
    venv = CrosswindSB3VecEnv(16, config=straight(3000.0), max_episode_steps=30, threads=2)
    venv.seed(0)
    venv.reset()
    venv.step(np.ones((16, 1), np.float32))
    # its own workers (not those of an environment an earlier test left to the garbage collector, which
    # stop on their own, later)
    own = list(venv._core.phys._executor._threads)
    assert own and all(t.name.startswith("hsr_gym") and t.is_alive() for t in own)
    venv.close()
    assert not any(t.is_alive() for t in own)


def test_core_uses_max_episode_steps():
    core = EnvCore(None, 1, 900, version=1)
    assert core.time_scale_s() == 900.0 and core.cfg.wind.record_s >= 900.0


def test_single_env_default_limit_is_the_registered_one():
    from hsr_gym.envs import crosswind
    assert crosswind.MAX_EPISODE_STEPS == MAX_EPISODE_STEPS
    assert gym.make("hsr_gym/CrosswindSpeed-v1").unwrapped._core.max_episode_steps == MAX_EPISODE_STEPS
