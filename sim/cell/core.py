"""The headless assembly cell: reset, step, targets, disturbances, the jack's pose.

The cell holds one task's part and hole (:mod:`sim.cell.task`; RJ45 by default).

One :class:`Cell` owns one ``MjModel``/``MjData`` pair. Nothing else should
call ``mj_step`` on its data. Each physics step (1 ms by default) runs the
Cartesian impedance controller and the fixture's slide actuator first.

The jack's pose (:class:`~sim.cell.fixture.FixturePose`: x, y [m] and yaw [rad]
offsets from the default pose) is part of the cell's state: set it with
:meth:`Cell.set_fixture_pose`; :meth:`Cell.reset` keeps it. The robot's home
pose does not move with the jack. Depth, latch and success are measured in
the jack's frame; the slide (vibration, shift) acts along the jack's own y axis.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import replace

import mujoco
import numpy as np

from sim.cell._sensor_kernel import contact_wrench, contact_wrenches
from sim.cell.disturbance import Disturbance
from sim.cell.fixture import FixturePose, Frame, JackPlacement, aligned_rotation
from sim.cell.impedance import ImpedanceController, ImpedanceGains
from sim.cell.kinematics import R_DOWN, mat_to_quat, solve_ik
from sim.cell.scene import build_model
from sim.cell.state import CellConfig, CellState
from sim.cell.targets import check_orientation, check_vec3
from sim.errors import InvalidParameter

#: IK seed giving an elbow-up posture above the jack.
_Q_SEED = np.array([0.1, 0.1, -0.1, -2.4, 0.0, 0.96, 2.34])
#: Fixture slide servo gains [N/m], [N s/m].
_FIXTURE_KP, _FIXTURE_KV = 2.0e5, 1.5e3
#: How far in XY the tip may be from the jack's axis and still count as "in" [m].
_IN_JACK_XY = 0.002
#: The latch counts as engaged once the tab has returned past this fraction of its rest angle.
_LATCH_RETURN = 0.6


def _has_body(m: mujoco.MjModel, name: str) -> bool:
    return mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_BODY, name) >= 0


class Cell:
    """The simulated cell with its impedance-controlled arm.

    Example:
        >>> cell = Cell()
        >>> s = cell.reset()
        >>> cell.set_target(s.tcp_position + [0, 0, -0.01])
        >>> s = cell.step(500)
    """

    #: Workspace box for TCP targets [m]; targets outside are refused.
    WORKSPACE = (np.array([0.2, -0.4, 0.0]), np.array([0.8, 0.4, 0.6]))

    def __init__(self, config: CellConfig | None = None) -> None:
        self.config = config or CellConfig()
        g = self.config.geometry
        assert g is not None  # CellConfig fills it in from the task
        self.geometry = g
        #: the assembly task (dimensions, success, the demonstrator's plan)
        self.task = self.config.task
        self.model = build_model(g, self.config.timestep)
        self.data = mujoco.MjData(self.model)
        m = self.model
        self._tcp = m.site("tcp").id
        self._ftsite = m.site("ft_site").id
        self._plug = m.body("plug").id
        #: the latch's qpos address, or None for a task without one
        self._latch_q = m.jnt_qposadr[m.joint("latch").id] if g.latch else None
        #: the geoms that push the part at no fixed gap: a detent's ridges, a latch's tab
        springs = ("detent_y+1", "detent_y-1", "latch_tab")
        bodies = {m.body(b).id for b in springs if _has_body(m, b)}
        self._springs = np.array([i for i in range(m.ngeom) if m.geom_bodyid[i] in bodies])
        self._fix_q = m.jnt_qposadr[m.joint("fixture_slide").id]
        self._fix_v = m.jnt_dofadr[m.joint("fixture_slide").id]
        self._fix_u = m.actuator("fixture_slide").id
        self._fs_adr = m.sensor_adr[m.sensor("ft_force").id]
        self._ts_adr = m.sensor_adr[m.sensor("ft_torque").id]
        self._plug_weight = m.body_subtreemass[self._plug] * m.opt.gravity  # (3,) [N]
        self._fix_mass = float(m.body_subtreemass[m.body("fixture").id])
        self._jack = JackPlacement(m, g)
        #: The mouth's centre at the jack's pose, slide at 0 [m] (follows set_fixture_pose).
        self.mouth_home = self._jack.frame.origin.copy()
        #: The TCP's home position [m]: above the default pose's mouth (never moves).
        self.home_position = self.mouth_home + np.array([0.0, 0.0, self.config.home_height])
        seed = _Q_SEED.copy()
        seed[6] -= g.plug_mount_yaw  # joint 7 turns back what the plug's mount turns
        self.q_home = solve_ik(m, "tcp", self.home_position, R_DOWN, seed)
        self.controller = ImpedanceController(m, "tcp", self.q_home, self.config.gains)
        self._vtcp = np.zeros(6)
        fc = self.config.ft_cutoff_hz
        dt = self.config.timestep
        self._ft_alpha = 1.0 if fc is None else 1.0 - float(np.exp(-2.0 * np.pi * fc * dt))
        self._ft_raw = m.sensor_adr[m.sensor("ft_force").id]
        assert self._ts_adr == self._ft_raw + 3, "force and torque sensors must be adjacent"
        self._ft = np.zeros(6)  # filtered sensor reading, site frame
        self._r_target = R_DOWN.copy()
        self.set_fixture_pose(self.config.fixture_pose)

    # -- commands -----------------------------------------------------------

    def reset(self, seed: int | None = None) -> CellState:
        """Back to the home pose, orientation R_DOWN, disturbance off, gains from the config.

        The jack's pose stays as it is (:meth:`set_fixture_pose`). ``seed`` perturbs
        nothing in the physics (the cell is deterministic); it is accepted so that
        callers can seed their own randomness uniformly.
        """
        del seed
        mujoco.mj_resetData(self.model, self.data)
        self.data.qpos[:] = self.q_home
        if self._latch_q is not None:
            self.data.qpos[self._latch_q] = self.model.qpos_spring[self._latch_q]
        self.data.qpos[self._fix_q] = 0.0
        self._target = self.home_position.copy()
        self._r_target[:] = R_DOWN
        self._f_ff: np.ndarray | None = None
        self.controller.set_gains(self.config.gains)
        self._disturbance = Disturbance()
        mujoco.mj_forward(self.model, self.data)
        # Hold the pose from the first instant: torques for the home target,
        # then recompute so that sensors see the arm held, not falling.
        self.data.ctrl[:7] = self.controller.compute(self.data, self._target, self._r_target)
        mujoco.mj_forward(self.model, self.data)
        self._ft[:] = self.data.sensordata[self._ft_raw : self._ft_raw + 6]
        return self.state()

    def set_fixture_pose(self, pose: FixturePose) -> CellState:
        """Place the jack at ``pose`` (offsets from the default pose [m, m, rad], within
        +-60 mm and +-30 deg: :class:`~sim.cell.fixture.FixturePose` refuses others) and reset
        the cell (the plug may have been in the old jack). Returns the state after reset."""
        self._jack.place(pose)
        self.mouth_home = self._jack.frame.origin.copy()
        return self.reset()

    @property
    def fixture_pose(self) -> FixturePose:
        """The jack's current pose (offsets from the default pose [m, m, rad])."""
        return self._jack.pose

    def jack_frame(self) -> Frame:
        """The jack frame at its pose (slide at 0): rotation (3, 3) ``R_base_jack`` and
        origin (3,) the mouth's centre [m], base frame."""
        f = self._jack.frame
        return Frame(rotation=f.rotation.copy(), origin=f.origin.copy())

    @property
    def jack_axis(self) -> np.ndarray:
        """(3,) unit direction of the fixture's slide (the jack's y axis), base frame."""
        return self._jack.axis.copy()

    def aligned_orientation(self) -> np.ndarray:
        """(4,) wxyz TCP orientation that enters the jack at its pose (plug down, latch
        side towards the jack's +y); pass it to :meth:`set_target`."""
        return mat_to_quat(aligned_rotation(self._jack.pose))

    def set_target(self, position: object, orientation: object | None = None) -> None:
        """TCP target position (3,) [m], within :attr:`WORKSPACE`, and optionally its
        orientation: a unit quaternion (4,) wxyz or a rotation (3, 3), base frame, with
        the plug axis within 60 deg of pointing down. Without one the orientation target
        stays as it is (``R_DOWN`` after :meth:`reset`). Bad input changes nothing."""
        p = check_vec3("target", position)
        lo, hi = self.WORKSPACE
        if np.any(p < lo) or np.any(p > hi):
            raise InvalidParameter(
                f"target {p.round(4).tolist()} is outside the workspace "
                f"{lo.tolist()}..{hi.tolist()} m"
            )
        if orientation is not None:
            self._r_target[:] = check_orientation(orientation)
        self._target[:] = p

    @property
    def target_orientation(self) -> np.ndarray:
        """(4,) wxyz of the current orientation target."""
        return mat_to_quat(self._r_target)

    @property
    def target_rotation(self) -> np.ndarray:
        """(3, 3) copy of the current orientation target ``R_base_tcp``."""
        return self._r_target.copy()

    def target_buffer(self) -> np.ndarray:
        """The live (3,) target array, for outer loops that write it in place each
        step (validated by their own limits); prefer :meth:`set_target` elsewhere."""
        return self._target

    def feedforward_buffer(self) -> np.ndarray:
        """The live (3,) feedforward force array [N] (created on first use), written
        in place by outer loops; :meth:`set_force_feedforward` (None) removes it."""
        if self._f_ff is None:
            self._f_ff = np.zeros(3)
        return self._f_ff

    def set_force_feedforward(self, force: object | None) -> None:
        """Extra force (3,) [N] the TCP applies, or None (used by admittance execution)."""
        self._f_ff = None if force is None else check_vec3("force feedforward", force)

    def set_gains(self, gains: ImpedanceGains) -> None:
        """New impedance gains; invalid gains raise and leave the old ones in force."""
        self.controller.set_gains(gains)

    def compliant_gains(self) -> ImpedanceGains:
        """The configured gains with the task's lateral damping ratio
        (:class:`~sim.cell.task.ComplianceSpec`) where they set no damping: what an
        execution holds the part with once it is in the hole."""
        g = self.config.gains
        if g.damping is not None or g.damping_ratio is not None:
            return g
        r = self.task.compliance.damping_ratio
        return replace(g, damping_ratio=(r, r, 1.0))

    def set_disturbance(self, disturbance: Disturbance) -> None:
        """Start a fixture disturbance; its ``onset`` is relative to now."""
        if not isinstance(disturbance, Disturbance):
            raise InvalidParameter("set_disturbance takes a sim.Disturbance")
        self._disturbance = Disturbance(
            kind=disturbance.kind,
            amplitude=disturbance.amplitude,
            frequency=disturbance.frequency,
            shift=disturbance.shift,
            shift_time=disturbance.shift_time,
            onset=self.data.time + disturbance.onset,
        )

    def touches_spring(self) -> bool:
        """Whether a spring in the hole (a detent's ridge, a latch's tab) is in contact
        now: it pushes the part at no fixed gap (the evaluation's walls,
        :mod:`sim.evaluation.drag`)."""
        if self._springs.size == 0:
            return False
        con = self.data.contact[: self.data.ncon]
        return bool(
            np.isin(con.geom1, self._springs).any() or np.isin(con.geom2, self._springs).any()
        )

    @property
    def tcp_site(self) -> int:
        """Index of the TCP site (the plug's tip) in the model."""
        return int(self._tcp)

    @property
    def target(self) -> np.ndarray:
        return self._target.copy()

    @property
    def disturbance(self) -> Disturbance:
        return self._disturbance

    # -- stepping -----------------------------------------------------------

    def step(self, n: int = 1) -> CellState:
        """Advance ``n`` physics steps (control at every step); returns the new state."""
        if n < 0:
            raise InvalidParameter(f"n must be >= 0, got {n}")
        self.advance(n)
        return self.state()

    def advance(self, n: int = 1, before_step: Callable[[], None] | None = None) -> None:
        """Like :meth:`step` without building a snapshot (for hot loops).

        ``before_step`` is called before each physics step, after the previous
        step's sensors are current: an outer loop (admittance) can update the
        target in place (:meth:`target_buffer`) at the full rate.
        """
        m, d = self.model, self.data
        ctrl = d.ctrl
        ctrl_fn = self.controller.compute
        dist = self._disturbance
        fq, fv, fu = self._fix_q, self._fix_v, self._fix_u
        ft, sd, adr, alpha = self._ft, d.sensordata, self._ft_raw, self._ft_alpha
        for _ in range(n):
            if before_step is not None:
                before_step()
            ctrl[:7] = ctrl_fn(d, self._target, self._r_target, self._f_ff)
            if dist.kind != "none" or d.qpos[fq] != 0.0 or d.qvel[fv] != 0.0:
                y, v, a = dist.offset(d.time)
                ctrl[fu] = (
                    _FIXTURE_KP * (y - d.qpos[fq])
                    + _FIXTURE_KV * (v - d.qvel[fv])
                    + self._fix_mass * a
                )
            else:
                ctrl[fu] = 0.0
            mujoco.mj_step(m, d)
            ft += alpha * (sd[adr : adr + 6] - ft)

    def idle(self, n: int = 1) -> None:
        """Advance the clock ``n`` steps without stepping the physics.

        Only for a caller that knows the cell is at rest (every joint still, no
        disturbance, a fixed target): there a step changes the state by less than the
        solver's noise. The live loop sleeps this way (:mod:`app.live.sleep`).
        """
        if n < 0:
            raise InvalidParameter(f"n must be >= 0, got {n}")
        self.data.time += n * self.model.opt.timestep

    # -- reading ------------------------------------------------------------

    def wrench(self) -> tuple[np.ndarray, np.ndarray]:
        """Force (3,) [N] and torque (3,) [N m] the environment exerts on the plug, base frame.

        MuJoCo's force/torque sensors give what the flange exerts on the plug
        subtree, in the site frame (low-pass filtered, see ``ft_cutoff_hz``);
        rotating to the base frame, negating and removing the subtree's weight
        (and its moment) leaves the contact wrench.
        """
        d = self.data
        force, torque = np.empty(3), np.empty(3)
        lever = d.subtree_com[self._plug] - d.site_xpos[self._ftsite]
        contact_wrench(self._ft, d.site_xmat[self._ftsite], self._plug_weight, lever, force, torque)
        return force, torque

    def wrench_of(
        self, r_site: np.ndarray, f_site: np.ndarray, t_site: np.ndarray, lever: np.ndarray
    ) -> tuple[np.ndarray, np.ndarray]:
        """The contact wrench of :meth:`wrench` from raw readings, row by row through the
        same kernel: site rotations (..., 3, 3), sensor force and torque in the site
        frame (..., 3) [N, N m] and the lever from the site to the plug's centre of mass
        (..., 3) [m]. The recorder converts whole chunks with it."""
        shape = np.shape(f_site)
        ft = np.concatenate([np.reshape(f_site, (-1, 3)), np.reshape(t_site, (-1, 3))], axis=1)
        xmat = np.ascontiguousarray(np.reshape(r_site, (-1, 9)), dtype=np.float64)
        arm = np.ascontiguousarray(np.reshape(lever, (-1, 3)), dtype=np.float64)
        force, torque = np.empty((len(ft), 3)), np.empty((len(ft), 3))
        contact_wrenches(ft.astype(np.float64), xmat, self._plug_weight, arm, force, torque)
        return force.reshape(shape), torque.reshape(shape)

    def force_sources(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Live views for compiled outer loops: the filtered site-frame sensor
        reading (6,), the site rotation (9,) and the plug's weight (3,), as used by
        :func:`sim.cell._sensor_kernel.contact_force`."""
        return self._ft, self.data.site_xmat[self._ftsite], self._plug_weight

    def mouth_position(self) -> np.ndarray:
        """Current position of the jack's mouth centre (moves with the pose and the slide) [m]."""
        return self._jack.mouth(float(self.data.qpos[self._fix_q]))

    def insertion(self) -> tuple[float, float, bool, bool]:
        """(depth [m], latch angle [rad], latch engaged, success)."""
        d = self.data
        angle = 0.0 if self._latch_q is None else float(d.qpos[self._latch_q])
        depth, latch, success = self.insertion_of(
            d.site_xpos[self._tcp], float(d.qpos[self._fix_q]), angle
        )
        return float(depth), angle, bool(latch), bool(success)

    def insertion_of(
        self, tip: np.ndarray, fixture: np.ndarray | float, angle: np.ndarray | float
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Depth [m], latch engaged and success for tip positions (..., 3) [m], fixture
        slide offsets (...) [m] and latch angles (...) [rad], measured in the jack's
        frame at its current pose; vectorised (the recorder converts whole chunks).

        A task without a latch is "latched" (seated) at full depth, within the task's
        depth tolerance; success needs the seat and the tip within the task's lateral
        tolerance of the hole's axis."""
        g, ok = self.geometry, self.task.success
        lx, ly, lz = self._jack.local(tip, fixture)
        in_xy = (np.abs(lx) < _IN_JACK_XY) & (np.abs(ly) < _IN_JACK_XY)
        depth = np.where(in_xy, np.maximum(0.0, -lz), 0.0)
        full = depth >= g.depth - ok.depth_tolerance
        if self._latch_q is None:
            latch = full
        else:
            rest = float(self.model.qpos_spring[self._latch_q])
            latch = (depth >= g.latch_depth) & (np.asarray(angle) >= _LATCH_RETURN * rest)
        lateral = np.hypot(lx, ly) <= ok.lateral_tolerance
        success = latch & full & lateral
        return depth, latch, success

    def state(self) -> CellState:
        """An immutable snapshot of the current state."""
        d = self.data
        mujoco.mj_objectVelocity(self.model, d, mujoco.mjtObj.mjOBJ_SITE, self._tcp, self._vtcp, 0)
        force, torque = self.wrench()
        depth, angle, latch, success = self.insertion()
        return CellState(
            time=float(d.time),
            q=d.qpos[:7].copy(),
            tcp_position=d.site_xpos[self._tcp].copy(),
            tcp_quat=mat_to_quat(d.site_xmat[self._tcp].reshape(3, 3)),
            tcp_velocity=np.concatenate([self._vtcp[3:], self._vtcp[:3]]),
            target=self._target.copy(),
            force=force,
            torque=torque,
            fixture_offset=float(d.qpos[self._fix_q]),
            depth=depth,
            latch_angle=angle,
            latch=latch,
            success=success,
        )
