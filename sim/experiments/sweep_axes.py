"""The axes a robustness sweep can vary, and how each one changes a case's setup.

An axis has a name (its unit in the suffix: ``_mm``, ``_hz``, ``_n``, ``_n_per_m``),
the values it allows, and an ``apply`` that writes its value into a
:class:`CaseSetup` (the disturbance, the execution config, hooks on the cell).
:data:`AXES` is the registry: a new axis is one more entry.

The jack pose axes (``jack_x_mm``, ``jack_y_mm``, ``jack_yaw_deg``: offsets from
the default pose, within the fixture's allowed range of :mod:`sim.cell.fixture`) write
:attr:`CaseSetup.fixture`; :func:`sim.experiments.sweep.run_case` places the jack there before
the reference is taken, so a task-parameterised model moves with the jack and a
plain one stays where it was taught. Other cell changes go in
:attr:`CaseSetup.prepare` (hooks run after the cell's reset, before the run).
"""

from __future__ import annotations

import math
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field
from typing import Any, Literal

import numpy as np

from sim.cell.core import Cell
from sim.cell.fixture import XY_RANGE, YAW_RANGE
from sim.errors import InvalidParameter
from sim.evaluation.config import STOP_LIMITS

Value = float | int | str


@dataclass(kw_only=True)
class CaseSetup:
    """What a case changes, filled in by the axes (mutable while it is built).

    Attributes:
        disturbance: keyword arguments of :class:`~sim.cell.disturbance.Disturbance`
            (SI units: ``amplitude`` / ``shift`` [m], ``frequency`` [Hz], ``onset`` [s]).
        admittance: keyword arguments that replace fields of the
            :class:`~sim.control.admittance.AdmittanceConfig`.
        evaluation: keyword arguments that replace fields of the
            :class:`~sim.evaluation.config.EvaluationConfig`.
        use_admittance: False runs impedance only.
        fixture: keyword arguments of :class:`~sim.cell.fixture.FixturePose` (``x``, ``y``
            [m], ``yaw`` [rad]: offsets from the default pose); missing keys are 0.
        prepare: hooks on the cell, run after its reset and before the run.
    """

    disturbance: dict[str, Any] = field(default_factory=dict)
    fixture: dict[str, float] = field(default_factory=dict)
    admittance: dict[str, Any] = field(default_factory=dict)
    evaluation: dict[str, Any] = field(default_factory=dict)
    use_admittance: bool = True
    prepare: list[Callable[[Cell], None]] = field(default_factory=list)


@dataclass(frozen=True, kw_only=True)
class Axis:
    """One sweepable parameter.

    Attributes:
        name: the axis' name in a design (unit in the suffix).
        unit: its unit, for messages and plots.
        kind: "float" (a closed range ``[low, high]``, or open at ``low`` when
            ``open_low``), "int" (integers in the range) or "choice" (one of ``choices``).
        default: the value a case has when the design neither sweeps nor fixes the axis
            (None: the axis does not apply then).
        apply: writes a value into a :class:`CaseSetup`.
    """

    name: str
    unit: str
    description: str
    apply: Callable[[CaseSetup, Any], None]
    kind: Literal["float", "int", "choice"] = "float"
    low: float = 0.0
    high: float = 0.0
    open_low: bool = False
    choices: tuple[str, ...] = ()
    default: Value | None = None

    def allowed(self) -> str:
        """The allowed values, in words ("in (0, 5] mm", "one of [...]")."""
        if self.kind == "choice":
            return f"one of {list(self.choices)}"
        if self.kind == "int":
            return f"an integer in [{int(self.low)}, {int(self.high)}]"
        lo = "(" if self.open_low else "["
        return f"in {lo}{self.low:g}, {self.high:g}] {self.unit}".rstrip()

    def check(self, value: object) -> Value:
        """``value`` as this axis' type, or :class:`InvalidParameter` saying what is allowed."""
        if self.kind == "choice":
            if value not in self.choices:
                raise InvalidParameter(f"{self.name} must be {self.allowed()}, got {value!r}")
            return str(value)
        if isinstance(value, bool) or not isinstance(value, int | float | np.number):
            raise InvalidParameter(
                f"{self.name} must be a number ({self.allowed()}), got {value!r}"
            )
        v = float(value)
        if self.kind == "int" and v != round(v):
            raise InvalidParameter(
                f"{self.name} must be an integer ({self.allowed()}), got {value!r}"
            )
        low_ok = v > self.low if self.open_low else v >= self.low
        if not (np.isfinite(v) and low_ok and v <= self.high):
            raise InvalidParameter(f"{self.name} must be {self.allowed()}, got {value!r}")
        return int(round(v)) if self.kind == "int" else v


