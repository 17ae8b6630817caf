"""Study ``fast-vs-full``: the fast model against the full FE solver on crosswind-on-curve runs (docs/model.md §Decisions D6).

For each scenario (a bundled scenario YAML with overrides) one irregularity record and one
turbulence record are made exactly as :func:`hsr_gym.simulate.run` makes them
(:func:`hsr_gym.simulate.build_excitation` with the scenario seed's two spawned streams);
the SAME records drive

* the fast model (:class:`hsr_gym.physics.engine.FastEngine`, via :func:`hsr_gym.simulate.run`
  at the scenario's ``dt_s``), and
* the full solver (:class:`hsr_gym.fe.CoupledFE`: the 31-DOF vehicle on the FE track in a
  moving window, curve, cant and wind through its ``route`` / ``wind`` arguments, nonlinear
  tensionless Hertz contact, dt 1e-4 s).

Both Q/Y records are evaluated by :func:`hsr_gym.physics.risk.summarize` with the same
filter and the same start (``skip_s`` of start-up discarded): peak ΔQ/Q0, n_R, (Y/Q)_2m and
the Prud'homme ratio, side by side with relative differences; plus band-wise RMS of the
wheel loads (where the two models differ in frequency) and the quasi-static means.

Acceptance (``tolerance``, 5 %: the fast model's accuracy criterion, docs/model.md, Reduced
track): a run in which neither model overturns passes when peak ΔQ/Q0 and peak n_R of the
fast model are within the tolerance of the FE solver's; a run in which either model overturns
(all four wheels of one side unloaded, :func:`hsr_gym.physics.risk.overturned`) is compared on
the TIME of the overturn instead (both must overturn, within the tolerance of the FE time) —
its peaks end at the overturn, and a run that stops before ``skip_s`` has none.
"""
from __future__ import annotations

import dataclasses
import math
from pathlib import Path

import numpy as np

from ..errors import ConfigError, SimulationError
from ..params._validate import check_keys
from ._common import (FE_SCHEMA, block, choice, fe_settings, finish, integer, load_config, new_figure, optional,
                      progress_bar, real, real_list, save_figure, summary_head, text)

NAME = "fast-vs-full"


def _scenarios(f, v, s):
    if not isinstance(v, (list, tuple)) or not v:
        raise ConfigError(f, v, "a non-empty list of {name, base, overrides} mappings", s)
    out = []
    from ..simulate import load_scenario
    for i, it in enumerate(v):
        check_keys(f"{f}[{i}]", it, ["name", "base"], ["overrides", "note"], source=s)
        ov = dict(it.get("overrides") or {})
        ov["name"] = it["name"]
        try:
            sc = load_scenario(it["base"], ov)
        except ConfigError as e:
            raise ConfigError(f"{f}[{i}].{e.field}", e.value, e.allowed, s) from None
        out.append({"name": str(it["name"]), "base": it["base"], "overrides": ov, "note": it.get("note", ""),
                    "scenario": sc})
    return out


SCHEMA = {
    "scenarios": _scenarios,
    "fe": block(FE_SCHEMA),
    "skip_s": real(0.0, 100.0),
    "tolerance": real(0.0, 1.0, lo_open=True),
    "filter": block({"kind": text(), "cutoff_hz": real(0.0, lo_open=True), "order": integer(1, 10)}),
    "bands_hz": real_list(0.0, 5000.0, min_len=2),
    # lateral wheel-rail law of BOTH models in every scenario (null: each scenario's own, i.e. its vehicle
    # set's `contact.lateral`); configs/studies/fast-vs-full-creep.yaml runs the crosswind cases with creep
    "contact": optional(choice("spring", "creep")),
}


