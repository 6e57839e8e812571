"""The generalisation experiment: teach at K jack poses, execute at M new ones.

:func:`generalise_experiment` teaches N scripted demonstrations (seeded) at K
jack poses spread over the taught range (:func:`sim.experiments.generalise.taught_poses`),
learns a task-parameterised and a plain model from the same demonstrations
(:func:`sim.experiments.generalise.learn_models`) and executes both at M new poses, some
within the taught range and some beyond it (:func:`sim.experiments.generalise.new_poses`),
each in its own cell at that pose, with admittance control. Each execution is
one row: the pose, whether it is inside the box spanned by the taught poses
(per axis), the model, the outcome and the peak force; success rates come
per model, inside and outside.
"""

from __future__ import annotations

import math
import threading
from collections.abc import Callable
from concurrent.futures import ThreadPoolExecutor
from dataclasses import dataclass, field
from typing import Any

from learning import LearnConfig, LearnedModel
from sim.cell.core import Cell
from sim.cell.fixture import XY_RANGE, YAW_RANGE, FixturePose
from sim.cell.state import CellConfig
from sim.cell.task import Task, load_task
from sim.errors import InvalidParameter
from sim.execution.executor import ExecutionConfig, ExecutionResult, Executor
from sim.experiments.generalise import (
    is_inside,
    learn_models,
    mm_deg,
    new_poses,
    pose_of,
    reference_for_cell,
    taught_box,
    taught_poses,
)
from sim.teaching.demonstration import Demonstration
from sim.teaching.demonstrator import synthesize

__all__ = ["MODELS", "GeneraliseConfig", "generalise_experiment", "teach", "teach_and_learn"]

#: The models compared, as the rows name them.
MODELS = ("tp", "plain")
Progress = Callable[[float], None]
_SLACK = 1e-9


@dataclass(frozen=True, kw_only=True)
class GeneraliseConfig:
    """The generalisation experiment (see :mod:`sim.experiments.generalise_experiment`).

    Attributes:
        demos: N scripted demonstrations (seeds ``seed .. seed + N - 1``), within [2, 100].
        taught_poses: K jack poses they are taught at (cycled), within [1, N].
        taught_xy: half-range of the taught x and y offsets [m].
        taught_yaw: half-range of the taught yaw [rad].
        inside: new poses drawn within +-(taught_xy, taught_xy, taught_yaw), [0, 200]
            (the spread taught poses span it; a row's ``inside`` is tested against
            the box the taught poses span, so with explicit ``taught`` poses set the
            range to match).
        outside: new poses beyond it, up to ``outside_factor`` times it, [0, 200].
        outside_factor: within [1, 3]; ``factor * taught_xy`` at most 60 mm and
            ``factor * taught_yaw`` at most 30 deg (the jack's allowed range).
        seed: seeds the demonstrations, the taught poses' order and the new poses.
        taught: explicit taught poses (replace the spread; K = their number).
        poses: explicit new poses (replace the inside/outside draws).
        rate: demonstrations' recording rate [Hz].
        learn: the learning parameters (both models).
        execution: how each run executes (default: admittance, as the paper).
        task: the assembly task the cells hold (default RJ45).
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
    task: Task = field(default_factory=lambda: load_task(None))

    def cell(self) -> Cell:
        """A new cell of the experiment's task."""
        return Cell(CellConfig(task=self.task))

    def __post_init__(self) -> None:
        def whole(name: str, lo: int, hi: int) -> None:
            v = getattr(self, name)
            if isinstance(v, bool) or not isinstance(v, int) or not lo <= v <= hi:
                raise InvalidParameter(
                    f"{name} must be a whole number within [{lo}, {hi}], got {v!r}"
                )

        whole("demos", 2, 100)
        whole("seed", -(2**31), 2**31 - 1)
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


def teach(
    config: GeneraliseConfig,
    *,
    progress: Progress | None = None,
    stop_event: threading.Event | None = None,
) -> list[Demonstration]:
    """The N scripted demonstrations at the taught poses (cycled), seeds ``seed + i``;
    ``progress(i / N)`` after each; a set ``stop_event`` ends early (fewer returned)."""
    cell, taught, demos = config.cell(), config.taught_list(), []
    for i in range(config.demos):
        if stop_event is not None and stop_event.is_set():
            break
        pose = taught[i % len(taught)]
        demos.append(synthesize(cell, config.seed + i, config.rate, fixture_pose=pose))
        if progress is not None:
            progress((i + 1) / config.demos)
    return demos


