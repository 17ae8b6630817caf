"""Tests of the ``hsr-gym`` command line (hsr_gym/cli.py, hsr_gym/report.py, hsr_gym/io.py, hsr_gym/plots.py).

In-process through ``main([...])`` with ``tmp_path``; subprocesses for ``python -m hsr_gym --help``
and for the runs killed by a signal (output safety).  Fast: the simulate runs are 1-2 s of model
time, the study/env-sanity/convergence runs their quick paths.
"""
from __future__ import annotations

import csv
import json
import math
import os
import select
import signal
import subprocess
import sys
import time
import types
from pathlib import Path

import numpy as np
import pytest

import hsr_gym
from hsr_gym import cli
from hsr_gym.cli import main
from hsr_gym.io import json_safe

REPO = Path(__file__).resolve().parents[1]
PNG_MAGIC = b"\x89PNG\r\n\x1a\n"


def _strict_json(text: str):
    """json.loads that refuses NaN / Infinity (strict JSON)."""
    def bad(c):
        raise ValueError(f"non-strict JSON constant {c}")
    return json.loads(text, parse_constant=bad)


def _header(path: Path) -> list[str]:
    with open(path, newline="") as fh:
        return next(csv.reader(fh))


def _one_error_line(capsys) -> str:
    err = capsys.readouterr().err
    lines = [ln for ln in err.splitlines() if ln.strip()]
    assert len(lines) == 1, err
    assert lines[0].startswith("hsr-gym: error: "), err
    assert "Traceback" not in err
    return lines[0]


# --------------------------------------------------------------------------- help

def test_python_m_help_subprocess():
    env = dict(os.environ, PYTHONPATH=str(REPO) + os.pathsep + os.environ.get("PYTHONPATH", ""))
    p = subprocess.run([sys.executable, "-m", "hsr_gym", "--help"], cwd=REPO, env=env, capture_output=True,
                       text=True, timeout=60)
    assert p.returncode == 0, p.stderr
    assert p.stdout.startswith("usage: hsr-gym")
    for cmd in ("modes", "irregularity", "wind", "simulate", "benchmark", "env-sanity", "study", "convergence"):
        assert cmd in p.stdout


@pytest.mark.parametrize("cmd, unit", [("modes", "Hz"), ("irregularity", "[m]"), ("wind", "[km/h]"),
                                       ("simulate", "[km/h]"), ("simulate", "[mm]"), ("benchmark", "JSON")])
def test_subcommand_help_names_units(cmd, unit, capsys):
    assert main([cmd, "--help"]) == 0
    out = capsys.readouterr().out
    assert out.startswith(f"usage: hsr-gym {cmd}")
    assert unit in out


# --------------------------------------------------------------------------- modes

@pytest.mark.parametrize("free, n_dof", [(False, 47), (True, 31)])
def test_modes_json_structure_and_sorting(free, n_dof, capsys):
    argv = ["modes", "--json", "--vehicle", "hsr_reference"] + (["--free"] if free else [])
    assert main(argv) == 0
    d = _strict_json(capsys.readouterr().out)
    assert d["vehicle"] == "hsr_reference"
    assert d["n_dof"] == n_dof
    modes = d["modes"]
    assert len(modes) == n_dof
    for m in modes:
        assert set(m) == {"frequency_hz", "damping_ratio", "dominant_dof"}
        assert isinstance(m["frequency_hz"], float) and m["frequency_hz"] >= 0.0
        assert isinstance(m["damping_ratio"], float) and math.isfinite(m["damping_ratio"])
        assert isinstance(m["dominant_dof"], str)
    f = [m["frequency_hz"] for m in modes]
    assert f == sorted(f)
    dofs = {m["dominant_dof"] for m in modes}
    assert "car_body.y" in dofs or "car_body.roll" in dofs
    if free:
        assert d["track"] is None
        assert not any(x.startswith("track_") for x in dofs)
        assert f[0] == 0.0  # the free vehicle has rigid-body modes
    else:
        assert d["track"] == "ballasted"
        assert any(x.startswith("track_z") for x in dofs) and any(x.startswith("track_y") for x in dofs)
        assert f[0] > 0.1  # the coupled model is held by the track: no rigid-body mode


def test_modes_table(capsys):
    assert main(["modes", "--vehicle", "dissertation"]) == 0
    out = capsys.readouterr().out
    assert "f [Hz]" in out and "dominant DOF" in out
    assert "car_body." in out and "track_z" in out


# --------------------------------------------------------------------------- irregularity

_ALL = ["x_m", "profile_m", "alignment_m", "cross_level_m", "gauge_m",
        "left_vertical_m", "right_vertical_m", "left_lateral_m", "right_lateral_m"]