def _risk(Q, Y, x, Q0, dt, route, vp, qf, skip_s):
    """Risk summary of one record, the first ``skip_s`` discarded; ``(None, k0)`` when the record
    (a run that overturned early) ends before ``skip_s``.

    ΔQ/Q0 and n_R are on Q low-pass filtered over the WHOLE record (both models start from their
    static equilibrium, so the causal filter starts in its steady state) and then evaluated from
    ``skip_s`` on.  Filtering only the retained part would start the filter at the instantaneous
    (unfiltered) Q at ``skip_s``, whose 5-200 Hz part differs between the models: a spurious
    start transient of several % of Q0 that decays over ~0.5 s (kept as ``max_dQ_Q0_restart`` /
    ``max_nR_restart`` for the record: the study's first version evaluated that way).
    Y/Q and Prud'homme (unfiltered Q and Y, 2 m sliding means) from ``skip_s`` on.
    """
    from ..physics.risk import intercept_ratio, lowpass, summarize, unloading
    k0 = int(round(skip_s / dt))
    if k0 > len(x) - 2:
        return None, k0
    bx = np.array([vp.geometry.bogie_semi_spacing_m, -vp.geometry.bogie_semi_spacing_m])
    xs = x[k0:]
    s = summarize(Q[k0:], Y[k0:], xs, Q0, dt=dt, outer_side=route.outer_side(xs[:, None] + bx[None, :]),
                  q_filter=qf)
    s["max_dQ_Q0_restart"], s["max_nR_restart"] = s["max_dQ_Q0"], s["max_nR"]
    Qf = lowpass(Q, dt, qf)[k0:]
    un, ir = unloading(Qf, Q0), intercept_ratio(Qf)
    i, j = int(np.argmax(un.vehicle)), int(np.argmax(ir.vehicle))
    s["max_dQ_Q0"], s["t_max_dQ_Q0"] = float(un.vehicle[i]), float((k0 + i) * dt)
    s["max_nR"], s["t_max_nR"] = float(ir.vehicle[j]), float((k0 + j) * dt)
    return s, k0


def _t_overturned(t, Q):
    """Time [s] of the first sample with all four wheels of one side unloaded (None: none)."""
    from ..physics.risk import overturned
    i = overturned(Q).first_index
    return None if i is None else float(t[i])


def _rel(a, b):
    """(b − a)/a, None where either is missing or a is zero or not finite."""
    if a is None or b is None or a == 0 or not (math.isfinite(a) and math.isfinite(b)):
        return None
    return (b - a) / a


def _within(d, tol) -> bool:
    return d is not None and abs(d) <= tol


def judge(fe_failed: bool, t_over_fe, t_over_fast, dQ_rel, nR_rel, tol: float) -> tuple[str, bool]:
    """(what the run is compared on, pass) — the study's acceptance rule (module docstring).

    ``t_over_*``: time of the overturn [s] or None; ``*_rel``: (fast − FE)/FE of the peaks or None.
    A failed FE run fails; a run in which either model overturns passes when both do, at the same
    time or within ``tol`` of the FE time; any other run passes when both peaks are within ``tol``.
    """
    if fe_failed:
        return "none (FE failed)", False
    if t_over_fe is not None or t_over_fast is not None:
        both = t_over_fe is not None and t_over_fast is not None
        ok = both and (t_over_fast == t_over_fe or _within(_rel(t_over_fe, t_over_fast), tol))
        return "overturn time", bool(ok)
    return "peak dQ/Q0 and nR", _within(dQ_rel, tol) and _within(nR_rel, tol)


def _band_rms(Q, dt, bands):
    """RMS [N] of the wheel-load fluctuation (mean removed) per band, averaged over the 8 wheels."""
    X = np.fft.rfft(Q - Q.mean(axis=0), axis=0)
    f = np.fft.rfftfreq(Q.shape[0], dt)
    n = Q.shape[0]
    P = (np.abs(X) ** 2) * 2 / n ** 2
    P[0] /= 2
    out = []
    for lo, hi in zip(bands[:-1], bands[1:]):
        m = (f >= lo) & (f < hi)
        out.append(float(np.sqrt(P[m].sum(axis=0).mean())))
    return out


