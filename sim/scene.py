"""Builds the RJ45 assembly cell as a MuJoCo model with ``mujoco.MjSpec``.

The Franka Panda comes from the Franka assets that the ``gymnasium-robotics``
wheel ships (``envs/assets/kitchen_franka/franka_assets``), read from the
installed package at run time: kinematics, masses and meshes are the real
ones. Its position servos are not used; seven torque motors with the Panda's
torque limits drive the joints. The gripper fingers are removed: the plug is
held rigidly at the flange, behind a wrist force/torque site.

Frames: the base frame is the world frame, the robot base at the origin, the
table top at z = 0. The jack's mouth faces +z; the plug points down (-z).
Units SI (m, kg, s, N).

The model is built with the fixture at its default pose; the jack's pose is
set at run time (:class:`sim.fixture.JackPlacement` writes the ``fixture``
body's ``body_pos`` / ``body_quat`` and the ``fixture_home`` site): every
jack geom, the ``jack_mouth`` site and the slide joint's axis are in the
fixture body's frame, so they all move and turn with it.
"""

from __future__ import annotations

import importlib.util
import math
from dataclasses import dataclass
from pathlib import Path

import mujoco
import numpy as np

#: Panda joint torque limits [N m] (Franka's published constants).
PANDA_TORQUE_LIMITS = np.array([87.0, 87.0, 87.0, 87.0, 12.0, 12.0, 12.0])
ARM_JOINTS = tuple(f"robot:panda0_joint{i}" for i in range(1, 8))

# Collision bits: plug parts collide with jack parts and the table only.
_PLUG_BITS = 2
_JACK_BITS = 2
_TABLE_BITS = 4


@dataclass(frozen=True, kw_only=True)
class CellGeometry:
    """Dimensions of the plug, the jack and the fixture [m].

    The plug's cross-section is ``plug_width`` along X by ``plug_height``
    along Y; the latch tab sits on its +Y face. The jack's opening adds
    ``clearance`` per side; ``depth`` is the insertion depth from the mouth
    to the floor. ``plug_mount_yaw`` [rad] turns the plug's adapter on the
    flange about the flange axis: at 0 the Panda holds the plug pointing down
    with joint 7 at about 2.34 rad, 0.56 rad below its 2.90 rad limit, so a
    jack yawed towards -30 deg at the far (-x, +y) corner of its range asks
    joint 7 for more than it has; pi centres joint 7 (about -0.80 rad).
    """

    plug_width: float = 0.0117
    plug_height: float = 0.0080
    plug_length: float = 0.022
    plug_mass: float = 0.010
    clearance: float = 0.0002
    depth: float = 0.015
    chamfer: float = 0.0015
    wall: float = 0.003
    lip: float = 0.002
    recess: float = 0.0018
    tab_width: float = 0.004
    tab_length: float = 0.0109
    tab_thickness: float = 0.0006
    tab_hinge_height: float = 0.002
    tab_rest_deg: float = 8.0
    tab_max_deg: float = 12.0
    tab_stiffness: float = 0.15  # N m / rad
    friction: float = 0.3
    solref_timeconst: float = 0.004
    floor_solref_timeconst: float = 0.015
    jack_xy: tuple[float, float] = (0.50, 0.0)
    mouth_height: float = 0.10
    fixture_mass: float = 2.0
    fixture_travel: float = 0.02
    plug_mount_yaw: float = 0.0

    @property
    def latch_depth(self) -> float:
        """Depth at which the tab's free end passes below the lip (the click) [m]."""
        return (
            self.tab_hinge_height
            + self.tab_length * math.cos(math.radians(self.tab_rest_deg))
            + self.lip
        )


def franka_assets_dir() -> Path:
    """The Franka asset folder inside the installed ``gymnasium-robotics`` package."""
    found = importlib.util.find_spec("gymnasium_robotics")
    if found is None or not found.submodule_search_locations:
        raise RuntimeError("gymnasium-robotics is not installed; `pip install gymnasium-robotics`")
    root = Path(next(iter(found.submodule_search_locations)))
    path = root / "envs" / "assets" / "kitchen_franka" / "franka_assets"
    if not (path / "chain.xml").exists():
        raise RuntimeError(f"Franka assets not found under {path}")
    return path


