"""The FE solver's creep-force lateral contact: the fast model's law, |Y| bounded by friction,
the spring default unchanged, bad input refused (docs/fe_solver.md, Creep contact)."""
import dataclasses

import numpy as np
import pytest

from hsr_gym.errors import ConfigError
from hsr_gym.fe import CoupledFE, FESettings, load_fe_settings
from hsr_gym.fe.creep_contact import creep_law, creep_wheel
from hsr_gym.params.track import load_track
from hsr_gym.params.vehicle import load_vehicle
from hsr_gym.physics import fast_model as fm
from hsr_gym.physics.creep import saturation
from hsr_gym.physics.route import Route
from hsr_gym.physics.vehicle import N_DOF


@pytest.fixture(scope="module")
def vt():
    return load_vehicle("hsr_reference"), load_track("ballasted")


@pytest.mark.parametrize("scale", [1e-4, 3e-3])       # linear range, and saturated wheels
def test_fe_creep_force_is_the_fast_models(vt, scale):
    """For one kinematic state (47 DOFs of the fast model, their velocities, rail lateral inputs,
    curvature, speed) the FE law's Fx, Fy, Mz and Y equal the fast creep model's outputs
    (Cq x + Cv1 ẋ/V + Du u + out0, saturated by s(β)/β of physics.creep.saturation and the
    lateral component −σ δ0 Q) to 1e-9 of their size; the larger state saturates some wheels."""
    vp, tp = vt
    m = fm.build_fast_model(vp, tp, lateral="creep")
    law = creep_law(vp, tp)
    rng = np.random.default_rng(3)
    x = rng.normal(0.0, scale, fm.N_TOTAL)
    xd = rng.normal(0.0, 50 * scale, fm.N_TOTAL)
    u = np.zeros(fm.N_INPUTS)
    u[fm.I_RAIL_Y:fm.I_RAIL_Y + 8] = rng.normal(0.0, scale, 8)
    u[fm.I_CURVATURE] = 1e-2 * scale       # R 1 km at the larger state
    V = 80.0

    def out(r):
        return m.Cq[r] @ x + m.Cv1[r] @ xd / V + m.Du[r] @ u + m.out0[r]

    for w in range(8):      # every wheel loaded: its vertical track mass set for Q = Q0 (1 ± 0.3)
        r = fm.O_Q + w
        q_target = vp.static_wheel_load_N * (1 + 0.3 * rng.uniform(-1, 1))
        x[N_DOF + w] += (q_target - out(r)) / m.Cq[r, N_DOF + w]
    w8 = np.arange(8)
    lat = N_DOF + 8 + w8
    z, zd = np.r_[x[:N_DOF], x[lat]], np.r_[xd[:N_DOF], xd[lat]]
    L = law.P @ z + law.Vr @ zd / V + law.Pu @ np.r_[u[fm.I_RAIL_Y:fm.I_RAIL_Y + 8], u[fm.I_CURVATURE]] + law.F0
    mu, u1 = tp.contact.friction, tp.contact.creep_linear_limit
    d0 = vp.wheel_rail.contact_angle_rad
    res = np.empty(4)
    n_sat = 0
    for w in range(8):
        fx, fy, mz = out(fm.O_FX + w), out(fm.O_FY + w), out(fm.O_MZ + w)
        assert L[[w, 8 + w, 16 + w]] == pytest.approx([fx, fy, mz], rel=1e-9, abs=1e-9 * abs(fy))
        Q, yrel = out(fm.O_Q + w), out(fm.O_YREL + w)
        assert Q > 0
        beta = np.hypot(fx, fy) / (mu * Q)
        s = saturation(beta, u1) / beta if beta > u1 else 1.0
        n_sat += s < 1.0
        y_fast = out(fm.O_Y + w) + (s - 1.0) * fy         # the engine's output: saturated share of Y
        sg = fm.wheel_side_sign(w)
        if sg * yrel > vp.wheel_rail.flange_clearance_m:  # the model's flange spring, as the engine adds it
            y_fast += -law.prm[2] * (yrel - sg * vp.wheel_rail.flange_clearance_m)
        # FE: a vertical gap that closes the wheel, the lateral gap −y_rel, the fast model's load Q
        assert creep_wheel(1e-4, -yrel, L[w], L[8 + w], L[16 + w], Q, law.sg[w], law.prm, 1e11, res)
        assert res[1] == pytest.approx(y_fast, rel=1e-9, abs=1e-9 * Q)
        assert res[[2, 3]] == pytest.approx([s * fx, s * mz], rel=1e-9, abs=1e-6)
        assert np.hypot(res[2], res[1] + sg * d0 * Q + law.prm[1] * yrel) <= mu * Q * (1 + 1e-12) or \
            sg * yrel > vp.wheel_rail.flange_clearance_m
    assert (n_sat > 0) == (scale > 1e-3)


