"""Deploy: a skill file executed on a Franka through franky, recorded in the store.

Order, so that nothing moves before everything was checked: read and check the skill
(:func:`app.skill_io.load_skill`), check the jack pose, move the skill to it
(:meth:`Skill.moved`), connect (:func:`app.robot.franky_arm.connect`, a few seconds at
most when no robot answers). Then the approach with franky's own motion (a
``CartesianMotion`` to the reference's first pose, slowed to ``APPROACH_DYNAMICS``);
``dry_run`` ends there. Otherwise franky's ``CartesianImpedanceTracker`` takes control
(holding the first pose for :data:`SETTLE_TIME`), with a force reaction at the skill's
force limit (``|F| > limit``: franky's ``TorqueStopMotion`` in the real-time loop, a
hardware-side second stop), and the
studio's loop (:class:`sim.execution.robot_loop.RobotRun`) runs over it. Ctrl-C or a
lost connection stops the arm (franky's stop) and says so. The run goes into the store
as a run whose ``params.source`` is ``"robot"``.
"""

from __future__ import annotations

import math
import time
from pathlib import Path
from typing import Any

import numpy as np

from app.robot.franky_arm import FrankyArm, RobotUnavailable, connect, damping, pose_matrix
from app.skill_io import load_skill, skill_config
from app.store import Store
from sim.errors import InvalidParameter
from sim.execution.config import ExecutionConfig, ExecutionResult
from sim.execution.robot_loop import RobotRun
from sim.execution.skill import Skill

__all__ = [
    "APPROACH_DYNAMICS",
    "SETTLE_TIME",
    "DeployInterrupted",
    "JackPose",
    "deploy",
    "record_run",
]

#: franky's relative dynamics factor for the approach (a tenth of the arm's limits).
APPROACH_DYNAMICS = 0.1
#: Seconds the tracker holds the first pose before the skill starts (:func:`_settle`).
SETTLE_TIME = 0.5
#: Where a jack may stand in the robot's base frame: |x|, |y| and z [m].
_REACH = 0.9


class DeployInterrupted(RobotUnavailable):
    """Ctrl-C or a lost connection ended the run; the arm was stopped."""


def parse_jack_pose(text: str) -> tuple[np.ndarray, float]:
    """``"X,Y,Z,YAW"`` (mm, deg): the jack's mouth in the robot's base frame -> origin (3,)
    [m] and yaw [rad]."""
    try:
        values = [float(v) for v in text.split(",")]
    except ValueError:
        values = []
    if len(values) != 4 or not all(math.isfinite(v) for v in values):
        raise InvalidParameter(
            f'--jack-pose must be four numbers "X,Y,Z,YAW" (mm, deg), got {text!r}'
        )
    x, y, z, yaw = values
    if max(abs(x), abs(y)) > _REACH * 1e3 or not 0.0 <= z <= _REACH * 1e3 or abs(yaw) > 180:
        raise InvalidParameter(
            f"--jack-pose {text!r} is out of reach: |X|, |Y| <= {_REACH * 1e3:g} mm, "
            f"0 <= Z <= {_REACH * 1e3:g} mm, |YAW| <= 180 deg"
        )
    return np.array([x, y, z]) * 1e-3, math.radians(yaw)


JackPose = tuple[np.ndarray, float]


def _force_reaction(tracker: Any, limit: float, fired: list[float]) -> None:
    import franky

    m = franky.Measure
    norm2 = m.FORCE_X * m.FORCE_X + m.FORCE_Y * m.FORCE_Y + m.FORCE_Z * m.FORCE_Z
    reaction = franky.Reaction(norm2 > limit * limit, franky.TorqueStopMotion())
    reaction.register_callback(lambda *_: fired.append(time.monotonic()))
    tracker.motion.add_reaction(reaction)


def _execute(
    robot: Any, arm: FrankyArm, skill: Skill, period: float
) -> tuple[ExecutionResult, str | None]:
    """The run and, where it was cut short (Ctrl-C, the connection lost), why."""
    import franky

    config = ExecutionConfig(evaluation=skill_config(skill), admittance=skill.admittance)
    k0 = skill.stiffness[0]
    tracker = franky.CartesianImpedanceTracker(
        robot,
        gains=franky.CartesianImpedanceGains.diagonal(k0, damping(k0)),
        period=period,
    )
    fired: list[float] = []
    _force_reaction(tracker, config.evaluation.force_limit, fired)
    arm.tracker = tracker
    arm.period_ms = max(1, round(period * 1e3))
    run = RobotRun(skill, config, period)
    cut: str | None = None
    try:
        _settle(arm, skill, period)
        result = run.run(arm)
    except KeyboardInterrupt:
        _stop(tracker)
        cut = "stopped by Ctrl-C: the arm was stopped"
        return run.abort("interrupted", cut), cut
    except franky.Exception as exc:  # ControlException, NetworkException
        _stop(tracker)
        cut = f"the robot left control ({exc}); the arm was stopped"
        return run.abort("lost", cut), cut
    why = _stop(tracker)
    if fired:
        result.record.events.append(
            {
                "t": round(run.t, 4),
                "kind": "force_reaction",
                "reason": "franky's force reaction"
                f" stopped the arm above {config.evaluation.force_limit:g} N",
            }
        )
        result.summary["stop_kind"] = result.summary.get("stop_kind") or "force_reaction"
    elif any(e["kind"] == "lost" for e in result.record.events):
        cut = (
            f"the connection to the robot was lost mid-run ({why or 'control ended'}); "
            "the arm stops itself when its controller's commands cease"
        )
    return result, cut


