"""The suite's robot: franky-sim's MuJoCo FR3 with the task's table, fixture and jack in its
scene, the plug on its flange, serving the libfranka protocol on a loopback address.

Run as ``python -m tests.robot.franky_cell HOST X_MM Y_MM YAW_DEG`` (the jack's mouth
centre in the robot's base frame). Built with franky-sim's scene API: the studio's parts
(:func:`sim.cell._spec_parts.add_fixture`, the plug of :mod:`sim.cell.scene`) are composed
with ``MjSpec``, written as MJCF and appended to ``sim.worldbody`` (table, fixture) and to
the FR3's link 7 at the flange (the plug, with the skill's tool offset: 0.1 m along the
flange axis). The arm's joint friction is left out (franky-sim models 0.2-1.1 N m of it; a
Franka compensates its friction below the torque interface, which franky-sim does not).
The 40 g below the flange that franky-sim's dynamics model lacks (fingers, plug) are set as
the robot's load (:func:`_load`), as Desk would have them on a Franka.
franky-sim leaves ``O_F_ext_hat_K`` at zero; :class:`ContactRobot` reports
the contact force on the plug there, as a real Franka's estimate would. The fixture's
slide follows commands read from stdin, one per line, each answered ``ok`` (or JSON):
``vibrate A_MM F_HZ`` (a vibration from the moment the plug is 1 mm into the jack),
``reset`` (the slide eased home, then the figures cleared; answered once done),
``status`` (JSON: the deepest insertion [m], the peak contact |F| [N], the peak reported
|F| [N], the tip [m]), ``quit``. After a reset, the vibration's onset and the figures wait
for the plug to have left the jack (a run that ended inside it leaves it there; the next
approach pulls it out).

The reported wrench is the contact wrench low-passed at :data:`CUTOFF_HZ`: what the studio's
loop is tuned to (its wrist sensor's filter) and what a Franka's estimate is, a filtered one.
Unfiltered, the solver's per-step contact force at the chamfer (a 4 ms, 2 kHz-wide pulse)
reads several times the force the arm exerts.
"""

from __future__ import annotations

import json
import math
import sys
import threading
import xml.etree.ElementTree as ET
from dataclasses import replace

import franky_sim
import mujoco
import numpy as np
from franky_sim.mujoco_simulator import FrankaMujocoRobot, MujocoSimulator

from sim.cell._spec_parts import PLUG_BITS, TABLE_BITS, add_fixture, box
from sim.cell.geometry import CellGeometry
from sim.cell.task import load_task

#: First-order low-pass of the reported wrench [Hz]: the studio's wrist sensor's (CellConfig's
#: ``ft_cutoff_hz``), which its force-state evaluation and stop are tuned to; a Franka's
#: ``O_F_ext_hat_K`` is a filtered estimate from the joint torques too.
CUTOFF_HZ = 50.0
#: Seconds of simulated time in which ``reset`` eases the slide home (a step would strike
#: a plug resting at the mouth: the slide's actuator is stiff).
RESET_TIME = 0.3
#: link 7's origin to the flange along its axis [m] (the FR3's).
_FLANGE = 0.107
#: The flange-to-plug-top distance of the studio's cell (sim.cell.scene._add_plug).
_ADAPTER = 0.070


class ContactRobot(FrankaMujocoRobot):
    """franky-sim's FR3 whose state reports ``O_F_ext_hat_K``: the contact wrench on the
    plug (force [N], torque about the TCP [N m], base frame) the harness last measured."""

    wrench: tuple[float, ...] = (0.0,) * 6

    @property
    def state(self):  # type: ignore[override]
        return super().state.replace(O_F_ext_hat_K=self.wrench)


class CellSim(MujocoSimulator):
    """MujocoSimulator whose robots are :class:`ContactRobot`."""

    def add_robot(self, *args, **kwargs):  # type: ignore[override]
        robot = super().add_robot(*args, **kwargs)
        robot.__class__ = ContactRobot
        return robot


