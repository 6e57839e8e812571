"""Reading a task specification (:mod:`sim.cell.task`'s format) into a task's fields:
every field checked against its range, one :class:`InvalidParameter` naming the field
and what is allowed for anything else; and the task's success and plan."""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import asdict, dataclass, replace
from typing import Any

from sim.cell.geometry import CellGeometry
from sim.errors import InvalidParameter

__all__ = ["ComplianceSpec", "PlanSpec", "SuccessSpec", "parse"]

_NAME_CHARS = set("abcdefghijklmnopqrstuvwxyz0123456789_-")


@dataclass(frozen=True, kw_only=True)
class SuccessSpec:
    """Success: full depth within ``depth_tolerance`` [m], the tip within
    ``lateral_tolerance`` [m] of the hole's axis, and the latch engaged where there is one."""

    depth_tolerance: float = 0.001
    lateral_tolerance: float = 0.002


@dataclass(frozen=True, kw_only=True)
class PlanSpec:
    """The scripted demonstrator's plan: the approach's goal above the mouth (lo, hi)
    [m] and the base speeds [m/s] through the chamfer, the body, the last 2 mm."""

    approach_height: tuple[float, float] = (0.008, 0.015)
    entry_speed: float = 0.003
    body_speed: float = 0.006
    seat_speed: float = 0.003


@dataclass(frozen=True, kw_only=True)
class ComplianceSpec:
    """How the arm holds the part across the insertion while it executes, from the part's
    engagement on (x and y of the base frame; along z, and on the approach, the paper's
    values stay). ``damping_ratio``: the inner impedance's, its damping
    ``2 ratio sqrt(K m)`` with the arm's apparent mass m of 2.5 kg.
    ``admittance_damping``: the admittance's D of eq. (4) [N s/m].

    Damping in the inner loop resists every motion of the part, so a vibrating jack must
    drag it: the contact force grows with the vibration's speed. Damping in the
    admittance only shapes how fast the offset follows the force error. The defaults move
    damping from the first to the second; RJ45 keeps the paper's (1.0 and 5 N s/m),
    its latch tab pressing the plug to one wall."""

    damping_ratio: float = 0.55
    admittance_damping: float = 30.0


_SECTIONS = {"name", "description", "part", "hole", "latch", "detent", "success", "plan"}
_SECTIONS |= {"friction", "fixture", "compliance"}


def _num(sec: Mapping[str, Any], where: str, key: str, lo: float, hi: float, default=None):
    v = sec.get(key, default)
    if v is None:
        raise InvalidParameter(f"{where}.{key} is required ({lo:g} to {hi:g})")
    if isinstance(v, bool) or not isinstance(v, int | float) or not math.isfinite(v):
        raise InvalidParameter(f"{where}.{key} must be a number, got {v!r}")
    if not lo <= float(v) <= hi:
        raise InvalidParameter(f"{where}.{key} must be within [{lo:g}, {hi:g}], got {v:g}")
    return float(v)


def _section(
    d: Mapping[str, Any], key: str, allowed: set[str], required: bool = False
) -> Mapping[str, Any]:
    """The table ``d[key]`` ({} where absent and not ``required``), its fields checked."""
    sec = d.get(key)
    if sec is None:
        if required:
            raise InvalidParameter(f"[{key}] is required")
        return {}
    if not isinstance(sec, Mapping):
        raise InvalidParameter(f"[{key}] must be a table of fields, got {type(sec).__name__}")
    unknown = set(sec) - allowed
    if unknown:
        raise InvalidParameter(
            f"[{key}] has unknown field(s) {sorted(unknown)}; allowed: {sorted(allowed)}"
        )
    return sec