def run(out_dir: Path, *, quick: bool = False, config=None, progress: bool = True) -> dict:
    from ..fe import CoupledFE
    from ..physics.risk import FilterSpec
    from ..simulate import build_excitation, run as fast_run
    cfg = load_config(NAME, SCHEMA, quick=quick, config=config)
    qf = FilterSpec(**cfg["filter"])
    rows, cases, traces = [], [], []
    keys = [("max_dQ_Q0", "dQ_Q0"), ("max_nR", "nR"), ("max_YQ", "YQ"), ("max_prudhomme_ratio", "prudhomme")]
    law = cfg.get("contact")
    for item in progress_bar(cfg["scenarios"], total=len(cfg["scenarios"]), desc=NAME, enabled=progress):
        sc = item["scenario"]
        if law is not None:            # the same law for the fast model and the FE solver (docs/fe_solver.md)
            sc = dataclasses.replace(sc, vehicle=sc.vehicle.with_lateral(law))
        # the fast model, exactly as `hsr-gym simulate` runs it
        from ..physics.engine import FastEngine
        eng = FastEngine(sc.vehicle, sc.track, sc.dt_s)
        fr = fast_run(sc, engine=eng)
        # the same records for the FE run
        ss = np.random.SeedSequence(sc.seed)
        rng_irr, rng_wind = (np.random.default_rng(s) for s in ss.spawn(2))
        ex = build_excitation(sc, rng_irr=rng_irr, rng_wind=rng_wind)
        sim = CoupledFE(sc.vehicle, sc.track, fe_settings(cfg["fe"]))
        s_fast, k_fast = _risk(fr.Q, fr.Y, fr.x, np.broadcast_to(eng.Q0, (8,)), sc.dt_s, sc.route,
                               sc.vehicle, qf, cfg["skip_s"])
        bands = cfg["bands_hz"]
        fb = [b for b in bands if b <= 0.5 / sc.dt_s]
        band_names = lambda bb: [f"{lo:g}-{hi:g} Hz" for lo, hi in zip(bb[:-1], bb[1:])]
        dt_fe = sim.nc.dt
        t_over_fast = _t_overturned(fr.t, fr.Q)
        case = {"name": item["name"], "base": item["base"], "note": item["note"], "vehicle": sc.vehicle.name,
                "contact": sc.vehicle.wheel_rail.lateral, "fe_contact": sim.contact,
                "speed_kmh": sc.speed_ms * 3.6, "mean_wind_kmh": (sc.wind.mean_ms * 3.6) if sc.wind else 0.0,
                "irregularity": (f"{sc.irregularity.family} class {sc.irregularity.track_class}"
                                 if sc.irregularity is not None else "none"),
                "wavelength_min_m": (sc.irregularity.wavelength_min_m if sc.irregularity is not None else None),
                "route": sc.route.name, "start_m": sc.start_m, "duration_s": sc.duration_s, "seed": sc.seed,
                "dt_fast_s": sc.dt_s, "dt_fe_s": dt_fe, "skip_s": cfg["skip_s"],
                "fast_wall_s": fr.wall_time_s, "Q0_fe_N": sim.Q0, "Q0_fast_N": float(np.mean(eng.Q0)),
                "fe_error": None, "fast_overturned": t_over_fast is not None, "fast_t_overturned_s": t_over_fast,
                "fast_t_end_s": float(fr.t[-1])}
        try:
            res = sim.run(sc.speed_ms, sc.duration_s, x_start_m=sc.start_m, irregularity=ex.irregularity,
                          defects=sc.defects, route=sc.route, wind_params=sc.wind.params if sc.wind else None,
                          mean_wind_ms=sc.wind.mean_ms if sc.wind else 0.0, wind=ex.wind,
                          x_offset_m=ex.x_offset_m)
        except SimulationError as e:       # reported, not hidden: the case fails the acceptance
            res, s_fe, k_fe = None, None, 0
            case["fe_error"] = str(e)
        else:
            s_fe, k_fe = _risk(res.Q_N, res.Y_N, res.x_m, np.full(8, sim.Q0), dt_fe, sc.route, sc.vehicle, qf,
                               cfg["skip_s"])
        case["fe_wall_s"] = None if res is None else res.timing.get("wall_s")
        t_over_fe = None if res is None else _t_overturned(res.t_s, res.Q_N)
        case["fe_overturned"] = None if res is None else t_over_fe is not None
        case["fe_t_end_s"] = None if res is None else float(res.t_s[-1])
        case["fe_t_overturned_s"] = t_over_fe
        none = {k: None for k, _ in keys}
        none.update(side_max_dQ_Q0=None, lifted=None)
        s_fe_, s_fast_ = s_fe or none, s_fast or none
        for k, short in keys:
            a, b = s_fe_[k], s_fast_[k]
            case[f"{short}_fe"], case[f"{short}_fast"] = a, b
            case[f"{short}_rel_diff"] = _rel(a, b)
        case["dQ_Q0_fe_side"], case["dQ_Q0_fast_side"] = s_fe_["side_max_dQ_Q0"], s_fast_["side_max_dQ_Q0"]
        for k in ("t_max_dQ_Q0", "max_dQ_Q0_restart", "max_nR_restart"):
            case[f"{k}_fe"], case[f"{k}_fast"] = s_fe_.get(k), s_fast_.get(k)
        case["lifted_fe"], case["lifted_fast"] = s_fe_["lifted"], s_fast_["lifted"]
        case.update(min_Q_fe_kN=None, min_Q_fast_kN=None, lift_share_fe=None, lift_share_fast=None)
        if s_fe is not None:
            case["min_Q_fe_kN"] = float(res.Q_N[k_fe:].min()) / 1e3
            # share of (time step x wheel) samples with Q <= 0 after the skip: how much lift-off each model has
            case["lift_share_fe"] = float(np.mean(res.Q_N[k_fe:] <= 0.0))
            case["mean_Q_fe_kN"] = (res.Q_N[k_fe:].mean(axis=0) / 1e3).tolist()
            case["band_rms_Q_fe_N"] = dict(zip(band_names(bands), _band_rms(res.Q_N[k_fe:], dt_fe, bands)))
        if s_fast is not None:
            case["min_Q_fast_kN"] = float(fr.Q[k_fast:].min()) / 1e3
            case["lift_share_fast"] = float(np.mean(fr.Q[k_fast:] <= 0.0))
            case["mean_Q_fast_kN"] = (fr.Q[k_fast:].mean(axis=0) / 1e3).tolist()
            case["band_rms_Q_fast_N"] = dict(zip(band_names(fb), _band_rms(fr.Q[k_fast:], sc.dt_s, fb)))
        case["t_overturned_rel_diff"] = _rel(t_over_fe, t_over_fast)
        case["compared_on"], case["pass"] = judge(res is None, t_over_fe, t_over_fast, case["dQ_Q0_rel_diff"],
                                                  case["nR_rel_diff"], cfg["tolerance"])
        case["pass_dQ_Q0"] = _within(case["dQ_Q0_rel_diff"], cfg["tolerance"])
        case["pass_nR"] = _within(case["nR_rel_diff"], cfg["tolerance"])
        cases.append(case)
        # wall times go to summary.json only: results.csv is byte-identical between runs
        rows.append({k: v for k, v in case.items() if not isinstance(v, (list, dict)) and not k.endswith("wall_s")})
        if res is not None:
            traces.append((item["name"], res, fr, dt_fe, sc))
    figs = [_fig_traces(out_dir, traces, qf), _fig_bars(out_dir, cases, cfg["tolerance"])]
    summary = {**summary_head(NAME, cfg), "filter": qf.describe(),
               "tolerance": cfg["tolerance"], "cases": cases,
               "all_pass": all(c["pass"] for c in cases),
               "max_abs_rel_diff_dQ_Q0": _max_abs([c["dQ_Q0_rel_diff"] for c in cases]),
               "max_abs_rel_diff_nR": _max_abs([c["nR_rel_diff"] for c in cases]),
               "fe_failures": [c["name"] for c in cases if c["fe_error"]],
               "by_band": _by_band(cases),
               "figures": figs}
    return finish(out_dir, rows, summary)


