"""The environment's physics layer against the reference implementations it must equal.

* build_inputs (the batched input kernel on per-episode tables) == hsr_gym.excitation.Excitation
  (the route, track and wind records sampled directly) on a canted curve with wind;
* risk_chunk's interval peaks (the batched criteria kernel, as the environment calls it) == the
  public vectorised criteria of hsr_gym.physics.risk on the whole record, including lifted
  wheels and a standstill;
* the speed controller respects its traction, braking, jerk and ATP limits;
* the route generator obeys the design rules it is given; the wind process and the
  anemometer do what their docstrings say; the ATP braking curve has its closed form.
"""
import dataclasses
import math

import numpy as np
import pytest

from hsr_gym.envs import _kernels as K
from hsr_gym.envs.config import load_config
from hsr_gym.envs.batch import BatchPhysics
from hsr_gym.excitation_kernel import build_inputs
from hsr_gym.physics import fast_model as fm
from hsr_gym.physics import risk_kernel as RK
from hsr_gym.envs.episode import (IRREGULARITY_DX_M, PROCESS_DT_S, ROUTE_DX_M, WIND_DT_S, anemometer_readings,
                                   irregularity_stretch, mean_wind_process, permitted_speed, turbulence_database)
from hsr_gym.excitation import Excitation
from hsr_gym.physics.irregularity import TrackIrregularity
from hsr_gym.constants import KMH
from hsr_gym.physics.wind import aero_loads, aero_loads_track

CURVE = {"name": "c", "line_speed_kmh": 300, "segments": [
    {"type": "straight", "length_m": 300}, {"type": "transition", "length_m": 300},
    {"type": "arc", "radius_m": 4000, "direction": "left", "cant_mm": 150, "length_m": 3000},
    {"type": "transition", "length_m": 300}, {"type": "straight", "length_m": 3000}]}


@pytest.fixture(scope="module")
def curve_physics():
    cfg = load_config({"route": CURVE, "track_class": 6})
    ph = BatchPhysics(cfg, 1)
    ep = ph.new_episode(np.random.default_rng(3))
    ph.reset_slot(0, ep)
    return ph, ep


def test_inputs_kernel_equals_excitation_on_a_canted_curve_with_wind(curve_physics):
    ph, ep = curve_physics
    # the same irregularity as a TrackIrregularity (record position 0 at route position irr_x0)
    irr = np.asarray(irregularity_stretch(ep, int((ep.route.length + 100.0) / IRREGULARITY_DX_M)), float)
    x = np.arange(irr.shape[0]) * IRREGULARITY_DX_M
    tr = TrackIrregularity(x, {"profile": 0.5 * (irr[:, 0] + irr[:, 1]), "cross_level": irr[:, 1] - irr[:, 0],
                               "alignment": 0.5 * (irr[:, 2] + irr[:, 3]), "gauge": irr[:, 2] - irr[:, 3]})
    wp = dataclasses.replace(ph.wind_params, direction_deg=90.0)
    Um = 22.0
    ex = Excitation(ph.vehicle, ep.route, tr, None, wp, Um, None, -ep.irr_x0)
    T, dt = 400, 0.005
    t = np.arange(1, T + 1) * dt
    xs = 350.0 + 70.0 * t + 3.0 * t ** 2          # through the transition into the arc, accelerating
    vs = 70.0 + 6.0 * t
    Uref = ex.inputs(t, xs, vs, dt)
    # kernel: constant mean wind blowing towards the right of the track (90° from the heading,
    # clockwise), no turbulence: plan direction φ = 0 and a route table whose heading column is
    # π/2 (the kernel's direction is heading − φ; the heading is used for nothing else)
    U = np.zeros((1, T, fm.N_INPUTS))
    W = np.zeros((1, T, 5))
    wp = np.zeros_like(ph.wp)
    wp[0, :, 0] = Um
    rt = ph.rt.copy()
    rt[0, :, 2] = math.pi / 2
    no_turb = np.zeros(1)
    build_inputs(t[None], xs[None], vs[None], ph.axles, ph.b0, ph.idb, ph.ik, ph.ioff, ph.irr_x0, IRREGULARITY_DX_M,
                 rt, ph.rt_x0, ROUTE_DX_M, ph.rt_n, wp, PROCESS_DT_S, ph.wp_n, ph.tdb, ph.tk, ph.toff, ph.tsign,
                 no_turb, WIND_DT_S, dt, np.zeros((1, 4)), np.ones(1, bool), ph.aero, U, W,
                 np.zeros((1, 2)))
    np.testing.assert_allclose(W[0, :, 4], math.pi / 2, rtol=1e-15)
    scale = np.maximum(np.abs(Uref).max(axis=0), 1e-12)
    rel = np.abs(U[0] - Uref).max(axis=0) / scale
    # rails, frame accelerations: identical formulas; the route table is linear between 0.5 m nodes
    assert rel[:16].max() < 1e-6, rel[:16]
    assert rel[16:20].max() < 1e-3, rel[16:20]     # second differences of the tabulated roll angle
    assert rel[20:23].max() < 1e-9, rel[20:23]     # aerodynamic loads: the same function
    assert np.all(U[0, :, 23] == 1.0)


