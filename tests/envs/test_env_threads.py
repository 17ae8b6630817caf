"""The multi-threaded step of the batched environment (docs/performance.md "The environment"): the
autoresets drawn on the worker threads beside the kernels, the episodes the SB3 adapter draws ahead,
the speed controller and the inputs in one kernel call, and the thread count, give exactly (bit for
bit) what the serial path gives."""
import numpy as np
import pytest

import hsr_gym  # noqa: F401
from hsr_gym.envs import _kernels as K
from hsr_gym.envs.batch import BatchPhysics
from hsr_gym.envs.config import load_config
from hsr_gym.envs.episode import IRREGULARITY_DX_M, PROCESS_DT_S, ROUTE_DX_M, WIND_DT_S
from hsr_gym.envs.vector import CrosswindSpeedVectorEnv, _masked, _merge_reset_info
from hsr_gym.excitation_kernel import build_inputs

#: short episodes (time limit 6 intervals; storms: lift-off and overturns) so that many sub-envs reset
STORM = "storm"
LIMIT = 6


class SerialResets(CrosswindSpeedVectorEnv):
    """The vector env's step as it was before the autoresets moved onto the worker threads: every
    resetting sub-env is reset (serially, on the calling thread) before the others are stepped."""

    def step(self, actions):
        a = np.asarray(actions, dtype=np.float64)
        resetting = self._needs_reset.copy()
        active = ~resetting
        a = np.where(active, a.reshape(self.num_envs), 0.0)
        for i in np.flatnonzero(resetting):
            self._core.reset_slot(i, self._rngs[i])
        out = self._core.step(a, active)
        terminated = out.terminated & active
        truncated = (self._core.steps >= self.max_episode_steps) & active
        reward = np.where(active, out.reward, 0.0)
        self._needs_reset = terminated | truncated
        info = _masked(out.info, active)
        if resetting.any():
            _merge_reset_info(info, self._reset_info(resetting), resetting)
        return out.obs, reward, terminated, truncated, info


def _flat(info: dict, prefix: str = "") -> dict:
    out = {}
    for k, v in info.items():
        if isinstance(v, dict):
            out.update(_flat(v, prefix + k + "."))
        elif np.asarray(v).dtype != object:
            out[prefix + k] = np.asarray(v)
    return out


def _run(env, steps: int = 16, seed: int = 7) -> list:
    """Everything the env returns over ``steps`` random steps (every third at line speed)."""
    obs, info = env.reset(seed=seed)
    rec = [("reset", obs, _flat(info))]
    rng = np.random.default_rng(seed)
    for k in range(steps):
        a = rng.uniform(-1, 1, (env.num_envs, 1)).astype(np.float32)
        if k % 3 == 0:
            a[:] = 1.0
        o, r, te, tr, info = env.step(a)
        rec.append((o, r, te, tr, _flat(info)))
    env.close()
    return rec


def _assert_same(ra: list, rb: list) -> int:
    """Bit-for-bit equality of two records, info entries under a False mask included; the resets seen."""
    resets = 0
    for a, b in zip(ra, rb, strict=True):
        for xa, xb in zip(a[:-1], b[:-1], strict=True):
            if isinstance(xa, str):
                assert xa == xb
            else:
                np.testing.assert_array_equal(xa, xb)
        assert a[-1].keys() == b[-1].keys()
        for k in a[-1]:
            np.testing.assert_array_equal(a[-1][k], b[-1][k], err_msg=k)
        resets += int(np.sum(a[-1].get("_route", 0)))
    return resets


@pytest.mark.parametrize("config", [None, STORM])
def test_autoresets_drawn_on_the_worker_threads_equal_resetting_first(config):
    """NEXT_STEP autoresets: the episodes drawn on the threads beside the kernels and started after them
    give what resetting those sub-envs first (serially) and then stepping the others gives, including
    the values under False masks (distance and jerk 0 on the reset step, the reset's commanded speed)."""
    n = 24
    new = _run(CrosswindSpeedVectorEnv(n, config=config, max_episode_steps=LIMIT, threads=2, version=1))
    old = _run(SerialResets(n, config=config, max_episode_steps=LIMIT, threads=2, version=1))
    resets = _assert_same(new, old)
    assert resets >= 2 * n                # the initial reset and at least one autoreset of every sub-env


def test_thread_count_does_not_change_the_results():
    """1, 2 and 3 threads (1, 2 and 3 slot ranges; twice as many while episodes are drawn): the same
    results bit for bit (each slot's arithmetic does not depend on the ranges)."""
    n = 48
    recs = [_run(CrosswindSpeedVectorEnv(n, config=STORM, max_episode_steps=LIMIT, threads=t, version=1), 10)
            for t in (1, 2, 3)]
    phys = BatchPhysics(load_config(STORM, version=1), n, threads=3)
    assert [len(phys.chunks(k)) for k in (1, 2)] == [3, 6]
    assert _assert_same(recs[0], recs[1]) > n
    _assert_same(recs[0], recs[2])


def test_a_failing_draw_is_raised_on_the_calling_thread_after_the_threads_stop():
    cfg = load_config(None, version=1)
    phys = BatchPhysics(cfg, 16, threads=2)
    rng = np.random.default_rng(0)
    for i in range(16):
        phys.reset_slot(i, phys.new_episode(rng))
    vcmd = np.full(16, 50.0)
    act = np.ones(16, bool)
    act[3] = False

    def bad():
        raise ValueError("no episode")
    with pytest.raises(ValueError, match="no episode"):
        phys.step(vcmd, act, [(3, bad, True)])
    ok = phys.step(vcmd, act, [(3, lambda: phys.new_episode(rng), True)])   # the threads still serve
    assert ok.x[3] == 0.0 and ok.distance[3] == 0.0 and len(ok.episodes) == 1
    phys.close()


