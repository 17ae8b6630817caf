"""The envelope agent (hsr_gym.agents.envelope_agent): the table speed at a grid node, the
conservative interpolation (= the minimum of the neighbouring nodes, never above any of them),
the braking look-ahead (closed form v² = v_curve² + 2 a d), the crawl where the table has no safe
speed, predict() single and batched, the
shipped table against the current model fingerprint (fails when the table is stale), bad input."""
from __future__ import annotations

import itertools
import json

import numpy as np
import pytest
import yaml

from hsr_gym.agents import make_agent
from hsr_gym.agents.envelope_agent import (DEFAULT_CONFIG, EnvelopeAgent, EnvelopeTable, TABLE_FORMAT, load_table,
                                           table_path)
from hsr_gym.envs.core import AXLE_SCALE, CANT_SCALE, KAPPA_SCALE, V_SCALE, WIND_SCALE, observation_table
from hsr_gym.errors import ConfigError

NAMES = [r[0] for r in observation_table(3)]
IDX = {n: i for i, n in enumerate(NAMES)}
KMH = 1.0 / 3.6


def obs(line_kmh=300.0, wind_ms=0.0, kappa=(0.0, 0.0, 0.0, 0.0), cant_mm=(0.0, 0.0, 0.0, 0.0), track_class=4,
        axle_t=13.85, line_ahead_kmh=None, m60=None, g3=None, theta_deg=90.0) -> np.ndarray:
    """One observation as the environment encodes it (float32, scaled): here + the 3 previews."""
    o = np.zeros(len(NAMES), np.float32)
    o[IDX["line_speed"]] = line_kmh * KMH / V_SCALE
    la = [line_kmh] * 3 if line_ahead_kmh is None else line_ahead_kmh
    for j in range(3):
        o[IDX[f"line_speed_ahead_preview {j}"]] = la[j] * KMH / V_SCALE
        o[IDX[f"curvature_ahead_preview {j}"]] = kappa[j + 1] * KAPPA_SCALE
        o[IDX[f"cant_ahead_preview {j}"]] = cant_mm[j + 1] / 1000.0 / CANT_SCALE
    o[IDX["curvature"]] = kappa[0] * KAPPA_SCALE
    o[IDX["cant"]] = cant_mm[0] / 1000.0 / CANT_SCALE
    o[IDX["wind_mean_10s"]] = wind_ms / WIND_SCALE
    o[IDX["wind_mean_60s"]] = (wind_ms if m60 is None else m60) / WIND_SCALE
    o[IDX["wind_gust_3s"]] = (wind_ms if g3 is None else g3) / WIND_SCALE
    o[IDX["track_class"]] = track_class / 6.0
    o[IDX["axle_load"]] = axle_t / AXLE_SCALE
    o[IDX["wind_dir_sin"]] = np.sin(np.radians(theta_deg))
    o[IDX["wind_dir_cos"]] = np.cos(np.radians(theta_deg))
    return o


def commanded_kmh(action, line_kmh=300.0) -> np.ndarray:
    return 0.5 * (np.asarray(action, np.float64).reshape(-1) + 1.0) * line_kmh


def plain_agent(table, **kw) -> EnvelopeAgent:
    """No margin, the gust and trend terms off, the wind taken as perpendicular: the agent reads
    the table at the 60 s mean."""
    kw.setdefault("direction", "worst")
    return EnvelopeAgent(table, wind_factor=1.0, wind_margin_ms=0.0, gust_factor=5.0, trend_gain=0.0, **kw)


def synthetic_table(rng=None) -> EnvelopeTable:
    """A small tensor grid: classes 4, 6; 12 and 17 t; straight + R 5000/2000 m × cant 0, 150 mm; 4 winds."""
    rng = np.random.default_rng(1) if rng is None else rng
    kap = np.array([0.0, 1 / 5000, 1 / 5000, 1 / 2000, 1 / 2000])
    cant = np.array([0.0, 0.0, 150.0, 0.0, 150.0])
    winds = np.array([0.0, 10.0, 20.0, 30.0])
    sp = rng.uniform(20.0, 90.0, (2, 2, 5, 4))
    return EnvelopeTable(np.array([4.0, 6.0]), np.array([12.0, 17.0]), kap, cant, winds, sp)


