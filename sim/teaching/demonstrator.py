"""A scripted, human-like demonstrator that drives the haptic input (never the target).

Like a person at the gizmo it grabs the handle, moves the plug from the home
pose down towards the jack along a curved path with an overshoot and a
correction, may clutch (release, bring the hand back, switch from a coarse to
a fine scale, grab again), aligns above the mouth by eye, may pause, and
pushes the plug in at a steady pace, slowing where contact comes (the mouth's
chamfer, the floor), holds, and lets go. If the plug is not latched after the
hold it lifts, re-aligns and pushes again (at most ``retries`` times).

Everything random comes from ``numpy.random.default_rng(seed)``: the tempo of
the whole demonstration and each phase's speed, the approach path, the aim
error, the overshoot, whether it clutches or pauses, the hand's tremor (8 to
12 Hz, 0.2 to 0.4 mm amplitude at the TCP target with the coarse scale, less
after a clutch to the fine scale; the compliant controller passes about a
tenth of it to the TCP itself, ~0.02 mm rms) and a slow drift. Tremor and
drift live in the hand: the mapping scales them like any other motion.
The ranges and the drawing live in :mod:`sim.teaching.demonstrator_plan`.

The path is defined relative to the jack (:meth:`Cell.jack_frame`): the aim
error, the detour and the alignment residual are lateral vectors in the
jack's frame, the plug descends along the jack's axis, and during the
approach the hand turns the handle so that the plug's yaw arrives aligned
with the jack. Demonstrations at different jack poses are the same skill
seen in different frames. Positions are (3,) base frame [m].
"""

from __future__ import annotations

from collections.abc import Iterator, Sequence
from dataclasses import replace

import numpy as np

from sim.cell.core import Cell
from sim.cell.fixture import FixturePose, yaw_matrix
from sim.cell.kinematics import R_DOWN
from sim.errors import InvalidParameter
from sim.teaching.demonstration import Demonstration
from sim.teaching.demonstrator_plan import (
    DemonstrationPlan,
    DemonstratorConfig,
    Range,
    config_for_task,
    draw_plan,
    hand_noise,
)
from sim.teaching.haptic import HapticConfig, HapticMapping
from sim.teaching.recorder import ChunkCallback, Recorder, RecorderConfig

__all__ = [
    "DemonstrationPlan",
    "DemonstratorConfig",
    "Range",
    "ScriptedDemonstrator",
    "draw_plan",
    "hand_noise",
    "synthesize",
    "synthesize_many",
]


def _minjerk(n: int) -> np.ndarray:
    """(n,) minimum-jerk progress from 0 (exclusive) to 1 (inclusive)."""
    tau = np.arange(1, n + 1) / n
    return tau**3 * (10.0 - 15.0 * tau + 6.0 * tau**2)