def _settle(arm: FrankyArm, skill: Skill, period: float) -> None:
    """Hold the reference's first pose for :data:`SETTLE_TIME` once the tracker has taken
    over from the approach (franky eases its gains in over 0.1 s; the arm dips up to 3 mm
    meanwhile), so that the skill starts from rest on its target."""
    position, rotation, k = skill.position[0], skill.rotations()[0], skill.stiffness[0]
    for _ in range(round(SETTLE_TIME / period)):
        arm.command(position, rotation, k)
        if arm.tick() is None:
            return


def _stop(tracker: Any) -> str | None:
    """franky's stop (a torque ramp to a damping-only hold); what franky raised, if it did
    (the connection already gone)."""
    import franky

    try:
        tracker.stop()
    except franky.Exception as exc:
        return str(exc)
    return None


def record_run(store: Store, session: str, result: ExecutionResult, params: dict[str, Any]) -> int:
    """The robot's run as a stored run (``params.source == "robot"``); returns its id."""
    session_id = store.sessions.ensure(session)
    run_id = store.runs.create(session_id, kind="run", params={**params, "source": "robot"})
    for e in result.record.events:
        extra = {k: v for k, v in e.items() if k not in ("t", "kind", "reason")}
        store.runs.add_event(run_id, float(e["t"]), str(e["kind"]), reason=e["reason"], data=extra)
    status = {"success": "succeeded", "failed": "failed", "stopped": "stopped"}[result.outcome]
    summary = {k: v for k, v in result.summary.items() if k != "events"}
    store.runs.finish(
        run_id,
        status,
        outcome={"outcome": result.outcome, "success": result.outcome == "success", **summary},
        traces=result.record.traces,
    )
    return run_id


def deploy(
    skill_path: str | Path,
    host: str,
    jack_pose: str,
    *,
    dry_run: bool = False,
    period: float = 0.001,
    store: Store | None = None,
    session: str = "robot",
) -> dict[str, Any]:
    """Execute the skill at ``skill_path`` on the robot at ``host`` with the jack at
    ``jack_pose`` ("X,Y,Z,YAW" mm, deg, base frame); see the module. Returns
    ``{"outcome", "summary", "run_id", "jack_pose"}`` (``{"outcome": "dry_run"}`` for a dry run).

    Raises:
        InvalidSkill: a bad skill file (before anything connects or moves).
        InvalidParameter: a bad jack pose or period. RobotUnavailable: no robot answers.
        DeployInterrupted: Ctrl-C or a lost connection (the arm was stopped).
    """
    if not (math.isfinite(period) and 0.0005 <= period <= 0.02):
        raise InvalidParameter(f"the loop period must be within [0.5, 20] ms, got {period * 1e3:g}")
    skill = load_skill(skill_path)
    origin, yaw = parse_jack_pose(jack_pose)
    moved = skill.moved(origin, yaw)
    robot = connect(host)
    arm = FrankyArm(robot, pose_matrix(skill.tool_translation, skill.tool_quat))
    import franky

    start = arm.ee_target(moved.position[0], moved.rotations()[0])
    try:
        robot.move(franky.CartesianMotion(start, relative_dynamics_factor=APPROACH_DYNAMICS))
    except KeyboardInterrupt:
        robot.stop()
        raise DeployInterrupted(
            "stopped by Ctrl-C during the approach: the arm was stopped"
        ) from None
    except (franky.ControlException, RuntimeError) as exc:  # RuntimeError: the planner's
        raise DeployInterrupted(f"the approach failed ({exc}); the arm was stopped") from None
    pose = {
        "x_mm": origin[0] * 1e3,
        "y_mm": origin[1] * 1e3,
        "z_mm": origin[2] * 1e3,
        "yaw_deg": math.degrees(yaw),
    }
    if dry_run:
        reached = arm.read().position
        return {"outcome": "dry_run", "approach_m": reached.tolist(), "jack_pose": pose}
    result, cut = _execute(robot, arm, moved, period)
    run_id = None
    if store is not None:
        params = {
            "host": host,
            "skill": str(skill_path),
            "jack_pose": pose,
            "task": skill.task,
            "period_ms": period * 1e3,
            "provenance": skill.provenance,
        }
        run_id = record_run(store, session, result, params)
    if cut is not None:
        stored = "" if run_id is None else f" (run {run_id} stored as stopped)"
        raise DeployInterrupted(cut + stored)
    return {
        "outcome": result.outcome,
        "summary": result.summary,
        "run_id": run_id,
        "jack_pose": pose,
    }