_VERTICAL_ONLY = ["x_m", "profile_m", "left_vertical_m", "right_vertical_m"]


@pytest.mark.parametrize("extra, columns", [
    (["--psd", "fra", "--track-class", "4"], _ALL),
    (["--psd", "sncf", "--quality", "poor"], _VERTICAL_ONLY),
    (["--psd", "braun"], _VERTICAL_ONLY),
    (["--psd", "kang"], _ALL),
])
def test_irregularity_csv_columns(extra, columns, tmp_path, capsys):
    out = tmp_path / "sub" / "irr.csv"
    argv = ["irregularity", *extra, "--length", "200", "--dx", "0.25", "--seed", "3", "--out", str(out)]
    assert main(argv) == 0
    assert _header(out) == columns
    data = np.loadtxt(out, delimiter=",", skiprows=1)
    assert data.shape == (801, len(columns))
    np.testing.assert_allclose(data[:, 0], np.arange(801) * 0.25)
    assert np.all(np.isfinite(data)) and np.std(data[:, 1]) > 0
    printed = capsys.readouterr().out.strip().splitlines()
    assert len(printed) == 1 and "RMS" in printed[0] and "profile" in printed[0] and "mm" in printed[0]
    # the same seed gives the same record
    out2 = tmp_path / "irr2.csv"
    assert main(argv[:-1] + [str(out2)]) == 0
    assert out.read_text() == out2.read_text()


# --------------------------------------------------------------------------- wind

def test_wind_csv_columns(tmp_path, capsys):
    out = tmp_path / "wind.csv"
    assert main(["wind", "--mean-kmh", "72", "--duration-s", "20", "--dt-s", "0.01", "--seed", "1",
                 "--out", str(out)]) == 0
    assert _header(out) == ["t_s", "u_ms", "v_ms", "w_ms"]
    data = np.loadtxt(out, delimiter=",", skiprows=1)
    assert data.shape == (2001, 4)
    np.testing.assert_allclose(data[:, 0], np.arange(2001) * 0.01, atol=1e-9)
    printed = capsys.readouterr().out.strip().splitlines()
    assert len(printed) == 1
    for c in "uvw":
        assert f"sigma_{c}" in printed[0]
    assert np.all(np.std(data[:, 1:], axis=0) > 0)


def test_wind_von_karman_and_zero_mean(tmp_path):
    out = tmp_path / "vk.csv"
    assert main(["wind", "--mean-kmh", "50", "--duration-s", "5", "--spectrum", "von_karman",
                 "--out", str(out)]) == 0
    assert _header(out) == ["t_s", "u_ms", "v_ms", "w_ms"]
    out0 = tmp_path / "calm.csv"
    assert main(["wind", "--mean-kmh", "0", "--duration-s", "5", "--out", str(out0)]) == 0
    assert np.all(np.loadtxt(out0, delimiter=",", skiprows=1)[:, 1:] == 0.0)


# --------------------------------------------------------------------------- simulate

REQUIRED_SUMMARY_KEYS = ("max_dQ_Q0", "max_nR", "max_YQ", "max_prudhomme_ratio", "overturned", "duration_s",
                         "wall_time_s", "real_time_factor", "inputs")


def test_simulate_writes_outputs(tmp_path, capsys):
    out = tmp_path / "run"
    assert main(["simulate", "--duration-s", "2", "--seed", "0", "--out", str(out)]) == 0
    summary = _strict_json((out / "summary.json").read_text())
    for k in REQUIRED_SUMMARY_KEYS:
        assert k in summary, k
    assert summary["duration_s"] == pytest.approx(2.0)
    assert isinstance(summary["overturned"], bool)
    assert summary["inputs"]["speed_kmh"] == pytest.approx(300.0)
    assert summary["inputs"]["vehicle"] == "hsr_reference"
    from hsr_gym.params._validate import load_yaml
    from hsr_gym.params.paths import bundled
    default_wind = load_yaml(bundled("scenarios", "default"))["wind"]["mean_kmh"]
    assert summary["inputs"]["wind"]["mean_kmh"] == pytest.approx(default_wind)
    assert summary["cli_overrides"] == {"duration_s": 2.0, "seed": 0}
    for k in ("max_dQ_Q0", "max_nR", "max_prudhomme_ratio"):
        assert isinstance(summary[k], float)
    assert isinstance(summary["max_YQ"], float) or summary.get("max_YQ_is_inf") is True

    header = _header(out / "timeseries.csv")
    assert header[:3] == ["t_s", "x_m", "speed_kmh"]
    for name in ("car_body.y_m", "car_body.roll_rad", "wheelset3.z_m", "Q0_kN", "Q7_kN", "Y0_kN", "Y7_kN",
                 "Q0_filtered_kN", "dQ_Q0", "nR", "YQ_2m", "prudhomme_ratio"):
        assert name in header, name
    assert len(header) == 3 + 31 + 8 + 8 + 8 + 4
    data = np.loadtxt(out / "timeseries.csv", delimiter=",", skiprows=1)
    assert data.shape == (401, len(header))
    np.testing.assert_allclose(data[:, 2], 300.0)
    q = data[:, header.index("Q0_kN"):header.index("Q7_kN") + 1]
    assert 30.0 < np.mean(q) < 110.0   # total wheel loads in kN (static ~68 kN)

    for png in ("wheel_loads.png", "car_body.png", "risk.png"):
        b = (out / png).read_bytes()
        assert b[:8] == PNG_MAGIC and len(b) > 10_000, png
    text = capsys.readouterr().out
    for word in ("dQ/Q0", "n_R", "Y/Q", "Prud'homme", "overturned", "real-time factor"):
        assert word in text