class ScriptedDemonstrator:
    """Drives ``haptic`` through one demonstration; iterate :meth:`updates` to run it.

    Example:
        >>> demo = ScriptedDemonstrator(haptic, seed=3)
        >>> for n in demo.updates():  # the handle was just moved
        ...     recorder.advance(n)   # or cell.advance(n): n physics steps
    """

    def __init__(
        self, haptic: HapticMapping, *, seed: int, config: DemonstratorConfig | None = None
    ) -> None:
        self.haptic = haptic
        self.cell: Cell = haptic.cell
        self.config = config or config_for_task(self.cell.task)
        self.seed = int(seed)
        self.retries_used = 0  #: re-attempts the last run needed
        self._k, self._handle = 0, self.cell.target  # hand: update index, handle position [m]
        self._yaw = 0.0  # the handle's yaw about base z [rad]
        self._rot = np.eye(3)  # the jack frame's rotation R_base_jack
        rng = np.random.default_rng(self.seed)
        self.plan: DemonstrationPlan = draw_plan(rng, self.config)
        dt_u = self.config.update_period
        self._steps = max(1, round(dt_u / self.cell.config.timestep))
        self._dt_u = self._steps * self.cell.config.timestep
        self._noise = hand_noise(rng, self.plan, self.config, self._dt_u)

    # -- the script ---------------------------------------------------------

    def updates(self) -> Iterator[int]:
        """Apply one handle update, then yield how many physics steps to advance."""
        p, cell, haptic = self.plan, self.cell, self.haptic
        self._k, self._handle, self._yaw = 0, cell.target, 0.0  # the gizmo starts at the TCP
        self._rot = cell.jack_frame().rotation
        self.retries_used = 0
        haptic.set_scale(p.coarse_scale)
        yield from self._wait(p.reaction)
        haptic.grab(self._handle, yaw_matrix(self._yaw))
        goal = cell.mouth_position() + self._rot @ [*p.aim_error, p.approach_height]
        path, yaws = self._approach_path(goal)
        yield from self._move(path, yaws)
        yield from self._move(self._line(goal, p.correction_time))
        if p.clutch:
            travel = self._handle - haptic.anchor[1]  # type: ignore[index]
            haptic.release()
            yield from self._wait(p.clutch_time)
            self._handle = self._handle - p.clutch_back * travel  # the hand went back, unseen
            haptic.set_scale(p.fine_scale)
            haptic.grab(self._handle, yaw_matrix(self._yaw))
        for attempt in range(self.config.retries + 1):
            yield from self._align()
            if p.pause > 0.0 and attempt == 0:
                yield from self._move(self._line(cell.target, p.pause))
            yield from self._move(self._insert_path())
            yield from self._move(self._line(cell.target, p.hold_end))
            if cell.insertion()[3]:
                break
            self.retries_used = attempt + 1  # not latched: lift and try again
            lift = cell.target
            lift[2] = cell.mouth_position()[2] + p.align_height
            yield from self._move(self._line(lift, 1.0))
        haptic.release()
        yield from self._wait(p.after_release)

    # -- phases (target-space paths, (n, 3) [m] at the update rate) --------------

    def _approach_path(self, goal: np.ndarray) -> tuple[np.ndarray, np.ndarray | None]:
        """The approach (n, 3) [m] with its detour (in the jack's frame), and the handle's
        yaw (n,) [rad] turning the plug to the jack's yaw on the way (None: no turn)."""
        p = self.plan
        start = self.cell.target
        delta = goal - start
        past = goal + p.overshoot * delta / np.linalg.norm(delta)
        length = float(np.linalg.norm(past - start)) + 0.5 * float(np.linalg.norm(p.detour))
        n = max(2, round(length / p.approach_speed / self._dt_u))
        s = _minjerk(n)[:, None]
        bulge = (self._rot @ [*p.detour, 0.0]) * np.sin(np.pi * s)
        path = start + s * (past - start) + bulge
        # The target's yaw now (relative to R_DOWN) and the turn that aligns it with the jack.
        r_yaw = self.cell.target_rotation @ R_DOWN.T
        turn = self.cell.fixture_pose.yaw - float(np.arctan2(r_yaw[1, 0], r_yaw[0, 0]))
        yaws = None if turn == 0.0 else self._yaw + s[:, 0] * turn
        return path, yaws

    def _line(self, goal: np.ndarray, duration: float) -> np.ndarray:
        start = self.cell.target
        n = max(1, round(duration / self._dt_u))
        return start + _minjerk(n)[:, None] * (np.asarray(goal) - start)

    def _align(self) -> Iterator[int]:
        """Look at the plug and the mouth, correct laterally (with an overshoot), then finely."""
        p, cell = self.plan, self.cell
        for overshoot in (p.align_overshoot, 0.0):
            goal_tcp = cell.mouth_position() + self._rot @ [*p.align_residual, p.align_height]
            err = goal_tcp - cell.state().tcp_position
            err[:2] *= 1.0 + overshoot
            duration = max(0.3, float(np.linalg.norm(err)) / p.align_speed)
            yield from self._move(self._line(cell.target + err, duration))

    def _insert_path(self) -> np.ndarray:
        """Straight down the jack's axis (base -z) from the current target to ``press`` below
        the floor, slower where contact comes: constant-speed legs, the speed smoothed
        over ``0.15`` s."""
        p, g, cell = self.plan, self.cell.geometry, self.cell
        start = cell.target
        z_mouth = cell.mouth_position()[2]
        legs = [  # (z at the end of the leg, speed [m/s])
            (z_mouth + 0.001, p.descend_speed),
            (z_mouth - 0.002, p.entry_speed),
            (z_mouth - g.depth + 0.003, p.body_speed),
            (z_mouth - g.depth - p.press, p.seat_speed),
        ]
        z0, v = start[2], []
        for z1, speed in legs:
            if z1 < z0:
                v.append(np.full(max(1, round((z0 - z1) / speed / self._dt_u)), speed))
                z0 = z1
        vel = np.concatenate(v)
        box = max(1, round(0.15 / self._dt_u))
        vel = np.convolve(np.pad(vel, box, mode="constant"), np.ones(box) / box, mode="same")
        vel = vel[vel > 1e-6 * vel.max()]
        z = start[2] - np.cumsum(vel) * (start[2] - z0) / vel.sum()
        path = np.repeat(start[None], z.shape[0], axis=0)
        path[:, 2] = z
        return path

    # -- the hand -----------------------------------------------------------

    def _wait(self, duration: float) -> Iterator[int]:
        """Hand off the handle (or idle): the robot holds its target."""
        for _ in range(max(1, round(duration / self._dt_u))):
            self._k += 1
            yield self._steps

    def _move(self, path: np.ndarray, yaws: np.ndarray | None = None) -> Iterator[int]:
        """Move the hand so that the target follows ``path`` (plus the hand's tremor and drift),
        turning the handle through ``yaws`` (n,) [rad] if given."""
        noise, last = self._noise, self._noise.shape[0] - 1
        # Handle positions: the path mapped back through the scale, plus the noise since now.
        handles = (
            self._handle - noise[min(self._k, last)] + (path - self.cell.target) / self.haptic.scale
        )
        move, steps = self.haptic.move, self._steps
        for i in range(path.shape[0]):
            self._k += 1
            self._handle = handles[i] + noise[min(self._k, last)]
            if yaws is None:
                move(self._handle)
            else:
                self._yaw = float(yaws[i])
                move(self._handle, yaw_matrix(self._yaw))
            yield steps


