"""The studio's execution as the outer loop over a robot's own Cartesian impedance.

Each cycle (period ``dt``, one reference row) the loop reads the robot's TCP pose and
the environment's force on the part (:class:`ArmReading`), runs the admittance law
(:class:`~sim.control.admittance.Admittance`, eqs. 3 and 4) and sends the robot's
impedance a target: ``x_cmd + f_ff / K`` with ``K`` the skill's stiffness at that row,
since the impedance's force is ``K (x_target - x)``, so the shifted target realises the
feedforward force. Every evaluation tick (10 ms) the force-state evaluation
(:class:`~sim.evaluation.evaluator.ForceStateEvaluator`, along the jack's axes) and the
safety stop (:func:`~sim.evaluation.stop.stop_decision`) act as in the cell; a stop
holds where the TCP is, fades the feedforward out and backs off along the jack's +z.

Success on a robot is what its pose shows: the tip at full depth within the task's
tolerances of the hole's axis at the jack pose given (a latch's click is not sensed).
The robot is an :class:`Arm` (``app.robot`` wraps franky); nothing here touches MuJoCo.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass
from typing import Protocol

import numpy as np

from sim.cell.disturbance import Disturbance
from sim.cell.fixture import yaw_matrix
from sim.cell.kinematics import mat_to_quat
from sim.cell.state import CellState
from sim.control.admittance import Admittance
from sim.evaluation.evaluator import Assessment, ForceStateEvaluator
from sim.evaluation.stop import StopDecision, stop_decision
from sim.execution.config import ExecutionConfig, ExecutionResult, Outcome
from sim.execution.record import RunRecorder
from sim.execution.skill import Skill
from sim.execution.summary import summarize

__all__ = ["Arm", "ArmReading", "LoopStats", "RobotRun"]

#: Half-width of the box around the hole's axis within which a tip counts as in the hole [m].
_IN_HOLE = 0.005
#: |F| below which the arm moves in free space (the tracking error counts there) [N].
_FREE = 1.0


@dataclass(frozen=True, kw_only=True)
class ArmReading:
    """One reading of the robot: ``q`` (7,) [rad], ``position`` (3,) TCP [m], ``rotation``
    (3, 3) ``R_base_tcp``, ``force`` (3,) the environment's force on the part [N], all in
    the robot's base frame."""

    q: np.ndarray
    position: np.ndarray
    rotation: np.ndarray
    force: np.ndarray


class Arm(Protocol):
    """A robot under Cartesian impedance (``app.robot.franky_arm.FrankyArm`` is one)."""

    def read(self) -> ArmReading: ...

    def command(
        self,
        position: np.ndarray,
        rotation: np.ndarray,
        stiffness: np.ndarray,
        velocity: np.ndarray | None = None,
        acceleration: np.ndarray | None = None,
    ) -> None:
        """Target TCP pose (3,) [m], (3, 3), stiffness (6,) [N/m, N m/rad] and the target's
        linear velocity (3,) [m/s] and acceleration (3,) [m/s^2] (None: at rest)."""
        ...

    def tick(self) -> float | None:
        """Wait for the next cycle (a period of the robot's own clock); the robot's seconds
        since the last, or None: control is lost."""
        ...


@dataclass(frozen=True, kw_only=True)
class LoopStats:
    """How the loop ran: ``rate_hz`` (cycles per second of the robot's clock),
    ``wall_rate_hz`` (per second of the host's clock; below ``rate_hz`` where the robot, a
    simulation, runs slower than real time), ``period_p95_ms`` (robot's clock),
    ``tracking_p95_mm`` (p95 distance of the TCP from the target commanded the cycle
    before, in free space: |F| < 1 N before the part engaged), ``cycles``."""

    rate_hz: float
    wall_rate_hz: float
    period_p95_ms: float
    tracking_p95_mm: float | None
    cycles: int

    def as_dict(self) -> dict[str, float | int | None]:
        return {
            "rate_hz": self.rate_hz,
            "wall_rate_hz": self.wall_rate_hz,
            "period_p95_ms": self.period_p95_ms,
            "tracking_p95_mm": self.tracking_p95_mm,
            "cycles": self.cycles,
        }


class _Lost(Exception):
    pass


def _derivatives(rows: np.ndarray, dt: float) -> tuple[np.ndarray, np.ndarray]:
    """(n, 3) positions [m] at ``dt`` [s] -> their velocity [m/s] and acceleration [m/s^2]
    (central differences): the impedance's feedforward of a moving target."""
    if rows.shape[0] < 3:
        return np.zeros_like(rows), np.zeros_like(rows)
    vel = np.gradient(rows, dt, axis=0)
    return vel, np.gradient(vel, dt, axis=0)