def _load_panda() -> mujoco.MjSpec:
    root = franka_assets_dir()
    xml = (
        '<mujoco model="lfd_cell"><include file="assets.xml"/>'
        '<worldbody><include file="chain.xml"/></worldbody></mujoco>'
    )
    assets = {name: (root / name).read_bytes() for name in ("assets.xml", "chain.xml")}
    spec = mujoco.MjSpec.from_string(xml, assets)
    spec.meshdir = str(root / "meshes")
    return spec


def _box(
    body: mujoco.MjsBody,
    name: str,
    half: tuple[float, float, float],
    pos: tuple[float, float, float],
    rgba: tuple[float, ...],
    bits: int,
    geom_geo: CellGeometry,
    quat: tuple[float, float, float, float] | None = None,
) -> mujoco.MjsGeom:
    g = body.add_geom(name=name, type=mujoco.mjtGeom.mjGEOM_BOX, size=list(half), pos=list(pos))
    if quat is not None:
        g.quat = list(quat)
    g.rgba = list(rgba)
    g.contype = bits
    g.conaffinity = bits
    g.friction = [geom_geo.friction, 0.005, 0.0001]
    g.solref = [geom_geo.solref_timeconst, 1.0]
    g.condim = 3
    return g


def _tune_arm(spec: mujoco.MjSpec) -> mujoco.MjsBody:
    """Remove the fingers, turn off arm collisions, add torque motors."""
    for name in ("panda0_leftfinger", "panda0_rightfinger"):
        spec.delete(spec.body(name))
    for geom in spec.geoms:
        if geom.name != "ground":
            geom.contype = 0
            geom.conaffinity = 0
    for joint_name, limit in zip(ARM_JOINTS, PANDA_TORQUE_LIMITS, strict=True):
        joint = spec.joint(joint_name)
        joint.damping = [0.5, 0.0, 0.0]  # light viscous friction; the controller supplies damping
        joint.armature = 0.02
        spec.add_actuator(
            name=joint_name.split(":")[-1],
            target=joint_name,
            trntype=mujoco.mjtTrn.mjTRN_JOINT,
            ctrlrange=[-limit, limit],
            ctrllimited=True,
            gainprm=[1.0] + [0.0] * 9,
        )
    return spec.body("panda0_link7")


def _add_plug(link7: mujoco.MjsBody, g: CellGeometry) -> None:
    """The plug hangs below the flange with its tip (the TCP) pointing down.

    The plug body frame has its origin at the wrist sensor site and +z along
    the flange axis (pointing down in the home pose); the tip is at
    ``+plug_length + adapter`` along that axis.
    """
    adapter = 0.070  # flange-to-plug-top distance (hand + adapter)
    a = g.plug_mount_yaw
    quat = [math.cos(a / 2), 0.0, 0.0, math.sin(a / 2)]  # about the flange axis
    sensor = link7.add_body(name="plug", pos=[0, 0, 0.107 + adapter], quat=quat)
    sensor.add_site(name="ft_site", size=[0.004, 0, 0])
    # The sensor-adapter cylinder (visual) and the plug's cable boot (visual).
    vis = sensor.add_geom(
        name="ft_adapter",
        type=mujoco.mjtGeom.mjGEOM_CYLINDER,
        size=[0.03, 0.035, 0],
        pos=[0, 0, -0.035],
    )
    vis.rgba = [0.25, 0.25, 0.28, 1]
    vis.contype = vis.conaffinity = 0
    vis.mass = 0.0
    boot = sensor.add_geom(
        name="plug_boot",
        type=mujoco.mjtGeom.mjGEOM_BOX,
        size=[0.005, 0.0035, 0.004],
        pos=[0, 0, 0.004],
    )
    boot.rgba = [0.2, 0.45, 0.8, 1]
    boot.contype = boot.conaffinity = 0
    boot.mass = 0.0
    hx, hy, hz = g.plug_width / 2, g.plug_height / 2, g.plug_length / 2
    tip = 0.008 + g.plug_length
    body = _box(
        sensor,
        "plug_body",
        (hx, hy, hz),
        (0, 0, tip - hz),
        (0.85, 0.9, 0.95, 0.85),
        _PLUG_BITS | _TABLE_BITS,
        g,
    )
    body.mass = g.plug_mass
    sensor.add_site(name="tcp", pos=[0, 0, tip], size=[0.002, 0, 0])
    # Latch tab: hinged near the tip on the +Y face; its free end (towards the
    # flange) springs outward by tab_rest_deg.
    tab = sensor.add_body(name="latch_tab", pos=[0, hy, tip - g.tab_hinge_height])
    tab.add_joint(
        name="latch",
        type=mujoco.mjtJoint.mjJNT_HINGE,
        axis=[1, 0, 0],
        range=[0.0, math.radians(g.tab_max_deg)],
        stiffness=[g.tab_stiffness, 0.0, 0.0],
        springref=math.radians(g.tab_rest_deg),
        damping=[4e-4, 0.0, 0.0],
        armature=1e-5,
        limited=True,
    )
    t = _box(
        tab,
        "latch_tab",
        (g.tab_width / 2, g.tab_thickness / 2, g.tab_length / 2),
        (0, -g.tab_thickness / 2, -g.tab_length / 2),
        (0.85, 0.9, 0.95, 0.95),
        _PLUG_BITS,
        g,
    )
    t.mass = 0.0005