def test_aero_track_loads_equal_aero_loads_for_a_fixed_direction(curve_physics):
    ph, _ = curve_physics
    rng = np.random.default_rng(0)
    V = rng.uniform(0, 90, 50)
    Um = rng.uniform(0, 40, 50)
    u, v, w = (rng.normal(0, 3, 50) for _ in range(3))
    for d in (90.0, 270.0, 60.0, 120.0):
        wp = dataclasses.replace(ph.wind_params, direction_deg=d)
        ref = aero_loads(V, Um, u, v, w, ph.vehicle.aerodynamics, wp, ph.cg)
        fy, fz, mx = aero_loads_track(V, Um, u, v, w, np.full(50, math.radians(d)), ph.vehicle.aerodynamics, wp,
                                      ph.cg)
        np.testing.assert_allclose(fy, ref.lateral_force_y_N, rtol=1e-12, atol=1e-9)
        np.testing.assert_allclose(fz, ref.lift_N, rtol=1e-12, atol=1e-9)
        np.testing.assert_allclose(mx, ref.roll_moment_x_N_m, rtol=1e-12, atol=1e-9)


def test_risk_kernel_peaks_equal_the_vectorised_criteria_with_lift_off_standstill_and_overturn():
    """risk_chunk as the environment calls it (chunk peaks only, carried state) against the public
    whole-record functions of hsr_gym.physics.risk (scipy's sosfilt, cumulative-sum sliding means)."""
    from scipy import signal
    from hsr_gym.physics.risk import (DEFAULT_Q_FILTER, intercept_ratio, lowpass, nadal, overturned,
                                      prudhomme, prudhomme_limit, unloading)
    rng = np.random.default_rng(1)
    Q0 = np.full(8, 68_000.0) + rng.uniform(-500, 500, 8)
    dt, T, n_chunks = 0.005, 200, 8
    t = np.arange(T * n_chunks) * dt
    Q = Q0 + 30_000 * np.sin(2 * np.pi * 1.3 * t)[:, None] * np.array([1, -1] * 4) \
        + rng.normal(0, 8_000, (t.size, 8))
    Q[300:330, 2] = 0.0                 # a lifted wheel (Q = 0: the engine clips lifted wheels to 0)
    Q[900:905, 5] = 0.0
    Q[1080:1090, 3] = 0.0               # lifted during the standstill
    Q[1550:1560, 0::2] = 0.0            # the left side off: overturned at step 150 of chunk 7
    Y = rng.normal(0, 15_000, (t.size, 8))
    v = np.concatenate([np.full(600, 40.0), np.linspace(40, 0, 400), np.zeros(200), np.linspace(0, 20, 400)])
    x = np.concatenate([[0.0], np.cumsum(v[1:] * dt)])
    P = Q0.reshape(4, 2).sum(axis=1)
    # the reference: every criterion on the whole record, then the peaks of each chunk
    qf = lowpass(Q, dt, DEFAULT_Q_FILTER)
    un, ir = unloading(qf, Q0), intercept_ratio(qf)
    nad, pru, ov = nadal(Q, Y, x), prudhomme(Y, x, P), overturned(Q)
    full = x - 2.0 >= x[0]
    # the kernel, chunk by chunk
    sos = DEFAULT_Q_FILTER.sos(dt)
    zi = (signal.sosfilt_zi(sos)[:, None, :] * Q[0][None, :, None])[None]
    cap, nch = RK.WINDOW_CAP, RK.N_WINDOW_CHANNELS
    win = (np.zeros((1, cap)), np.zeros((1, cap, nch)), np.zeros((1, cap, nch)), np.zeros((1, cap), np.int64))
    meta, lastbad = np.zeros((1, 4)), np.full((1, nch), -1, np.int64)
    Q0side = Q0.reshape(2, 2, 2).sum(axis=1)[None]
    lim = prudhomme_limit(P)[None]
    out = np.zeros((1, RK.N_RISK_OUT))
    for c in range(n_chunks):
        sl = slice(c * T, (c + 1) * T)
        QY = np.concatenate([Q[sl], Y[sl]], axis=1)[None]
        RK.risk_chunk(QY, np.zeros((1, 0, 8)), x[None, sl], Q0side, lim, sos, zi, *win, meta, lastbad, 2.0, 0.0,
                      0.0, False, np.ones(1, bool), out, np.zeros((1, 0, RK.N_STEP_COLUMNS)))
        f = full[sl]
        yq = nad.mean[sl][f]
        yq = yq[np.isfinite(yq)]
        pr = pru.ratio[sl][f]
        hit = np.flatnonzero(ov.step[sl])
        ref = np.array([un.vehicle[sl].max(), un.side[sl, 0].max(), un.side[sl, 1].max(), ir.vehicle[sl].max(),
                        yq.max() if yq.size else -np.inf, pr.max() if pr.size else -np.inf,
                        float(nad.lifted[sl].any()), float(hit[0]) if hit.size else -1.0])
        got = out[0]
        finite = np.isfinite(ref)
        assert np.array_equal(np.isfinite(got), finite), (c, got, ref)
        np.testing.assert_allclose(got[finite], ref[finite], rtol=1e-9, atol=1e-9)
        if c == 1:                      # the chunk with the lifted wheel: lifted, Y/Q of the other windows finite
            assert got[6] == 1.0 and np.isfinite(got[4])
    assert out[0, 7] == 150.0