# --------------------------------------------------------------------------- the shipped table


def test_shipped_table_is_not_stale():
    """The shipped table's model fingerprint and solver config equal what the current code and
    configs/envelopes/env_agent.yaml give: a change of the physics sources, a parameter value or the
    config makes this fail (regenerate with the build command, docs/baselines.md)."""
    from hsr_gym import envelope
    d = yaml.safe_load(table_path("env_agent").read_text())
    assert d["format"] == TABLE_FORMAT and d["config_name"] == DEFAULT_CONFIG
    cfg = envelope.load_config(d["config_name"])
    assert d["config"] == json.loads(json.dumps(cfg.to_dict())), "configs/envelopes/env_agent.yaml changed"
    fp = envelope.model_fingerprint(cfg)
    assert d["model_fingerprint"] == fp, "the model changed since the table was built: rebuild it"


def test_shipped_table_covers_the_environment():
    """The grid spans what the environment and the suite draw: classes 4-6, 13.85 and 17 t, straight
    and R 1800-9000 m, cant 0-170 mm, mean winds up to 95 km/h (the sharp curve's cap)."""
    t = load_table()
    assert t.track_classes[0] <= 4 and t.track_classes[-1] >= 6
    assert t.axle_loads_t[0] <= 13.85 + 1e-6 and t.axle_loads_t[-1] >= 17.0 - 1e-6
    assert t.column_kappa[0] == 0.0 and t.column_kappa[-1] >= 1 / 1800 - 1e-12
    assert t.winds_ms[-1] >= 95 * KMH
    assert np.all(t.speeds_ms >= 0) and np.all(np.isfinite(t.speeds_ms))


def test_agent_commands_the_table_value_at_a_node():
    """At a grid node (straight, class 4, the vehicle's own axle load, every wind node) with no
    margin, the commanded speed is exactly min(line speed, the table value)."""
    t = load_table()
    ag = plain_agent(t)
    ai = int(np.argmin(np.abs(t.axle_loads_t - 13.85)))
    cu = int(np.flatnonzero(t.curve_kappa == 0.0)[0])
    for wi, w in enumerate(t.winds_ms):
        a, _ = ag.predict(obs(wind_ms=w, axle_t=t.axle_loads_t[ai]))
        table_kmh = t.speeds_ms[0, ai, cu, wi] / KMH
        want = min(300.0, table_kmh if table_kmh > 0 else ag.crawl_kmh)        # no safe speed: the crawl
        assert commanded_kmh(a)[0] == pytest.approx(want, abs=2e-3), w


# --------------------------------------------------------------------------- interpolation


def test_interpolation_is_the_minimum_of_the_neighbouring_nodes():
    """Closed: on a tensor grid, the value at any query equals the minimum over the nodes whose every
    coordinate is the query's lower or upper bracketing node (one node where it sits on one)."""
    t = synthetic_table()
    rng = np.random.default_rng(7)
    kn = np.array([0.0, 1 / 5000, 1 / 2000])
    cn = np.array([0.0, 150.0])
    for _ in range(300):
        q = dict(tc=rng.choice([4.0, 5.0, 6.0]), ax=rng.uniform(12.0, 17.0), k=rng.uniform(0.0, 1 / 2000),
                 c=rng.uniform(0.0, 150.0), w=rng.uniform(0.0, 30.0))
        if rng.random() < 0.3:
            q["k"] = rng.choice(kn)
        if rng.random() < 0.3:
            q["w"] = rng.choice(t.winds_ms)
        v = t.safe_speed_ms(q["k"], q["c"], q["w"], q["tc"], q["ax"])

        def nb(nodes, x):
            return sorted({int(np.searchsorted(nodes, x, "right") - 1), int(np.searchsorted(nodes, x, "left"))}
                          & set(range(len(nodes))))
        nodes = []
        for ci, ai, ki, wi in itertools.product(nb(t.track_classes, q["tc"]), nb(t.axle_loads_t, q["ax"]),
                                                nb(kn, q["k"]), nb(t.winds_ms, q["w"])):
            cants = [0.0] if ki == 0 else [cn[i] for i in nb(cn, q["c"])]
            for c in cants:
                cu = int(np.flatnonzero((np.abs(t.curve_kappa - kn[ki]) < 1e-15) & (t.curve_cant_mm == c))[0])
                nodes.append(t.speeds_ms[ci, ai, cu, wi])
        assert v == pytest.approx(min(nodes), abs=1e-12), q
        assert all(v <= x + 1e-12 for x in nodes)


