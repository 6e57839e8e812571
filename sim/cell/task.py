"""Assembly tasks as data: the part, its hole, a latch or detent, success, the plan.

A :class:`Task` is a frozen, validated value; the cell, the evaluation (its band is
the task's play), the scripted demonstrator and the dry run read it. Built-in tasks
(:data:`BUILTIN`) and user tasks share one specification, a mapping in millimetres,
grams and seconds, as a TOML file (:func:`load_task`) or JSON (``POST /api/tasks``)::

    name = "peg_square_10"
    description = "a 10 mm square peg"
    [part]
    shape = "box"            # or "cylinder" (then diameter_mm)
    width_mm = 10.0          # along the hole's x
    height_mm = 10.0         # along its y (the slide's axis)
    length_mm = 25.0
    chamfer_mm = 0.5         # at the tip (0: square)
    mass_g = 20.0
    [hole]
    clearance_mm = 0.1       # per side; or width_mm / height_mm (diameter_mm)
    depth_mm = 15.0
    chamfer_mm = 1.0         # at the mouth
    [detent]                 # optional: a force bump near full depth
    depth_mm = 13.0
    interference_mm = 0.1
    stiffness_n_per_mm = 20.0
    [success]
    depth_tolerance_mm = 1.0
    lateral_tolerance_mm = 2.0
    [plan]                   # the scripted demonstrator's
    approach_height_mm = [8.0, 15.0]
    entry_speed_mm_s = 3.0
    body_speed_mm_s = 6.0
    seat_speed_mm_s = 3.0
    [compliance]             # how the arm holds the part across while executing
    damping_ratio = 0.55     # the inner impedance's, along x and y
    admittance_damping_n_s_per_m = 30.0

``[latch]`` (the RJ45 plug's spring tab) takes the tab's dimensions; ``friction`` and
``[fixture]`` (``mass_kg``, ``travel_mm``) are optional. A task without a latch is
seated at full depth (within ``depth_tolerance_mm``): that is its "latch" for the
rest of the studio (the dwell waits for it, a stop after it is too late).
"""

from __future__ import annotations

import tomllib
from collections.abc import Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from sim.cell._task_spec import ComplianceSpec, PlanSpec, SuccessSpec, parse
from sim.cell.geometry import CellGeometry
from sim.errors import InvalidParameter

__all__ = [
    "BUILTIN",
    "DEFAULT_TASK",
    "ComplianceSpec",
    "PlanSpec",
    "SuccessSpec",
    "Task",
    "load_task",
    "task_names",
]

DEFAULT_TASK = "rj45"
_NAME_CHARS = set("abcdefghijklmnopqrstuvwxyz0123456789_-")


@dataclass(frozen=True, kw_only=True)
class Task:
    """One assembly task (build it with :meth:`from_dict` or take a :data:`BUILTIN`).

    Attributes:
        name: lower case letters, digits, ``_`` and ``-`` (1-40).
        description: one line.
        geometry: the cell's dimensions for this task.
        success: what counts as inserted. plan: the scripted demonstrator's.
        compliance: how the arm holds the part across the insertion while executing.
        spec: the specification it was built from (mm, g), as given with defaults.
    """

    name: str
    description: str = ""
    geometry: CellGeometry = field(default_factory=CellGeometry)
    success: SuccessSpec = field(default_factory=SuccessSpec)
    plan: PlanSpec = field(default_factory=PlanSpec)
    compliance: ComplianceSpec = field(default_factory=ComplianceSpec)
    spec: Mapping[str, Any] = field(default_factory=dict, compare=False)

    @property
    def has_latch(self) -> bool:
        return self.geometry.latch

    @property
    def clearance(self) -> float:
        """The largest clearance per side [m] (the evaluation's band is twice it)."""
        return self.geometry.play

    def summary(self) -> dict[str, Any]:
        """Name, description and the dimensions a user compares tasks by (mm)."""
        g = self.geometry
        ox, oy = g.opening
        return {
            "name": self.name,
            "description": self.description,
            "part": g.plug_shape,
            "part_mm": [round(g.plug_width * 1e3, 4), round(g.plug_height * 1e3, 4)],
            "hole_mm": [round(2e3 * ox, 4), round(2e3 * oy, 4)],
            "clearance_mm": round(self.clearance * 1e3, 4),
            "band_mm": round(2e3 * self.clearance, 4),
            "depth_mm": round(g.depth * 1e3, 4),
            "latch": g.latch,
            "detent": g.detent_depth is not None,
        }

    @classmethod
    def from_dict(cls, d: Mapping[str, Any]) -> Task:
        """The task a specification describes (the module docstring); one clear
        :class:`InvalidParameter` naming the field and what is allowed otherwise."""
        return cls(**parse(d))

    def as_dict(self) -> dict[str, Any]:
        return dict(self.spec)