def test_speed_controller_respects_its_limits():
    cfg = load_config({"route": CURVE})
    c = cfg.dynamics
    n, nk, h = 3, 4000, 0.05                    # 200 s: enough to stop from 80 m/s
    rt = np.zeros((n, 40000, 5))
    rt[:, :, 4] = 83.3
    line = np.full(40000, 83.3)
    line[20000:] = 30.0                      # a lower line speed ahead for slot 2: the ATP braking curve
    rt[2, :, 4] = permitted_speed(line, ROUTE_DX_M, c.service_brake_ms2 * c.atp_brake_fraction)
    kv, ka, kx = (np.zeros((n, nk + 1)) for _ in range(3))
    v0 = np.array([0.0, 80.0, 80.0])
    K.speed_knots(v0, np.zeros(n), np.zeros(n), np.array([83.3, 0.0, 83.3]), rt, np.zeros(n), ROUTE_DX_M,
                  np.full(n, 40000), nk, h, c.max_accel_ms2, c.power_per_mass_W_kg, c.resistance_a_ms2,
                  c.resistance_b_1_s, c.resistance_c_1_m, c.service_brake_ms2, c.jerk_limit_ms3, c.tracking_time_s,
                  kv, ka, kx)
    assert ka.max() <= c.max_accel_ms2 + 1e-12
    assert ka.min() >= -c.service_brake_ms2 - 0.2 - 1e-12            # brake + running resistance
    moving = kv[:, 1:-1] > 0.1          # the knot that ends at standstill may brake harder (the stop itself)
    assert np.abs(np.diff(ka[:, :-1], axis=1))[moving].max() <= c.jerk_limit_ms3 * h + 1e-12
    assert np.all(kv >= 0.0) and kv[1, -1] == 0.0                    # slot 1 brakes to a stop and stays
    np.testing.assert_allclose(np.diff(kx, axis=1), kv[:, :-1] * h + 0.5 * ka[:, :-1] * h * h, rtol=1e-12, atol=1e-9)
    # slot 0 accelerates from rest: power-limited above v = P/(m a)
    assert kv[0, -1] > 5.0
    # slot 2 never runs much above the permitted speed (tracking lag, not a violation of the ATP curve)
    x_over = kx[2] >= 20000 * ROUTE_DX_M
    assert np.all(kv[2][x_over] <= 30.0 + 3.0)