def test_interpolation_never_exceeds_a_neighbour_on_the_shipped_table():
    """Random queries inside the shipped grid: the value is never above any bracketing node of its column."""
    t = load_table()
    rng = np.random.default_rng(3)
    n = 400
    k = rng.uniform(0.0, t.column_kappa[-1], n)
    c = rng.uniform(0.0, 170.0, n)
    w = rng.uniform(0.0, t.winds_ms[-1], n)
    tc = rng.choice([4.0, 5.0, 6.0], n)
    ax = rng.uniform(t.axle_loads_t[0], t.axle_loads_t[-1], n)
    v = t.safe_speed_ms(k, c, w, tc, ax)
    for i in range(n):
        j = int(np.searchsorted(t.column_kappa, k[i], "right") - 1)
        _, cants, idx = t.columns[j]
        m = int(np.clip(np.searchsorted(cants, c[i], "right") - 1, 0, len(cants) - 1))
        wi = int(np.searchsorted(t.winds_ms, w[i], "right") - 1)
        ci = int(np.searchsorted(t.track_classes, tc[i], "right") - 1)
        ai = int(np.searchsorted(t.axle_loads_t, ax[i], "right") - 1)
        assert v[i] <= t.speeds_ms[ci, ai, idx[m], wi] + 1e-12
        assert v[i] <= t.speeds_ms[min(ci + 1, len(t.track_classes) - 1), ai, idx[m], min(wi + 1, len(t.winds_ms) - 1)] + 1e-12


def test_outside_the_grid_stops():
    t = synthetic_table()
    assert t.safe_speed_ms(0.0, 0.0, 31.0, 4.0, 12.0) == 0.0          # wind above the last node
    assert t.safe_speed_ms(1 / 1000, 0.0, 5.0, 4.0, 12.0) == 0.0      # sharper than the sharpest column


def test_no_safe_speed_commands_the_crawl_speed():
    """Where the table has no safe speed (0: unsafe even at a standstill) the agent commands
    ``crawl_kmh`` instead of a stop (crawl_kmh = 0: the stop), braked for ahead like any allowed
    speed (sqrt(v_crawl² + 2 a D)); where the table has a speed, however small, that speed."""
    t = synthetic_table()
    t.speeds_ms[:] = 300.0 * KMH
    curve = (np.abs(t.curve_kappa - 1 / 2000) < 1e-15) & (t.curve_cant_mm == 150.0)
    t.speeds_ms[:, :, curve, :] = 0.0
    here = dict(kappa=[1 / 2000] * 4, cant_mm=[150.0] * 4, wind_ms=5.0, track_class=4, axle_t=12.0)
    for crawl in (40.0, 25.0, 0.0):
        a, _ = plain_agent(t, crawl_kmh=crawl).predict(obs(**here))
        assert commanded_kmh(a)[0] == pytest.approx(crawl, abs=5e-3)
    ahead = dict(kappa=[0.0, 0.0, 0.0, 1 / 2000], cant_mm=[0.0, 0.0, 0.0, 150.0], wind_ms=5.0, track_class=4,
                 axle_t=12.0)
    a, _ = plain_agent(t, crawl_kmh=40.0).predict(obs(**ahead))          # seen at 2000 m: braked for over 1000 m
    assert commanded_kmh(a)[0] == pytest.approx(np.sqrt((40 * KMH) ** 2 + 2 * 0.49 * 1000.0) / KMH, abs=5e-3)
    t.speeds_ms[:, :, curve, :] = 10.0 * KMH                            # a safe speed below the crawl: kept
    a, _ = plain_agent(t, crawl_kmh=40.0).predict(obs(**here))
    assert commanded_kmh(a)[0] == pytest.approx(10.0, abs=5e-3)
    assert t.safe_speed_ms(1 / 2000, 150.0, 5.0, 4.0, 12.0) == pytest.approx(10.0 * KMH)   # the table itself