def _vibration(key: str, scale: float) -> Callable[[CaseSetup, Any], None]:
    def apply(setup: CaseSetup, value: Any) -> None:
        setup.disturbance["kind"] = "vibration"
        setup.disturbance[key] = float(value) * scale

    return apply


def _shift(setup: CaseSetup, value: Any) -> None:
    setup.disturbance["kind"] = "shift" if value != 0 else setup.disturbance.get("kind", "none")
    setup.disturbance["shift"] = float(value) * 1e-3


def _controller(setup: CaseSetup, value: Any) -> None:
    setup.use_admittance = value == "admittance"


def _k_adm(setup: CaseSetup, value: Any) -> None:
    setup.admittance["k_adm"] = (float(value),) * 3


def _admittance_field(key: str) -> Callable[[CaseSetup, Any], None]:
    def apply(setup: CaseSetup, value: Any) -> None:
        setup.admittance[key] = float(value)

    return apply


def _stop_limit(name: str, description: str) -> Axis:
    """The axis of one of the safety stop's limits (:data:`STOP_LIMITS`)."""
    lim = STOP_LIMITS[name]

    def apply(setup: CaseSetup, value: Any) -> None:
        setup.evaluation[lim.field] = float(value) * lim.scale

    return Axis(
        name=name,
        unit=lim.unit,
        low=lim.low,
        high=lim.high,
        apply=apply,
        description=description,
    )


def _jack(key: str, scale: float) -> Callable[[CaseSetup, Any], None]:
    def apply(setup: CaseSetup, value: Any) -> None:
        setup.fixture[key] = float(value) * scale

    return apply


def _jack_offset(key: str, description: str) -> Axis:
    """The axis ``jack_<key>_mm``: the jack's offset along base ``key`` (x, y) [mm],
    within the fixture's range."""
    span = round(XY_RANGE * 1e3, 9)
    return Axis(
        name=f"jack_{key}_mm",
        unit="mm",
        low=-span,
        high=span,
        apply=_jack(key, 1e-3),
        description=description,
    )


def _seed(setup: CaseSetup, value: Any) -> None:
    del setup, value  # applied by sim.experiments.sweep (the onset delay needs the design's seed)


#: Every axis a design may name, by name.
AXES: dict[str, Axis] = {
    a.name: a
    for a in (
        Axis(
            name="amplitude_mm",
            unit="mm",
            low=0.0,
            high=5.0,
            open_low=True,
            apply=_vibration("amplitude", 1e-3),
            description="fixture vibration amplitude along Y (default 1 mm with a frequency axis)",
        ),
        Axis(
            name="frequency_hz",
            unit="Hz",
            low=0.0,
            high=5.0,
            open_low=True,
            apply=_vibration("frequency", 1.0),
            description="fixture vibration frequency (default 1 Hz with an amplitude axis)",
        ),
        Axis(
            name="shift_mm",
            unit="mm",
            low=-10.0,
            high=10.0,
            apply=_shift,
            description="step shift of the fixture along Y once the plug is engaged",
        ),
        Axis(
            name="controller",
            unit="",
            kind="choice",
            choices=("admittance", "impedance"),
            default="admittance",
            apply=_controller,
            description="admittance control, or impedance only (the baseline)",
        ),
        Axis(
            name="k_adm_n_per_m",
            unit="N/m",
            low=0.0,
            high=1000.0,
            apply=_k_adm,
            description="K_adm of eq. (3), the same on x, y, z (default 100)",
        ),
        Axis(
            name="rc",
            unit="",
            low=0.0,
            high=5.0,
            apply=_admittance_field("rc"),
            description="the admittance weight R_c without a disturbance (default 1)",
        ),
        Axis(
            name="rc_vibration",
            unit="",
            low=0.0,
            high=5.0,
            apply=_admittance_field("rc_vibration"),
            description="R_c on an axis classified as vibration (default 0.5)",
        ),
        Axis(
            name="rc_translation",
            unit="",
            low=0.0,
            high=5.0,
            apply=_admittance_field("rc_translation"),
            description="R_c on an axis classified as translation (default 0.3)",
        ),
        _stop_limit("force_limit_n", "the safety stop's force limit (default 25 N)"),
        _stop_limit(
            "amplitude_limit_mm",
            "vibration amplitude at or below which a run never stops (default 1)",
        ),
        _stop_limit(
            "amplitude_band_mm",
            "resolution band above the amplitude limit: a run always stops at limit + band "
            "(default 0.2, the jack's clearance)",
        ),
        _jack_offset(
            "x",
            "jack offset along base X from its default pose (a task-parameterised model "
            "moves with the jack; a plain one stays where it was taught)",
        ),
        _jack_offset("y", "jack offset along base Y from its default pose"),
        Axis(
            name="jack_yaw_deg",
            unit="deg",
            low=-round(math.degrees(YAW_RANGE), 9),
            high=round(math.degrees(YAW_RANGE), 9),
            apply=_jack("yaw", math.pi / 180.0),
            description="jack yaw about base +z through its mouth, from its default pose "
            "(vibration and shift act along the turned slide)",
        ),
        Axis(
            name="seed",
            unit="",
            kind="int",
            low=0,
            high=2**31 - 1,
            apply=_seed,
            description="repeat seed: 0 is the nominal case; s > 0 delays the disturbance's "
            "onset by a seeded fraction of its period (vibration) or of 0.5 s (shift)",
        ),
    )
}