def test_permitted_speed_is_the_braking_curve():
    dx, a = 0.5, 0.49
    line = np.full(20001, 83.3)
    line[12000:14000] = 40.0
    vp = permitted_speed(line, dx, a)
    x = np.arange(line.size) * dx
    d = 12000 * dx - x
    expected = np.where(d > 0, np.minimum(83.3, np.sqrt(40.0 ** 2 + 2 * a * np.maximum(d, 0))), 40.0)
    expected[14000:] = 83.3
    np.testing.assert_allclose(vp[:12000], expected[:12000], rtol=1e-12)
    np.testing.assert_allclose(vp[12000:14000], 40.0, rtol=1e-12)
    np.testing.assert_allclose(vp[14000:], 83.3, rtol=1e-12)
    assert np.all(vp <= line)


def test_route_generator_obeys_its_design_rules():
    cfg = load_config()
    g = cfg.route.generator
    for seed in range(20):
        r = g.generate(np.random.default_rng(seed))
        assert g.length_m.values[0] <= r.length <= cfg.route.max_length_m
        for s in r.segments:
            if s.kind == "arc":
                V = s.line_speed_ms / KMH
                D = abs(s.cant_m) * 1e3
                I = 11.8 * V * V / s.radius_m - D
                assert g.radius_m[0] - 50 <= s.radius_m <= g.radius_m[1] + 50
                assert D <= g.max_cant_mm + 1e-9
                assert I <= g.max_deficiency_mm + 1e-6
            if s.kind == "transition":
                V = s.line_speed_ms
                dD = abs(s.cant_end_m - s.cant_start_m) * 1e3
                assert V * dD / s.length_m <= g.max_cant_rate_mm_s + 1e-6


def test_wind_process_storm_and_clipping():
    cfg = load_config({"wind": {"process": {"storm_probability": 1.0, "base_kmh": 20, "storm_peak_kmh": 100,
                                            "storm_rise_s": 30, "storm_hold_s": 100, "storm_decay_s": 30,
                                            "storm_start_fraction": 0.0, "gust_rate_per_min": 0.0,
                                            "drift_sigma": 0.0, "max_kmh": 90}}})
    t = np.arange(-60.0, 601.0)
    U, phi, info = mean_wind_process(cfg.wind.process, np.random.default_rng(0), t, 400.0)
    assert info["storm"]
    np.testing.assert_allclose(U[t < 0], 20 * KMH)
    assert U.max() == pytest.approx(90 * KMH)                      # clipped at max_kmh
    np.testing.assert_allclose(U[(t > 40) & (t < 120)], 90 * KMH)
    np.testing.assert_allclose(U[t > 170], 20 * KMH)


def test_anemometer_means_without_noise_equal_the_wind():
    cfg = load_config({"anemometer": {"noise_ms": 0.0, "gain_sigma": 0.0, "direction_noise_deg": 0.0}})
    t_proc = np.arange(-60.0, cfg.wind.record_s + 1.0)
    U = 10.0 + 0.05 * (t_proc + 60.0)
    phi = np.full_like(t_proc, 0.3)

    def no_turb(tq):
        z = np.zeros_like(tq)
        return z, z, z
    a = anemometer_readings(cfg, np.random.default_rng(0), t_proc, U, phi, no_turb, 20.0)
    k = 100                            # reading at t = 100 s: means of a linear ramp
    assert a[k, 0] == pytest.approx(np.mean(10.0 + 0.05 * (np.arange(90.25, 100.01, 0.25) + 60.0)), rel=1e-9)
    assert a[k, 1] == pytest.approx(np.mean(10.0 + 0.05 * (np.arange(40.25, 100.01, 0.25) + 60.0)), rel=1e-9)
    assert a[k, 2] == pytest.approx(np.mean(10.0 + 0.05 * (np.arange(97.25, 100.01, 0.25) + 60.0)), rel=1e-9)
    np.testing.assert_allclose(a[:, 3], 0.3, atol=1e-12)