def test_simulate_curve_smooth_steady(tmp_path, capsys):
    out = tmp_path / "curve"
    assert main(["simulate", "--radius-m", "4000", "--cant-mm", "120", "--speed-kmh", "250", "--wind-kmh", "40",
                 "--smooth", "--steady-wind", "--duration-s", "1", "--no-plots", "--out", str(out)]) == 0
    s = _strict_json((out / "summary.json").read_text())
    inp = s["inputs"]
    assert inp["irregularity"] is None
    assert inp["wind"] == {**inp["wind"], "mean_kmh": pytest.approx(40.0), "turbulent": False}
    segs = inp["route"]["segments"]
    assert [g["type"] for g in segs] == ["straight", "transition", "arc"]
    assert segs[0]["length_m"] == 100.0 and segs[1]["length_m"] == 200.0
    assert segs[2]["radius_m"] == 4000.0 and segs[2]["cant_mm"] == pytest.approx(120.0)
    assert sum(g["length_m"] for g in segs) >= 250 / 3.6 * 1.0
    assert not (out / "risk.png").exists()


def test_scenario_overrides_mapping():
    """simulate.scenario_overrides: --track-class keeps the scenario's band, --wind-kmh adds a wind when
    the scenario has none, --radius-m gives Route.single_curve sized to the run: an arc of
    start + v·T − (100 m straight + 200 m clothoid) + 50 m margin (docs/cli.md)."""
    from hsr_gym.simulate import scenario_overrides
    base = {"speed_kmh": 200.0, "duration_s": 10.0, "irregularity": {"family": "fra", "track_class": 6,
                                                                     "wavelength_min_m": 2.0}}
    ov = scenario_overrides(base, track_class=4, wind_kmh=30.0, steady_wind=True)
    assert ov["irregularity"] == {"family": "fra", "track_class": 4, "wavelength_min_m": 2.0}
    assert ov["wind"] == {"mean_kmh": 30.0, "turbulent": False}   # added: the base has no wind
    assert scenario_overrides(base, steady_wind=True) == {}          # no wind to make steady
    r = scenario_overrides({**base, "start_m": 40.0}, curve=(2500.0, 0.0))["route"]
    assert [g["type"] for g in r["segments"]] == ["straight", "transition", "arc"]
    assert r["segments"][2]["length_m"] == pytest.approx(40 + 200 / 3.6 * 10 - 300 + 50, abs=1e-3)
    assert r["segments"][2]["radius_m"] == 2500.0 and r["segments"][2]["direction"] == "left"
    # a run shorter than the lead-in still gets the 50 m arc
    r = scenario_overrides(base, duration_s=1.0, curve=(2500.0, 100.0))["route"]
    assert r["segments"][2]["length_m"] == pytest.approx(50.0)
    assert r["segments"][2]["cant_mm"] == pytest.approx(100.0)


