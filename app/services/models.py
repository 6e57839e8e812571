"""The model service: learn a reference (SMMD-DTW + GMM/GMR) from demonstrations, read it.

Learning runs in the "learn" job lane, whose thread hands the work to a
worker process (:mod:`app.runtime.worker_tasks`) and writes the result: the
model row is ``learning`` from the start (a crash leaves it ``interrupted`` at
the next start), then ``ready`` with its arrays, quality report and
force-field dry-run verdict, or ``failed`` with the reason.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from app import limits
from app.errors import Conflict, Unprocessable
from app.runtime.worker_tasks import posed
from app.runtime.workers import run_task
from app.schemas import LearnIn
from app.services.core import Core
from app.services.jobs import Job
from learning import LearnConfig, LearnedModel, LearningError
from sim.cell.fixture import FixturePose


def dry_run_summary(
    model: Any, pose: FixturePose | None = None, task: Any = None
) -> dict[str, Any]:
    """The force-field dry run of ``model``'s reference with the jack at ``pose`` (None:
    the default pose; a task-parameterised model is moved there), in this worker's cell
    of ``task`` (a :class:`sim.Task`; None: RJ45)."""
    from sim.execution.forcefield import ForceField
    from sim.experiments.generalise import reference_for_cell

    cell = posed(pose, task)
    return ForceField(cell, reference_for_cell(model, cell)).dry_run().summary()


def model_at_live(st: Core, model_id: int) -> LearnedModel:
    """Ready model ``model_id`` where the live jack stands (a task-parameterised model is
    moved to the live situation; a plain one is returned as stored)."""
    from sim.experiments.generalise import model_for_cell

    _, model = load_model(st, model_id)
    return model_for_cell(model, st.sim.cell)


def _learn(
    st: Core, job: Job, model_id: int, demo_ids: list[int], cfg: LearnConfig, frames: str
) -> Any:
    from app.services.tasks import session_task

    """Learning and its dry run in a worker process (this thread waits and writes)."""
    models = st.store.models
    try:
        job.report(0.0, "loading")
        demos = [st.store.demonstrations.get(i)[1] for i in demo_ids]
        out = run_task(
            st.jobs.workers,
            "app.runtime.worker_tasks:learn",
            {
                "demos": demos,
                "config": cfg,
                "frames": task_frames(demos, frames),
                "task": session_task(st, models.get(model_id)["session_id"]),
            },
            on_progress=lambda p: job.report(p["fraction"], p["stage"]),
            stop=job.stop_event,
        )
        meta = {**out["metadata"], "dry_run": out["dry_run"], "taught_poses": taught_poses(demos)}
        models.save_ready(model_id, out["arrays"], meta)
    except BaseException as exc:
        reason = str(exc) if isinstance(exc, ValueError) else f"{type(exc).__name__}: {exc}"
        models.mark_failed(model_id, reason)
        raise
    return {"model_id": model_id}


def task_frames(demos: list[Any], mode: str) -> list[dict[str, Any]] | None:
    """Each demonstration's frames for a task-parameterised model, or None for a plain one.

    ``mode``: "on", "off", or "auto" (task-parameterised when the demonstrations were
    taught at more than one jack pose). Only the frames that vary between the
    demonstrations are kept, the jack's always (:func:`sim.experiments.generalise.varying_frames`).
    """
    from sim.experiments.generalise import demo_situations, varying_frames

    poses = {d.fixture_pose for d in demos}
    if mode == "off" or (mode == "auto" and len(poses) < 2):
        return None
    situations = demo_situations(demos)
    names = varying_frames(situations)
    return [{n: s[n] for n in names} for s in situations]


def taught_poses(demos: list[Any]) -> list[dict[str, float]]:
    """The jack poses the demonstrations were taught at (x_mm, y_mm, yaw_deg each)."""
    return [d.fixture_pose.as_mm_deg() for d in demos]


def pose_inside(taught: list[dict[str, float]], pose: dict[str, float]) -> bool:
    """``pose`` lies in the box the taught poses span, per axis (x, y, yaw;
    :func:`sim.experiments.generalise.is_inside`). Poses in mm/deg."""
    from sim.experiments.generalise import is_inside, taught_box

    def of(p: dict[str, float]) -> FixturePose:
        return FixturePose.from_mm_deg(p["x_mm"], p["y_mm"], p["yaw_deg"])

    return bool(taught) and is_inside(of(pose), taught_box([of(p) for p in taught]))


def model_out(st: Core, info: dict[str, Any], *, rate_hz: float | None = None) -> dict[str, Any]:
    """A model's info as the API shows it; with the decimated reference when ``rate_hz``."""
    out = {k: v for k, v in info.items() if k not in ("metadata", "arrays")}
    meta = info.get("metadata") or {}
    out["task"] = meta.get("assembly_task") or info["params"].get("task") or "rj45"
    job = st.jobs.find("learn", model_id=info["id"])
    if job is not None and job.active:  # a finished job's id is no part of the model
        out["job_id"] = job.id
        out["progress"] = {"stage": job.stage, "fraction": round(job.progress, 3)}
    if meta:
        out["summary"] = {
            k: meta.get(k) for k in ("samples", "duration_s", "demos", "reference", "timings")
        }
        out["summary"]["config"] = meta.get("config")
        out["quality"] = meta.get("quality")
        out["dry_run"] = meta.get("dry_run")
        taught = meta.get("taught_poses") or [{"x_mm": 0.0, "y_mm": 0.0, "yaw_deg": 0.0}]
        live = st.sim.cell.fixture_pose.as_mm_deg()
        out["poses"] = {
            "task_parameterised": bool(meta.get("task_frames")),
            "taught": taught,
            "live": live,
            "live_inside": pose_inside(taught, live),
        }
    if rate_hz is not None and info["status"] == "ready":
        _, arrays = st.store.models.load(info["id"])
        out["reference"] = _decimated(arrays, rate_hz)
    return out