def _parts_xml(g: CellGeometry, yaw: float) -> ET.Element:
    """The table, fixture and plug composed with MjSpec, as an MJCF tree."""
    spec = mujoco.MjSpec()
    world = spec.worldbody
    table = box(
        world, "table", (0.6, 0.6, 0.02), (0.3, 0, -0.02), (0.45, 0.36, 0.28, 1), TABLE_BITS, g
    )
    table.contype = TABLE_BITS
    add_fixture(world, g)
    fixture = spec.body("fixture")
    fixture.quat = [math.cos(yaw / 2), 0.0, 0.0, math.sin(yaw / 2)]
    plug = world.add_body(name="plug", pos=[0, 0, 0.107 + _ADAPTER])
    tip = 0.008 + g.plug_length
    hx, hy, hz = g.plug_width / 2, g.plug_height / 2, g.plug_length / 2
    body = box(
        plug,
        "plug_body",
        (hx, hy, hz),
        (0, 0, tip - hz),
        (0.85, 0.9, 0.95, 1),
        PLUG_BITS | TABLE_BITS,
        g,
    )
    body.mass = g.plug_mass
    plug.add_site(name="tcp", pos=[0, 0, tip], size=[0.002, 0, 0])
    return ET.fromstring(spec.to_xml())


def build(x: float, y: float, yaw: float) -> tuple[CellSim, CellState]:
    g = replace(load_task("rj45").geometry, jack_xy=(x, y), latch=False)
    sim = CellSim()
    option = sim.scene.find("option")
    if option is None:
        option = ET.SubElement(sim.scene, "option")
    option.set("integrator", "implicitfast")
    option.set("cone", "elliptic")
    option.set("impratio", "5")
    robot = sim.add_robot()
    for joint in sim.worldbody.iter("joint"):  # see the module: the robot's friction is its own
        if (joint.get("name") or "").startswith("robot0_fr3_joint"):
            joint.set("frictionloss", "0")
    parts = _parts_xml(g, yaw).find("worldbody")
    assert parts is not None
    link7 = next(b for b in sim.worldbody.iter("body") if b.get("name") == "robot0_fr3_link7")
    for child in list(parts):
        if child.get("name") == "plug":
            child.set("pos", f"0 0 {0.107 + _ADAPTER}")
            child.set("childclass", "main")
            link7.append(child)
        else:
            sim.worldbody.append(child)
    contact = sim.scene.find("contact")
    assert contact is not None
    for other in ("hand", "left_finger", "right_finger", "fr3_link7", "fr3_link6"):
        ET.SubElement(contact, "exclude", body1="plug", body2=f"robot0_{other}")
    act = sim.scene.find("actuator")
    assert act is not None
    ET.SubElement(
        act,
        "position",
        name="slide",
        joint="fixture_slide",
        kp="20000",
        kv="300",
        ctrlrange="-0.02 0.02",
        ctrllimited="true",
    )
    assert isinstance(robot, ContactRobot)
    return sim, CellState(sim, robot, g)


def _load(m: mujoco.MjModel, d: mujoco.MjData) -> tuple[float, tuple[float, ...]]:
    """(mass [kg], centre of mass in the flange frame [m]) of what hangs below the flange
    beyond franky-sim's own hand model (its 0.73 kg hand body): the fingers and the plug.
    A Franka compensates the gravity of the load configured in Desk; franky-sim, of the
    load set here (uncompensated, these 40 g sag the TCP 0.5 mm at 800 N/m)."""
    link7 = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_BODY, "robot0_fr3_link7")
    names = ("robot0_left_finger", "robot0_right_finger", "plug")
    ids = [mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_BODY, n) for n in names]
    mass = float(sum(m.body_mass[i] for i in ids))
    com_w = sum(m.body_mass[i] * d.xipos[i] for i in ids) / mass
    r = d.xmat[link7].reshape(3, 3)
    com = r.T @ (com_w - d.xpos[link7]) - np.array([0.0, 0.0, _FLANGE])
    return mass, tuple(com.tolist())