class RobotRun:
    """One execution of a skill (already at the robot's jack pose, :meth:`Skill.moved`)
    on an :class:`Arm`, at ``dt`` [s] per cycle; :meth:`run` returns the result."""

    def __init__(self, skill: Skill, config: ExecutionConfig, dt: float) -> None:
        self.skill, self.cfg, self.dt = skill, config, dt
        ref = skill.reference().resampled(dt)
        n_dwell = round(config.dwell / dt)
        idx = np.minimum(np.round(ref.t * skill.rate).astype(np.int64), skill.t.shape[0] - 1)
        pad = np.concatenate([idx, np.full(n_dwell, idx[-1])])
        self.rows = np.concatenate([ref.position, np.repeat(ref.position[-1:], n_dwell, 0)])
        self.vel, self.acc = _derivatives(self.rows, dt)
        self.fexp = np.concatenate([ref.force, np.repeat(ref.force[-1:], n_dwell, 0)])
        sig = ref.force_sigma
        self.sigma = np.concatenate([sig, np.repeat(sig[-1:], n_dwell, 0)])
        self.rot = skill.rotations()[pad]
        self.k_sched = skill.stiffness[pad]
        self.ref_end = ref.t.shape[0] - 1
        self.adm = Admittance(config.admittance, dt)
        self.jack_r = yaw_matrix(skill.jack_yaw)
        self.evaluator = ForceStateEvaluator(
            config.evaluation.resolved(skill.play), dt, axes=self.jack_r
        )
        self.ticks = max(1, round(config.evaluation.period / dt))
        self.rec = RunRecorder(rate=config.record_rate, dt=dt)
        self.cmd, self.ff = np.zeros(3), np.zeros(3)
        self.times: dict[str, float | None] = {"onset": None, "engaged": None, "stop": None}
        self.stop: StopDecision | None = None
        self.outcome: Outcome = "failed"
        self._peak_engaged = 0.0
        self._periods: list[float] = []
        self._wall: list[float] = []
        self._track: list[float] = []
        self._last_target: np.ndarray | None = None
        self.t = 0.0

    # -- what the pose shows -------------------------------------------------------

    def insertion(self, tip: np.ndarray) -> tuple[float, bool]:
        """(depth along the hole's axis [m], success) of a TCP position (3,) [m]."""
        lx, ly, lz = self.jack_r.T @ (tip - self.skill.jack_origin)
        ok = self.skill.success
        depth = max(0.0, -lz) if abs(lx) < _IN_HOLE and abs(ly) < _IN_HOLE else 0.0
        full = depth >= ok["depth_m"] - ok["depth_tolerance_m"]
        return depth, bool(full and math.hypot(lx, ly) <= ok["lateral_tolerance_m"])

    def _state(self, r: ArmReading, target: np.ndarray) -> CellState:
        depth, success = self.insertion(r.position)
        return CellState(
            time=self.t,
            q=np.asarray(r.q, dtype=np.float64),
            tcp_position=r.position,
            tcp_quat=mat_to_quat(r.rotation),
            tcp_velocity=np.zeros(6),
            target=target,
            force=r.force,
            torque=np.zeros(3),
            fixture_offset=0.0,
            depth=depth,
            latch_angle=0.0,
            latch=success,
            success=success,
        )

    # -- the loop --------------------------------------------------------------------

    def _cycle(self, arm: Arm, i: int, k: np.ndarray) -> ArmReading:
        r = arm.read()
        if self._last_target is not None and self.times["engaged"] is None:
            if float(np.linalg.norm(r.force)) < _FREE:
                self._track.append(float(np.linalg.norm(r.position - self._last_target)))
        self.adm.step(r.force, r.position, self.rows[i], self.fexp[i], self.cmd, self.ff)
        target = self.cmd + self.ff / k[:3]
        arm.command(target, self.rot[i], k, self.vel[i], self.acc[i])
        self._last_target = target
        self.evaluator.step(r.force, r.position, self.rows[i], self.t)
        return r

    def _pace(self, arm: Arm) -> None:
        step = arm.tick()
        if step is None:
            raise _Lost
        self._periods.append(step)
        self._wall.append(time.perf_counter())
        self.t += self.dt

    def run(self, arm: Arm) -> ExecutionResult:
        """Follow the reference and dwell; stop safely when the evaluation says so."""
        n = self.rows.shape[0]
        reason = None
        r = arm.read()
        try:
            for i in range(n):
                r = self._cycle(arm, i, self.k_sched[i])
                self._pace(arm)
                if (i + 1) % self.ticks and i != n - 1:
                    continue
                reason = self._evaluate(r, i)
                if reason is not None or self.outcome == "success":
                    break
            else:
                self.rec.event(self.t, "failed", "the reference ended without full depth")
            if reason is not None:
                self._safe_stop(arm, reason, r)
        except _Lost:
            self.outcome = "stopped"
            self.rec.event(self.t, "lost", "the robot left control (connection or a reflex)")
        return self._result()

    def _evaluate(self, r: ArmReading, i: int) -> str | None:
        cfg, ev = self.cfg, self.evaluator
        deviation = r.position - self.rows[i]
        a: Assessment = ev.assess(self.t, self.fexp[i], self.sigma[i], deviation)
        if cfg.use_admittance and cfg.adapt:
            adm = cfg.admittance
            goal = np.where(
                a.axis_class == 2,
                adm.rc_vibration,
                np.where(a.axis_class == 1, adm.rc_translation, adm.rc),
            )
            self.adm.set_rc_goal(goal)
            self.adm.relax_rc(cfg.evaluation.period)
        s = self._state(r, self.cmd)
        if self.times["engaged"] is None and s.depth >= 0.001:
            self.times["engaged"] = self.t
        self.rec.sample(s, self.rows[i], self.fexp[i], a, self.adm.rc, self.cmd.copy())
        if self.rec.last_class != a.classification:
            self.rec.event(self.t, "classification", a.classification)
            self.rec.last_class = a.classification
        fmag = ev.take_tick_peak()
        if self.times["engaged"] is not None:
            self._peak_engaged = max(self._peak_engaged, fmag)
        decision = stop_decision(ev.config, a, fmag)
        if decision is not None:
            self.stop = decision
            return decision.reason
        if i >= self.ref_end and s.success:
            self.outcome = "success"
            self.rec.event(self.t, "success", "full depth at the jack pose (tip within tolerance)")
        return None

    def _safe_stop(self, arm: Arm, reason: str, r: ArmReading) -> None:
        """Hold where the TCP is while the feedforward fades, then back off along +z."""
        cfg = self.cfg
        self.outcome = "stopped"
        self.times["stop"] = self.t
        self.rec.event(self.t, "stop", reason)
        hold, rot = r.position.copy(), r.rotation.copy()
        k = self.k_sched[min(int(self.t / self.dt), self.k_sched.shape[0] - 1)]
        ff0 = self.ff / k[:3]
        n_hold = max(1, round(cfg.hold_time / self.dt))
        for j in range(n_hold):
            arm.command(hold + ff0 * (1.0 - (j + 1) / n_hold), rot, k)
            self._pace(arm)
        self.rec.event(self.t, "hold", "holding, feedforward released")
        up = self.jack_r[:, 2]
        lift = 0.0
        for _ in range(round(3.0 * cfg.backoff_distance / cfg.backoff_speed / self.dt)):
            r = arm.read()
            if float(np.linalg.norm(r.force)) <= cfg.backoff_force:
                lift = min(cfg.backoff_distance, lift + cfg.backoff_speed * self.dt)
            arm.command(hold + lift * up, rot, k)
            self._pace(arm)
            self.rec.sample_plain(self._state(r, hold), hold, np.zeros(3), self.adm.rc, hold)
            if lift >= cfg.backoff_distance:
                break
        self.rec.event(self.t, "backed_off", f"retreated {lift * 1e3:.1f} mm")

    def abort(self, kind: str, reason: str) -> ExecutionResult:
        """The result of a run that ended outside the loop (Ctrl-C, the connection lost):
        stopped, with the event ``kind`` and its reason."""
        self.outcome = "stopped"
        self.rec.event(self.t, kind, reason)
        return self._result()

    def stats(self) -> LoopStats:
        p = np.asarray(self._periods[1:] or [self.dt])
        w = self._wall
        wall = (len(w) - 1) / (w[-1] - w[0]) if len(w) > 1 and w[-1] > w[0] else 1.0 / self.dt
        return LoopStats(
            rate_hz=float(1.0 / p.mean()),
            wall_rate_hz=float(wall),
            period_p95_ms=float(np.percentile(p, 95) * 1e3),
            tracking_p95_mm=float(np.percentile(self._track, 95) * 1e3) if self._track else None,
            cycles=len(self._periods),
        )

    def _result(self) -> ExecutionResult:
        record = self.rec.finish()
        if record.traces["t"].size == 0:  # lost before the first tick: no summary to make
            return ExecutionResult(
                outcome=self.outcome, record=record, summary={"events": record.events}
            )
        latched = np.flatnonzero(record.latch > 0.5)
        summary = summarize(
            record,
            outcome=self.outcome,
            controller="admittance" if self.cfg.use_admittance else "impedance",
            disturbance=Disturbance(),
            times={**self.times, "latch": float(record.t[latched[0]]) if latched.size else None},
            peak_force=self.evaluator.peak,
            peak_force_insertion=self._peak_engaged,
            stop_decision=self.stop,
        )
        summary["loop"] = self.stats().as_dict()
        return ExecutionResult(outcome=self.outcome, record=record, summary=summary)