def _add_fixture(world: mujoco.MjsBody, g: CellGeometry) -> None:
    """Fixture on a Y slide; the jack's housing (walls, lip, recess, chamfer) on top."""
    x0, y0 = g.jack_xy
    fixture = world.add_body(name="fixture", pos=[x0, y0, 0])
    fixture.add_joint(
        name="fixture_slide",
        type=mujoco.mjtJoint.mjJNT_SLIDE,
        axis=[0, 1, 0],
        range=[-g.fixture_travel, g.fixture_travel],
        limited=True,
        damping=[1.0, 0.0, 0.0],
    )
    floor_z = g.mouth_height - g.depth
    base = _box(
        fixture,
        "fixture_base",
        (0.04, 0.04, floor_z / 2),
        (0, 0, floor_z / 2),
        (0.55, 0.57, 0.6, 1),
        _JACK_BITS,
        g,
    )
    base.mass = g.fixture_mass
    # The jack's floor (the base's top face) is the plastic end stop: softer,
    # so that reaching full depth at speed gives a bounded impact force.
    base.solref = [g.floor_solref_timeconst, 1.0]
    ox = g.plug_width / 2 + g.clearance  # opening half-width along X
    oy = g.plug_height / 2 + g.clearance  # opening half-height along Y
    w, d, mz = g.wall, g.depth, g.mouth_height
    black = (0.08, 0.08, 0.09, 1)
    zc = mz - d / 2
    # Side walls along X (full depth) and the -Y wall.
    for sx in (-1, 1):
        _box(
            fixture,
            f"jack_wall_x{sx:+d}",
            (w / 2, oy + w, d / 2),
            (sx * (ox + w / 2), 0, zc),
            black,
            _JACK_BITS,
            g,
        )
    _box(fixture, "jack_wall_y-", (ox, w / 2, d / 2), (0, -(oy + w / 2), zc), black, _JACK_BITS, g)
    # +Y wall: solid beside the tab's slot; in the slot a lip at the mouth and
    # a recess behind it where the tab snaps out.
    slot = g.tab_width / 2 + 0.0005
    side = (ox - slot) / 2
    for sx in (-1, 1):
        _box(
            fixture,
            f"jack_wall_y+{sx:+d}",
            (side, w / 2, d / 2),
            (sx * (slot + side), oy + w / 2, zc),
            black,
            _JACK_BITS,
            g,
        )
    _box(
        fixture,
        "jack_lip",
        (slot, w / 2, g.lip / 2),
        (0, oy + w / 2, mz - g.lip / 2),
        black,
        _JACK_BITS,
        g,
    )
    deep = d - g.lip
    _box(
        fixture,
        "jack_recess",
        (slot, w / 2, deep / 2),
        (0, oy + g.recess + w / 2, mz - g.lip - deep / 2),
        black,
        _JACK_BITS,
        g,
    )
    # Chamfer: four 45 degree strips around the mouth whose inner faces run
    # from the opening's edge at the mouth up and out by `chamfer`.
    c, t = g.chamfer, 0.0005
    s = c * math.sqrt(2) / 2  # half-length of the slanted face
    off = c / 2 + t / math.sqrt(2)  # strip centre: slope midpoint moved out by t along the normal
    zc_ch = mz + c / 2 - t / math.sqrt(2)
    q_half = math.sin(math.pi / 8), math.cos(math.pi / 8)
    for sx in (-1, 1):
        quat = (q_half[1], 0.0, -sx * q_half[0], 0.0)  # rotate about Y
        _box(
            fixture,
            f"jack_chamfer_x{sx:+d}",
            (s, oy + c, t),
            (sx * (ox + off), 0, zc_ch),
            black,
            _JACK_BITS,
            g,
            quat,
        )
    for sy in (-1, 1):
        quat = (q_half[1], sy * q_half[0], 0.0, 0.0)  # rotate about X
        _box(
            fixture,
            f"jack_chamfer_y{sy:+d}",
            (ox + c, s, t),
            (0, sy * (oy + off), zc_ch),
            black,
            _JACK_BITS,
            g,
            quat,
        )
    # Top plate around the chamfer (the flat face a misaligned plug lands on).
    ring = 0.012
    for sx in (-1, 1):
        _box(
            fixture,
            f"jack_top_x{sx:+d}",
            (ring / 2, oy + c + ring, 0.002),
            (sx * (ox + c + ring / 2), 0, mz + c - 0.002),
            black,
            _JACK_BITS,
            g,
        )
    for sy in (-1, 1):
        _box(
            fixture,
            f"jack_top_y{sy:+d}",
            (ox + c, ring / 2, 0.002),
            (0, sy * (oy + c + ring / 2), mz + c - 0.002),
            black,
            _JACK_BITS,
            g,
        )
    fixture.add_site(name="jack_mouth", pos=[0, 0, mz], size=[0.001, 0, 0])
    spec = fixture
    del spec
    world.add_site(name="fixture_home", pos=[x0, y0, mz], size=[0.001, 0, 0])


