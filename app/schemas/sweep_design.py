"""The JSON Schema of a sweep's design, generated from the axis registry.

Every rule on one value is here (an axis' name, its range or choices, a grid
list's length, a ``{min, max, num}``'s ``num``), and ``oneOf`` says that a design
is a grid (no ``samples``) or a random design (with ``samples``), never both or
neither. :meth:`sim.experiments.sweep.SweepDesign.from_dict` checks the same
again and the rules across fields that JSON Schema cannot say (documented on
:class:`app.schemas.sweeps.SweepIn`).
"""

from __future__ import annotations

from typing import Any

from sim.experiments.sweep_axes import AXES, MAX_AXIS_VALUES, Axis

__all__ = ["DESIGN_ONE_OF", "FIXED_SCHEMA", "GRID_SCHEMA", "RANDOM_SCHEMA"]


def _value(axis: Axis) -> dict[str, Any]:
    """One value of ``axis``."""
    if axis.kind == "choice":
        return {"enum": list(axis.choices)}
    low = {"exclusiveMinimum" if axis.open_low else "minimum": axis.low}
    kind = "integer" if axis.kind == "int" else "number"
    return {"type": kind, **low, "maximum": axis.high}


def _listed(axis: Axis, most: int | None = None) -> dict[str, Any]:
    out = {"type": "array", "items": _value(axis), "minItems": 1}
    return out if most is None else {**out, "maxItems": most}


def _grid_axis(axis: Axis) -> dict[str, Any]:
    """A grid axis: a list of values, or ``{min, max, num}`` evenly spaced (numbers only)."""
    if axis.kind == "choice":
        return _listed(axis, MAX_AXIS_VALUES)
    spaced = {
        "type": "object",
        "required": ["min", "max", "num"],
        "additionalProperties": False,
        "properties": {
            "min": _value(axis),
            "max": _value(axis),
            "num": {"type": "integer", "minimum": 1, "maximum": MAX_AXIS_VALUES},
        },
    }
    return {"oneOf": [_listed(axis, MAX_AXIS_VALUES), spaced]}


def _random_axis(axis: Axis) -> dict[str, Any]:
    """A random axis: ``{min, max}`` (numbers) or a list of values to draw from."""
    if axis.kind == "choice":
        return _listed(axis)
    ranged = {
        "type": "object",
        "required": ["min", "max"],
        "additionalProperties": False,
        "properties": {"min": _value(axis), "max": _value(axis)},
    }
    return {"oneOf": [_listed(axis), ranged]}


def _axes(spec: Any, *, least: int) -> dict[str, Any]:
    """An object of axis name to ``spec(axis)``, with at least ``least`` axes, or null."""
    obj = {
        "type": "object",
        "minProperties": least,
        "additionalProperties": False,
        "properties": {name: spec(axis) for name, axis in AXES.items()},
    }
    return {"anyOf": [obj, {"type": "null"}]}


GRID_SCHEMA = _axes(_grid_axis, least=1)
RANDOM_SCHEMA = _axes(_random_axis, least=1)
FIXED_SCHEMA = _axes(_value, least=0)

_NULL = {"type": "null"}
#: A grid (an object, no random, no samples) or a random design (an object, samples).
DESIGN_ONE_OF: list[dict[str, Any]] = [
    {
        "title": "grid",
        "required": ["grid"],
        "properties": {"grid": {"type": "object"}, "random": _NULL, "samples": _NULL},
    },
    {
        "title": "random",
        "required": ["random", "samples"],
        "properties": {"random": {"type": "object"}, "grid": _NULL, "samples": {"type": "integer"}},
    },
]
