"""Building blocks of the cell's ``MjSpec``: boxes, collision bits and the jack's fixture.

Used by :mod:`sim.cell.scene`; every jack geom, the ``jack_mouth`` site and the
slide joint are in the ``fixture`` body's frame, so they move with it.
"""

from __future__ import annotations

import math

import mujoco

from sim.cell.geometry import CellGeometry

# Collision bits: plug parts collide with jack parts and the table only.
PLUG_BITS = 2
JACK_BITS = 2
TABLE_BITS = 4
#: A round hole's floor, and its mouth (chamfer strips, top plate): a round part's
#: chamfered tip meets them, its capsule side only the walls (JACK_BITS).
FLOOR_BITS = 8
MOUTH_BITS = 16


def box(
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


def add_fixture(world: mujoco.MjsBody, g: CellGeometry) -> None:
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
    base = box(
        fixture,
        "fixture_base",
        (0.04, 0.04, floor_z / 2),
        (0, 0, floor_z / 2),
        (0.55, 0.57, 0.6, 1),
        FLOOR_BITS if g.plug_shape == "cylinder" else JACK_BITS,
        g,
    )
    base.mass = g.fixture_mass
    # The jack's floor (the base's top face) is the plastic end stop: softer,
    # so that reaching full depth at speed gives a bounded impact force.
    base.solref = [g.floor_solref_timeconst, 1.0]
    if g.plug_shape == "cylinder":
        _round_hole(fixture, g)
        _finish_fixture(world, fixture, g)
        return
    ox, oy = g.opening  # the opening's half-widths along X and Y
    w, d, mz = g.wall, g.depth, g.mouth_height
    black = (0.08, 0.08, 0.09, 1)
    zc = mz - d / 2
    # Side walls along X (full depth) and the -Y wall.
    for sx in (-1, 1):
        box(
            fixture,
            f"jack_wall_x{sx:+d}",
            (w / 2, oy + w, d / 2),
            (sx * (ox + w / 2), 0, zc),
            black,
            JACK_BITS,
            g,
        )
    box(fixture, "jack_wall_y-", (ox, w / 2, d / 2), (0, -(oy + w / 2), zc), black, JACK_BITS, g)
    if g.latch:
        _latch_wall(fixture, g, ox, oy)
    else:
        box(fixture, "jack_wall_y+", (ox, w / 2, d / 2), (0, oy + w / 2, zc), black, JACK_BITS, g)
    # Chamfer: four 45 degree strips around the mouth whose inner faces run
    # from the opening's edge at the mouth up and out by `chamfer`.
    c, t = g.chamfer, 0.0005
    s = c * math.sqrt(2) / 2  # half-length of the slanted face
    off = c / 2 + t / math.sqrt(2)  # strip centre: slope midpoint moved out by t along the normal
    zc_ch = mz + c / 2 - t / math.sqrt(2)
    q_half = math.sin(math.pi / 8), math.cos(math.pi / 8)
    for sx in (-1, 1):
        quat = (q_half[1], 0.0, -sx * q_half[0], 0.0)  # rotate about Y
        box(
            fixture,
            f"jack_chamfer_x{sx:+d}",
            (s, oy + c, t),
            (sx * (ox + off), 0, zc_ch),
            black,
            JACK_BITS,
            g,
            quat,
        )
    for sy in (-1, 1):
        quat = (q_half[1], sy * q_half[0], 0.0, 0.0)  # rotate about X
        box(
            fixture,
            f"jack_chamfer_y{sy:+d}",
            (ox + c, s, t),
            (0, sy * (oy + off), zc_ch),
            black,
            JACK_BITS,
            g,
            quat,
        )
    # Top plate around the chamfer (the flat face a misaligned plug lands on).
    ring = 0.012
    for sx in (-1, 1):
        box(
            fixture,
            f"jack_top_x{sx:+d}",
            (ring / 2, oy + c + ring, 0.002),
            (sx * (ox + c + ring / 2), 0, mz + c - 0.002),
            black,
            JACK_BITS,
            g,
        )
    for sy in (-1, 1):
        box(
            fixture,
            f"jack_top_y{sy:+d}",
            (ox + c, ring / 2, 0.002),
            (0, sy * (oy + c + ring / 2), mz + c - 0.002),
            black,
            JACK_BITS,
            g,
        )
    if g.detent_depth is not None:
        _detent(fixture, g, ox, oy)
    _finish_fixture(world, fixture, g)


def _finish_fixture(world: mujoco.MjsBody, fixture: mujoco.MjsBody, g: CellGeometry) -> None:
    """The mouth's site on the fixture and the fixture's home site in the world."""
    x0, y0 = g.jack_xy
    fixture.add_site(name="jack_mouth", pos=[0, 0, g.mouth_height], size=[0.001, 0, 0])
    world.add_site(name="fixture_home", pos=[x0, y0, g.mouth_height], size=[0.001, 0, 0])


def _latch_wall(fixture: mujoco.MjsBody, g: CellGeometry, ox: float, oy: float) -> None:
    """The +Y wall: solid beside the latch tab's slot; in the slot a lip at the mouth and
    a recess behind it where the tab snaps out."""
    w, d, mz = g.wall, g.depth, g.mouth_height
    black = (0.08, 0.08, 0.09, 1)
    zc = mz - d / 2
    slot = g.tab_width / 2 + 0.0005
    side = (ox - slot) / 2
    for sx in (-1, 1):
        box(
            fixture,
            f"jack_wall_y+{sx:+d}",
            (side, w / 2, d / 2),
            (sx * (slot + side), oy + w / 2, zc),
            black,
            JACK_BITS,
            g,
        )
    box(
        fixture,
        "jack_lip",
        (slot, w / 2, g.lip / 2),
        (0, oy + w / 2, mz - g.lip / 2),
        black,
        JACK_BITS,
        g,
    )
    deep = d - g.lip
    box(
        fixture,
        "jack_recess",
        (slot, w / 2, deep / 2),
        (0, oy + g.recess + w / 2, mz - g.lip - deep / 2),
        black,
        JACK_BITS,
        g,
    )


def _round_hole(fixture: mujoco.MjsBody, g: CellGeometry) -> None:
    """A round hole as a ring of ``hole_segments`` wall segments whose inner faces form a
    regular polygon with the stated clearance as its inscribed circle, each with its
    45 degree chamfer strip at the mouth and its piece of the top plate."""
    n, (r, _) = g.hole_segments, g.opening
    w, d, mz, c, t = g.wall, g.depth, g.mouth_height, g.chamfer, 0.0005
    black = (0.08, 0.08, 0.09, 1)
    tan = math.tan(math.pi / n)
    ring = 0.012
    for i in range(n):
        th = 2.0 * math.pi * i / n
        cs, sn = math.cos(th), math.sin(th)
        qz = (math.cos(th / 2), 0.0, 0.0, math.sin(th / 2))
        wall_r = r + w / 2
        box(
            fixture,
            f"jack_wall_{i:02d}",
            (w / 2, (r + w) * tan, d / 2),
            (wall_r * cs, wall_r * sn, mz - d / 2),
            black,
            JACK_BITS,
            g,
            qz,
        )
        if c > 0:
            off = c / 2 + t / math.sqrt(2)
            quat = _quat_mul(qz, (math.cos(math.pi / 8), 0.0, -math.sin(math.pi / 8), 0.0))
            box(
                fixture,
                f"jack_chamfer_{i:02d}",
                (c * math.sqrt(2) / 2, (r + c + t) * tan, t),
                ((r + off) * cs, (r + off) * sn, mz + c / 2 - t / math.sqrt(2)),
                black,
                MOUTH_BITS,
                g,
                quat,
            )
        top_r = r + c + ring / 2
        box(
            fixture,
            f"jack_top_{i:02d}",
            (ring / 2, (r + c + ring) * tan, 0.002),
            (top_r * cs, top_r * sn, mz + c - 0.002),
            black,
            MOUTH_BITS,
            g,
            qz,
        )


def _detent(fixture: mujoco.MjsBody, g: CellGeometry, ox: float, oy: float) -> None:
    """A spring tab on each Y wall ``detent_depth`` below the mouth, as a receptacle's
    retention springs are: a rounded ridge (a capsule along X) that reaches into the hole
    by ``detent_interference`` beyond the part's face, on a slide into the wall with
    stiffness ``detent_stiffness`` [N/m]. The part pushes it back as it passes: a
    force bump near full depth, then the spring's friction on the part's faces."""
    rho = 0.0005  # the ridge's radius
    depth = g.detent_depth
    assert depth is not None
    inner = g.plug_height / 2 - g.detent_interference  # the ridge's crest from the axis
    along_x = [math.cos(math.pi / 4), 0.0, math.sin(math.pi / 4), 0.0]
    for sy in (-1, 1):
        tab = fixture.add_body(
            name=f"detent_y{sy:+d}", pos=[0, sy * (inner + rho), g.mouth_height - depth]
        )
        tab.add_joint(
            name=f"detent_y{sy:+d}",
            type=mujoco.mjtJoint.mjJNT_SLIDE,
            axis=[0, sy, 0],
            range=[0.0, oy - inner],
            limited=True,
            stiffness=[g.detent_stiffness, 0.0, 0.0],
            damping=[2.0, 0.0, 0.0],
            armature=0.01,
        )
        ridge = tab.add_geom(
            name=f"jack_detent_y{sy:+d}",
            type=mujoco.mjtGeom.mjGEOM_CAPSULE,
            size=[rho, 0.8 * ox, 0],
            quat=along_x,
        )
        ridge.rgba = [0.6, 0.6, 0.62, 1]
        ridge.contype = ridge.conaffinity = JACK_BITS
        ridge.friction = [g.friction, 0.005, 0.0001]
        ridge.solref = [g.solref_timeconst, 1.0]
        ridge.mass = 0.001


def _quat_mul(
    a: tuple[float, float, float, float], b: tuple[float, float, float, float]
) -> tuple[float, float, float, float]:
    w1, x1, y1, z1 = a
    w2, x2, y2, z2 = b
    return (
        w1 * w2 - x1 * x2 - y1 * y2 - z1 * z2,
        w1 * x2 + x1 * w2 + y1 * z2 - z1 * y2,
        w1 * y2 - x1 * z2 + y1 * w2 + z1 * x2,
        w1 * z2 + x1 * y2 - y1 * x2 + z1 * w2,
    )