def _band_key(c):
    wl = c["wavelength_min_m"]
    return "smooth" if wl is None else f"{wl:g}-300 m"


def _by_band(cases) -> dict:
    """Acceptance per synthesised irregularity band (1-300 m: the study's original runs; 3-300 m: the
    Gymnasium environment's band); peaks over the runs compared on them, overturn times over the others."""
    out = {}
    for key in sorted({_band_key(c) for c in cases}):
        cs = [c for c in cases if _band_key(c) == key]
        pk = [c for c in cs if c["compared_on"] == "peak dQ/Q0 and nR"]
        ov = [c for c in cs if c["compared_on"] == "overturn time"]
        out[key] = {"cases": [c["name"] for c in cs], "compared_on_peaks": [c["name"] for c in pk],
                    "compared_on_overturn_time": [c["name"] for c in ov],
                    "n_pass": sum(bool(c["pass"]) for c in cs),
                    "max_abs_rel_diff_dQ_Q0": _max_abs([c["dQ_Q0_rel_diff"] for c in pk]),
                    "max_abs_rel_diff_nR": _max_abs([c["nR_rel_diff"] for c in pk]),
                    "max_abs_rel_diff_t_overturned": _max_abs([c["t_overturned_rel_diff"] for c in ov]),
                    "no_lift_cases": [c["name"] for c in pk if c["lifted_fe"] is False and c["lifted_fast"] is False],
                    "all_pass": all(c["pass"] for c in cs)}
    return out


