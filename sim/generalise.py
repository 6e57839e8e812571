"""Generalisation to new jack poses: a model at a cell's jack, and the experiment.

:func:`reference_for_cell` turns a learned model into the reference for a
cell as it stands: a task-parameterised model (learned with the
demonstrations' frames, :meth:`sim.demonstration.Demonstration.frames`) is
moved to the cell's situation ``{"start": the TCP's home pose, "jack":
cell.jack_frame()}``; a plain model is used as it is. Either way the reference
carries the model's orientation (the TP model's follows the jack).

:func:`generalise_experiment` teaches N scripted demonstrations at K jack
poses, learns a TP model and a plain model from the same demonstrations, and
executes both at M new poses. The taught poses spread over the taught range
(x, y within +-``taught_xy``, yaw within +-``taught_yaw``): each axis takes
the K evenly spaced levels from -range to +range (K = 1: the centre), in a
seeded order per axis (a Latin square), so for K >= 2 they span the whole
range. The new poses: ``inside`` drawn uniformly within the taught range,
``outside`` drawn uniformly within ``outside_factor`` times it with at least
one axis beyond it. A row is *inside* when its pose lies within the box
spanned by the taught poses' x, y and yaw, per axis (bounds included).
"""

from __future__ import annotations

import math
import threading
from collections.abc import Callable, Sequence
from concurrent.futures import ThreadPoolExecutor
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from learning import Frame as TaskFrame
from learning import LearnConfig, LearnedModel, LearningError, learn
from sim.cell import Cell
from sim.demonstration import Demonstration
from sim.demonstrator import synthesize
from sim.errors import InvalidParameter
from sim.execution import ExecutionConfig, ExecutionResult, Executor
from sim.fixture import XY_RANGE, YAW_RANGE, FixturePose
from sim.kinematics import R_DOWN
from sim.reference import Reference

__all__ = [
    "FRAME_NAMES",
    "GeneraliseConfig",
    "cell_situation",
    "demo_situations",
    "generalise_experiment",
    "learn_models",
    "model_for_cell",
    "new_poses",
    "reference_for_cell",
    "taught_box",
    "taught_poses",
    "varying_frames",
]

#: The frames a cell provides, named as :meth:`Demonstration.frames` names them.
FRAME_NAMES = ("start", "jack")
MODELS = ("tp", "plain")
Progress = Callable[[float], None]
_SLACK = 1e-9
#: A frame "varies" between demonstrations beyond these: origin [m], rotation entries.
_FRAME_TOL_M = 1e-3
_FRAME_TOL_ROT = math.radians(1.0)


def _task_frame(rotation: np.ndarray, origin: np.ndarray) -> TaskFrame:
    return TaskFrame(rotation=np.asarray(rotation, np.float64), origin=np.asarray(origin))


def cell_situation(cell: Cell) -> dict[str, TaskFrame]:
    """The cell's frames for a TP model: ``"start"``, the TCP's home pose (where
    :meth:`Cell.reset` puts it: ``home_position``, ``R_DOWN``), and ``"jack"``,
    :meth:`Cell.jack_frame` at the jack's current pose."""
    jack = cell.jack_frame()
    return {
        "start": _task_frame(R_DOWN, cell.home_position),
        "jack": _task_frame(jack.rotation, jack.origin),
    }


def demo_situations(demos: Sequence[Demonstration]) -> list[dict[str, TaskFrame]]:
    """Each demonstration's frames (:meth:`Demonstration.frames`) as :class:`learning.Frame`."""
    return [{k: _task_frame(f.rotation, f.origin) for k, f in d.frames().items()} for d in demos]


def model_for_cell(model: LearnedModel, cell: Cell) -> LearnedModel:
    """A TP model moved to the cell's situation (the frames of :func:`cell_situation`
    that it was taught in: ``start`` and/or ``jack``); a plain model as it is.

    Raises:
        InvalidParameter: the model names a frame the cell does not provide.
    """
    names = tuple(getattr(model, "frame_names", ()))
    if not names:
        return model
    unknown = sorted(set(names) - set(FRAME_NAMES))
    if unknown:
        raise InvalidParameter(
            f"the model was taught in frames {list(names)}, but a cell provides only "
            f"{list(FRAME_NAMES)} (no {unknown}); learn with the demonstrations' frames()"
        )
    here = cell_situation(cell)
    try:
        return model.at({n: here[n] for n in names})
    except LearningError as exc:
        raise InvalidParameter(f"cannot move the model to the cell's jack: {exc}") from exc


