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
set at run time (:class:`sim.cell.fixture.JackPlacement` writes the ``fixture``
body's ``body_pos`` / ``body_quat`` and the ``fixture_home`` site): every
jack geom, the ``jack_mouth`` site and the slide joint's axis are in the
fixture body's frame, so they all move and turn with it.
"""

from __future__ import annotations

import importlib.util
import math
from pathlib import Path

import mujoco
import numpy as np

from sim.cell._spec_parts import (
    FLOOR_BITS,
    JACK_BITS,
    MOUTH_BITS,
    PLUG_BITS,
    TABLE_BITS,
    add_fixture,
    box,
)
from sim.cell.geometry import CellGeometry

#: Panda joint torque limits [N m] (Franka's published constants).
PANDA_TORQUE_LIMITS = np.array([87.0, 87.0, 87.0, 87.0, 12.0, 12.0, 12.0])
ARM_JOINTS = tuple(f"robot:panda0_joint{i}" for i in range(1, 8))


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


def _add_plug(spec: mujoco.MjSpec, link7: mujoco.MjsBody, g: CellGeometry) -> None:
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
    tip = 0.008 + g.plug_length
    body = _part_geom(spec, sensor, g, tip)
    body.mass = g.plug_mass
    sensor.add_site(name="tcp", pos=[0, 0, tip], size=[0.002, 0, 0])
    if not g.latch:
        return
    hy = g.plug_height / 2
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
    t = box(
        tab,
        "latch_tab",
        (g.tab_width / 2, g.tab_thickness / 2, g.tab_length / 2),
        (0, -g.tab_thickness / 2, -g.tab_length / 2),
        (0.85, 0.9, 0.95, 0.95),
        PLUG_BITS,
        g,
    )
    t.mass = 0.0005


def _part_geom(
    spec: mujoco.MjSpec, sensor: mujoco.MjsBody, g: CellGeometry, tip: float
) -> mujoco.MjsGeom:
    """The part below the sensor, its tip at ``tip`` along the flange axis: a box or a
    cylinder primitive, or with ``plug_chamfer`` a convex mesh of the same with its tip
    bevelled (MuJoCo collides a mesh as its convex hull, which this one is)."""
    rgba = (0.85, 0.9, 0.95, 0.85)
    hx, hy, hz = g.plug_width / 2, g.plug_height / 2, g.plug_length / 2
    if g.plug_shape == "cylinder" and 2 * hz > hx + _tip_chamfer(g):
        return _round_part(spec, sensor, g, tip, rgba)
    if g.plug_chamfer <= 0.0 and g.plug_shape == "box":
        return box(
            sensor, "plug_body", (hx, hy, hz), (0, 0, tip - hz), rgba, PLUG_BITS | TABLE_BITS, g
        )
    if g.plug_chamfer <= 0.0:
        geom = sensor.add_geom(
            name="plug_body",
            type=mujoco.mjtGeom.mjGEOM_CYLINDER,
            size=[hx, hz, 0],
            pos=[0, 0, tip - hz],
        )
    else:
        c = g.plug_chamfer
        if g.plug_shape == "box":
            outline = np.array(
                [(sx * hx, sy * hy) for sx, sy in ((1, 1), (-1, 1), (-1, -1), (1, -1))]
            )
            inner = outline - np.sign(outline) * c
        else:
            a = np.linspace(0.0, 2.0 * np.pi, 32, endpoint=False)
            outline = hx * np.column_stack([np.cos(a), np.sin(a)])
            inner = outline * (hx - c) / hx
        layers = [(outline, tip - 2 * hz), (outline, tip - c), (inner, tip)]
        verts = np.concatenate([np.column_stack([xy, np.full(len(xy), z)]) for xy, z in layers])
        mesh = spec.add_mesh()
        mesh.name = "plug_mesh"
        mesh.uservert = verts.ravel().tolist()
        geom = sensor.add_geom(
            name="plug_body", type=mujoco.mjtGeom.mjGEOM_MESH, meshname="plug_mesh"
        )
    geom.rgba = list(rgba)
    geom.contype = geom.conaffinity = PLUG_BITS | TABLE_BITS
    geom.friction = [g.friction, 0.005, 0.0001]
    geom.solref = [g.solref_timeconst, 1.0]
    geom.condim = 3
    return geom


def _tip_chamfer(g: CellGeometry) -> float:
    """The chamfer [m] of a round part's collided tip: the part's, at most half its radius
    and at least 0.1 mm (the tip's frustum needs a height)."""
    return max(min(g.plug_chamfer, g.plug_width / 4), 1e-4)


def _round_part(
    spec: mujoco.MjSpec,
    sensor: mujoco.MjsBody,
    g: CellGeometry,
    tip: float,
    rgba: tuple[float, float, float, float],
) -> mujoco.MjsGeom:
    """A round part as MuJoCo collides it fast, in two pieces with their own partners.

    Its side is a capsule of the part's radius whose cylinder runs from the part's top to
    its chamfer (its rounded end reaches past the tip, inside the floor): it meets the
    hole's walls only (``JACK_BITS``; capsule against box is an analytic test). Its
    chamfered tip is a short convex frustum (16 sides) that meets the hole's mouth
    (chamfer strips, top plate: ``MOUTH_BITS``), its floor (``FLOOR_BITS``) and the table,
    so the part enters, lands and seats where its true tip is; deep in the hole its
    bounds no longer overlap the mouth's, and only the capsule's tests remain. The true
    shape is drawn, not collided."""
    r, hz = g.plug_width / 2, g.plug_length / 2
    c = _tip_chamfer(g)
    half = hz - r / 2 - c / 2  # the capsule's cylinder: from tip - 2 hz + r to tip - c
    part = sensor.add_geom(
        name="plug_body",
        type=mujoco.mjtGeom.mjGEOM_CAPSULE,
        size=[r, half, 0],
        pos=[0, 0, tip - c - half],
    )
    ring = np.linspace(0.0, 2.0 * np.pi, 16, endpoint=False)
    xy = np.column_stack([np.cos(ring), np.sin(ring)])
    layers = [(xy * r * np.cos(np.pi / 16), tip - 2.0 * c), (xy * (r - c), tip)]
    verts = np.concatenate([np.column_stack([p, np.full(len(p), z)]) for p, z in layers])
    mesh = spec.add_mesh()
    mesh.name = "plug_tip_mesh"
    mesh.uservert = verts.ravel().tolist()
    foot = sensor.add_geom(
        name="plug_tip", type=mujoco.mjtGeom.mjGEOM_MESH, meshname="plug_tip_mesh"
    )
    foot.mass = 0.0
    part.contype = part.conaffinity = JACK_BITS
    foot.contype = foot.conaffinity = MOUTH_BITS | FLOOR_BITS | TABLE_BITS
    for geom in (part, foot):
        geom.rgba = [0, 0, 0, 0]
        geom.friction = [g.friction, 0.005, 0.0001]
        geom.solref = [g.solref_timeconst, 1.0]
        geom.condim = 3
    shape = sensor.add_geom(
        name="plug_shape",
        type=mujoco.mjtGeom.mjGEOM_CYLINDER,
        size=[r, hz, 0],
        pos=[0, 0, tip - hz],
    )
    shape.rgba = list(rgba)
    shape.contype = shape.conaffinity = 0
    shape.mass = 0.0
    return part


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
    _add_plug(spec, link7, g)
    world = spec.worldbody
    table = box(
        world, "table", (0.6, 0.6, 0.02), (0.3, 0, -0.02), (0.45, 0.36, 0.28, 1), TABLE_BITS, g
    )
    table.contype = TABLE_BITS
    add_fixture(world, g)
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