def synthesize(
    cell: Cell,
    seed: int,
    rate: float = 100.0,
    *,
    config: DemonstratorConfig | None = None,
    on_chunk: ChunkCallback | None = None,
    fixture_pose: FixturePose | None = None,
) -> Demonstration:
    """Reset ``cell`` and record one scripted demonstration at ``rate`` Hz, with the jack
    at ``fixture_pose`` (None: where it stands). The demonstration carries the pose."""
    rec_config = RecorderConfig(rate=rate)  # validates the rate before anything moves
    if fixture_pose is not None:
        cell.set_fixture_pose(FixturePose.coerce(fixture_pose))
    cell.reset()
    haptic = HapticMapping(cell, HapticConfig())
    demonstrator = ScriptedDemonstrator(haptic, seed=seed, config=config)
    recorder = Recorder(cell, rec_config, on_chunk=on_chunk, haptic=haptic)
    recorder.start(source="scripted", seed=int(seed), meta={"plan": demonstrator.plan.summary()})
    for n in demonstrator.updates():
        recorder.advance(n)
    demo = recorder.stop()
    return replace(demo, meta={**demo.meta, "retries": demonstrator.retries_used})


def synthesize_many(
    count: int,
    seed: int = 0,
    rate: float = 100.0,
    *,
    config: DemonstratorConfig | None = None,
    cell: Cell | None = None,
    fixture_poses: Sequence[FixturePose] | None = None,
) -> list[Demonstration]:
    """``count`` demonstrations with seeds ``seed, seed + 1, ...`` in one cell, the jack at
    ``fixture_poses`` cycled over the demonstrations (None: where it stands)."""
    if not 1 <= int(count) <= 100:
        raise InvalidParameter(f"count must be within [1, 100], got {count}")
    poses = None if fixture_poses is None else [FixturePose.coerce(f) for f in fixture_poses]
    if poses is not None and not poses:
        raise InvalidParameter("fixture_poses must hold at least one pose, or be None")
    cell = cell or Cell()
    return [
        synthesize(
            cell,
            seed + i,
            rate,
            config=config,
            fixture_pose=None if poses is None else poses[i % len(poses)],
        )
        for i in range(int(count))
    ]