def teach_and_learn(
    config: GeneraliseConfig,
    *,
    progress: Progress | None = None,
    stop_event: threading.Event | None = None,
) -> tuple[list[Demonstration], dict[str, LearnedModel] | None]:
    """:func:`teach`, then both models (``{"tp", "plain"}``; None when stopped early)."""
    share = config.demos / (config.demos + 2.0)  # learning weighs about two demonstrations
    demos = teach(
        config,
        progress=None if progress is None else (lambda f: progress(share * f)),
        stop_event=stop_event,
    )
    if len(demos) < config.demos:
        return demos, None
    models = learn_models(demos, config.learn)
    if progress is not None:
        progress(1.0)
    return demos, models


def _row(pose: FixturePose, name: str, inside: bool, res: ExecutionResult) -> dict[str, Any]:
    s = res.summary
    events: Any = s.get("events", [])
    stops = [e["reason"] for e in events if e.get("kind") == "stop"]
    return {
        "pose": mm_deg(pose),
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
    demos: list[Demonstration] | None = None,
) -> dict[str, Any]:
    """Teach, learn both models and execute them at the new poses (see the module).

    ``progress(fraction)`` after each demonstration, the learning and each run;
    setting ``stop_event`` stops the current run safely and skips the rest
    (``"cancelled": True``, the rows done so far). ``workers`` threads execute in
    parallel, each with its own cell. ``models`` (``{"tp", "plain"}``, learned from
    demonstrations at ``config``'s taught poses, e.g. by :func:`teach_and_learn`;
    ``demos`` them, for the report) skips teaching and learning.

    Returns ``{"rows": [...], "rates": {model: {"inside"|"outside"|"all": {"success",
    "runs", "rate"}}}, "taught_poses": [[x_mm, y_mm, yaw_deg], ...], "taught_box":
    {"lo", "hi"} ([x_mm, y_mm, yaw_deg]), "demos": [{"pose", "seed", "success"}],
    "cancelled": bool}``; each row: ``pose`` [x_mm, y_mm, yaw_deg], ``inside``,
    ``model`` ("tp" | "plain"), ``outcome``, ``success``, ``stopped``,
    ``peak_force_n``, ``final_depth_mm``, ``latch``, ``stop_reason`` (or None).
    """
    cfg = config or GeneraliseConfig()
    if isinstance(workers, bool) or not isinstance(workers, int) or not 1 <= workers <= 16:
        raise InvalidParameter(f"workers must be a whole number within [1, 16], got {workers!r}")
    if models is not None and set(models) != set(MODELS):
        raise InvalidParameter(f"models must be {{'tp', 'plain'}}, got {sorted(models)}")
    taught, targets = cfg.taught_list(), cfg.new_list()
    box = taught_box(taught)
    jobs = [(p, name) for p in targets for name in MODELS]
    learn_share = 0.0 if models is not None else (cfg.demos + 2.0) / (cfg.demos + 2.0 + len(jobs))
    done, lock = [0], threading.Lock()

    def stopped() -> bool:
        return stop_event is not None and stop_event.is_set()

    def ran_one() -> None:
        with lock:
            done[0] += 1
            if progress is not None:
                progress(learn_share + (1.0 - learn_share) * done[0] / len(jobs))

    if models is None:
        demos, models = teach_and_learn(
            cfg,
            progress=None if progress is None else (lambda f: progress(learn_share * f)),
            stop_event=stop_event,
        )
    results: list[dict[str, Any] | None] = [None] * len(jobs)
    if models is not None and not stopped():
        runnable = models

        def work(indices: list[int]) -> None:
            cell = cfg.cell()
            for i in indices:
                if stopped():
                    return
                pose, name = jobs[i]
                cell.set_fixture_pose(pose)
                ref = reference_for_cell(runnable[name], cell)
                res = Executor(cell, ref, cfg.execution).run(stop_event=stop_event)
                if not stopped():
                    results[i] = _row(pose, name, is_inside(pose, box), res)
                ran_one()

        n = min(workers, len(jobs))
        with ThreadPoolExecutor(max_workers=n) as pool:
            for fut in [pool.submit(work, list(range(w, len(jobs), n))) for w in range(n)]:
                fut.result()
    rows = [r for r in results if r is not None]
    return {
        "rows": rows,
        "rates": _rates(rows),
        "taught_poses": [mm_deg(p) for p in taught],
        "taught_box": {"lo": mm_deg(pose_of(box[0])), "hi": mm_deg(pose_of(box[1]))},
        "demos": [
            {"pose": mm_deg(d.fixture_pose), "seed": d.seed, "success": bool(d.success)}
            for d in demos or []
        ],
        "cancelled": stopped(),
    }