def test_fe_creep_lifted_wheel_carries_nothing(vt):
    """The wheel law is tensionless: a wheel whose compression δ = g_z + σ δ0 y_rel is ≤ 0 carries
    Q = Y = Fx = Mz = 0, whatever its creepages."""
    law = creep_law(*vt)
    res = np.full(4, 7.0)
    assert not creep_wheel(-1e-6, 0.0, 1e4, 2e4, 30.0, 5e4, 1.0, law.prm, 1e11, res)
    assert np.all(res == 0.0)
    d0 = law.prm[0]          # closed vertically but lifted by the tread slope: y_rel = −2e-6/δ0 on the left wheel
    assert not creep_wheel(1e-6, 2e-6 / d0 * 1.0001, 1e4, 2e4, 30.0, 5e4, 1.0, law.prm, 1e11, res)


@pytest.fixture(scope="module")
def creep_run(vt):
    """300 km/h on the arc of R 5000 m / 150 mm at low friction (μ = 0.05): creep forces saturate."""
    vp, tp = vt
    tp = dataclasses.replace(tp, contact=dataclasses.replace(tp.contact, friction=0.05))
    route = Route.constant_curve(5000.0, 0.15, 3000.0, 0.0, 0.0, 83.3)
    sim = CoupledFE(vp, tp, FESettings(window_bays=120), contact="creep")
    return sim, tp, sim.run(83.3, 0.04, x_start_m=200.0, route=route)


def test_fe_creep_bounded_by_friction(creep_run, vt):
    """|Y| ≤ μQ for the creep force outside flange contact in an FE run: the creep part of Y
    (Y + σ δ0 Q + kg y_rel, with Fx) never exceeds μQ where σ y_rel ≤ c_f, so
    |Y| ≤ (μ + δ0) Q + kg c_f; and the case is not vacuous (creep forces at ≥ 0.9 μQ)."""
    sim, tp, r = creep_run
    vp = vt[0]
    law = sim.creep
    d0, kg, cf, mu = law.prm[0], law.prm[1], law.prm[3], tp.contact.friction
    assert r.yrel_m is not None and np.all(np.isfinite(r.Y_N))
    sg = law.sg[None, :]
    tread = (sg * r.yrel_m <= cf) & (r.Q_N > 0)
    creep_y = r.Y_N + sg * d0 * r.Q_N + kg * r.yrel_m
    creep = np.hypot(r.creep_FxMz[:, :8], creep_y)
    assert tread.mean() > 0.5
    assert np.all(creep[tread] <= mu * r.Q_N[tread] * (1 + 1e-9))
    assert np.all(np.abs(r.Y_N[tread]) <= (mu + d0) * r.Q_N[tread] + kg * cf + 1e-6)
    assert np.max(creep[tread] / r.Q_N[tread]) >= 0.9 * mu
    del vp