# --------------------------------------------------------------------------- look-ahead


def test_lookahead_brakes_for_a_restrictive_curve_ahead():
    """Closed form: a curve allowing v_c seen at the preview distance d_i (straight allowing the line
    speed here and at the nearer previews) gives the command sqrt(v_c² + 2 a D), a the agent's
    braking rate and D the previous preview distance (0, 500, 1000 m for d_i = 500, 1000, 2000 m:
    the curve may begin just beyond it)."""
    t = synthetic_table()
    t.speeds_ms[:] = 300.0 * KMH
    curve = (np.abs(t.curve_kappa - 1 / 2000) < 1e-15) & (t.curve_cant_mm == 150.0)
    t.speeds_ms[:, :, curve, :] = 150.0 * KMH
    ag = plain_agent(t)
    assert ag.brake_ms2 == pytest.approx(0.7 * 0.7)                    # configs/envs/default.yaml dynamics
    assert ag.effective_distances_m().tolist() == [0.0, 0.0, 500.0, 1000.0]
    for j, d in enumerate((0.0, 500.0, 1000.0)):
        kap = [0.0] * 4
        cant = [0.0] * 4
        kap[j + 1] = 1 / 2000
        cant[j + 1] = 150.0
        a, _ = ag.predict(obs(wind_ms=5.0, kappa=kap, cant_mm=cant, track_class=4, axle_t=12.0))
        want = min(300.0, np.sqrt((150.0 * KMH) ** 2 + 2 * 0.49 * d) / KMH)
        assert commanded_kmh(a)[0] == pytest.approx(want, abs=5e-3), d
    # a lower line speed ahead is braked for the same way
    a, _ = ag.predict(obs(wind_ms=5.0, line_ahead_kmh=[300.0, 100.0, 100.0], track_class=4, axle_t=12.0))
    assert commanded_kmh(a)[0] == pytest.approx(np.sqrt((100 * KMH) ** 2 + 2 * 0.49 * 500.0) / KMH, abs=5e-3)


def test_wind_estimate():
    t = synthetic_table()
    ag = EnvelopeAgent(t, wind_factor=1.1, wind_margin_ms=1.5, gust_factor=1.25, trend_gain=2.0, trend_deadband=0.1)
    # F max(m60, g3 / G) + gain max(0, m10 - (1 + deadband) m60) + margin
    assert ag.wind_estimate_ms(10.0, 8.0, 15.0) == pytest.approx(1.1 * max(8.0, 12.0) + 2.0 * (10.0 - 8.8) + 1.5)
    assert ag.wind_estimate_ms(10.0, 12.0, 10.0) == pytest.approx(1.1 * 12.0 + 1.5)
    assert ag.wind_estimate_ms(8.7, 8.0, 8.0) == pytest.approx(1.1 * 8.0 + 1.5)       # inside the deadband


# --------------------------------------------------------------------------- wind direction


