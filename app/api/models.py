"""Models: learn a reference (SMMD-DTW + GMM/GMR) from stored demonstrations, read it back.

Learning runs in the "learn" job lane: the model row is ``learning`` from the
start (a crash leaves it ``interrupted`` at the next start), then ``ready``
with its arrays, quality report and force-field dry-run verdict, or
``failed`` with the reason.
"""

from __future__ import annotations

from typing import Annotated, Any

import numpy as np
from fastapi import APIRouter, Query, Response, status

from app import limits
from app.api.context import Studio, StudioDep
from app.errors import Conflict, Unprocessable
from app.jobs import Job, worker_cell
from app.schemas import LearnIn, ModelOut
from learning import LearnConfig, LearnedModel, LearningError

router = APIRouter(prefix="/api/models", tags=["models"])

#: Longest a ``wait: true`` request waits for learning [s].
LEARN_WAIT_S = 600.0
RateQuery = Annotated[
    float,
    Query(gt=0.0, le=1000.0, allow_inf_nan=False, description="reference samples per second"),
]


def dry_run_summary(model: Any) -> dict[str, Any]:
    """The force-field dry run of ``model``'s reference, in this worker's own cell."""
    from sim.forcefield import ForceField
    from sim.reference import Reference

    cell = worker_cell()
    cell.reset()
    ref = Reference.from_model(model, cell.config.timestep)
    return ForceField(cell, ref).dry_run().summary()


def _learn(st: Studio, job: Job, model_id: int, demo_ids: list[int], cfg: LearnConfig) -> Any:
    from learning import learn

    models = st.store.models
    try:
        job.report(0.0, "loading")
        demos = [st.store.demonstrations.get(i)[1] for i in demo_ids]
        model = learn(demos, config=cfg, progress=lambda stage, f: job.report(f, stage))
        job.report(0.0, "dry_run")
        verdict = dry_run_summary(model)
        models.save_ready(model_id, model.to_arrays(), {**model.metadata(), "dry_run": verdict})
    except BaseException as exc:
        reason = str(exc) if isinstance(exc, ValueError) else f"{type(exc).__name__}: {exc}"
        models.mark_failed(model_id, reason)
        raise
    return {"model_id": model_id}


def model_out(st: Studio, info: dict[str, Any], *, rate_hz: float | None = None) -> dict[str, Any]:
    """A model's info as the API shows it; with the decimated reference when ``rate_hz``."""
    out = {k: v for k, v in info.items() if k not in ("metadata", "arrays")}
    meta = info.get("metadata") or {}
    job = st.jobs.find("learn", model_id=info["id"])
    if job is not None and job.active:
        out["progress"] = {"stage": job.stage, "fraction": round(job.progress, 3)}
    if meta:
        out["summary"] = {
            k: meta.get(k) for k in ("samples", "duration_s", "demos", "reference", "timings")
        }
        out["summary"]["config"] = meta.get("config")
        out["quality"] = meta.get("quality")
        out["dry_run"] = meta.get("dry_run")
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


@router.post(
    "",
    response_model=ModelOut,
    status_code=status.HTTP_201_CREATED,
    responses={202: {"description": "learning in the background (wait: false)"}},
    summary="Learn a model from demonstrations",
)
def create_model(body: LearnIn, st: StudioDep, response: Response) -> dict[str, Any]:
    """SMMD-DTW alignment with ``clusters`` phases, GMM with ``components`` Gaussians, GMR
    reference at 1 kHz; returns the reference (decimated to 50 Hz), its covariance, the
    expected force, the quality report and the dry-run verdict. 422 for fewer than 2 or
    repeated ids, or demonstrations the method cannot use (also one longer than
    ``limits.MAX_SAMPLES`` samples); 404 for unknown ids; 429 ``busy`` when the learning
    lane is full (1 learning, 4 waiting)."""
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
    cfg = LearnConfig(clusters=body.clusters, components=body.components, workers=1)
    params = {
        "clusters": body.clusters,
        "components": body.components,
        "allow_incomplete": body.allow_incomplete,
    }
    with st.control:
        st.jobs.check_room("learn")  # 429 busy: nothing is created when the lane is full
        model_id = st.store.models.create_pending(session_id, ids, params)
        job = st.jobs.submit(
            "learn", lambda job: _learn(st, job, model_id, ids, cfg), ref={"model_id": model_id}
        )
    if not body.wait:
        response.status_code = status.HTTP_202_ACCEPTED
        return model_out(st, st.store.models.get(model_id))
    assert job.future is not None
    try:
        job.future.result(LEARN_WAIT_S)
    except LearningError as exc:
        raise type(exc)(f"{exc} (model {model_id} is marked failed)") from exc
    return model_out(st, st.store.models.get(model_id), rate_hz=50.0)


@router.get("", response_model=list[ModelOut], summary="Models, oldest first (no arrays)")
def list_models(
    st: StudioDep,
    session: Annotated[str | None, Query(description="only this session (by name)")] = None,
) -> list[dict[str, Any]]:
    sid = None if session is None else st.session_id(session)
    return [model_out(st, info) for info in st.store.models.list(sid)]


@router.get("/{model_id}", response_model=ModelOut, summary="One model with its reference")
def get_model(
    model_id: int,
    st: StudioDep,
    rate_hz: RateQuery = 50.0,
    reference: Annotated[bool, Query(description="include the reference arrays")] = True,
) -> dict[str, Any]:
    """The reference, covariance and expected force decimated to ``rate_hz``."""
    return model_out(st, st.store.models.get(model_id), rate_hz=rate_hz if reference else None)


@router.get(
    "/{model_id}/data",
    summary="The model file (.npz, readable by `lfd-studio execute --model`)",
    responses={200: {"content": {"application/octet-stream": {}}}},
)
def export_model(model_id: int, st: StudioDep) -> Response:
    from app.model_io import model_to_bytes

    info, arrays = st.store.models.load(model_id)
    model = LearnedModel.from_arrays(arrays, info["metadata"])
    return Response(
        model_to_bytes(model),
        media_type="application/octet-stream",
        headers={"Content-Disposition": f'attachment; filename="model_{model_id:04d}.npz"'},
    )


def load_model(st: Studio, model_id: int) -> tuple[dict[str, Any], LearnedModel]:
    """A ready model from the store (409 when it is not ready)."""
    info = st.store.models.get(model_id)
    if info["status"] != "ready":
        raise Conflict(
            f"model {model_id} is {info['status']}; only a ready model can be executed"
            + (f" ({info['error']})" if info.get("error") else "")
        )
    info, arrays = st.store.models.load(model_id)
    return info, LearnedModel.from_arrays(arrays, info["metadata"])