def test_fe_creep_smooth_straight(vt):
    """On smooth straight track in calm air the lateral law does not touch the vertical dynamics: the
    creep run's wheel loads are the spring run's within 1e-4 Q0 (both 2 % sleeper passing at 300 km/h),
    and Y stays at the inclined tread's static value (the fast model's Y0 = −σ δ0 Q0 + σ f23 δ0/r0, ±324 N)
    within 50 N."""
    vp, tp = vt
    r = {law: CoupledFE(vp, tp, FESettings(window_bays=120), contact=law).run(83.3, 0.02, x_start_m=100.0)
         for law in ("spring", "creep")}
    q0 = vp.static_wheel_load_N
    m = fm.build_fast_model(vp, tp, lateral="creep")
    y0 = m.out0[fm.O_Y:fm.O_Y + 8]
    assert np.max(np.abs(r["creep"].Q_N - r["spring"].Q_N)) < 1e-4 * q0
    assert np.max(np.abs(r["creep"].Y_N - y0[None, :])) < 50.0
    assert np.all(np.abs(y0) > 300.0)


def test_spring_stays_the_fe_default(vt):
    """The bundled vehicle sets' FE solver runs the spring law (the default: existing FE results unchanged);
    the vehicle set's contact block, FESettings.contact and the constructor's ``contact`` select creep."""
    vp, tp = vt
    s = FESettings(window_bays=80)
    assert s.contact is None and load_fe_settings().contact is None
    assert CoupledFE(vp, tp, s).contact == "spring"
    assert CoupledFE(vp, tp, s).creep is None
    assert CoupledFE(vp.with_lateral("creep"), tp, s).contact == "creep"
    assert CoupledFE(vp, tp, dataclasses.replace(s, contact="creep")).contact == "creep"
    assert CoupledFE(vp.with_lateral("creep"), tp, s, contact="spring").contact == "spring"


def test_bad_contact_refused(vt, tmp_path):
    """A bad ``contact`` value is a ConfigError naming the field: FESettings, an FE config file, the
    solver's argument, the fast-vs-full study config."""
    vp, tp = vt
    with pytest.raises(ConfigError) as e:
        FESettings(contact="kalker")
    assert e.value.field == "contact"
    p = tmp_path / "fe.yaml"
    p.write_text("dt_s: 1.0e-4\ncontact: hertz\n")
    with pytest.raises(ConfigError) as e:
        load_fe_settings(p)
    assert e.value.field == "contact"
    with pytest.raises(ConfigError) as e:
        CoupledFE(vp, tp, FESettings(window_bays=80), contact="Creep")
    assert e.value.field == "contact"
    from hsr_gym.params.paths import bundled
    from hsr_gym.studies._common import load_config
    from hsr_gym.studies.fast_vs_full import SCHEMA
    txt = bundled("studies", "fast-vs-full").read_text().replace("contact: null", "contact: kalker")
    c = tmp_path / "fvf.yaml"
    c.write_text(txt)
    with pytest.raises(ConfigError) as e:
        load_config("fast-vs-full", SCHEMA, config=c)
    assert e.value.field == "contact"


@pytest.mark.slow
def test_fast_vs_full_with_creep_quick(tmp_path):
    """``hsr-gym study fast-vs-full`` with the creep law in BOTH models (configs/studies/fast-vs-full-creep.yaml,
    quick block: 3 s of 60 km/h turbulent wind on FRA class 6, and the 90 km/h class 4 run that overturns; ≈ 2 min):
    on the run compared on its peaks the fast model's peak ΔQ/Q0 and n_R are within 5 % of the FE solver's
    (measured 0.09 % / 0.06 %); in the other both models overturn (their times are 10 % apart, not within
    5 %: docs/reproduction.md §2, "With the creep contact")."""
    from hsr_gym.params.paths import bundled
    from hsr_gym.studies import run_study
    s = run_study("fast-vs-full", tmp_path / "out", quick=True, config=bundled("studies", "fast-vs-full-creep"),
                  progress=False)
    cases = {c["name"]: c for c in s["cases"]}
    assert all(c["contact"] == "creep" and c["fe_contact"] == "creep" for c in cases.values())
    pk = cases["R5000_300kmh_wind60_FRA6"]
    assert pk["compared_on"] == "peak dQ/Q0 and nR" and pk["pass"]
    assert abs(pk["dQ_Q0_rel_diff"]) <= 0.05 and abs(pk["nR_rel_diff"]) <= 0.05
    ov = cases["R5000_300kmh_wind90_FRA4"]
    assert ov["fe_overturned"] and ov["fast_overturned"]