class CellState:
    """The slide's motion and the plug's contact wrench, stepped with the simulation."""

    def __init__(self, sim: CellSim, robot: ContactRobot, g: CellGeometry) -> None:
        self.sim, self.robot, self.g = sim, robot, g
        self.lock = threading.Lock()
        self.vibration: tuple[float, float] | None = None
        self.onset: float | None = None
        self.reset_pending = False
        self.home_from, self.home_t0 = 0.0, None
        self.homed = threading.Event()
        self.tip = np.zeros(3)
        self.clear = False  # the plug was out of the jack since the reset
        self.depth = 0.0
        self.peak = 0.0
        self.peak_reported = 0.0

    def start(self) -> None:
        m, d = self.sim.model, self.sim.data
        assert m is not None and d is not None, "start the simulation first"
        self.m, self.d = m, d
        self.plug_bodies = {mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_BODY, "plug")}
        self.tcp = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_SITE, "tcp")
        self.mouth = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_SITE, "jack_mouth")
        self.slide = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_ACTUATOR, "slide")
        tau = 1.0 / (2.0 * math.pi * CUTOFF_HZ)
        self.alpha = m.opt.timestep / (m.opt.timestep + tau)
        self.wrench = np.zeros(6)
        self.robot.set_load(*_load(m, d), (0.0,) * 9)
        self.sim.register_pre_step_callback(lambda _s: self.pre())
        self.sim.register_post_step_callback(lambda _s: self.post())

    def pre(self) -> None:
        d = self.d
        with self.lock:
            if self.reset_pending:  # the slide eases home; the arm stays where it is
                self.vibration, self.onset = None, None
                self.home_from, self.home_t0 = float(d.ctrl[self.slide]), float(d.time)
                self.reset_pending = False
            vib, onset = self.vibration, self.onset
        if self.home_t0 is not None:
            s = min(1.0, (d.time - self.home_t0) / RESET_TIME)
            d.ctrl[self.slide] = self.home_from * 0.5 * (1.0 + math.cos(math.pi * s))
            if s >= 1.0:
                with self.lock:
                    self.home_t0, self.clear = None, False
                    self.depth, self.peak, self.peak_reported = 0.0, 0.0, 0.0
                self.homed.set()
            return
        off = 0.0
        if vib is not None and onset is not None:
            amp, f = vib
            off = amp * math.sin(2 * math.pi * f * (d.time - onset))
        d.ctrl[self.slide] = off

    def post(self) -> None:
        m, d = self.m, self.d
        force, torque = np.zeros(3), np.zeros(3)
        f6 = np.zeros(6)
        tip = d.site_xpos[self.tcp]
        for i in range(d.ncon):
            c = d.contact[i]
            b1, b2 = m.geom_bodyid[c.geom1], m.geom_bodyid[c.geom2]
            if (b1 in self.plug_bodies) == (b2 in self.plug_bodies):
                continue
            mujoco.mj_contactForce(m, d, i, f6)
            fw = c.frame.reshape(3, 3).T @ f6[:3]  # on geom2 from geom1, world frame
            fw = fw if b2 in self.plug_bodies else -fw
            force += fw
            torque += np.cross(c.pos - tip, fw)
        self.wrench += self.alpha * (np.concatenate([force, torque]) - self.wrench)
        self.robot.wrench = tuple(self.wrench.tolist())
        depth = float(d.site_xpos[self.mouth][2] - tip[2])
        self.tip = tip.copy()
        with self.lock:
            self.clear = self.clear or depth < 0.0
            if not self.clear:  # still in the jack from the run before
                return
            self.depth = max(self.depth, depth)
            self.peak = max(self.peak, float(np.linalg.norm(force)))
            self.peak_reported = max(self.peak_reported, float(np.linalg.norm(self.wrench[:3])))
            if self.vibration is not None and self.onset is None and depth >= 0.001:
                self.onset = float(d.time)

    def command(self, line: str) -> str:
        words = line.split()
        with self.lock:
            if words[:1] == ["vibrate"]:
                self.vibration = (float(words[1]) * 1e-3, float(words[2]))
                self.onset = None
            elif words[:1] == ["reset"]:
                self.reset_pending = True
                self.homed.clear()
            elif words[:1] == ["status"]:
                return json.dumps(
                    {
                        "depth_m": self.depth,
                        "peak_n": self.peak,
                        "peak_reported_n": self.peak_reported,
                        "tip_m": self.tip.tolist(),
                    }
                )
        if words[:1] == ["reset"] and not self.homed.wait(10.0 * RESET_TIME + 5.0):
            return "timeout"
        return "ok"


def main() -> None:
    host, x, y, yaw = sys.argv[1], *(float(v) for v in sys.argv[2:5])
    sim, cell = build(x * 1e-3, y * 1e-3, math.radians(yaw))
    with sim, franky_sim.SimulationServer(sim, hostname_candidates=[host]) as server:
        cell.start()
        server.run_async()
        print("ready", flush=True)
        for line in sys.stdin:
            if line.strip() == "quit":
                break
            if line.strip():
                print(cell.command(line), flush=True)
        server.running = False


if __name__ == "__main__":
    main()