def parse(d: Mapping[str, Any]) -> dict[str, Any]:
    """The fields of the task the specification ``d`` describes (``Task(**fields)``)."""
    if not isinstance(d, Mapping):
        raise InvalidParameter(f"a task specification must be a table, got {type(d).__name__}")
    unknown = set(d) - _SECTIONS
    if unknown:
        raise InvalidParameter(f"unknown field(s) {sorted(unknown)}; allowed: {sorted(_SECTIONS)}")
    name = d.get("name")
    if not isinstance(name, str) or not 1 <= len(name) <= 40 or set(name) - _NAME_CHARS:
        raise InvalidParameter(
            f"name must be 1-40 characters of a-z, 0-9, '_' and '-', got {name!r}"
        )
    desc = d.get("description", "")
    if not isinstance(desc, str) or len(desc) > 200:
        raise InvalidParameter("description must be a string of at most 200 characters")
    part_keys = {"shape", "width_mm", "height_mm", "diameter_mm", "length_mm", "chamfer_mm"}
    part = _section(d, "part", part_keys | {"mass_g"}, required=True)
    shape = part.get("shape", "box")
    if shape not in ("box", "cylinder"):
        raise InvalidParameter(f"part.shape must be 'box' or 'cylinder', got {shape!r}")
    if shape == "cylinder":
        if "width_mm" in part or "height_mm" in part:
            raise InvalidParameter("a cylinder part takes part.diameter_mm, not width/height")
        width = height = _num(part, "part", "diameter_mm", 1.0, 40.0)
    else:
        if "diameter_mm" in part:
            raise InvalidParameter("a box part takes part.width_mm and part.height_mm")
        width = _num(part, "part", "width_mm", 1.0, 40.0)
        height = _num(part, "part", "height_mm", 1.0, 40.0)
    length = _num(part, "part", "length_mm", 5.0, 60.0)
    p_chamfer = _num(part, "part", "chamfer_mm", 0.0, 5.0, 0.0)
    if p_chamfer >= 0.5 * min(width, height):
        raise InvalidParameter(
            f"part.chamfer_mm ({p_chamfer:g}) must be less than half the part's smaller "
            f"side ({0.5 * min(width, height):g} mm)"
        )
    mass = _num(part, "part", "mass_g", 1.0, 500.0, 10.0)
    hole_keys = {"clearance_mm", "width_mm", "height_mm", "diameter_mm", "depth_mm"}
    hole = _section(d, "hole", hole_keys | {"chamfer_mm", "wall_mm"}, required=True)
    cx, cy = _clearances(hole, shape, width, height)
    depth = _num(hole, "hole", "depth_mm", 3.0, 40.0)
    if depth >= length - 2.0:
        raise InvalidParameter(
            f"hole.depth_mm ({depth:g}) must be at least 2 mm shorter than the part ({length:g} mm)"
        )
    h_chamfer = _num(hole, "hole", "chamfer_mm", 0.0, 5.0, 1.0)
    wall = _num(hole, "hole", "wall_mm", 1.0, 10.0, 3.0)
    friction = _num(d, "task", "friction", 0.0, 2.0, 0.3)
    fixture = _section(d, "fixture", {"mass_kg", "travel_mm"})
    base = CellGeometry()
    geo: dict[str, Any] = {
        "plug_shape": shape,
        "plug_width": width * 1e-3,
        "plug_height": height * 1e-3,
        "plug_length": length * 1e-3,
        "plug_chamfer": p_chamfer * 1e-3,
        "plug_mass": mass * 1e-3,
        "clearance": cx * 1e-3,
        "clearance_y": None if cy == cx else cy * 1e-3,
        "depth": depth * 1e-3,
        "chamfer": h_chamfer * 1e-3,
        "wall": wall * 1e-3,
        "friction": friction,
        "fixture_mass": _num(fixture, "fixture", "mass_kg", 0.2, 20.0, base.fixture_mass),
        "fixture_travel": 1e-3
        * _num(fixture, "fixture", "travel_mm", 2.0, 40.0, base.fixture_travel * 1e3),
        "latch": False,
    }
    geo.update(_latch(d, shape, depth))
    geo.update(_detent(d, depth, cy))
    success = _section(d, "success", {"depth_tolerance_mm", "lateral_tolerance_mm"})
    plan = _section(d, "plan", {"approach_height_mm", *(f"{k}_speed_mm_s" for k in _SPEEDS)})
    return dict(
        name=name,
        description=desc,
        geometry=CellGeometry(**geo),
        success=SuccessSpec(
            depth_tolerance=1e-3 * _num(success, "success", "depth_tolerance_mm", 0.1, 5.0, 1.0),
            lateral_tolerance=1e-3
            * _num(success, "success", "lateral_tolerance_mm", 0.1, 5.0, 2.0),
        ),
        plan=_plan(plan),
        compliance=_compliance(d),
        spec=_plain(d),
    )


def _compliance(d: Mapping[str, Any]) -> ComplianceSpec:
    sec = _section(d, "compliance", {"damping_ratio", "admittance_damping_n_s_per_m"})
    base = ComplianceSpec()
    return ComplianceSpec(
        damping_ratio=_num(sec, "compliance", "damping_ratio", 0.2, 2.0, base.damping_ratio),
        admittance_damping=_num(
            sec, "compliance", "admittance_damping_n_s_per_m", 1.0, 200.0, base.admittance_damping
        ),
    )


_SPEEDS = ("entry", "body", "seat")