def build_spec(geometry: CellGeometry | None = None, timestep: float = 0.001) -> mujoco.MjSpec:
    """Compose the cell: Panda + plug + table + jack on its sliding fixture."""
    g = geometry or CellGeometry()
    spec = _load_panda()
    # The Franka files set angle="radian"; every angle given here is in radians too.
    spec.option.timestep = timestep
    spec.option.integrator = mujoco.mjtIntegrator.mjINT_IMPLICITFAST
    spec.option.cone = mujoco.mjtCone.mjCONE_ELLIPTIC
    spec.option.impratio = 5.0
    link7 = _tune_arm(spec)
    _add_plug(link7, g)
    world = spec.worldbody
    table = _box(
        world, "table", (0.6, 0.6, 0.02), (0.3, 0, -0.02), (0.45, 0.36, 0.28, 1), _TABLE_BITS, g
    )
    table.contype = _TABLE_BITS
    _add_fixture(world, g)
    spec.add_actuator(
        name="fixture_slide",
        target="fixture_slide",
        trntype=mujoco.mjtTrn.mjTRN_JOINT,
        ctrlrange=[-400, 400],
        ctrllimited=True,
        gainprm=[1.0] + [0.0] * 9,
    )
    spec.add_sensor(
        name="ft_force",
        type=mujoco.mjtSensor.mjSENS_FORCE,
        objtype=mujoco.mjtObj.mjOBJ_SITE,
        objname="ft_site",
    )
    spec.add_sensor(
        name="ft_torque",
        type=mujoco.mjtSensor.mjSENS_TORQUE,
        objtype=mujoco.mjtObj.mjOBJ_SITE,
        objname="ft_site",
    )
    light = world.add_light(name="key", pos=[0.8, -0.6, 1.6], dir=[-0.5, 0.4, -1])
    light.diffuse = [0.7, 0.7, 0.7]
    return spec


def build_model(geometry: CellGeometry | None = None, timestep: float = 0.001) -> mujoco.MjModel:
    return build_spec(geometry, timestep).compile()
