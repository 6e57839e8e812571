"""One run in progress: follow the reference, evaluate every tick, stop safely.

A run has these phases: *approach* (to the reference's first point, if the
TCP is elsewhere), *follow* (one reference row per 1 kHz control step),
*dwell* (hold the last row until the latch engages, up to ``dwell`` s) and,
after a safety stop, *hold* (freeze where the TCP is, fade the feedforward
out) and *back off* (retreat along +z at a gentle speed while the force stays
below ``backoff_force``). Everything is recorded at ``record_rate``.

A reference with an orientation (:attr:`Reference.orientation`) is tracked too:
the approach turns the TCP from its orientation target at the start to the
reference's first one (smoothstep, with the position), then the orientation
target follows the reference, updated at the start of an evaluation tick
(10 ms; to the rotation of the middle of the tick) once it has turned by more
than ``_TURN_STEP`` (0.05 deg) from the target in force: a reference that holds
its orientation leaves the target alone (each change is a small step, and a
stair of them at 100 Hz would look like motion to the swing tracker). Without
one, the orientation target stays as it is (``R_DOWN`` after the reset).
"""

from __future__ import annotations

import math
from collections.abc import Callable
from typing import Protocol

import numpy as np

from sim.cell._sensor_kernel import contact_force
from sim.cell.core import Cell, CellState
from sim.cell.disturbance import Disturbance
from sim.control.admittance import Admittance
from sim.control.reference import Reference
from sim.errors import InvalidParameter
from sim.evaluation._step_kernel import fold_step
from sim.evaluation.evaluator import Assessment, ForceStateEvaluator
from sim.evaluation.replay import TraceRecorder
from sim.evaluation.stop import StopDecision, stop_decision
from sim.execution.config import ExecutionConfig, ExecutionResult, Outcome
from sim.execution.orientation import plan_rotations, turn_to
from sim.execution.record import RunRecord, RunRecorder
from sim.execution.summary import summarize

#: Turn [rad] between the orientation now and the reference's first that calls for an approach.
_TURN_TOL = math.radians(1.0)
#: Smallest turn [rad] of the reference from the orientation target in force that moves it.
_TURN_STEP = math.radians(0.05)


class RunParts(Protocol):
    """What a run is made of (:class:`sim.execution.executor.Executor` is one)."""

    cell: Cell
    config: ExecutionConfig
    dt: float
    ref: Reference


class _Stop(Exception):
    def __init__(self, reason: str) -> None:
        self.reason = reason