def _decimated(arrays: dict[str, np.ndarray], rate_hz: float) -> dict[str, Any]:
    t = arrays["t"]
    n = int(t.shape[0])
    dt = float(t[1] - t[0]) if n > 1 else 1.0
    # A tiny rate_hz (down to 5e-324) must not divide by zero or overflow: at most one
    # sample per stride of the whole reference (plus the last one).
    per_sample = rate_hz * dt
    stride = n if per_sample <= 0 or 1.0 / per_sample >= n else max(1, round(1.0 / per_sample))
    idx = np.arange(0, t.shape[0], stride)
    if idx[-1] != t.shape[0] - 1:
        idx = np.append(idx, t.shape[0] - 1)
    return {
        "rate_hz": 1.0 / (stride * dt),
        "samples": int(idx.shape[0]),
        **{k: arrays[k][idx].tolist() for k in ("t", "position", "position_cov", "force")},
        "force_cov": arrays["force_cov"][idx].tolist(),
    }


def create_model(st: Core, body: LearnIn) -> dict[str, Any]:
    """Start learning a model from stored demonstrations in the "learn" lane; returns the
    ``learning`` model at once (its ``job_id`` names the job; :func:`wait_model` waits).

    Raises:
        Unprocessable: repeated ids, or demonstrations the method cannot use.
        Conflict: a demonstration still being recorded.
        Busy: the learning lane is full.
    """
    ids = list(body.demo_ids)
    if len(set(ids)) != len(ids):
        raise Unprocessable(f"demo_ids must be distinct, got {ids}")
    infos = [st.store.demonstrations.info(i) for i in ids]
    for info in infos:
        if info["recording"]:
            raise Conflict(f"demonstration {info['id']} is still being recorded")
        if info["samples"] > limits.MAX_SAMPLES:
            raise Unprocessable(
                f"demonstration {info['id']} has {info['samples']} samples; learning accepts "
                f"at most {limits.MAX_SAMPLES} per demonstration"
            )
        if not info["complete"] and not body.allow_incomplete:
            raise Unprocessable(
                f"demonstration {info['id']} is incomplete (stopped or interrupted before the "
                "plug latched); leave it out or pass allow_incomplete: true"
            )
    session_id = infos[0]["session_id"] if body.session is None else st.session_id(body.session)
    task = st.store.sessions.get(session_id)["task"]
    for info in infos:
        if info["task"] != task:
            raise Unprocessable(
                f"demonstration {info['id']} was recorded on task {info['task']!r} but session "
                f"{session_id} holds task {task!r}; learn from demonstrations of its task"
            )
    cfg = LearnConfig(clusters=body.clusters, components=body.components, workers=1)
    params = {
        "clusters": body.clusters,
        "components": body.components,
        "allow_incomplete": body.allow_incomplete,
        "task_frames": body.task_frames,
        "task": task,
    }
    with st.control:
        st.jobs.check_room("learn")  # 429 busy: nothing is created when the lane is full
        model_id = st.store.models.create_pending(session_id, ids, params)
        st.jobs.submit(
            "learn",
            lambda job: _learn(st, job, model_id, ids, cfg, body.task_frames),
            ref={"model_id": model_id},
        )
    return model_out(st, st.store.models.get(model_id))


