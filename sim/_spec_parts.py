"""Building blocks of the cell's ``MjSpec``: boxes, collision bits and the jack's fixture.

Used by :mod:`sim.scene`; every jack geom, the ``jack_mouth`` site and the
slide joint are in the ``fixture`` body's frame, so they move with it.
"""

from __future__ import annotations

import math

import mujoco

from sim.geometry import CellGeometry

# Collision bits: plug parts collide with jack parts and the table only.
PLUG_BITS = 2
JACK_BITS = 2
TABLE_BITS = 4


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
        JACK_BITS,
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
    # +Y wall: solid beside the tab's slot; in the slot a lip at the mouth and
    # a recess behind it where the tab snaps out.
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
    fixture.add_site(name="jack_mouth", pos=[0, 0, mz], size=[0.001, 0, 0])
    spec = fixture
    del spec
    world.add_site(name="fixture_home", pos=[x0, y0, mz], size=[0.001, 0, 0])