def reference_for_cell(model: LearnedModel, cell: Cell) -> Reference:
    """The reference to execute ``model`` in ``cell`` at its jack's pose, at the cell's
    control period, with the model's orientation (see :func:`model_for_cell`)."""
    return Reference.from_model(model_for_cell(model, cell), dt=cell.config.timestep)


def varying_frames(situations: Sequence[dict[str, TaskFrame]]) -> list[str]:
    """Names of the frames that differ between the demonstrations (origin by more than
    1 mm or rotation by more than 1 deg from the first's), ``"jack"`` always.

    A frame that is the same in every demonstration (the scripted demonstrator always
    starts at home) says nothing about how the task changes, and it hurts: TP-GMM's
    EM lets a component specialise on the demonstrations at one taught pose, tight in
    that frame, and the product then pulls the reference towards that pose (with 6
    scripted demonstrations at 3 poses, 12 components, "start" + "jack": 1 to 13 mm
    off the jack's axis inside the jack at new poses; "jack" alone: 0.2 mm).
    """
    first = situations[0]
    keep = []
    for name in first:
        f0 = first[name]
        moved = any(
            np.linalg.norm(s[name].origin - f0.origin) > _FRAME_TOL_M
            or np.abs(s[name].rotation - f0.rotation).max() > _FRAME_TOL_ROT
            for s in situations[1:]
        )
        if moved or name == "jack":
            keep.append(name)
    return keep


def learn_models(
    demos: Sequence[Demonstration], config: LearnConfig | None = None
) -> dict[str, LearnedModel]:
    """``{"tp": learned with the demonstrations' frames that vary (:func:`varying_frames`),
    "plain": learned without frames}``, from the same demonstrations."""
    situations = demo_situations(demos)
    names = varying_frames(situations)
    frames = [{n: s[n] for n in names} for s in situations]
    return {
        "tp": learn(list(demos), config=config, frames=frames),
        "plain": learn(list(demos), config=config),
    }


# -- poses --------------------------------------------------------------------


def _pose(a: np.ndarray) -> FixturePose:
    return FixturePose(x=float(a[0]), y=float(a[1]), yaw=float(a[2]))


def taught_poses(count: int, seed: int, *, xy: float, yaw: float) -> list[FixturePose]:
    """``count`` poses spread over x, y within +-``xy`` [m] and yaw within +-``yaw`` [rad].

    Per axis the evenly spaced levels from -range to +range (one pose: the centre), in
    a seeded order (x increasing): of 64 seeded orders, the one whose x, y spread most
    (largest determinant of their covariance; the first of equals). Poses on a line
    in x, y would tell a TP model that every jack stands on that line.
    """
    levels = np.linspace(-1.0, 1.0, count) if count > 1 else np.zeros(1)
    rng = np.random.default_rng((int(seed) & 0xFFFFFFFFFFFFFFFF, 2))
    best, best_det = None, -1.0
    for _ in range(64):
        y, w = rng.permutation(levels), rng.permutation(levels)
        det = float(np.linalg.det(np.cov(np.stack([levels, y])))) if count > 2 else 0.0
        if det > best_det + 1e-12:
            best, best_det = (y, w), det
    assert best is not None
    cols = np.stack([levels, *best], axis=1) * np.array([xy, xy, yaw])
    return [_pose(c) for c in cols]


def new_poses(
    inside: int, outside: int, seed: int, *, xy: float, yaw: float, factor: float
) -> list[FixturePose]:
    """``inside`` poses uniform within +-(xy, xy, yaw), then ``outside`` poses uniform
    within ``factor`` times that with at least one axis beyond it (seeded)."""
    rng = np.random.default_rng((int(seed) & 0xFFFFFFFFFFFFFFFF, 3))
    half = np.array([xy, xy, yaw])
    out = [_pose(rng.uniform(-1.0, 1.0, 3) * half) for _ in range(inside)]
    while len(out) < inside + outside:
        a = rng.uniform(-factor, factor, 3)
        if np.any(np.abs(a) > 1.0):
            out.append(_pose(a * half))
    return out


def taught_box(poses: Sequence[FixturePose]) -> tuple[np.ndarray, np.ndarray]:
    """(lo, hi), each (3,) [m, m, rad]: the box spanned by the poses' x, y, yaw."""
    a = np.array([[p.x, p.y, p.yaw] for p in poses])
    return a.min(axis=0), a.max(axis=0)


def _inside(pose: FixturePose, box: tuple[np.ndarray, np.ndarray]) -> bool:
    a = np.array([pose.x, pose.y, pose.yaw])
    return bool(np.all(a >= box[0] - _SLACK) and np.all(a <= box[1] + _SLACK))