@pytest.mark.parametrize("flag, field, edge, extra", [
    ("--speed-kmh", "speed_kmh", "hi", {"duration_s": 1.0}),
    ("--wind-kmh", "wind.mean_kmh", "hi", {}),
    ("--wind-kmh", "wind.mean_kmh", "lo", {}),
    ("--duration-s", "duration_s", "lo", {}),
])
def test_simulate_flag_ranges_are_the_loader_ranges(flag, field, edge, extra, capsys):
    """A simulate flag and the scenario field it sets accept the same values (one range,
    params.scenario.SCENARIO_BOUNDS): at the bound both accept (or both refuse an open bound), just
    beyond it both refuse."""
    from hsr_gym.errors import ConfigError
    from hsr_gym.params.scenario import SCENARIO_BOUNDS
    from hsr_gym.simulate import load_scenario
    b = SCENARIO_BOUNDS[field]
    at = b.hi if edge == "hi" else b.lo
    beyond = at + (1e-3 if edge == "hi" else -1e-3)
    is_open = b.hi_open if edge == "hi" else b.lo_open

    def cli_ok(v):
        try:
            cli.build_parser().parse_args(["simulate", "--out", "x", flag, repr(v)])
            return True
        except SystemExit:
            capsys.readouterr()
            return False

    def loader_ok(v):
        ov = dict(extra, **({"wind": {"mean_kmh": v}} if field == "wind.mean_kmh" else {field: v}))
        try:
            load_scenario("default", ov)
            return True
        except ConfigError as e:
            assert e.field == field
            return False

    assert cli_ok(at) == loader_ok(at) == (not is_open)
    assert cli_ok(beyond) is False and loader_ok(beyond) is False


# --------------------------------------------------------------------------- benchmark (module faked)

def test_benchmark_uses_module(tmp_path, monkeypatch, capsys):
    calls = {}

    def run_benchmark(quick=False, parts=(), progress=False):
        calls["quick"] = quick
        calls["parts"] = parts
        return {"rtf": np.float64(12.5), "worst": float("inf"), "n": np.int64(3)}

    fake = types.ModuleType("hsr_gym.benchmark")
    fake.PARTS = ("engine", "env", "fe")
    fake.run_benchmark = run_benchmark
    fake.format_report = lambda d: f"REPORT rtf={d['rtf']}"
    monkeypatch.setitem(sys.modules, "hsr_gym.benchmark", fake)
    monkeypatch.setattr(hsr_gym, "benchmark", fake, raising=False)
    out = tmp_path / "b" / "bench.json"
    assert main(["benchmark", "--quick", "--only", "env,fe", "--out", str(out)]) == 0
    assert calls == {"quick": True, "parts": ("env", "fe")}
    assert "REPORT rtf=12.5" in capsys.readouterr().out
    assert _strict_json(out.read_text()) == {"rtf": 12.5, "worst": None, "worst_is_inf": True, "n": 3}


def test_benchmark_bad_part(capsys):
    assert main(["benchmark", "--only", "gpu"]) == 2
    assert "--only" in _one_error_line(capsys)


def test_benchmark_missing_module(monkeypatch, capsys):
    monkeypatch.setitem(sys.modules, "hsr_gym.benchmark", None)   # makes the import fail
    monkeypatch.delattr(hsr_gym, "benchmark", raising=False)
    assert main(["benchmark"]) == 1
    assert "benchmark module is not available" in _one_error_line(capsys)


# --------------------------------------------------------------------------- JSON safety

def test_json_safe_inf_nan_numpy():
    d = json_safe({"max_YQ": float("inf"), "a": np.float32(1.5), "b": np.int64(2), "c": np.bool_(True),
                   "per_bogie": [1.0, np.inf], "arr": np.array([1, 2]), "nan": float("nan"), "p": Path("x"),
                   "nested": {"t": (np.float64(-np.inf),)}})
    assert d["max_YQ"] is None and d["max_YQ_is_inf"] is True
    assert d["a"] == 1.5 and d["b"] == 2 and d["c"] is True and d["arr"] == [1, 2] and d["p"] == "x"
    assert d["per_bogie"] == [1.0, None] and d["per_bogie_is_inf"] == [False, True]
    assert d["nan"] is None and d["nan_is_nan"] is True
    assert d["nested"] == {"t": [None], "t_is_inf": [True]}
    json.dumps(d, allow_nan=False)


# --------------------------------------------------------------------------- bad input

def _bad_scenario(tmp_path: Path) -> str:
    p = tmp_path / "bad_scenario.yaml"
    p.write_text("name: bad\nvehicle: hsr_reference\nroute: curve_r250\nspeed_kmh: -5\n")
    return str(p)