class RunSession:
    """One run, advanced one evaluation tick (10 ms of sim time) per :meth:`tick`.

    Phases: "follow" (approach, reference, dwell), then after a stop "hold" and
    "backoff", then "done". The live server calls :meth:`tick` from its
    simulation thread at wall-clock pace; :meth:`Executor.run` calls it in a loop.
    """

    def __init__(
        self, executor: RunParts, disturbance: Disturbance, trace: TraceRecorder | None = None
    ) -> None:
        """``trace``: record the evaluator's inputs for replay (:mod:`sim.evaluation.replay`)."""
        self.ex = executor
        cfg, cell = executor.config, executor.cell
        self.cfg, self.cell, self.dist = cfg, cell, disturbance
        self.dt = executor.dt
        cell.reset()
        self.adm = Admittance(cfg.admittance, self.dt)
        # judged along the jack's axes (a yawed jack's slide is its y), see the evaluator
        # its resolution band is the part's play across its hole (sim.evaluation.stop)
        self.evaluator = ForceStateEvaluator(
            cfg.evaluation.resolved(
                cell.geometry.play, latch=cell.task.has_latch, friction=cell.geometry.friction
            ),
            self.dt,
            axes=cell.jack_frame().rotation,
        )
        self.trace = trace
        if trace is not None:
            trace.begin(self.dt, self.evaluator.rt.T)
        self.ticks = max(1, round(cfg.evaluation.period / self.dt))
        self.rec = RunRecorder(rate=cfg.record_rate, dt=self.dt)
        self._sigma = executor.ref.force_sigma
        self.rows, self.fexp, self.sigma, self.ref_end = self._plan(cell.state().tcp_position)
        #: (N, 3, 3) orientation target per row, or None (the target stays as it is).
        n_dwell = round(cfg.dwell / self.dt)
        n_approach = self.rows.shape[0] - executor.ref.t.shape[0] - n_dwell
        self.rotations = plan_rotations(
            cell.target_rotation, executor.ref.orientation, n_approach, n_dwell
        )
        self._r_applied = cell.target_rotation
        self.force = np.zeros(3)
        self.cmd, self.ff = cell.target_buffer(), cell.feedforward_buffer()
        self.k = np.zeros(1, dtype=np.int64)
        self.state: dict[str, float | None] = {"onset": None, "engaged": None, "stop": None}
        self.phase = "follow"
        self.outcome: Outcome = "failed"
        self.assessment: Assessment | None = None
        self._stop_reason: str | None = None
        self.stop: StopDecision | None = None
        self._peak_after_engaged = 0.0
        self._seated = False  # the latch has clicked and the evaluator was told
        self._control = self._make_control()
        self._early_onset = self._planned_onset()
        if disturbance.kind != "none" and cfg.onset == "start":
            cell.set_disturbance(disturbance)
            self.state["onset"] = 0.0
            self.rec.event(0.0, "disturbance", f"{disturbance.kind} started")

    @property
    def done(self) -> bool:
        return self.phase == "done"

    @property
    def progress(self) -> float:
        if self.done:
            return 1.0
        return min(0.99, float(self.k[0]) / self.rows.shape[0])

    def request_stop(self, reason: str = "stopped by the user") -> None:
        """Ask for a safe stop at the next tick (hold, then back off)."""
        if self.phase == "follow":
            self._stop_reason = reason

    def _planned_onset(self) -> float | None:
        """Time [s] to start a vibration early so that it has ``onset_phase`` when the
        reference is 1 mm into the jack (None: start it at engagement)."""
        cfg, dist = self.cfg, self.dist
        if cfg.onset_phase is None or cfg.onset != "engaged" or dist.kind != "vibration":
            return None
        inside = np.flatnonzero(self.cell.mouth_position()[2] - self.rows[:, 2] >= 0.001)
        if inside.size == 0:
            return None
        lead = cfg.onset_phase / (2.0 * math.pi * dist.frequency)
        return max(0.0, inside[0] * self.dt - lead)

    def _plan(self, start: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray, int]:
        """Per-step rows for approach, reference and dwell: positions (N, 3) [m],
        expected forces (N, 3) [N], force sigmas (N, 3) [N], index of the reference's end."""
        cfg, ref = self.cfg, self.ex.ref
        n_app = 0
        turn = turn_to(self.cell.target_rotation, ref.orientation)
        if np.linalg.norm(ref.position[0] - start) > 1e-3 or turn > _TURN_TOL:
            n_app = round(cfg.approach_time / self.dt)
        a = np.arange(1, n_app + 1) / max(n_app, 1)
        s = (a * a * (3 - 2 * a))[:, None]
        n_dwell = round(cfg.dwell / self.dt)
        pos = np.concatenate(
            [
                start + s * (ref.position[0] - start),
                ref.position,
                np.repeat(ref.position[-1:], n_dwell, axis=0),
            ]
        )
        fexp = np.concatenate(
            [np.zeros((n_app, 3)), ref.force, np.repeat(ref.force[-1:], n_dwell, axis=0)]
        )
        sig = np.concatenate(
            [
                np.repeat(self._sigma[:1], n_app, axis=0),
                self._sigma,
                np.repeat(self._sigma[-1:], n_dwell, axis=0),
            ]
        )
        return pos, fexp, sig, n_app + ref.t.shape[0] - 1

    def _track_orientation(self) -> None:
        """Set the orientation target of the coming tick (its middle row); a commanded
        position outside the cell's workspace stops the run."""
        if self.rotations is None:
            return
        j = min(int(self.k[0]) + self.ticks // 2, self.rotations.shape[0] - 1)
        r = self.rotations[j]
        # trace(R_applied^T R) = 1 + 2 cos(turn)
        if float(np.vdot(self._r_applied, r)) > 1.0 + 2.0 * math.cos(_TURN_STEP):
            return
        try:
            self.cell.set_target(self.cmd, r)
        except InvalidParameter as exc:
            raise _Stop(f"orientation target refused: {exc}") from None
        self._r_applied = r

    def _make_control(self) -> Callable[[], None]:
        rows, fexp, n_total = self.rows, self.fexp, self.rows.shape[0]
        force, cmd, ff, k = self.force, self.cmd, self.ff, self.k
        ft, xmat, weight = self.cell.force_sources()
        tcp = self.cell.data.site_xpos[self.cell.tcp_site]
        adm, push = self.adm, self.evaluator.push
        ext, dt, rt = self.evaluator.extremes, self.dt, self.evaluator.rt
        walls, wall_force = self.evaluator.fit.state.walls, self.evaluator.fit.wall_force
        mu = self.evaluator.mu
        use_adm = self.cfg.use_admittance
        trace = self.trace

        def control() -> None:
            i = min(int(k[0]), n_total - 1)
            contact_force(ft, xmat, weight, force)
            if use_adm:
                adm.step(force, tcp, rows[i], fexp[i], cmd, ff)
            else:
                cmd[:] = rows[i]
                np.negative(fexp[i], out=ff)
            push(force)
            fold_step(tcp, rows[i], force, k[0] * dt, ext, walls, wall_force, rt, mu)
            if trace is not None:
                trace.step(int(k[0]), force, tcp, rows[i])
            k[0] += 1

        return control

    def tick(self) -> bool:
        """Advance 10 ms of sim time; True once the run is over."""
        if self.phase == "follow":
            self._tick_follow()
        elif self.phase == "hold":
            self._tick_hold()
        elif self.phase == "backoff":
            self._tick_backoff()
        return self.done

    def _tick_follow(self) -> None:
        n_total = self.rows.shape[0]
        try:
            self._track_orientation()
        except _Stop as stop:
            self._begin_stop(stop.reason)
            return
        self.cell.advance(min(self.ticks, n_total - int(self.k[0])), self._control)
        i = int(self.k[0]) - 1
        s = self.cell.state()
        try:
            self._evaluate(s, self.rows[i], self.fexp[i], self.sigma[i])
            if self._stop_reason is not None:
                raise _Stop(self._stop_reason)
        except _Stop as stop:
            self._begin_stop(stop.reason)
            return
        if i >= self.ref_end and s.success:
            self.outcome = "success"
            self.rec.event(s.time, "success", "full depth with the latch engaged")
            self.phase = "done"
        elif self.k[0] >= n_total:
            self.rec.event(s.time, "failed", "the reference ended without the latch engaged")
            self.phase = "done"

    def _hold_in_hole(self) -> None:
        """The part is in the hole: from now on the arm holds it with the task's lateral
        compliance (:class:`~sim.cell.task.ComplianceSpec`), where the configuration sets
        no damping of its own; on the approach it kept the paper's."""
        self.cell.set_gains(self.cell.compliant_gains())
        if self.cfg.admittance.damping is None:
            self.adm.set_lateral_damping(self.cell.task.compliance.admittance_damping)

    def _evaluate(
        self, s: CellState, x_ref: np.ndarray, f_exp: np.ndarray, sigma: np.ndarray
    ) -> None:
        cfg, ev, state, rec = self.cfg, self.evaluator.config, self.state, self.rec
        deviation = s.tcp_position - x_ref
        spring = self.cell.touches_spring()
        a = self.evaluator.assess(s.time, f_exp, sigma, deviation, spring=spring)
        self.assessment = a
        reseat = bool(s.latch and not self._seated)
        if reseat:
            self._seated = True
            self.evaluator.reseat(deviation)
        if cfg.use_admittance and cfg.adapt:
            # the class of each of the jack's axes sets R_c along its namesake base axis
            # (the jack turns at most 30 deg from the base's axes)
            goal = np.where(
                a.axis_class == 2,
                cfg.admittance.rc_vibration,
                np.where(a.axis_class == 1, cfg.admittance.rc_translation, cfg.admittance.rc),
            )
            self.adm.set_rc_goal(goal)
            self.adm.relax_rc(ev.period)
        if self._early_onset is not None and state["onset"] is None:
            if s.time + 0.5 * self.dt >= self._early_onset:
                self.cell.set_disturbance(self.dist)
                state["onset"] = s.time
                rec.event(s.time, "disturbance", f"{self.dist.kind} started (phase lead)")
        if state["engaged"] is None and s.depth >= 0.001:
            state["engaged"] = s.time
            self._hold_in_hole()
            if self.dist.kind != "none" and state["onset"] is None:
                self.cell.set_disturbance(self.dist)
                state["onset"] = s.time
                rec.event(s.time, "disturbance", f"{self.dist.kind} started (plug engaged)")
        rec.sample(s, x_ref, f_exp, a, self.adm.rc, self.cmd)
        if rec.last_class != a.classification:
            rec.event(s.time, "classification", a.classification)
            rec.last_class = a.classification
        fmag = self.evaluator.take_tick_peak()  # every 1 kHz sample, not just this tick's
        self._peak_after_engaged = max(
            self._peak_after_engaged, fmag if state["engaged"] is not None else 0.0
        )
        if self.trace is not None:
            self.trace.tick(s.time, f_exp, sigma, deviation, a, fmag, reseat=reseat, spring=spring)
        decision = stop_decision(ev, a, fmag)
        if decision is not None:
            self.stop = decision
            raise _Stop(decision.reason)

    # -- safe stop: hold, then back off ------------------------------------

    def _begin_stop(self, reason: str) -> None:
        t0 = self.cell.data.time
        self.outcome = "stopped"
        self.state["stop"] = t0
        if self.cell.state().latch:
            reason += " (too late: the latch had already engaged)"
        self.rec.event(t0, "stop", reason)
        self._hold = self.cell.state().tcp_position.copy()
        self._ff0 = self.ff.copy()
        self._n_hold = max(1, round(self.cfg.hold_time / self.dt))
        self._k_hold = 0
        self._lift = 0.0
        self._k_back = 0
        self.phase = "hold"

    def _tick_hold(self) -> None:
        cell, cmd, ff = self.cell, self.cmd, self.ff
        for _ in range(self.ticks):
            self._k_hold += 1
            cmd[:] = self._hold
            ff[:] = self._ff0 * max(0.0, 1.0 - self._k_hold / self._n_hold)
            cell.advance(1)
        self.rec.sample_plain(cell.state(), self._hold, np.zeros(3), self.adm.rc, cmd)
        if self._k_hold >= self._n_hold:
            ff[:] = 0.0
            self.rec.event(cell.data.time, "hold", "holding, feedforward released")
            self.phase = "backoff"

    def _tick_backoff(self) -> None:
        cfg, cell, cmd = self.cfg, self.cell, self.cmd
        s = cell.state()
        paused = np.linalg.norm(s.force) > cfg.backoff_force
        self.rec.sample_plain(s, self._hold + [0, 0, self._lift], np.zeros(3), self.adm.rc, cmd)
        for _ in range(self.ticks):
            if not paused:
                self._lift = min(cfg.backoff_distance, self._lift + cfg.backoff_speed * self.dt)
            cmd[:] = self._hold + [0.0, 0.0, self._lift]
            cell.advance(1)
        self._k_back += self.ticks
        limit = round(3.0 * cfg.backoff_distance / cfg.backoff_speed / self.dt)
        if self._lift >= cfg.backoff_distance or self._k_back >= limit:
            self.rec.event(cell.data.time, "backed_off", f"retreated {self._lift * 1e3:.1f} mm")
            self.phase = "done"

    # -- results ------------------------------------------------------------

    def live(self) -> dict[str, object]:
        """The run's current evaluation for displays: S, H, class, R_c, estimates."""
        a = self.assessment
        return {
            "phase": self.phase,
            "progress": self.progress,
            "time": float(self.cell.data.time),
            "state": a.state.tolist() if a else [0, 0, 0],
            "changes": a.changes.tolist() if a else [0, 0, 0],
            "classification": a.classification if a else "none",
            "rc": self.adm.rc.tolist(),
            "amplitude_m": a.amplitude.tolist() if a else [0.0, 0.0, 0.0],
            "frequency_hz": a.frequency.tolist() if a else [0.0, 0.0, 0.0],
            "trust": a.trust.tolist() if a else [0, 0, 0],
        }

    def result(self) -> ExecutionResult:
        if not self.done:
            raise RuntimeError("the run is not finished; call tick() until it returns True")
        record = self.rec.finish()
        return ExecutionResult(outcome=self.outcome, record=record, summary=self._summary(record))

    def _summary(self, rec: RunRecord) -> dict[str, object]:
        latched = np.flatnonzero(rec.latch > 0.5)
        return summarize(
            rec,
            outcome=self.outcome,
            controller="admittance" if self.cfg.use_admittance else "impedance",
            disturbance=self.dist,
            times={**self.state, "latch": float(rec.t[latched[0]]) if latched.size else None},
            peak_force=self.evaluator.peak,
            peak_force_insertion=self._peak_after_engaged,
            stop_decision=self.stop,
        )