def _mm_deg(pose: FixturePose) -> list[float]:
    return [round(pose.x_mm, 3), round(pose.y_mm, 3), round(pose.yaw_deg, 3)]


# -- the experiment -------------------------------------------------------------


@dataclass(frozen=True, kw_only=True)
class GeneraliseConfig:
    """The generalisation experiment (see the module docstring).

    Attributes:
        demos: N scripted demonstrations (seeds ``seed .. seed + N - 1``), within [2, 100].
        taught_poses: K jack poses they are taught at (cycled), within [1, N].
        taught_xy: half-range of the taught x and y offsets [m].
        taught_yaw: half-range of the taught yaw [rad].
        inside: new poses drawn within the taught range, [0, 200].
        outside: new poses beyond it, up to ``outside_factor`` times it, [0, 200].
        outside_factor: within [1, 3]; ``factor * taught_xy`` at most 60 mm and
            ``factor * taught_yaw`` at most 30 deg (the jack's allowed range).
        seed: seeds the demonstrations, the taught poses' order and the new poses.
        taught: explicit taught poses (replace the spread; K = their number).
        poses: explicit new poses (replace the inside/outside draws).
        rate: demonstrations' recording rate [Hz].
        learn: the learning parameters (both models).
        execution: how each run executes (default: admittance, as the paper).
    """

    demos: int = 6
    taught_poses: int = 3
    taught_xy: float = 0.030
    taught_yaw: float = math.radians(15.0)
    inside: int = 10
    outside: int = 10
    outside_factor: float = 1.5
    seed: int = 0
    taught: tuple[FixturePose, ...] | None = None
    poses: tuple[FixturePose, ...] | None = None
    rate: float = 100.0
    learn: LearnConfig = field(default_factory=LearnConfig)
    execution: ExecutionConfig = field(default_factory=ExecutionConfig)

    def __post_init__(self) -> None:
        def whole(name: str, lo: int, hi: int) -> None:
            v = getattr(self, name)
            if isinstance(v, bool) or not isinstance(v, int) or not lo <= v <= hi:
                raise InvalidParameter(
                    f"{name} must be a whole number within [{lo}, {hi}], got {v!r}"
                )

        whole("demos", 2, 100)
        for name in ("taught", "poses"):
            value = getattr(self, name)
            if value is not None:
                poses = tuple(FixturePose.coerce(p) for p in value)
                if not poses:
                    raise InvalidParameter(f"{name} must hold at least one pose, or be None")
                object.__setattr__(self, name, poses)
        if self.taught is not None:
            object.__setattr__(self, "taught_poses", len(self.taught))
        whole("taught_poses", 1, self.demos)
        whole("inside", 0, 200)
        whole("outside", 0, 200)
        if self.poses is None and self.inside + self.outside < 1:
            raise InvalidParameter("the experiment needs at least one new pose (inside + outside)")
        f = self.outside_factor
        if not (math.isfinite(f) and 1.0 <= f <= 3.0):
            raise InvalidParameter(f"outside_factor must be within [1, 3], got {f}")
        for name, value, limit, unit, scale in (
            ("taught_xy", self.taught_xy, XY_RANGE, "mm", 1e3),
            ("taught_yaw", self.taught_yaw, YAW_RANGE, "deg", math.degrees(1.0)),
        ):
            if not (math.isfinite(value) and 0.0 <= value and value * f <= limit + _SLACK):
                raise InvalidParameter(
                    f"{name} = {value * scale:g} {unit} times outside_factor {f:g} leaves the "
                    f"jack's allowed range (+-{limit * scale:g} {unit}); allowed {name} within "
                    f"[0, {limit * scale / f:g}] {unit}"
                )

    def taught_list(self) -> list[FixturePose]:
        """The K taught poses."""
        if self.taught is not None:
            return list(self.taught)
        return taught_poses(self.taught_poses, self.seed, xy=self.taught_xy, yaw=self.taught_yaw)

    def new_list(self) -> list[FixturePose]:
        """The M new poses."""
        if self.poses is not None:
            return list(self.poses)
        return new_poses(
            self.inside,
            self.outside,
            self.seed,
            xy=self.taught_xy,
            yaw=self.taught_yaw,
            factor=self.outside_factor,
        )