BAD = [
    (["irregularity", "--psd", "fra", "--track-class", "7", "--length", "100", "--out", "{tmp}/a.csv"],
     "--track-class"),
    (["irregularity", "--psd", "foo", "--length", "100", "--out", "{tmp}/a.csv"], "--psd"),
    (["irregularity", "--psd", "fra", "--length", "100", "--dx", "0", "--out", "{tmp}/a.csv"], "--dx"),
    (["irregularity", "--psd", "fra", "--length", "-5", "--out", "{tmp}/a.csv"], "--length"),
    (["irregularity", "--psd", "fra", "--length", "100", "--dx", "0.6", "--out", "{tmp}/a.csv"], "--dx"),
    (["irregularity", "--psd", "sncf", "--track-class", "3", "--length", "100", "--out", "{tmp}/a.csv"],
     "--track-class"),
    (["irregularity", "--psd", "fra", "--wavelength-min-m", "50", "--wavelength-max-m", "20", "--length", "100",
      "--out", "{tmp}/a.csv"], "--wavelength-min-m"),
    (["simulate", "--speed-kmh", "nan", "--out", "{tmp}/s"], "--speed-kmh"),
    (["simulate", "--speed-kmh", "0", "--out", "{tmp}/s"], "--speed-kmh"),
    (["simulate", "--scenario", "missing.yaml", "--out", "{tmp}/s"], "--scenario"),
    (["simulate", "--scenario", "no_such_scenario", "--out", "{tmp}/s"], "--scenario"),
    (["simulate", "--radius-m", "-100", "--cant-mm", "100", "--out", "{tmp}/s"], "--radius-m"),
    (["simulate", "--radius-m", "1000", "--cant-mm", "250", "--out", "{tmp}/s"], "--cant-mm"),
    (["simulate", "--radius-m", "1000", "--out", "{tmp}/s"], "--cant-mm"),
    (["simulate", "--cant-mm", "100", "--out", "{tmp}/s"], "--radius-m"),
    (["simulate", "--track-class", "7", "--out", "{tmp}/s"], "--track-class"),
    (["simulate", "--duration-s", "1000", "--out", "{tmp}/s"], "--duration-s"),
    (["simulate", "--smooth", "--track-class", "3", "--out", "{tmp}/s"], "--track-class"),
    (["simulate", "--scenario", "{bad_scenario}", "--out", "{tmp}/s"], "speed_kmh"),
    (["wind", "--mean-kmh", "-3", "--duration-s", "10", "--out", "{tmp}/w.csv"], "--mean-kmh"),
    (["wind", "--mean-kmh", "50", "--duration-s", "10", "--dt-s", "0.01", "--f-max-hz", "60", "--out",
      "{tmp}/w.csv"], "--f-max-hz"),
    (["wind", "--mean-kmh", "50", "--duration-s", "10", "--params", "{tmp}/none.yaml", "--out", "{tmp}/w.csv"],
     "--params"),
    (["wind", "--mean-kmh", "50", "--duration-s", "10", "--out", "{tmp}"], "--out"),
    (["modes", "--free", "--track", "ballasted"], "--track"),
    (["modes", "--vehicle", "no_such_vehicle"], "--vehicle"),
    (["frobnicate"], "COMMAND"),
    ([], "COMMAND"),
]


@pytest.mark.parametrize("argv, names", BAD, ids=[" ".join(a[:4]) or "<empty>" for a, _ in BAD])
def test_bad_input_exit_2_one_line(argv, names, tmp_path, monkeypatch, capsys):
    monkeypatch.chdir(tmp_path)
    argv = [a.format(tmp=tmp_path, bad_scenario=_bad_scenario(tmp_path)) for a in argv]
    assert main(argv) == 2
    line = _one_error_line(capsys)
    assert names in line, line
    assert not (tmp_path / "s" / "summary.json").exists()


# --------------------------------------------------------------------------- one JSON writer

def test_study_summary_uses_the_one_json_convention(tmp_path):
    """The studies' summary.json is written by hsr_gym.io (null + "<key>_is_inf"), not with "inf"
    strings: the same bytes as the simulate/benchmark writer for the same dict."""
    from hsr_gym.io import json_text
    from hsr_gym.studies._common import write_summary
    d = {"max_YQ": float("inf"), "peaks": [1.0, -np.inf], "n": np.int64(2)}
    p = write_summary(tmp_path, d)
    assert p.read_text() == json_text(d)
    assert _strict_json(p.read_text()) == {"max_YQ": None, "max_YQ_is_inf": True, "peaks": [1.0, None],
                                           "peaks_is_inf": [False, True], "n": 2}


# --------------------------------------------------------------------------- output safety (in-process)

def _siblings(target: Path) -> list[str]:
    """Names beside ``target`` that belong to it (temporary folders/files of a write)."""
    return sorted(p.name for p in target.parent.iterdir() if p.name.startswith(f".{target.name}."))


def _snapshot(d: Path) -> dict:
    return {p.relative_to(d).as_posix(): p.read_bytes() for p in sorted(d.rglob("*")) if p.is_file()}


SIM_QUICK = ["simulate", "--duration-s", "0.2", "--no-plots", "--no-progress"]