def test_sb3_episodes_drawn_ahead_equal_episodes_drawn_at_the_reset():
    """The SB3 adapter with threads draws the next episodes ahead (beside the kernels); with one thread it
    draws them at the reset: the same observations, rewards, dones and infos (terminal observations
    included), and a reset() without new seeds starts the episodes waiting."""
    pytest.importorskip("stable_baselines3")
    from hsr_gym.envs.sb3 import CrosswindSB3VecEnv

    def run(threads):
        env = CrosswindSB3VecEnv(16, config=STORM, max_episode_steps=LIMIT, threads=threads)
        started = []
        orig = env._core.reset_slot

        def reset_slot(i, rng, episode=None):
            started.append(episode is not None)
            return orig(i, rng, episode)
        env._core.reset_slot = reset_slot
        env.seed(3)
        rec = [env.reset()]
        rng = np.random.default_rng(1)
        for k in range(20):
            if k == 11:
                rec.append(env.reset())            # no new seeds: the same generators go on
            env.step_async(rng.uniform(-1, 1, (16, 1)).astype(np.float32))
            obs, rew, done, infos = env.step_wait()
            rec += [obs, rew, done]
            rec += [np.concatenate([np.ravel(np.asarray(v, float)) for d in infos for v in d.values()])]
        env.close()
        return rec, started
    a, drawn_a = run(1)
    b, drawn_b = run(2)
    for x, y in zip(a, b, strict=True):
        np.testing.assert_array_equal(x, y)
    assert not any(drawn_a)
    assert sum(drawn_b) >= 4               # resets that started an episode drawn ahead (one drawn per step)


def test_controller_inputs_is_the_stages_one_by_one():
    """controller_inputs (one call per range) = speed_knots, the frozen slots held, samples and
    build_inputs called one after the other, bit for bit, compiled and as Python."""
    cfg = load_config(None, version=1)
    ph = BatchPhysics(cfg, 3)
    rng = np.random.default_rng(5)
    for i in range(3):
        ph.reset_slot(i, ph.new_episode(rng))
    ph.vcmd[:] = [80.0, 20.0, 60.0]
    ph.v[:] = [70.0, 30.0, 0.0]
    ph.t[:] = 3.0
    c = cfg.dynamics
    frozen = np.array([False, True, False])
    active = np.array([True, True, False])
    T, nk = ph.T, ph.n_knots
    lim = (c.max_accel_ms2, c.power_per_mass_W_kg, c.resistance_a_ms2, c.resistance_b_1_s, c.resistance_c_1_m,
           c.service_brake_ms2, c.jerk_limit_ms3, c.tracking_time_s)

    def tables():
        return (ph.axles, ph.b0, ph.idb, ph.ik, ph.ioff, ph.irr_x0, IRREGULARITY_DX_M)

    def wind():
        return (ph.wp, PROCESS_DT_S, ph.wp_n, ph.tdb, ph.tk, ph.toff, ph.tsign, ph.tscale, WIND_DT_S)

    def outs():
        z = np.zeros
        return [z((3, nk + 1)), z((3, nk + 1)), z((3, nk + 1)), z((3, T)), z((3, T)), z((3, T)),
                ph.ex_state.copy(), z((3, T, ph.U.shape[2])), z((3, T, 5)), z((3, 2))]
    for fused, speed, smp, inputs in ((K.controller_inputs, K.speed_knots, K.samples, build_inputs),
                                      (K.controller_inputs.py_func, K.speed_knots.py_func, K.samples.py_func,
                                       build_inputs.py_func)):
        a = outs()
        kv, ka, kx, xs, vs, ts, st, U, W, ws = a
        fused(ph.v, ph.a, ph.x, ph.t, ph.vcmd, frozen, ph.rt, ph.rt_x0, ROUTE_DX_M, ph.rt_n, nk, ph.h_knot, *lim,
              ph.n_sub, ph.dt, kv, ka, kx, xs, vs, ts, *tables(), *wind(), st, active, ph.aero, U, W, ws)
        b = outs()
        kv, ka, kx, xs, vs, ts, st, U, W, ws = b
        speed(ph.v, ph.a, ph.x, ph.vcmd, ph.rt, ph.rt_x0, ROUTE_DX_M, ph.rt_n, nk, ph.h_knot, *lim, kv, ka, kx)
        kv[frozen], ka[frozen], kx[frozen] = ph.v[frozen, None], 0.0, ph.x[frozen, None]
        smp(kv, ka, kx, ph.h_knot, ph.n_sub, xs, vs)
        ts[:] = ph.t[:, None] + ph.dt * np.arange(1, T + 1)[None, :]
        inputs(ts, xs, vs, *tables(), ph.rt, ph.rt_x0, ROUTE_DX_M, ph.rt_n, *wind(), ph.dt, st, active, ph.aero,
               U, W, ws)
        for x, y in zip(a, b, strict=True):
            np.testing.assert_array_equal(x, y)
        assert np.all(a[0][1] == 30.0) and np.all(a[1][1] == 0.0)      # the frozen slot holds its speed
        assert np.all(a[7][2] == 0.0)                                    # the inactive slot's inputs not built