def _row(pose: FixturePose, name: str, inside: bool, res: ExecutionResult) -> dict[str, Any]:
    s = res.summary
    stops = [e["reason"] for e in s.get("events", []) if e.get("kind") == "stop"]  # type: ignore[union-attr]
    return {
        "pose": _mm_deg(pose),
        "inside": inside,
        "model": name,
        "outcome": res.outcome,
        "success": res.outcome == "success",
        "stopped": res.outcome == "stopped",
        "peak_force_n": round(float(s["peak_force_n"]), 4),  # type: ignore[arg-type]
        "final_depth_mm": round(float(s["final_depth_m"]) * 1e3, 3),  # type: ignore[arg-type]
        "latch": bool(s["latch"]),
        "stop_reason": stops[0] if stops else None,
    }


def _rates(rows: list[dict[str, Any]]) -> dict[str, dict[str, dict[str, float | int]]]:
    out: dict[str, dict[str, dict[str, float | int]]] = {}
    for name in MODELS:
        mine = [r for r in rows if r["model"] == name]
        out[name] = {}
        for where, keep in (("inside", True), ("outside", False), ("all", None)):
            sel = [r for r in mine if keep is None or r["inside"] == keep]
            ok = sum(r["success"] for r in sel)
            out[name][where] = {
                "success": ok,
                "runs": len(sel),
                "rate": ok / len(sel) if sel else 0.0,
            }
    return out


def generalise_experiment(
    config: GeneraliseConfig | None = None,
    *,
    progress: Progress | None = None,
    stop_event: threading.Event | None = None,
    workers: int = 1,
    models: dict[str, LearnedModel] | None = None,
) -> dict[str, Any]:
    """Teach, learn both models and execute them at the new poses (see the module).

    ``progress(fraction)`` after each demonstration, the learning and each run;
    setting ``stop_event`` stops the current run safely and skips the rest
    (``"cancelled": True``, the rows done so far). ``workers`` threads execute in
    parallel, each with its own cell. ``models`` (``{"tp", "plain"}``, learned from
    demonstrations at ``config``'s taught poses) skips teaching and learning.

    Returns ``{"rows": [...], "rates": {model: {"inside"|"outside"|"all": {"success",
    "runs", "rate"}}}, "taught_poses": [[x_mm, y_mm, yaw_deg], ...], "taught_box":
    {"lo", "hi"} ([x_mm, y_mm, yaw_deg]), "demos": [...], "cancelled": bool}``.
    """
    cfg = config or GeneraliseConfig()
    if not 1 <= int(workers) <= 16:
        raise InvalidParameter(f"workers must be within [1, 16], got {workers}")
    taught, targets = cfg.taught_list(), cfg.new_list()
    box = taught_box(taught)
    units = (0 if models else cfg.demos + 2) + len(MODELS) * len(targets)
    done = [0]
    lock = threading.Lock()

    def tick(n: int = 1) -> None:
        with lock:
            done[0] += n
            if progress is not None:
                progress(min(1.0, done[0] / units))

    def stopped() -> bool:
        return stop_event is not None and stop_event.is_set()

    demos: list[Demonstration] = []
    if models is None:
        cell = Cell()
        for i in range(cfg.demos):
            if stopped():
                break
            pose = taught[i % len(taught)]
            demos.append(synthesize(cell, cfg.seed + i, cfg.rate, fixture_pose=pose))
            tick()
        if not stopped():
            models = learn_models(demos, cfg.learn)
            tick(2)
    out: dict[str, Any] = {
        "taught_poses": [_mm_deg(p) for p in taught],
        "taught_box": {
            "lo": _mm_deg(_pose(box[0])),
            "hi": _mm_deg(_pose(box[1])),
        },
        "demos": [
            {"pose": _mm_deg(d.fixture_pose), "seed": d.seed, "success": bool(d.success)}
            for d in demos
        ],
    }
    jobs = [(p, name) for p in targets for name in MODELS]
    results: list[dict[str, Any] | None] = [None] * len(jobs)
    if models is not None and not stopped():
        runnable = models

        def work(indices: list[int]) -> None:
            cell = Cell()
            for i in indices:
                if stopped():
                    return
                pose, name = jobs[i]
                cell.set_fixture_pose(pose)
                ref = reference_for_cell(runnable[name], cell)
                res = Executor(cell, ref, cfg.execution).run(stop_event=stop_event)
                if not stopped():
                    results[i] = _row(pose, name, _inside(pose, box), res)
                tick()

        n = min(int(workers), len(jobs))
        with ThreadPoolExecutor(max_workers=n) as pool:
            for fut in [pool.submit(work, list(range(w, len(jobs), n))) for w in range(n)]:
                fut.result()
    rows = [r for r in results if r is not None]
    out.update(rows=rows, rates=_rates(rows), cancelled=stopped())
    return out