def _clearances(hole: Mapping[str, Any], shape: str, width: float, height: float):
    given = [k for k in ("clearance_mm", "width_mm", "height_mm", "diameter_mm") if k in hole]
    if "clearance_mm" in hole:
        if len(given) > 1:
            raise InvalidParameter(f"hole takes clearance_mm or the opening, not both: {given}")
        c = _num(hole, "hole", "clearance_mm", 0.0, 2.0)
        return c, c
    if shape == "cylinder":
        dia = _num(hole, "hole", "diameter_mm", 1.0, 44.0)
        if dia <= width:
            raise InvalidParameter(
                f"the part does not fit its hole: diameter {width:g} mm, hole {dia:g} mm"
            )
        return (dia - width) / 2, (dia - width) / 2
    w = _num(hole, "hole", "width_mm", 1.0, 44.0)
    h = _num(hole, "hole", "height_mm", 1.0, 44.0)
    if w <= width or h <= height:
        raise InvalidParameter(
            f"the part does not fit its hole: part {width:g} x {height:g} mm, "
            f"opening {w:g} x {h:g} mm"
        )
    cx, cy = (w - width) / 2, (h - height) / 2
    if max(cx, cy) > 2.0:
        raise InvalidParameter(f"a clearance per side must be at most 2 mm, got {max(cx, cy):g}")
    return cx, cy


_LATCH_FIELDS = {
    "tab_width_mm": ("tab_width", 1e-3, 0.5, 10.0),
    "tab_length_mm": ("tab_length", 1e-3, 2.0, 30.0),
    "tab_thickness_mm": ("tab_thickness", 1e-3, 0.2, 2.0),
    "hinge_height_mm": ("tab_hinge_height", 1e-3, 0.5, 10.0),
    "rest_deg": ("tab_rest_deg", 1.0, 1.0, 30.0),
    "max_deg": ("tab_max_deg", 1.0, 2.0, 45.0),
    "stiffness_nm_per_rad": ("tab_stiffness", 1.0, 0.01, 5.0),
    "lip_mm": ("lip", 1e-3, 0.5, 5.0),
    "recess_mm": ("recess", 1e-3, 0.5, 5.0),
}


def _latch(d: Mapping[str, Any], shape: str, depth_mm: float) -> dict[str, Any]:
    if "latch" not in d:
        return {}
    sec = _section(d, "latch", set(_LATCH_FIELDS))
    if shape != "box":
        raise InvalidParameter("a latch needs a box part (its tab sits on the part's +y face)")
    base = asdict(CellGeometry())
    out: dict[str, Any] = {"latch": True}
    for key, (attr, scale, lo, hi) in _LATCH_FIELDS.items():
        out[attr] = scale * _num(sec, "latch", key, lo, hi, base[attr] / scale)
    g = replace(CellGeometry(), **out)
    if g.latch_depth * 1e3 > depth_mm:
        raise InvalidParameter(
            f"the latch clicks at {g.latch_depth * 1e3:.2f} mm, deeper than the hole "
            f"({depth_mm:g} mm): shorten the tab or deepen the hole"
        )
    return out


def _detent(d: Mapping[str, Any], depth_mm: float, cy_mm: float) -> dict[str, Any]:
    if "detent" not in d:
        return {}
    sec = _section(d, "detent", {"depth_mm", "interference_mm", "stiffness_n_per_mm"})
    at = _num(sec, "detent", "depth_mm", 1.0, depth_mm - 0.5)
    return {
        "detent_depth": at * 1e-3,
        "detent_interference": 1e-3 * _num(sec, "detent", "interference_mm", 0.01, 0.5, 0.1),
        "detent_stiffness": 1e3 * _num(sec, "detent", "stiffness_n_per_mm", 1.0, 200.0, 20.0),
    }


def _plan(sec: Mapping[str, Any]) -> PlanSpec:
    base = PlanSpec()
    h = sec.get("approach_height_mm")
    if h is None:
        height = base.approach_height
    else:
        ok = isinstance(h, list | tuple) and len(h) == 2
        ok = ok and all(isinstance(v, int | float) and not isinstance(v, bool) for v in h)
        if not ok or not 3.0 <= h[0] <= h[1] <= 50.0:
            raise InvalidParameter(
                f"plan.approach_height_mm must be [lo, hi] with 3 <= lo <= hi <= 50, got {h!r}"
            )
        height = (h[0] * 1e-3, h[1] * 1e-3)
    speeds = {
        f"{k}_speed": 1e-3
        * _num(sec, "plan", f"{k}_speed_mm_s", 0.5, 20.0, getattr(base, f"{k}_speed") * 1e3)
        for k in _SPEEDS
    }
    return PlanSpec(approach_height=height, **speeds)


def _plain(d: Mapping[str, Any]) -> dict[str, Any]:
    return {k: _plain(v) if isinstance(v, Mapping) else v for k, v in d.items()}
