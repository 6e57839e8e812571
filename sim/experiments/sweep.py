"""Robustness sweeps: a design of cases over the axes of :mod:`sim.experiments.sweep_axes`,
and one case.

A design is a grid (every combination of each axis' values) or ``samples``
seeded random draws from each axis' range; ``fixed`` sets axes that do not
vary. As a plain dict (what the REST API and the CLI's ``--design`` read)::

    {"grid": {"amplitude_mm": {"min": 0.5, "max": 2.0, "num": 4},
              "frequency_hz": [0.5, 1.0, 2.0]},
     "fixed": {"controller": "admittance"}, "seed": 0, "start_s": 0.0}
    {"random": {"amplitude_mm": {"min": 0.5, "max": 2.0},
                "controller": ["admittance", "impedance"]},
     "samples": 200, "seed": 7}

Case ``i`` is a pure function of the design and ``i`` (its random draws come
from ``default_rng([seed, i])``), so a case computes the same anywhere, in any
order; :func:`run_case` is one headless execution of the reference in a cell
that may be reused from case to case (it resets at each start).
"""

from __future__ import annotations

import math
from collections.abc import Callable, Iterator, Mapping
from dataclasses import dataclass, field, replace
from typing import Any

import numpy as np

from sim.cell.core import Cell
from sim.cell.disturbance import Disturbance
from sim.cell.fixture import FixturePose
from sim.control.admittance import AdmittanceConfig
from sim.control.reference import Reference
from sim.errors import InvalidParameter
from sim.evaluation.evaluator import EvaluationConfig
from sim.execution.executor import ExecutionConfig, Executor
from sim.experiments.sweep_axes import (
    AXES,
    Axis,
    CaseSetup,
    Value,
    allowed_axes,
    axis_named,
    grid_values,
    random_range,
)

__all__ = ["MAX_CASES", "Case", "CaseCancelled", "SweepDesign", "error_row", "run_case"]

#: The most cases one design may have.
MAX_CASES = 100_000
#: Onset delay range of a seeded shift [s] (a vibration's is one period).
_SHIFT_DELAY_S = 0.5
_VIBRATION_AXES = ("amplitude_mm", "frequency_hz")
#: Defaults of a vibration when only one of its axes is given: 1 mm, 1 Hz.
_VIBRATION_DEFAULTS = {"amplitude": 1e-3, "frequency": 1.0}


class CaseCancelled(Exception):
    """The caller asked the case to stop (its partial result is dropped)."""


@dataclass(frozen=True, kw_only=True)
class Case:
    """One case of a design.

    Attributes:
        index: its position in the design (0-based); rows are sorted by it.
        params: the values of the swept and fixed axes, by axis name (units in the names).
        seed: the design's seed; start_s: the reference's start [s] (see :class:`SweepDesign`).
    """

    index: int
    params: dict[str, Value]
    seed: int = 0
    start_s: float = 0.0

    def as_dict(self) -> dict[str, Any]:
        return {
            "index": self.index,
            "params": dict(self.params),
            "seed": self.seed,
            "start_s": self.start_s,
        }

    @classmethod
    def from_dict(cls, d: Mapping[str, Any]) -> Case:
        return cls(
            index=int(d["index"]),
            params=dict(d["params"]),
            seed=int(d["seed"]),
            start_s=float(d["start_s"]),
        )

    def _filled(self) -> CaseSetup:
        s = CaseSetup()
        for name, axis in AXES.items():
            value = self.params.get(name, axis.default)
            if value is not None:
                axis.apply(s, value)
        return s

    def fixture_pose(self) -> FixturePose:
        """Where this case puts the jack (the default pose unless a jack axis says)."""
        return FixturePose(**self._filled().fixture)

    def setup(self) -> tuple[Disturbance, ExecutionConfig, list[Callable[[Cell], None]]]:
        """The disturbance, execution config and cell hooks of this case (its jack pose:
        :meth:`fixture_pose`)."""
        s = self._filled()
        d = s.disturbance
        if d.get("kind") == "vibration":
            for key, default in _VIBRATION_DEFAULTS.items():
                d.setdefault(key, default)
        repeat = int(self.params.get("seed", 0))
        if repeat > 0 and d.get("kind") in ("vibration", "shift"):
            span = 1.0 / d["frequency"] if d["kind"] == "vibration" else _SHIFT_DELAY_S
            d["onset"] = float(np.random.default_rng([self.seed, repeat]).uniform(0.0, span))
        config = ExecutionConfig(
            use_admittance=s.use_admittance,
            admittance=replace(AdmittanceConfig(), **s.admittance),
            evaluation=replace(EvaluationConfig(), **s.evaluation),
        )
        return Disturbance(**d), config, s.prepare


