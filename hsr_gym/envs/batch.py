"""The batched physics behind the single and the vector environment.

:class:`BatchPhysics` holds ``n`` slots (sub-environments).  Each slot runs an
:class:`~hsr_gym.envs.episode.Episode`; :meth:`BatchPhysics.step` advances
every slot by one control interval in one pass per stage:

1. the speed controller and traction/braking limits (:func:`_kernels.speed_knots`),
2. the fast model's inputs at every physics step, aerodynamic loads included
   (:func:`hsr_gym.excitation_kernel.build_inputs`, the same assembly as
   :meth:`hsr_gym.excitation.Excitation.inputs` and the same aerodynamic
   formulas as :func:`hsr_gym.physics.wind.aero_loads`),
3. the 31-DOF fast engine (:class:`~hsr_gym.physics.engine.FastEngine`), one
   batched call per vehicle variant (axle load),
4. the risk criteria with carried state (:func:`hsr_gym.physics.risk_kernel.risk_chunk`,
   the kernel :class:`~hsr_gym.physics.risk.RiskMonitor` runs).

Stages 1, 2 and 4 are loop kernels compiled by numba when it is installed; without it the
same source runs as Python (slow, same results).  Stages 1 and 2 are one call per range of
slots (:func:`_kernels.controller_inputs`).  With ``threads`` > 1 the slots are cut into
contiguous ranges that the calling thread and the workers take in turn (the kernels release
the GIL), and the episodes of the slots that restart in the step (the vector env's
autoresets) are drawn by the same threads beside them; the results do not depend on the
thread count (tested bit for bit).

The single environment is a batch of one, so a vector environment of ``n``
slots gives the same trajectories as ``n`` single environments (to
floating-point rounding of batched matrix products; tested).
"""
from __future__ import annotations

import itertools
import time
from dataclasses import dataclass, field

import numpy as np
from scipy import signal

from ..constants import N_WHEELS, prudhomme_limit_N
from ..errors import ConfigError
from ..excitation_kernel import build_inputs
from ..params.track import load_track
from ..params.vehicle import VehicleParams, load_vehicle
from ..params.wind import load_wind
from ..physics import fast_model as fm
from ..physics import risk_kernel as RK
from ..physics.aero import aero_model
from ..physics.engine import EngineState, FastEngine
from ..physics.risk import DEFAULT_Q_FILTER
from ..physics.vehicle import axle_positions
from . import _kernels as K
from .config import EnvConfig
from .episode import (IRREGULARITY_DX_M, PROCESS_DT_S, ROUTE_DX_M, WIND_DT_S, Episode, build_episode,
                       irregularity_database, route_table_grid, turbulence_database)

KNOT_S = 0.05      #: knot length of the speed controller [s] (acceleration constant per knot)
#: stages timed in BatchPhysics.timing [s], summed over the threads: the speed controller and the inputs
#: (aerodynamic loads included) in one call (_kernels.controller_inputs), the engine, the risk criteria
TIMING_STAGES = ("inputs", "engine", "risk")
#: the rest of BatchPhysics.timing [s]: episodes drawn on the worker threads (``draws``) and started in their
#: slots (``starts``) within a step
TIMING_RESETS = ("draws", "starts")
CHUNK_SLOTS = 8    #: least slots per range of a multi-threaded step (BatchPhysics.chunks)
_ENGINES: dict = {}


def engine_for(vehicle: str, axle_load_t: float | None, track: str, dt: float,
               contact: str | None = None) -> tuple[VehicleParams, FastEngine]:
    """The vehicle and its fast engine, built once per process for each (vehicle, axle load, track, dt,
    lateral contact law; ``contact`` None: the vehicle set's)."""
    key = (vehicle, None if axle_load_t is None else round(float(axle_load_t), 9), track, float(dt), contact)
    if key not in _ENGINES:
        v = load_vehicle(vehicle)
        if axle_load_t is not None:
            v = v.with_axle_load(axle_load_t)
        if contact is not None:
            v = v.with_lateral(contact)
        _ENGINES[key] = (v, FastEngine(v, load_track(track), dt))
    return _ENGINES[key]