def allowed_axes() -> str:
    """Every axis and its values, in words (for error messages)."""
    return "; ".join(f"{a.name}: {a.allowed()}" for a in AXES.values())


#: The most values one grid axis may list or generate.
MAX_AXIS_VALUES = 10_000


def axis_named(name: object) -> Axis:
    """The axis ``name``; an unknown name is refused with every axis allowed."""
    if not isinstance(name, str) or name not in AXES:
        raise InvalidParameter(f"unknown axis {name!r}; allowed axes: {allowed_axes()}")
    return AXES[name]


def grid_values(axis: Axis, spec: object) -> tuple[Value, ...]:
    """A grid axis' values: a list, or ``{"min", "max", "num"}`` (evenly spaced)."""
    if isinstance(spec, Mapping):
        if axis.kind == "choice" or set(spec) != {"min", "max", "num"}:
            raise InvalidParameter(
                f"grid axis {axis.name} takes a list of values"
                + ("" if axis.kind == "choice" else ' or {"min", "max", "num"}')
                + f"; got {dict(spec)!r}"
            )
        num = spec["num"]
        if isinstance(num, float) and num.is_integer():
            num = int(num)  # JSON's 9.0 is the integer 9
        if isinstance(num, bool) or not isinstance(num, int) or not 1 <= num <= MAX_AXIS_VALUES:
            raise InvalidParameter(f"{axis.name}: num must be an integer in [1, {MAX_AXIS_VALUES}]")
        lo, hi = axis.check(spec["min"]), axis.check(spec["max"])
        values = [float(v) for v in np.linspace(float(lo), float(hi), num)]
    elif isinstance(spec, list | tuple):
        values = list(spec)
    else:
        raise InvalidParameter(f"grid axis {axis.name} takes a list of values, got {spec!r}")
    if not 1 <= len(values) <= MAX_AXIS_VALUES:
        raise InvalidParameter(
            f"grid axis {axis.name} needs 1 to {MAX_AXIS_VALUES} values, got {len(values)}"
        )
    return tuple(axis.check(v) for v in values)


def random_range(axis: Axis, spec: object) -> tuple[Value, ...]:
    """A random axis' range ``(min, max)`` (numbers) or its choices (a list)."""
    if isinstance(spec, Mapping) and axis.kind != "choice":
        if set(spec) != {"min", "max"}:
            raise InvalidParameter(
                f'random axis {axis.name} takes {{"min", "max"}} or a list, got {dict(spec)!r}'
            )
        lo, hi = axis.check(spec["min"]), axis.check(spec["max"])
        if float(hi) < float(lo):
            raise InvalidParameter(f"{axis.name}: max must be >= min, got {lo}..{hi}")
        return (lo, hi)
    if isinstance(spec, list | tuple) and spec:
        return tuple(axis.check(v) for v in spec)
    raise InvalidParameter(f"random axis {axis.name} takes a non-empty list of values or a range")