def _check_grid_size(raw: Mapping[str, Any]) -> None:
    """Refuse a grid of more than :data:`MAX_CASES` cases before its values are checked
    one by one (a list's length or ``num`` counts; other shapes are judged later)."""
    cases = 1
    for spec in raw.values():
        num = spec.get("num") if isinstance(spec, Mapping) else None
        size = len(spec) if isinstance(spec, list | tuple) else num
        if isinstance(size, int | float) and not isinstance(size, bool) and size >= 1:
            cases *= int(size)
    if cases > MAX_CASES:
        raise InvalidParameter(f"the design has {cases} cases; allowed: 1 to {MAX_CASES}")


@dataclass(frozen=True, kw_only=True)
class SweepDesign:
    """A validated design (build it with :meth:`from_dict`).

    Attributes:
        mode: "grid" or "random".
        axes: grid: each axis' values; random: each axis' ``(min, max)`` or choices.
        samples: random: the number of cases.
        fixed: axes held at one value in every case.
        seed: the design's seed (random draws, seeded onset delays).
        start_s: skip the reference's first ``start_s`` seconds (its free-space
            approach), so that a quick sweep spends its time in contact; 0 runs it whole.
    """

    mode: str
    axes: dict[str, tuple[Value, ...]]
    samples: int = 0
    fixed: dict[str, Value] = field(default_factory=dict)
    seed: int = 0
    start_s: float = 0.0

    @classmethod
    def from_dict(cls, d: Mapping[str, Any]) -> SweepDesign:
        """Parse and validate a design dict (see the module docstring).

        Raises:
            InvalidParameter: no axis, an unknown axis, a value outside its axis'
                range, more than :data:`MAX_CASES` cases, or conflicting axes.
        """
        if not isinstance(d, Mapping):
            raise InvalidParameter("a sweep design must be an object")
        known = {"grid", "random", "samples", "fixed", "seed", "start_s"}
        if extra := sorted(set(d) - known):
            raise InvalidParameter(f"unknown design fields {extra}; allowed: {sorted(known)}")
        if ("grid" in d) == ("random" in d):
            raise InvalidParameter('a design needs exactly one of "grid" or "random"')
        mode = "grid" if "grid" in d else "random"
        raw = d[mode]
        if not isinstance(raw, Mapping) or not raw:
            raise InvalidParameter(
                f"the design's {mode} must name at least one axis; allowed axes: {allowed_axes()}"
            )
        if mode == "grid":
            _check_grid_size(raw)
        parse = grid_values if mode == "grid" else random_range
        axes = {str(k): parse(axis_named(k), v) for k, v in raw.items()}
        fixed_raw = d.get("fixed") or {}
        if not isinstance(fixed_raw, Mapping):
            raise InvalidParameter("fixed must be an object of axis name to one value")
        fixed = {str(k): axis_named(k).check(v) for k, v in fixed_raw.items()}
        if both := sorted(set(axes) & set(fixed)):
            raise InvalidParameter(f"axes {both} are both swept and fixed; choose one")
        names = set(axes) | set(fixed)
        if names & set(_VIBRATION_AXES) and "shift_mm" in names:
            raise InvalidParameter(
                "a case is either a vibration (amplitude_mm, frequency_hz) or a shift "
                "(shift_mm), not both"
            )
        samples = d.get("samples", 0)
        if mode == "random":
            if (
                isinstance(samples, bool)
                or not isinstance(samples, int)
                or not 1 <= samples <= MAX_CASES
            ):
                raise InvalidParameter(
                    f"a random design needs samples in [1, {MAX_CASES}], got {samples!r}"
                )
        elif samples:
            raise InvalidParameter("samples applies to a random design only")
        seed, start_s = d.get("seed", 0), d.get("start_s", 0.0)
        if isinstance(seed, bool) or not isinstance(seed, int) or not 0 <= seed < 2**31:
            raise InvalidParameter(f"seed must be an integer in [0, 2^31), got {seed!r}")
        if isinstance(start_s, bool) or not isinstance(start_s, int | float):
            raise InvalidParameter(f"start_s must be a number of seconds, got {start_s!r}")
        if not (math.isfinite(start_s) and 0.0 <= start_s <= 60.0):
            raise InvalidParameter(f"start_s must be within [0, 60] s, got {start_s}")
        design = cls(
            mode=mode,
            axes=axes,
            samples=int(samples),
            fixed=fixed,
            seed=seed,
            start_s=float(start_s),
        )
        if not 1 <= len(design) <= MAX_CASES:
            raise InvalidParameter(f"the design has {len(design)} cases; allowed: 1 to {MAX_CASES}")
        return design

    def as_dict(self) -> dict[str, Any]:
        """The design as :meth:`from_dict` reads it (grid values listed)."""
        out: dict[str, Any] = {"seed": self.seed, "start_s": self.start_s, "fixed": self.fixed}
        if self.mode == "grid":
            out["grid"] = {k: list(v) for k, v in self.axes.items()}
        else:
            out["random"] = {k: self._range_dict(k, v) for k, v in self.axes.items()}
            out["samples"] = self.samples
        return out

    @staticmethod
    def _range_dict(name: str, spec: tuple[Value, ...]) -> Any:
        numeric = AXES[name].kind != "choice" and len(spec) == 2
        return {"min": spec[0], "max": spec[1]} if numeric else list(spec)

    def __len__(self) -> int:
        if self.mode == "random":
            return self.samples
        return math.prod(len(v) for v in self.axes.values())

    def case(self, index: int) -> Case:
        """Case ``index`` (0 <= index < len(self)), computed on its own."""
        n = len(self)
        if not 0 <= index < n:
            raise InvalidParameter(f"case index must be in [0, {n}), got {index}")
        params: dict[str, Value] = {}
        if self.mode == "grid":
            rest = index
            sizes = [len(v) for v in self.axes.values()]
            for (name, values), later in zip(self.axes.items(), _strides(sizes), strict=True):
                params[name] = values[rest // later]
                rest %= later
        else:
            rng = np.random.default_rng([self.seed, index])
            for name, spec in self.axes.items():
                params[name] = _draw(AXES[name], spec, rng)
        params.update(self.fixed)
        return Case(index=index, params=params, seed=self.seed, start_s=self.start_s)

    def cases(self, indices: Iterator[int] | list[int] | None = None) -> list[Case]:
        """The cases (all, or those of ``indices``), in the order given."""
        return [self.case(i) for i in (range(len(self)) if indices is None else indices)]


def _strides(sizes: list[int]) -> list[int]:
    """Row-major strides: the last axis varies fastest."""
    return [math.prod(sizes[i + 1 :]) for i in range(len(sizes))]


def _draw(axis: Axis, spec: tuple[Value, ...], rng: np.random.Generator) -> Value:
    numeric_range = axis.kind != "choice" and len(spec) == 2 and isinstance(spec[0], int | float)
    if axis.kind == "choice" or not numeric_range:
        return spec[int(rng.integers(len(spec)))]
    lo, hi = float(spec[0]), float(spec[1])
    if axis.kind == "int":
        return int(rng.integers(int(lo), int(hi) + 1))
    value = float(rng.uniform(lo, hi))
    return value if not axis.open_low or value > lo else float(hi)


def _trimmed(reference: Reference, start_s: float) -> Reference:
    """The reference from ``start_s`` on, on its own time base from 0."""
    if start_s <= 0.0:
        return reference
    i = int(np.searchsorted(reference.t, reference.t[0] + start_s))
    if i >= reference.t.shape[0] - 1:
        raise InvalidParameter(
            f"start_s {start_s:g} s is beyond the reference, which lasts {reference.duration:.2f} s"
        )
    t = reference.t[i:]
    return Reference(
        t=t - t[0],
        position=reference.position[i:],
        position_cov=reference.position_cov[i:],
        force=reference.force[i:],
        force_cov=reference.force_cov[i:],
        task=reference.task,
    )


def run_case(
    cell: Cell,
    reference: Reference | Callable[[Cell], Reference],
    case: Case,
    *,
    should_stop: Callable[[], bool] | None = None,
) -> dict[str, Any]:
    """Execute ``reference`` once under ``case``'s setup in ``cell``, headless; the row.

    The jack goes to the case's pose first (:meth:`Case.fixture_pose`; the cell keeps
    it afterwards). ``reference`` is either fixed in the base frame (it stays where it
    was taught, wherever the jack is) or a function of the cell at that pose, e.g.
    ``lambda c: reference_for_cell(model, c)`` (a task-parameterised model moves with
    the jack). A cell's history does not change a row: placing the jack and the
    executor's start reset it.

    Row fields: ``index``, ``params``, ``outcome`` ("success", "stopped", "failed"),
    ``classification`` (most severe after engagement), ``stop_s`` [s] (None without a
    stop), ``stop_reason``, ``peak_force_n`` [N], ``mean_abs_force_n`` (3,) [N] (mean
    |F| per axis over the insertion), ``amplitude_estimate_mm`` [mm],
    ``duration_s`` [s] (simulated), ``final_depth_mm`` [mm], ``error`` (None).

    Raises:
        CaseCancelled: ``should_stop()`` became true (checked every 10 ms of sim time).
    """
    disturbance, config, prepare = case.setup()
    pose = case.fixture_pose()
    if cell.fixture_pose != pose:
        cell.set_fixture_pose(pose)
    for hook in prepare:
        hook(cell)
    ref = reference if isinstance(reference, Reference) else reference(cell)
    session = Executor(cell, _trimmed(ref, case.start_s), config).start(disturbance)
    while not session.tick():
        if should_stop is not None and should_stop():
            raise CaseCancelled(f"case {case.index} cancelled")
    s = session.result().summary
    events: Any = s["events"]
    stop_reason = next((e["reason"] for e in events if e["kind"] == "stop"), None)
    mean_abs: Any = s["avg_abs_force_n"]
    return {
        "index": case.index,
        "params": dict(case.params),
        "outcome": str(s["outcome"]),
        "classification": str(s["classification"]),
        "stop_s": s["stop_s"],
        "stop_reason": stop_reason,
        "peak_force_n": float(s["peak_force_n"]),  # type: ignore[arg-type]
        "mean_abs_force_n": [float(v) for v in mean_abs],
        "amplitude_estimate_mm": float(s["amplitude_estimate_m"]) * 1e3,  # type: ignore[arg-type]
        "duration_s": float(s["duration_s"]),  # type: ignore[arg-type]
        "final_depth_mm": float(s["final_depth_m"]) * 1e3,  # type: ignore[arg-type]
        "error": None,
    }


def error_row(case: Case, reason: str) -> dict[str, Any]:
    """The row of a case that could not run: outcome "error" with the reason."""
    return {
        "index": case.index,
        "params": dict(case.params),
        "outcome": "error",
        "classification": None,
        "stop_s": None,
        "stop_reason": None,
        "peak_force_n": None,
        "mean_abs_force_n": None,
        "amplitude_estimate_mm": None,
        "duration_s": None,
        "final_depth_mm": None,
        "error": reason,
    }