@pytest.mark.parametrize("hz", [4.0, 2.5, 1.0])
def test_anemometer_gust_is_the_largest_3s_mean_in_the_last_60s(hz):
    """The 3 s gust reading (a running maximum) equals the maximum over the 3 s running means of the last
    60 s computed window by window (windows of 229, 143 and 58 samples: odd and even lengths)."""
    cfg = load_config({"anemometer": {"sample_hz": hz}})
    t_proc = np.arange(-60.0, cfg.wind.record_s + 1.0)
    rng = np.random.default_rng(1)
    U = 15.0 + 5.0 * rng.random(t_proc.size)
    phi = np.zeros_like(t_proc)

    def no_turb(tq):
        z = np.zeros_like(tq)
        return z, z, z
    a = anemometer_readings(cfg, np.random.default_rng(2), t_proc, U, phi, no_turb, 20.0)
    # the samples the station took, again (same generator, same draws)
    r = np.random.default_rng(2)
    ts = np.arange(-60.0, cfg.wind.record_s + 1e-9, 1.0 / hz)
    gain = 1.0 + cfg.anemometer.gain_sigma * r.standard_normal()
    speed = np.maximum(gain * np.abs(np.interp(ts, t_proc, U)) + cfg.anemometer.noise_ms * r.standard_normal(ts.size),
                       0.0)
    n3, n60 = max(int(round(3.0 * hz)), 1), int(round(60.0 * hz))
    assert (n60 - n3 + 1) % 2 == (0 if hz == 1.0 else 1)
    means = np.convolve(speed, np.full(n3, 1.0 / n3), "valid")       # means[m]: the mean of speed[m : m + n3]
    for k in range(a.shape[0]):
        i = min(int(math.floor((k * cfg.control_interval_s + 60.0) * hz + 1e-6)) + 1, ts.size)
        assert a[k, 2] == pytest.approx(means[i - n60:i - n3 + 1].max(), rel=1e-12), k


def test_batch_equals_slots_alone():
    """Two slots advanced together equal each advanced alone (no cross-talk)."""
    cfg = load_config({"route": CURVE})
    rng = np.random.default_rng(4)
    both = BatchPhysics(cfg, 2)
    eps = [both.new_episode(rng) for _ in range(2)]
    for i, e in enumerate(eps):
        both.reset_slot(i, e)
    alone = [BatchPhysics(cfg, 1) for _ in range(2)]
    for a, e in zip(alone, eps):
        a.reset_slot(0, e)
    for k in range(5):
        r = both.step(np.array([80.0, 40.0]))
        for i, a in enumerate(alone):
            ri = a.step(np.array([[80.0, 40.0][i]]))
            np.testing.assert_allclose(r.risk[i], ri.risk[0], rtol=1e-12, atol=1e-12)
            assert r.x[i] == ri.x[0]


def test_turbulence_at_the_car_is_the_database_scaled_by_the_mean_wind(curve_physics):
    """The kernel's wind: u, v, w of the database row (offset, sign) times U(t)/U_ref, U and φ from the
    1 s mean-wind table."""
    ph, ep = curve_physics
    cfg = ph.cfg
    U_ref = cfg.wind.reference_kmh * KMH
    db = turbulence_database(cfg.wind.params_name, ph.wind_params, U_ref, cfg.database_seed)
    T, dt = 300, 0.005
    t = 12.0 + np.arange(1, T + 1) * dt
    xs = 2000.0 + 80.0 * (t - 12.0)
    vs = np.full(T, 80.0)
    U, W, ws = np.zeros((1, T, fm.N_INPUTS)), np.zeros((1, T, 5)), np.zeros((1, 2))
    build_inputs(t[None], xs[None], vs[None], ph.axles, ph.b0, ph.idb, ph.ik, ph.ioff, ph.irr_x0, IRREGULARITY_DX_M,
                 ph.rt, ph.rt_x0, ROUTE_DX_M, ph.rt_n, ph.wp, PROCESS_DT_S, ph.wp_n, ph.tdb, ph.tk, ph.toff,
                 ph.tsign, ph.tscale, WIND_DT_S, dt, np.zeros((1, 4)), np.ones(1, bool), ph.aero, U, W, ws)
    Um = np.interp(t, np.arange(ep.wp.shape[0]) * PROCESS_DT_S, ep.wp[:, 0])
    rows = np.arange(db.shape[0])
    ut = np.interp(t / WIND_DT_S, rows, db[(rows + ep.turb_off) % db.shape[0], 0].astype(float))
    vt = np.interp(t / WIND_DT_S, rows, db[(rows + ep.turb_off) % db.shape[0], 1].astype(float))
    np.testing.assert_allclose(W[0, :, 0], Um, rtol=1e-12)
    np.testing.assert_allclose(W[0, :, 1], ut * Um / U_ref, rtol=1e-9, atol=1e-9)
    np.testing.assert_allclose(W[0, :, 2], ep.v_sign * vt * Um / U_ref, rtol=1e-9, atol=1e-9)
    assert ep.v_sign in (-1.0, 1.0) and np.std(W[0, :, 1]) > 0.1
    wh = np.hypot(W[0, :, 0] + W[0, :, 1], W[0, :, 2])
    np.testing.assert_allclose(ws[0], [wh.mean(), wh.max()], rtol=1e-12)