def test_simulate_twice_refuses_then_overwrite_replaces_whole(tmp_path, capsys):
    """A second `simulate --out DIR` into the (now non-empty) DIR is refused with one line naming the
    path and --overwrite, exit 2, DIR unchanged; with --overwrite and --no-plots DIR is replaced
    whole: the old PNGs and a stray file are gone, only the new summary.json and timeseries.csv
    are there.  An empty existing folder is accepted without --overwrite."""
    out = tmp_path / "run"
    assert main(["simulate", "--duration-s", "0.2", "--no-progress", "--out", str(out)]) == 0
    (out / "notes.txt").write_text("mine")
    assert {"wheel_loads.png", "car_body.png", "risk.png"} <= set(os.listdir(out))
    before = _snapshot(out)
    capsys.readouterr()
    assert main(SIM_QUICK + ["--seed", "1", "--out", str(out)]) == 2
    line = _one_error_line(capsys)
    assert str(out) in line and "--overwrite" in line and "not empty" in line
    assert _snapshot(out) == before
    assert main(SIM_QUICK + ["--seed", "1", "--overwrite", "--out", str(out)]) == 0
    assert sorted(os.listdir(out)) == ["summary.json", "timeseries.csv"]
    assert _strict_json((out / "summary.json").read_text())["seed"] == 1
    assert _siblings(out) == []
    empty = tmp_path / "empty"
    empty.mkdir()
    assert main(SIM_QUICK + ["--out", str(empty)]) == 0
    assert sorted(os.listdir(empty)) == ["summary.json", "timeseries.csv"]


@pytest.mark.parametrize("existing", [False, True])
@pytest.mark.parametrize("where", ["run", "plots"])
def test_simulate_failure_leaves_target_as_it_was(where, existing, tmp_path, monkeypatch, capsys):
    """A run that fails (in the simulation, or while writing: the plots come after summary.json and
    timeseries.csv) exits 2 and leaves no target (or the old one, even with --overwrite) and no
    temporary folder beside it."""
    from hsr_gym import plots, simulate
    from hsr_gym.errors import SimulationError

    def boom(*a, **k):
        raise SimulationError(f"injected failure in {where}")
    monkeypatch.setattr(simulate if where == "run" else plots, "run" if where == "run" else "plot_all", boom)
    out = tmp_path / "run"
    if existing:
        out.mkdir()
        (out / "summary.json").write_text("{}")
    argv = ["simulate", "--duration-s", "0.2", "--no-progress", "--out", str(out)]
    argv += ["--overwrite"] if existing else []
    assert main(argv) == 2
    assert "injected failure" in _one_error_line(capsys)
    assert os.listdir(tmp_path) == (["run"] if existing else [])
    if existing:
        assert _snapshot(out) == {"summary.json": b"{}"}


def test_study_failure_and_refusal_leave_target_as_it_was(tmp_path, capsys):
    """`study` with a config that fails validation (inside the study run) leaves no output folder and
    no temporary folder; a non-empty --out is refused before the study runs."""
    bad = tmp_path / "bad.yaml"
    bad.write_text("study: moving-load\nbogus: 1\n")
    out = tmp_path / "st"
    assert main(["study", "moving-load", "--quick", "--no-progress", "--config", str(bad), "--out", str(out)]) == 2
    assert str(bad) in _one_error_line(capsys)       # the config names its file in the error
    assert sorted(os.listdir(tmp_path)) == ["bad.yaml"]
    out.mkdir()
    (out / "keep.txt").write_text("x")
    assert main(["study", "moving-load", "--quick", "--no-progress", "--out", str(out)]) == 2
    assert "--overwrite" in _one_error_line(capsys)
    assert _snapshot(out) == {"keep.txt": b"x"}


def test_atomic_file_keeps_old_content_on_failure(tmp_path):
    """hsr_gym.io.atomic_file: the new content replaces the file only when the block succeeds; an
    exception inside leaves the old file and no temporary file."""
    from hsr_gym.io import atomic_file
    p = tmp_path / "a.csv"
    p.write_text("old")
    with pytest.raises(RuntimeError):
        with atomic_file(p) as fh:
            fh.write("new, half")
            raise RuntimeError("stop")
    assert p.read_text() == "old" and os.listdir(tmp_path) == ["a.csv"]
    with atomic_file(p) as fh:
        fh.write("new")
    assert p.read_text() == "new" and os.listdir(tmp_path) == ["a.csv"]