@dataclass
class StepResult:
    """What one control interval gave, per slot (arrays of length n)."""

    x: np.ndarray               #: position at the end [m]
    v: np.ndarray               #: speed at the end [m/s]
    a: np.ndarray               #: acceleration at the end [m/s²]
    distance: np.ndarray        #: distance covered [m]
    jerk: np.ndarray            #: mean |jerk| over the interval [m/s³]
    risk: np.ndarray            #: (n, N_RISK_OUT) interval peaks (physics.risk_kernel.RISK_COLUMNS)
    wind_ms: np.ndarray         #: mean horizontal wind speed at the car over the interval [m/s]
    gust_ms: np.ndarray         #: largest horizontal wind speed at the car over the interval [m/s]
    wind_mean_ms: np.ndarray    #: the mean wind U(t) (the process, no turbulence) at the end [m/s]
    overturned: np.ndarray      #: bool
    time_s: np.ndarray          #: episode time at the end [s]
    episodes: list = field(default_factory=list)   #: the episodes of ``draws`` (BatchPhysics.step), in order


class BatchPhysics:
    def __init__(self, cfg: EnvConfig, n: int, threads: int = 1):
        if not isinstance(n, int) or n < 1:
            raise ConfigError("num_envs", n, "an integer >= 1")
        self.cfg = cfg
        self.n = n
        self.T = cfg.steps_per_interval
        self.dt = cfg.dt_s
        sub = max(1, int(round(KNOT_S / self.dt)))
        if self.T % sub:
            sub = 1
        self.n_sub = sub
        self.n_knots = self.T // sub
        self.h_knot = sub * self.dt
        base, _ = engine_for(cfg.vehicle, None, cfg.track, cfg.dt_s, cfg.contact)
        self.vehicle = base
        self.axles = axle_positions(base)
        self.b0 = base.geometry.contact_semi_base_m
        self.cg = base.geometry.car_body_cg_height_m
        self.half_length = float(np.max(np.abs(self.axles))) + 5.0
        self.wind_params = load_wind(cfg.wind.params_name)   # (set_config keeps it in step with cfg)
        self.aero = aero_model(base.aerodynamics, self.wind_params, self.cg)
        self.sos = DEFAULT_Q_FILTER.sos(self.dt)
        self._zi_unit = signal.sosfilt_zi(self.sos)          # the filter's steady state for a unit input
        self.episodes: list[Episode | None] = [None] * n
        z = lambda *s: np.zeros(s)  # noqa: E731
        self.x, self.v, self.a, self.t, self.vcmd = z(n), z(n), z(n), z(n), z(n)
        self.overturned = np.zeros(n, bool)
        self.key = [None] * n
        self.groups: dict = {}            # engine key -> {"slots", "state" (EngineState), "engine"}
        self.ex_state = z(n, 4)
        self.Q0 = z(n, 8)
        self.Q0side = z(n, 2, 2)
        self.lim = z(n, 4)
        nsec = self.sos.shape[0]
        self.zi = z(n, nsec, 8, 2)
        cap, nch = RK.WINDOW_CAP, RK.N_WINDOW_CHANNELS
        self.win_x, self.win_v, self.win_f = z(n, cap), z(n, cap, nch), z(n, cap, nch)
        self.win_g = np.zeros((n, cap), np.int64)
        self.win_meta = z(n, 4)
        self.lastbad = np.full((n, nch), -1, np.int64)
        self.last_risk = np.full((n, RK.N_RISK_OUT), 0.0)
        self._no_qf = np.zeros((n, 0, N_WHEELS))                 # risk_chunk filters Q itself
        self._no_steps = np.zeros((n, 0, RK.N_STEP_COLUMNS))     # and reports only the peaks
        # tables sized once for the longest route the scenario can draw (no reallocation mid-run)
        _, rows = route_table_grid(cfg, cfg.route.max_length_m, self.half_length)
        self._tables_cap = (0, 0)
        self.rt = self.wp = None
        self._ensure_rows(rows, int(round(cfg.wind.record_s / PROCESS_DT_S)) + 1)
        self.rt_x0, self.irr_x0 = z(n), z(n)
        self.rt_n, self.wp_n = np.zeros(n, np.int64), np.zeros(n, np.int64)
        # the track databases in use (stacked by key) and where each slot reads
        self.irr_keys: list = []
        self.idb = np.zeros((1, 2, 4), np.float32)
        self.ik, self.ioff = np.zeros(n, np.int64), np.zeros(n, np.int64)
        # the turbulence databases in use (stacked; almost always one) and where each slot reads
        self.turb_keys: list = []
        self.tdb = np.zeros((1, 2, 3), np.float32)
        self.tk, self.toff = np.zeros(n, np.int64), np.zeros(n, np.int64)
        self.tsign, self.tscale = z(n), z(n)
        # work arrays
        self.U = np.zeros((n, self.T + 1, fm.N_INPUTS))   # row 0: the engine's current input (work space)
        self.wind = np.zeros((n, self.T, 5))
        self.QY = np.zeros((n, self.T, 16))
        self.kv, self.ka, self.kx = z(n, self.n_knots + 1), z(n, self.n_knots + 1), z(n, self.n_knots + 1)
        self.xs, self.vs, self.ts = z(n, self.T), z(n, self.T), z(n, self.T)
        self.risk_out = z(n, RK.N_RISK_OUT)
        self.wstat = z(n, 2)
        self.timing = dict.fromkeys(TIMING_STAGES + TIMING_RESETS + ("steps",), 0.0)
        self.threads = max(1, int(threads))
        self._executor = None
        self._act = np.ones(n, bool)

    # ------------------------------------------------------------------ episodes
    def new_episode(self, rng: np.random.Generator) -> Episode:
        return build_episode(self.cfg, rng, vehicle_half_length_m=self.half_length, wind_params=self.wind_params)

    def _ensure_capacity(self, ep: Episode):
        self._ensure_rows(ep.rt.shape[0], ep.wp.shape[0])

    def _ensure_rows(self, route_rows: int, wind_rows: int):
        need = (route_rows, wind_rows)
        cap = self._tables_cap
        if all(a <= b for a, b in zip(need, cap)):
            return
        new = tuple(max(a, b) for a, b in zip(need, cap))
        n = self.n

        def grow(old, shape, dtype):
            arr = np.zeros(shape, dtype)
            if old is not None:
                sl = tuple(slice(0, s) for s in old.shape)
                arr[sl] = old
            return arr
        self.rt = grow(self.rt, (n, new[0], 5), np.float64)
        self.wp = grow(self.wp, (n, new[1], 2), np.float64)
        self._tables_cap = new

    def reset_slot(self, i: int, ep: Episode) -> None:
        """Start episode ``ep`` in slot ``i``: tables, speed, static equilibrium, risk state."""
        self._ensure_capacity(ep)
        self.episodes[i] = ep
        nr, nw = ep.rt.shape[0], ep.wp.shape[0]
        self.rt[i, :nr], self.wp[i, :nw] = ep.rt, ep.wp
        self.rt_x0[i], self.irr_x0[i] = ep.rt_x0, ep.irr_x0
        self.rt_n[i], self.wp_n[i] = nr, nw
        self._set_irregularity(i, ep)
        self._set_turbulence(i, ep)
        self.x[i], self.v[i], self.a[i], self.t[i] = 0.0, ep.v0_ms, 0.0, 0.0
        self.vcmd[i] = ep.v0_ms
        self.overturned[i] = False
        self.ex_state[i] = 0.0
        # the engine of this slot's vehicle variant
        _, eng = engine_for(self.cfg.vehicle, ep.axle_load_t, self.cfg.track, self.dt, self.cfg.contact)
        # initial inputs (t = 0) and static equilibrium
        sl = slice(i, i + 1)
        U0 = np.zeros((1, 1, fm.N_INPUTS))
        W0 = np.zeros((1, 1, 5))
        build_inputs(np.zeros((1, 1)), self.x[sl, None].copy(), self.v[sl, None].copy(), self.axles, self.b0,
                     self.idb, self.ik[sl], self.ioff[sl], self.irr_x0[sl], IRREGULARITY_DX_M, self.rt[sl],
                     self.rt_x0[sl], ROUTE_DX_M, self.rt_n[sl], self.wp[sl], PROCESS_DT_S, self.wp_n[sl],
                     self.tdb, self.tk[sl], self.toff[sl], self.tsign[sl], self.tscale[sl], WIND_DT_S, self.dt,
                     np.zeros((1, 4)), np.ones(1, bool), self.aero, U0, W0, np.zeros((1, 2)))
        st = eng.initial_state(U0[:, 0])
        self._place(i, (ep.axle_load_t,), eng, st)
        q_init = eng.outputs_now(st)[0, fm.O_Q:fm.O_Y + 8]
        self.Q0[i] = eng.Q0
        self.Q0side[i] = eng.Q0.reshape(2, 2, 2).sum(axis=1)
        self.lim[i] = prudhomme_limit_N(eng.Q0.reshape(4, 2).sum(axis=1))
        # risk state seeded with the initial sample (as simulate.run does)
        self.zi[i] = self._zi_unit[:, None, :] * q_init[None, :8, None]
        self.win_meta[i] = 0.0
        self.lastbad[i] = -1
        out = np.zeros((1, RK.N_RISK_OUT))
        self._risk_kernel(sl, q_init[None, None, :], self.x[sl, None].copy(), out, np.ones(1, bool))
        self.overturned[i] = bool(st.overturned[0])
        self.last_risk[i] = 0.0

    def _set_irregularity(self, i: int, ep: Episode) -> None:
        """Where slot ``i`` reads the track database."""
        self.idb, self.ik[i] = _stacked(self.irr_keys, self.idb, ep.irr_key,
                                        lambda: irregularity_database(*ep.irr_key)[0])
        self.ioff[i] = ep.irr_off

    def _set_turbulence(self, i: int, ep: Episode) -> None:
        """Where slot ``i`` reads the turbulence database (scale 0: no turbulence)."""
        if ep.turb_key is None:
            self.tk[i], self.toff[i], self.tsign[i], self.tscale[i] = 0, 0, 0.0, 0.0
            return
        name, U_ref, seed = ep.turb_key
        self.tdb, self.tk[i] = _stacked(self.turb_keys, self.tdb, ep.turb_key,
                                        lambda: turbulence_database(name, self.wind_params, U_ref, seed))
        self.toff[i], self.tsign[i], self.tscale[i] = ep.turb_off, ep.v_sign, 1.0 / U_ref

    def set_config(self, cfg: EnvConfig) -> None:
        """A new scenario with the same control interval, step, vehicle and track (EnvCore.set_scenario)."""
        self.cfg = cfg
        self.wind_params = load_wind(cfg.wind.params_name)
        self.aero = aero_model(self.vehicle.aerodynamics, self.wind_params, self.cg)

    def wind_now(self, i: int) -> tuple[float, float, float, float]:
        """(U, φ, u, v) at slot ``i``'s current time: mean wind, the direction it blows towards
        (plan), and the scaled turbulence the car sees (for rendering and info)."""
        t = float(self.t[i])
        n = int(self.wp_n[i])
        k = min(int(t // PROCESS_DT_S), n - 2)
        w = min(max(t / PROCESS_DT_S - k, 0.0), 1.0)
        U = float(self.wp[i, k, 0] * (1 - w) + self.wp[i, k + 1, 0] * w)
        phi = float(self.wp[i, k, 1] * (1 - w) + self.wp[i, k + 1, 1] * w)
        r = (int(round(t / WIND_DT_S)) + int(self.toff[i])) % self.tdb.shape[1]
        s = U * self.tscale[i]
        row = self.tdb[self.tk[i], r]
        return U, phi, float(row[0] * s), float(row[1] * s * self.tsign[i])

    def _place(self, i: int, key, eng: FastEngine, st: EngineState) -> None:
        """Slot ``i``'s engine state ``st`` (one row) into the batch of engine ``key`` (slots kept sorted),
        leaving the batch of its previous engine if it changes."""
        old = self.key[i]
        if old == key:
            g = self.groups[key]
            row = int(np.flatnonzero(g["slots"] == i)[0])
            for f in ("zeta", "u_last", "overturned", "lifted_steps", "y_offset"):
                getattr(g["state"], f)[row] = getattr(st, f)[0]
            return
        if old is not None:
            g = self.groups[old]
            keep = np.flatnonzero(g["slots"] != i)
            if keep.size:
                g["slots"], g["state"] = g["slots"][keep], g["state"].take(keep)
            else:
                del self.groups[old]
        if key in self.groups:
            g = self.groups[key]
            slots = np.concatenate([g["slots"], [i]])
            order = np.argsort(slots, kind="stable")
            g["slots"], g["state"] = slots[order], EngineState.join([g["state"], st]).take(order)
        else:
            self.groups[key] = {"slots": np.array([i]), "state": st, "engine": eng}
        self.key[i] = key

    # ------------------------------------------------------------------ stepping
    def chunks(self, per_thread: int = 1) -> list[tuple[int, int]]:
        """The contiguous slot ranges (lo, hi) a step's kernels run over: one with ``threads`` = 1 or
        fewer than 2 · CHUNK_SLOTS slots, else ``per_thread`` per thread (at least CHUNK_SLOTS slots
        each).  Each range costs a little more work (≈ 0.2 ms per range of a 64-slot step, measured), so a
        step has one per thread, and two while episodes are drawn beside them: the threads take the next
        range not yet started, so the one that draws an episode takes fewer."""
        n = self.n
        k = 1 if self.threads == 1 else min(per_thread * self.threads, n // CHUNK_SLOTS)
        if k <= 1:
            return [(0, n)]
        b = np.linspace(0, n, k + 1).astype(int)
        return [(int(lo), int(hi)) for lo, hi in zip(b[:-1], b[1:])]

    def step(self, vcmd: np.ndarray, active: np.ndarray | None = None, draws=()) -> StepResult:
        """Advance every slot (or the ``active`` ones; the others are left unchanged) by one interval.

        With ``threads`` > 1 and enough slots, the batch is cut into contiguous ranges
        (:meth:`chunks`) that the calling thread and ``threads`` − 1 workers take in turn (every kernel
        releases the GIL; numpy's large-array loops do too); each slot's arithmetic is the same either
        way.

        ``draws``: (slot, draw, start) triples: ``draw()`` gives slot's next :class:`Episode` from the
        slot's own generator (touching nothing else) and runs on the threads beside the kernels; the
        episodes are in the result's ``episodes``.  Those with ``start`` true (inactive slots: the vector
        env's autoresets) are then started (:meth:`reset_slot`) in slot order before the result is
        assembled, so the result is that of resetting those slots first and stepping the rest (the slots'
        distance and jerk are 0); the others are drawn ahead of their reset (the SB3 adapter).
        """
        n, T, dt = self.n, self.T, self.dt
        act = np.ones(n, bool) if active is None else np.asarray(active, bool)
        self.vcmd[:] = np.where(act, vcmd, self.vcmd)
        x_start, a_start = self.x.copy(), self.a.copy()
        self._act = act
        tasks = [(self._draw_task, d) for d in draws] + [(self._advance_range, c)
                                                          for c in self.chunks(2 if draws else 1)]
        out = self._run(tasks)
        eps = [e for e, _ in out[:len(draws)]]
        for part in out:
            for k, v in part[1].items():
                self.timing[k] += v
        self.overturned |= act & (self.risk_out[:, 7] >= 0.0)
        # commit the state of active slots
        self.x = np.where(act, self.kx[:, -1], self.x)
        self.v = np.where(act, self.kv[:, -1], self.v)
        self.a = np.where(act, self.ka[:, -1], self.a)
        self.t = np.where(act, self.t + T * dt, self.t)
        self.last_risk = np.where(act[:, None], self.risk_out, self.last_risk)
        starts = sorted((d[0], ep) for d, ep in zip(draws, eps) if d[2])
        if starts:
            t0 = time.perf_counter()
            for i, ep in starts:
                self.reset_slot(i, ep)
                x_start[i], a_start[i] = self.x[i], self.a[i]
            self.timing["starts"] += time.perf_counter() - t0
        jerk = np.abs(np.diff(np.concatenate([a_start[:, None], self.ka[:, :-1]], axis=1), axis=1)).sum(axis=1) \
            / (T * dt)
        self.timing["steps"] += 1
        return StepResult(self.x.copy(), self.v.copy(), self.a.copy(), self.x - x_start, jerk, self.risk_out.copy(),
                          self.wstat[:, 0].copy(), self.wstat[:, 1].copy(), self.wind[:, -1, 0].copy(),
                          self.overturned.copy(), self.t.copy(), eps)

    def _run(self, tasks: list) -> list:
        """Run ``tasks`` ((function, argument) pairs, each giving (result, timing dict)) on the calling thread
        and up to ``threads`` − 1 workers, each thread taking the next task not yet started; the results in
        task order.  An exception is raised (the first in task order) once every thread has stopped."""
        nt = min(self.threads, len(tasks))
        if nt <= 1:
            return [f(a) for f, a in tasks]
        res: list = [None] * len(tasks)
        err: list = []
        nxt = itertools.count()        # next() on a count is atomic under the GIL

        def work():
            for k in iter(nxt.__next__, None):
                if k >= len(tasks) or err:
                    return
                try:
                    f, a = tasks[k]
                    res[k] = f(a)
                except BaseException as e:   # noqa: BLE001 -- re-raised on the calling thread
                    err.append((k, e))
        futs = [self._pool().submit(work) for _ in range(nt - 1)]
        try:
            work()
        finally:
            for f in futs:
                f.result()
        if err:
            raise min(err, key=lambda p: p[0])[1]
        return res

    def close(self) -> None:
        """Shut the worker thread pool down (a later multi-threaded step starts a new one)."""
        ex, self._executor = self._executor, None
        if ex is not None:
            ex.shutdown(wait=True)

    def _pool(self):
        if self._executor is None:
            from concurrent.futures import ThreadPoolExecutor
            self._executor = ThreadPoolExecutor(max(self.threads - 1, 1), thread_name_prefix="hsr_gym")
        return self._executor

    @staticmethod
    def _draw_task(d) -> tuple:
        t0 = time.perf_counter()
        ep = d[1]()
        return ep, {"draws": time.perf_counter() - t0}

    def _advance_range(self, chunk: tuple[int, int]) -> tuple:
        """Stages 1–4 for the slots lo..hi−1 (inactive ones are skipped by every stage); (None, the stages'
        times [s])."""
        lo, hi = chunk
        dt = self.dt
        sl = slice(lo, hi)
        act = self._act[sl]
        clock = [time.perf_counter()]
        c = self.cfg.dynamics
        # stages 1 and 2 in one call; overturned and inactive slots stay where they are (the engine freezes an
        # overturned vehicle)
        K.controller_inputs(self.v[sl], self.a[sl], self.x[sl], self.t[sl], self.vcmd[sl], self.overturned[sl] | ~act,
                            self.rt[sl], self.rt_x0[sl], ROUTE_DX_M, self.rt_n[sl], self.n_knots, self.h_knot,
                            c.max_accel_ms2, c.power_per_mass_W_kg, c.resistance_a_ms2, c.resistance_b_1_s,
                            c.resistance_c_1_m, c.service_brake_ms2, c.jerk_limit_ms3, c.tracking_time_s, self.n_sub,
                            dt, self.kv[sl], self.ka[sl], self.kx[sl], self.xs[sl], self.vs[sl], self.ts[sl],
                            self.axles, self.b0, self.idb, self.ik[sl], self.ioff[sl], self.irr_x0[sl],
                            IRREGULARITY_DX_M, self.wp[sl], PROCESS_DT_S, self.wp_n[sl], self.tdb, self.tk[sl],
                            self.toff[sl], self.tsign[sl], self.tscale[sl], WIND_DT_S, self.ex_state[sl], act,
                            self.aero, self.U[sl, 1:], self.wind[sl], self.wstat[sl])
        xs = self.xs[sl]
        clock.append(time.perf_counter())
        whole = None     # the engine's outputs when one call covered the whole range (the risk kernel reads them)
        for g in self.groups.values():
            slots, st, eng = g["slots"], g["state"], g["engine"]
            rows = np.flatnonzero((slots >= lo) & (slots < hi) & self._act[slots])
            if rows.size == 0:
                continue
            sel = slots[rows]
            contiguous = sel[-1] - sel[0] + 1 == sel.size
            # a contiguous block of slots is a view of the work array (no gather copy)
            Ug = self.U[sel[0]:sel[-1] + 1] if contiguous else self.U[sel]
            if rows.size == slots.size:
                Y, g["state"] = eng.advance(st, Ug, forces_only=True, workspace=True)
            else:
                Y, st2 = eng.advance(st.take(rows), Ug, forces_only=True, workspace=True)
                for f in ("zeta", "u_last", "overturned", "lifted_steps", "y_offset"):
                    getattr(st, f)[rows] = getattr(st2, f)
            if contiguous and sel.size == hi - lo:
                whole = Y
            elif contiguous:
                self.QY[sel[0]:sel[-1] + 1] = Y
            else:
                self.QY[sel] = Y
        clock.append(time.perf_counter())
        self._risk_kernel(sl, self.QY[sl] if whole is None else whole, xs, self.risk_out[sl], act)
        clock.append(time.perf_counter())
        return None, {name: t1 - t0 for name, t0, t1 in zip(TIMING_STAGES, clock[:-1], clock[1:])}

    def __getstate__(self):
        """Pickle without the thread pool and without the track / turbulence databases (tens of MB),
        which are rebuilt from their keys: they are deterministic and the same in every process."""
        d = self.__dict__.copy()
        d["_executor"] = None
        d["idb"] = d["tdb"] = None
        return d

    def __setstate__(self, d):
        self.__dict__.update(d)
        self.idb = (np.stack([irregularity_database(*k)[0] for k in self.irr_keys]) if self.irr_keys
                    else np.zeros((1, 2, 4), np.float32))
        self.tdb = (np.stack([turbulence_database(k[0], self.wind_params, k[1], k[2]) for k in self.turb_keys])
                    if self.turb_keys else np.zeros((1, 2, 3), np.float32))

    # ------------------------------------------------------------------ pieces
    def _risk_kernel(self, sl, QY, xs, out, act):
        RK.risk_chunk(QY, self._no_qf[sl], xs, self.Q0side[sl], self.lim[sl], self.sos, self.zi[sl], self.win_x[sl],
                      self.win_v[sl], self.win_f[sl], self.win_g[sl], self.win_meta[sl], self.lastbad[sl], 2.0, 0.0,
                      0.0, False, act, out, self._no_steps[sl])

    # ------------------------------------------------------------------ lookups for observations
    def route_state(self, x: np.ndarray) -> np.ndarray:
        """Route table (κ, ρ, heading, line speed, permitted speed) at positions x (n, k) per slot → (n, k, 5)."""
        u = (x - self.rt_x0[:, None]) / ROUTE_DX_M
        hi = (self.rt_n - 1)[:, None]
        u = np.minimum(np.maximum(u, 0.0), hi)
        i = np.minimum(u.astype(np.intp), hi - 1)
        w = (u - i)[:, :, None]
        r = np.arange(self.n)[:, None]
        return self.rt[r, i] * (1.0 - w) + self.rt[r, i + 1] * w

    def line_at(self, x: np.ndarray) -> np.ndarray:
        return self.route_state(x)[:, :, 3]


def _stacked(keys: list, stack: np.ndarray, key, build) -> tuple[np.ndarray, int]:
    """(stack, index) of the database ``key`` in ``stack`` (databases stacked along axis 0 in the
    order of ``keys``), appending ``build()`` the first time ``key`` is met."""
    if key not in keys:
        db = build()
        stack = db[None] if not keys else np.concatenate([stack, db[None]])
        keys.append(key)
    return stack, keys.index(key)


__all__ = ["BatchPhysics", "StepResult", "engine_for", "KNOT_S"]