def _max_abs(vals):
    v = [abs(x) for x in vals if x is not None]
    return max(v) if v else None


def _fig_traces(out_dir, traces, qf) -> str:
    from ..physics.risk import lowpass
    fig, axes = new_figure(max(len(traces), 1), 1, height_per_row=2.6)
    for ax, (name, res, fr, dt_fe, sc) in zip(axes[:, 0], traces):
        outer = int(sc.route.outer_side(res.x_m[-1:])[0])
        w = outer if outer >= 0 else 1          # leading axle, outer rail
        q_fe = lowpass(res.Q_N, dt_fe, qf)[:, w]
        q_fa = lowpass(fr.Q, sc.dt_s, qf)[:, w]
        inner = 1 - w
        ax.plot(res.t_s, res.Q_N[:, inner] / 1e3, color="0.8", lw=0.5, label=f"FE raw Q{inner} (inner)")
        ax.plot(res.t_s, lowpass(res.Q_N, dt_fe, qf)[:, inner] / 1e3, color="#08306b", lw=1.5,
                label=f"FE filtered Q{inner} (inner)")
        ax.plot(fr.t, lowpass(fr.Q, sc.dt_s, qf)[:, inner] / 1e3, "--", color="#6baed6", lw=1.5,
                label=f"fast filtered Q{inner}")
        ax.plot(res.t_s, q_fe / 1e3, color="#67000d", lw=1.5, label=f"FE filtered Q{w} (outer)")
        ax.plot(fr.t, q_fa / 1e3, "--", color="#fb6a4a", lw=1.5, label=f"fast filtered Q{w}")
        ax.set_ylabel("Q [kN]")
        ax.set_title(name, fontsize=9)
        ax.grid(alpha=0.3)
    axes[0, 0].legend(fontsize=7, ncol=3)
    axes[-1, 0].set_xlabel("time [s]")
    return save_figure(fig, out_dir, "fast_vs_full_wheel_loads.png")


def _fig_bars(out_dir, cases, tol) -> str:
    fig, axes = new_figure(1, 2, height_per_row=3.2, width=10.0)
    x = np.arange(len(cases))
    for ax, short, lab in ((axes[0, 0], "dQ_Q0", r"peak $\Delta Q/Q_0$"), (axes[0, 1], "nR", r"peak $n_R$")):
        ax.bar(x - 0.2, [c[f"{short}_fe"] or 0.0 for c in cases], 0.4, label="full FE", color="#08306b")
        ax.bar(x + 0.2, [c[f"{short}_fast"] or 0.0 for c in cases], 0.4, label="fast model", color="#fb6a4a")
        for i, c in enumerate(cases):
            d = c[f"{short}_rel_diff"]
            if c["compared_on"] == "overturn time":         # judged on the overturn time, not the peaks
                dt = c["t_overturned_rel_diff"]
                top = max(c[f"{short}_fe"] or 0.0, c[f"{short}_fast"] or 0.0)
                ax.text(i, top * 1.02 + 0.01, "t_ov " + ("—" if dt is None else f"{100 * dt:+.1f} %"), ha="center",
                        fontsize=7, color="#67000d")
            elif d is not None:
                ax.text(i, max(c[f"{short}_fe"], c[f"{short}_fast"]) * 1.02, f"{100 * d:+.1f} %", ha="center",
                        fontsize=8)
        ax.set_xticks(x, [c["name"] for c in cases], rotation=20, fontsize=7)
        ax.set_ylabel(lab)
        ax.grid(alpha=0.3, axis="y")
    axes[0, 0].legend()
    fig.suptitle(f"fast model vs full FE (acceptance ±{100 * tol:g} %; t_ov: runs judged on the overturn time)")
    return save_figure(fig, out_dir, "fast_vs_full_peaks.png")