def test_clean_stale_removes_only_dead_writers(tmp_path):
    """Temporary siblings of a killed writer (its pid no longer runs on this host) are removed by
    the next write to the same target; a live writer's (this process) and other names are kept."""
    from hsr_gym import io
    dead = subprocess.Popen([sys.executable, "-c", "pass"])
    dead.wait()
    target = tmp_path / "run"
    host = io._host()
    stale = tmp_path / f".run.hsr-gym-tmp.{host}.{dead.pid}.0123abcd"
    live = tmp_path / f".run.hsr-gym-tmp.{host}.{os.getpid()}.89abcdef"
    other = tmp_path / f".other.hsr-gym-tmp.{host}.{dead.pid}.0123abcd"
    for d in (stale, live, other):
        d.mkdir()
        (d / "summary.json").write_text("{}")
    assert main(SIM_QUICK + ["--out", str(target)]) == 0
    assert not stale.exists() and live.is_dir() and other.is_dir()
    assert sorted(os.listdir(target)) == ["summary.json", "timeseries.csv"]


# --------------------------------------------------------------------------- output safety (killed subprocess)

def _spawn(argv: list[str]) -> subprocess.Popen:
    env = dict(os.environ, PYTHONPATH=str(REPO) + os.pathsep + os.environ.get("PYTHONPATH", ""))
    # SIGINT back to its default in the child (a parent shell may start it ignored)
    return subprocess.Popen([sys.executable, "-m", "hsr_gym", *argv], cwd=REPO, env=env, stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE, preexec_fn=lambda: signal.signal(signal.SIGINT, signal.SIG_DFL))


def _wait_for(proc: subprocess.Popen, ready, timeout: float = 120.0) -> bytes:
    """Read the child's stderr until ``ready(stderr_so_far)`` is true (the run is under way)."""
    err = b""
    t_end = time.monotonic() + timeout
    while time.monotonic() < t_end:
        if ready(err):
            return err
        if proc.poll() is not None:
            break
        r, _, _ = select.select([proc.stderr], [], [], 0.05)
        if r:
            err += os.read(proc.stderr.fileno(), 65536)
    proc.kill()
    raise AssertionError(f"the run did not get under way (rc {proc.poll()}): {err.decode(errors='replace')}")


def _old_target(tmp_path: Path) -> tuple[Path, dict]:
    out = tmp_path / "out"
    out.mkdir()
    (out / "summary.json").write_text('{"old": true}\n')
    (out / "wheel_loads.png").write_bytes(PNG_MAGIC + b"old")
    return out, _snapshot(out)


KILLS = [(signal.SIGINT, 130), (signal.SIGTERM, 143), (signal.SIGKILL, -signal.SIGKILL)]


def _kill_midway(argv, ready, settle_s, sig, rc):
    """Start ``hsr-gym argv``, wait until ``ready(stderr so far)``, let it run ``settle_s`` more, send
    ``sig`` and check the exit status ``rc``."""
    proc = _spawn(argv)
    try:
        _wait_for(proc, ready)
        time.sleep(settle_s)
        proc.send_signal(sig)
        proc.wait(timeout=60)
    finally:
        proc.kill()
    assert proc.returncode == rc, proc.stderr.read().decode(errors="replace")


@pytest.mark.skipif(os.name != "posix", reason="POSIX signals")
@pytest.mark.parametrize("sig, rc", KILLS, ids=[s.name for s, _ in KILLS])
def test_killed_simulate_leaves_target_as_it_was(sig, rc, tmp_path):
    """`simulate --overwrite --out DIR` killed mid-run (its progress bar is on stderr) by SIGINT,
    SIGTERM or SIGKILL: DIR keeps its old files byte for byte, nothing is left beside it (simulate
    writes its temporary folder only after the run), and the status is 130 / 143 / killed."""
    out, before = _old_target(tmp_path)
    # the creep contact makes the run last ≈ 2 s on a quiet box (the spring's 25 s run can end within the
    # 0.3 s settle there, and the kill then lands in the write, which is another test's case)
    _kill_midway(["simulate", "--contact", "creep", "--duration-s", "25", "--no-plots", "--progress", "--overwrite",
                  "--out", str(out)], lambda err: b"simulate default" in err, 0.3, sig, rc)
    assert _snapshot(out) == before
    assert _siblings(out) == []


@pytest.mark.skipif(os.name != "posix", reason="POSIX signals")
@pytest.mark.parametrize("sig, rc", KILLS, ids=[s.name for s, _ in KILLS])
def test_killed_study_leaves_target_as_it_was(sig, rc, tmp_path):
    """`study moving-load --quick --overwrite --out DIR` killed while its temporary folder exists:
    DIR keeps its old files byte for byte; after SIGINT/SIGTERM the temporary folder is removed,
    after SIGKILL it stays and hsr_gym.io.clean_stale (run by the next write) removes it."""
    from hsr_gym.io import clean_stale
    out, before = _old_target(tmp_path)
    _kill_midway(["study", "moving-load", "--quick", "--no-progress", "--overwrite", "--out", str(out)],
                 lambda err: bool(_siblings(out)), 0.5, sig, rc)
    assert _snapshot(out) == before
    if sig == signal.SIGKILL:
        left = _siblings(out)
        assert left and all(".hsr-gym-tmp." in n for n in left)
        clean_stale(out)
    assert _siblings(out) == []