def wait_model(st: Core, model_id: int, timeout: float) -> dict[str, Any]:
    """Model ``model_id`` once its learning has ended (ready: with its reference at 50 Hz)
    or after ``timeout`` seconds (still ``learning``).

    Raises:
        LearningError: learning failed on the demonstrations (the model is marked failed);
            whatever else the learning job raised.
    """
    job = st.jobs.find("learn", model_id=model_id)
    if job is not None and st.jobs.wait(job, timeout) and job.future is not None:
        exc = job.future.exception()
        if isinstance(exc, LearningError):
            raise type(exc)(f"{exc} (model {model_id} is marked failed)") from exc
        if exc is not None:
            raise exc
    info = st.store.models.get(model_id)
    return model_out(st, info, rate_hz=50.0 if info["status"] == "ready" else None)


def load_model(st: Core, model_id: int) -> tuple[dict[str, Any], LearnedModel]:
    """A ready model from the store (409 when it is not ready)."""
    info = st.store.models.get(model_id)
    if info["status"] != "ready":
        raise Conflict(
            f"model {model_id} is {info['status']}; only a ready model can be executed"
            + (f" ({info['error']})" if info.get("error") else "")
        )
    info, arrays = st.store.models.load(model_id)
    return info, LearnedModel.from_arrays(arrays, info["metadata"])


def model_file(st: Core, model_id: int) -> bytes:
    """Model ``model_id`` as the ``.npz`` that ``lfd-studio execute --model`` reads."""
    from app.model_io import model_to_bytes

    info, arrays = st.store.models.load(model_id)
    return model_to_bytes(LearnedModel.from_arrays(arrays, info["metadata"]))


def skill_file(st: Core, model_id: int, pose: FixturePose | None = None) -> bytes:
    """Model ``model_id`` as a skill file (``.npz``, ``docs/skills.md``) with the jack at
    ``pose`` (None: the default pose) on its session's task: what ``lfd-studio skill
    export`` writes (a task-parameterised model moved there first)."""
    from app.services.tasks import session_task
    from app.skill_io import export_skill, skill_to_bytes

    info, model = load_model(st, model_id)
    cell = posed(pose, session_task(st, info["session_id"]))
    skill = export_skill(model, cell, provenance={"model_id": model_id})
    return skill_to_bytes(skill)


def force_field(st: Core, model_id: int) -> dict[str, Any]:
    """The force field of model ``model_id`` on a grid slice and its dry-run verdict, in
    this worker's own cell with the jack where the live one stands:
    ``{"points": (n, 3) [m], "vectors": (n, 3) [N], "verdict"}``."""
    from app.services.tasks import session_task
    from sim.execution.forcefield import ForceField
    from sim.experiments.generalise import reference_for_cell

    info, model = load_model(st, model_id)
    cell = posed(st.sim.cell.fixture_pose, session_task(st, info["session_id"]))
    ff = ForceField(cell, reference_for_cell(model, cell))
    points, vectors = ff.grid()
    return {
        "points": points.tolist(),
        "vectors": vectors.tolist(),
        "verdict": ff.dry_run().summary(),
    }