# -- the built-in tasks -------------------------------------------------------------------

_RJ45 = {
    "name": "rj45",
    "description": "RJ45 plug (11.7 x 8.0 mm) with its latch tab, 0.2 mm clearance per side",
    "part": {"shape": "box", "width_mm": 11.7, "height_mm": 8.0, "length_mm": 22.0},
    "hole": {"clearance_mm": 0.2, "depth_mm": 15.0, "chamfer_mm": 1.5},
    "latch": {},
    # the paper's cell: its latch tab presses the plug to one wall
    "compliance": {"damping_ratio": 1.0, "admittance_damping_n_s_per_m": 5.0},
}
_USB_A = {
    "name": "usb_a",
    "description": "USB-A plug 12.0 x 4.5 mm into a 12.5 x 5.12 mm opening, a friction detent",
    "part": {"shape": "box", "width_mm": 12.0, "height_mm": 4.5, "length_mm": 20.0},
    "hole": {"width_mm": 12.5, "height_mm": 5.12, "depth_mm": 12.0, "chamfer_mm": 1.0},
    "detent": {"depth_mm": 10.0, "interference_mm": 0.1, "stiffness_n_per_mm": 20.0},
}


def _peg(name: str, desc: str, part: dict[str, Any], hole: dict[str, Any]) -> dict[str, Any]:
    return {
        "name": name,
        "description": desc,
        "part": {"length_mm": 30.0, "chamfer_mm": 0.5, "mass_g": 20.0, **part},
        "hole": {"depth_mm": 15.0, "chamfer_mm": 1.0, **hole},
    }


_SPECS = [
    _RJ45,
    _USB_A,
    _peg(
        "peg_round_8",
        "IndustReal's 8 mm round peg, 7.986 mm into 8.1 mm (0.057 mm per side)",
        {"shape": "cylinder", "diameter_mm": 7.986},
        {"diameter_mm": 8.1},
    ),
    _peg(
        "peg_round_12",
        "IndustReal's 12 mm round peg, 11.983 mm into 12.2 mm (0.109 mm per side)",
        {"shape": "cylinder", "diameter_mm": 11.983},
        {"diameter_mm": 12.2},
    ),
    _peg(
        "peg_rect_12",
        "IndustReal's 12 mm rectangular peg, about 0.11 mm per side",
        {"shape": "box", "width_mm": 11.98, "height_mm": 7.98},
        {"width_mm": 12.2, "height_mm": 8.2},
    ),
]
#: The built-in tasks by name.
BUILTIN: dict[str, Task] = {s["name"]: Task.from_dict(s) for s in _SPECS}


def task_names() -> list[str]:
    return list(BUILTIN)


def load_task(ref: str | Path | Task | None) -> Task:
    """A built-in task by name, a task from a TOML file (a path ending in ``.toml``), or
    ``ref`` itself; None is :data:`DEFAULT_TASK`."""
    if ref is None:
        return BUILTIN[DEFAULT_TASK]
    if isinstance(ref, Task):
        return ref
    text = str(ref)
    if text in BUILTIN:
        return BUILTIN[text]
    if text.endswith(".toml"):
        path = Path(text)
        try:
            data = tomllib.loads(path.read_text())
        except OSError as exc:
            raise InvalidParameter(f"cannot read task file {path}: {exc.strerror}") from None
        except tomllib.TOMLDecodeError as exc:
            raise InvalidParameter(f"{path} is not valid TOML: {exc}") from None
        try:
            return Task.from_dict(data)
        except InvalidParameter as exc:
            raise InvalidParameter(f"{path}: {exc}") from None
    raise InvalidParameter(
        f"unknown task {text!r}; built-in tasks: {', '.join(BUILTIN)}, or a .toml file"
    )
