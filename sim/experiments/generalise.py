"""Generalisation to new jack poses: a learned model at a cell's jack, and the poses.

:func:`reference_for_cell` turns a learned model into the reference for a
cell as it stands: a task-parameterised (TP) model is moved to the cell's
situation ``{"start": the TCP's home pose, "jack": cell.jack_frame()}`` (the
frames it was taught in, named as :meth:`Demonstration.frames` names them); a
plain model is used as it is. Either way the reference carries the model's
heading (:meth:`Reference.from_model`); the TP model's turns with the jack.
:func:`learn_models` learns both kinds from the same demonstrations.

The poses of the generalisation experiment (:mod:`sim.experiments.generalise_experiment`):
:func:`taught_poses` spreads K poses over the taught range (x, y within
+-``xy``, yaw within +-``yaw``): each axis takes the K evenly spaced levels
from -range to +range (K = 1: the centre), in the seeded order that spreads
x, y most, so for K >= 2 they span the whole range. :func:`new_poses` draws
poses uniformly within the taught range ("inside") and within ``factor``
times it with at least one axis beyond it ("outside"). A pose is *inside*
(:func:`is_inside`) when it lies within the box spanned by the taught poses'
x, y and yaw, per axis, bounds included (:func:`taught_box`).
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np

from learning import Frame as TaskFrame
from learning import LearnConfig, LearnedModel, LearningError, learn
from sim.cell.core import Cell
from sim.cell.fixture import FixturePose
from sim.cell.kinematics import R_DOWN
from sim.control.reference import Reference
from sim.errors import InvalidParameter
from sim.teaching.demonstration import Demonstration

__all__ = [
    "FRAME_NAMES",
    "cell_situation",
    "demo_situations",
    "is_inside",
    "learn_models",
    "mm_deg",
    "model_for_cell",
    "new_poses",
    "pose_of",
    "reference_for_cell",
    "taught_box",
    "taught_poses",
    "varying_frames",
]

#: The frames a cell provides, named as :meth:`Demonstration.frames` names them.
FRAME_NAMES = ("start", "jack")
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
    names: tuple[str, ...] = tuple(model.frame_names)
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


def pose_of(a: np.ndarray) -> FixturePose:
    """The pose of 3 numbers ``(x, y, yaw)`` [m, m, rad]."""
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
    return [pose_of(c) for c in cols]


def new_poses(
    inside: int, outside: int, seed: int, *, xy: float, yaw: float, factor: float
) -> list[FixturePose]:
    """``inside`` poses uniform within +-(xy, xy, yaw), then ``outside`` poses uniform
    within ``factor`` times that with at least one axis beyond it (seeded)."""
    rng = np.random.default_rng((int(seed) & 0xFFFFFFFFFFFFFFFF, 3))
    half = np.array([xy, xy, yaw])
    out = [pose_of(rng.uniform(-1.0, 1.0, 3) * half) for _ in range(inside)]
    while len(out) < inside + outside:
        a = rng.uniform(-factor, factor, 3)
        if np.any(np.abs(a) > 1.0):
            out.append(pose_of(a * half))
    return out


def taught_box(poses: Sequence[FixturePose]) -> tuple[np.ndarray, np.ndarray]:
    """(lo, hi), each (3,) [m, m, rad]: the box spanned by the poses' x, y, yaw."""
    a = np.array([[p.x, p.y, p.yaw] for p in poses])
    return a.min(axis=0), a.max(axis=0)


def is_inside(pose: FixturePose, box: tuple[np.ndarray, np.ndarray]) -> bool:
    """Whether ``pose`` lies within ``box`` (:func:`taught_box`) on every axis."""
    a = np.array([pose.x, pose.y, pose.yaw])
    return bool(np.all(a >= box[0] - _SLACK) and np.all(a <= box[1] + _SLACK))


def mm_deg(pose: FixturePose) -> list[float]:
    """``[x_mm, y_mm, yaw_deg]`` (rounded to 1e-3) for reports."""
    return [round(pose.x_mm, 3), round(pose.y_mm, 3), round(pose.yaw_deg, 3)]