# --------------------------------------------------------------------------- study, env-sanity, convergence

def test_study_moving_load_quick(tmp_path, capsys):
    """`study moving-load --quick` writes results.csv, strict-JSON summary.json and the figures it
    lists, and prints the headline: the FE beam's moving-load deflection agrees with the closed-form
    solution within the study's 1 % tolerance (docs/reproduction.md)."""
    out = tmp_path / "ml"
    assert main(["study", "moving-load", "--quick", "--no-progress", "--out", str(out)]) == 0
    s = _strict_json((out / "summary.json").read_text())
    assert s["study"] == "moving-load" and s["quick"] is True
    assert s["figures"] and sorted(os.listdir(out)) == sorted(["results.csv", "summary.json", *s["figures"]])
    assert s["moving_load_max_abs_error"] <= s["tolerance"] == 0.01
    rows = list(csv.DictReader(open(out / "results.csv")))
    assert rows and all(float(r["deflection_fe_m"]) > 0 for r in rows if r.get("deflection_fe_m"))
    text = capsys.readouterr().out
    assert f"study moving-load: wrote {out}/results.csv" in text
    assert "moving_load_all_within_tolerance: True" in text
    assert _siblings(out) == []


def test_env_sanity_quick_travel_times(tmp_path, capsys):
    """`env-sanity` on a 2 km straight (config YAML over the default): every value finite, the
    requested episodes per policy, and the travel times of the closed form L / v: line_speed runs
    at the 300 km/h line speed (24 s), constant_80kmh at 80 km/h (90 s; +1 control interval at most)."""
    cfg = tmp_path / "tiny.yaml"
    cfg.write_text("name: tiny\ndescription: a 2 km straight at 300 km/h\n"
                   "route: {name: tiny, line_speed_kmh: 300, segments: [{type: straight, length_m: 2000}]}\n")
    out = tmp_path / "sanity.json"
    assert main(["env-sanity", "--episodes", "2", "--num-envs", "2", "--policies", "line_speed,constant_80kmh",
                 "--config", str(cfg), "--no-progress", "--out", str(out)]) == 0
    d = _strict_json(out.read_text())
    assert set(d) == {"line_speed", "constant_80kmh"}
    for name, v_kmh in (("line_speed", 300.0), ("constant_80kmh", 80.0)):
        r = d[name]
        assert r["episodes"] == 2 and r["all_finite"] is True and r["overturns"] == 0
        t = 2000.0 / (v_kmh / 3.6)
        assert t - 1e-6 <= r["mean_travel_time_s"] <= t + 1.0, (name, r["mean_travel_time_s"])
    text = capsys.readouterr().out
    assert "line_speed" in text and f"wrote {out}" in text
    assert main(["env-sanity", "--episodes", "1", "--policies", "no_such_policy", "--config", str(cfg)]) == 2
    assert "--policies" in _one_error_line(capsys)


def test_convergence_quick(tmp_path, capsys):
    """`convergence --duration-s 0.2 --steps-ms 20,0.5`: the reference is the default scenario at
    0.5 ms for 0.2 s (equal to a direct library run), a step equal to the reference has zero errors
    (same seed, same irregularities and gusts), and 20 ms differs from it (wheel-load RMS error
    > 1 %: the runs really used different steps)."""
    from hsr_gym.simulate import load_scenario, run
    out = tmp_path / "conv.json"
    assert main(["convergence", "--duration-s", "0.2", "--steps-ms", "20,0.5", "--out", str(out)]) == 0
    d = _strict_json(out.read_text())
    assert d["reference_dt_s"] == 0.0005 and d["steps_s"] == [0.02, 0.0005]
    assert set(d["cases"]) == {"class6_default_wind_300kmh", "class4_default_wind_300kmh", "class6_calm_300kmh"}
    direct = run(load_scenario("default", {"duration_s": 0.2, "dt_s": 0.0005})).summary
    assert d["cases"]["class6_default_wind_300kmh"]["reference"]["max_dQ_Q0"] == direct["max_dQ_Q0"]
    for c in d["cases"].values():
        coarse, same = c["rows"]
        assert coarse["dt_s"] == 0.02 and same["dt_s"] == 0.0005
        assert same["max_dQ_Q0_rel_err"] == 0.0 and same["rms_dQ_rel_err"] == 0.0
        assert coarse["rms_dQ_rel_err"] > 0.01
    assert "time-step convergence against dt = 0.5 ms" in capsys.readouterr().out