def test_direction_equivalence_closed_forms():
    """Invariant: at 90° the equivalent perpendicular wind is the wind itself (ρ = 1 to the bisection's
    tolerance) at every train and wind speed.  Closed form: at a standstill the steady loads scale
    with U² at a fixed yaw angle, so ρ(0, U, θ) = sqrt(W(0, U, θ) / W(0, U, 90°)), W the rigid-body
    unloading ½ (|M_x − h_c F_y| / b0 + F_z) of the coefficient table, whatever U."""
    from hsr_gym.agents.envelope_agent import DirectionEquivalence
    from hsr_gym.params.vehicle import load_vehicle
    from hsr_gym.params.wind import load_wind
    from hsr_gym.physics.wind import aero_loads_track
    e = DirectionEquivalence()
    i90 = int(np.flatnonzero(np.isclose(e.TH_GRID_DEG, 90.0))[0])
    assert np.max(np.abs(e.ratio[:, :, i90] - 1.0)) < 1e-9
    veh, wind = load_vehicle("hsr_reference"), load_wind("default")
    hc, b0 = veh.geometry.car_body_cg_height_m, veh.geometry.contact_semi_base_m

    def W(th_deg, U=10.0):
        fy, fz, mx = aero_loads_track(0.0, U, 0.0, 0.0, 0.0, np.radians(th_deg), veh.aerodynamics, wind, hc)
        return 0.5 * (abs(mx - hc * fy) / b0 + fz)
    for j in (4, 12, 20, 28, 52, 60):
        th = e.TH_GRID_DEG[j]
        want = np.sqrt(W(th) / W(90.0))
        assert np.allclose(e.ratio[0, :, j], want, rtol=1e-9, atol=1e-9), th
    assert np.all(e.ratio >= 0.0)


def test_measured_direction_against_the_perpendicular_rule():
    """Invariants of the direction rule on the shipped table: searching every direction (margin 180°)
    includes 90°, so the command is never above the perpendicular rule's; a tailwind at speed
    (θ = 0, margin 0) barely loads the car, so the command is the line speed where the
    perpendicular rule restricts."""
    t = load_table()
    worst = EnvelopeAgent(t, direction="worst")
    every = EnvelopeAgent(t, direction="measured", direction_margin_deg=180.0)
    tail = EnvelopeAgent(t, direction="measured", direction_margin_deg=0.0)
    rows = np.stack([obs(wind_ms=w, theta_deg=th, kappa=kap, cant_mm=c)
                     for w in (5.0, 15.0, 20.0, 24.0, 28.0) for th in (0.0, 40.0, 90.0, 130.0, 250.0)
                     for kap, c in (((0.0,) * 4, (0.0,) * 4), ((1 / 3000,) * 4, (150.0,) * 4))])
    v_worst = commanded_kmh(worst.predict(rows)[0])
    v_every = commanded_kmh(every.predict(rows)[0])
    assert np.all(v_every <= v_worst + 1e-6)
    assert np.any(v_every < v_worst - 1.0)                  # some direction loads more than 90° at some speed
    r = obs(wind_ms=24.0, theta_deg=0.0)
    assert commanded_kmh(worst.predict(r)[0])[0] < 200.0
    assert commanded_kmh(tail.predict(r)[0])[0] == pytest.approx(300.0, abs=1e-3)


def test_direction_ranges_follow_the_heading_change():
    """Closed form: a left curve (κ > 0) turns a wind of fixed compass direction clockwise relative to
    the track by d κ at the preview distance d, so the range there is [−m, m + d κ] (degrees); a
    right curve widens it on the other side."""
    ag = EnvelopeAgent(synthetic_table(), direction_margin_deg=15.0)
    k = 1.0 / 2000.0
    lo, hi = ag.direction_ranges_deg(np.array([[0.0, k, k, k], [0.0, 0.0, -k, 0.0]]))
    d = np.array([0.0, 500.0, 1000.0, 2000.0])
    assert np.allclose(lo[0], -15.0) and np.allclose(hi[0], 15.0 + np.degrees(d * k))
    assert np.allclose(hi[1], 15.0)
    assert np.allclose(lo[1], -15.0 - np.degrees(np.array([0.0, 0.0, 1000.0, 2000.0]) * k))


# --------------------------------------------------------------------------- predict


def test_predict_single_and_batched():
    ag = make_agent("envelope")
    assert isinstance(ag, EnvelopeAgent)
    rows = np.stack([obs(wind_ms=w, track_class=tc) for w, tc in [(0.0, 4), (15.0, 5), (20.0, 6), (25.0, 4)]])
    a1, st = ag.predict(rows[1])
    assert a1.shape == (1,) and a1.dtype == np.float32 and st is None
    ab, st = ag.predict(rows, state="s", episode_start=np.ones(4, bool))
    assert ab.shape == (4, 1) and st == "s"
    for i in range(4):
        assert ab[i, 0] == ag.predict(rows[i])[0][0]
    assert np.all(ab >= -1) and np.all(ab <= 1)
    v = commanded_kmh(ab)
    assert v[0] == pytest.approx(300.0, abs=1e-3)                      # calm: line speed
    assert np.all(np.diff(v[[0, 3]]) <= 0)                              # stronger wind, same class: not faster


# --------------------------------------------------------------------------- bad input


def test_bad_input_names_the_field(tmp_path):
    with pytest.raises(ConfigError) as e:
        make_agent("envelope:no-such-table")
    assert e.value.field == "agent.table"
    t = synthetic_table()
    for kw, f in [({"wind_factor": 0.9}, "agent.wind_factor"), ({"wind_margin_ms": -1.0}, "agent.wind_margin_ms"), ({"wind_margin_ms": float("nan")},
                  "agent.wind_margin_ms"), ({"gust_factor": 0.5}, "agent.gust_factor"),
                  ({"trend_gain": -1}, "agent.trend_gain"), ({"brake_ms2": 0.0}, "agent.brake_ms2"),
                  ({"crawl_kmh": -1.0}, "agent.crawl_kmh"), ({"crawl_kmh": 150.0}, "agent.crawl_kmh"),
                  ({"trend_deadband": -0.1}, "agent.trend_deadband"), ({"direction": "north"}, "agent.direction"),
                  ({"direction_margin_deg": 200.0}, "agent.direction_margin_deg")]:
        with pytest.raises(ConfigError) as e:
            EnvelopeAgent(t, **kw)
        assert e.value.field == f
    with pytest.raises(ConfigError) as e:
        EnvelopeAgent("table")
    assert e.value.field == "agent.table"
    p = tmp_path / "bad.json"
    p.write_text(json.dumps({"format": "something else"}))
    with pytest.raises(ConfigError) as e:
        make_agent(f"envelope:{p}")
    assert e.value.field == "format"
    p.write_text("{not json")
    with pytest.raises(ConfigError) as e:
        load_table(p)
    assert e.value.field == "agent.table"
    with pytest.raises(ConfigError) as e:
        plain_agent(t).predict(np.zeros(25))
    assert e.value.field == "obs"


def test_trend_deadband_is_twice_the_measured_noise_of_the_10s_mean():
    """The default dead band (0.17 of m60) is 2 σ of (m10 − m60) / m60 in steady turbulence: measured
    on the suite's `steady_strong_wind` scenario (no storm, no gust bursts) at a constant 30 % of the
    line speed, 16 episodes, readings after the first 60 s (docs/baselines.md, section (d): σ 0.087,
    3,824 readings; g3 / m60 median 1.283).  Fails when the anemometer or the turbulence changes the noise by more than 10 %."""
    import gymnasium as gym
    from hsr_gym.agents.envelope_agent import DEFAULT_TREND_DEADBAND
    from hsr_gym.evaluation import load_suite
    s = load_suite()
    sc = next(m for m in s.scenarios if m.name == "steady_strong_wind")
    env = gym.make_vec("hsr_gym/CrosswindSpeed-v1", num_envs=16, vectorization_mode="vector_entry_point",
                       config=sc.mapping)
    obs, _ = env.reset(seed=list(range(1000, 1016)))
    d, g = [], []
    for t in range(300):
        obs, _, te, tr, _ = env.step(np.full((16, 1), -0.4, np.float32))
        if t > 60:
            m10, m60 = obs[:, IDX["wind_mean_10s"]] * WIND_SCALE, obs[:, IDX["wind_mean_60s"]] * WIND_SCALE
            d += list(((m10 - m60) / m60)[~(te | tr)])
            g += list((obs[:, IDX["wind_gust_3s"]] * WIND_SCALE / m60)[~(te | tr)])
    env.close()
    sigma = float(np.std(d))
    assert len(d) > 3000
    assert DEFAULT_TREND_DEADBAND == pytest.approx(2.0 * sigma, rel=0.10), sigma
    # and the 3 s gust over the 60 s mean: median 1.283 there, so g3 / 1.2 (the gust term) reads ≈ 7 % above m60
    assert float(np.median(g)) == pytest.approx(1.283, rel=0.03)
