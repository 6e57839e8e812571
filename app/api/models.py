"""Models: ``POST /api/models`` learns from stored demonstrations; read them back.

The work is :mod:`app.services.models`' (shared with the viser panel); these
routes parse and shape.
"""

from __future__ import annotations

from typing import Annotated, Any

from fastapi import APIRouter, Query, Response, status

from app.api.deps import StudioDep
from app.api.waiting import DEFAULT_WAIT_S, TimeoutQuery, WaitQuery, answer, started
from app.schemas import LearnIn, ModelOut
from app.schemas.fixture import FIXTURE_XY_MM, FIXTURE_YAW_DEG
from app.services import models
from app.services.models import model_out
from sim.cell.fixture import FixturePose

router = APIRouter(prefix="/api/models", tags=["models"])

RateQuery = Annotated[
    float,
    Query(gt=0.0, le=1000.0, allow_inf_nan=False, description="reference samples per second"),
]


@router.post(
    "",
    response_model=ModelOut,
    status_code=status.HTTP_202_ACCEPTED,
    responses=started(ModelOut, status.HTTP_201_CREATED),
    summary="Learn a model from demonstrations (background; returns at once)",
)
def create_model(
    body: LearnIn,
    st: StudioDep,
    response: Response,
    wait: WaitQuery = False,
    timeout_s: TimeoutQuery = DEFAULT_WAIT_S,
) -> dict[str, Any]:
    """SMMD-DTW alignment with ``clusters`` phases, GMM with ``components`` Gaussians, GMR
    reference at 1 kHz. Answers 202 at once with the ``learning`` model (``Location``:
    ``/api/models/{id}``, its job in ``job_id``); poll it until ``ready`` (with the
    reference decimated to 50 Hz, the covariance, the expected force, the quality report
    and the dry-run verdict) or ``failed``. ``wait=true`` (or ``wait: true`` in the body)
    answers 201 with the ready model once learned, within ``timeout_s``. 422 for fewer
    than 2 or repeated ids, or demonstrations the method cannot use (also one longer
    than ``limits.MAX_SAMPLES`` samples; with wait, also when learning fails on them);
    404 for unknown ids; 429 ``busy`` when the learning lane is full (1 learning,
    4 waiting)."""
    out = models.create_model(st, body)
    waited = wait or body.wait
    if waited:
        out = models.wait_model(st, out["id"], timeout_s)
    answer(
        response,
        f"/api/models/{out['id']}",
        waited=waited,
        ended=out["status"] != "learning",
        ended_status=status.HTTP_201_CREATED,
    )
    return out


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
    return Response(
        models.model_file(st, model_id),
        media_type="application/octet-stream",
        headers={"Content-Disposition": f'attachment; filename="model_{model_id:04d}.npz"'},
    )


def _offset(limit: float, what: str) -> Any:
    """A jack offset query number within [-limit, limit] (the schema states the range)."""
    return Query(
        ge=-limit,
        le=limit,
        allow_inf_nan=False,
        description=f"the jack's {what} from its default pose (default 0)",
    )


XQuery = Annotated[float, _offset(FIXTURE_XY_MM, f"x offset, +-{FIXTURE_XY_MM:g} mm")]
YQuery = Annotated[float, _offset(FIXTURE_XY_MM, f"y offset, +-{FIXTURE_XY_MM:g} mm")]
YawQuery = Annotated[float, _offset(FIXTURE_YAW_DEG, f"yaw, +-{FIXTURE_YAW_DEG:g} deg")]


@router.get(
    "/{model_id}/skill",
    summary="The model as a skill file at a jack pose (.npz, `lfd-studio deploy --skill`)",
    responses={200: {"content": {"application/octet-stream": {}}}},
)
def export_skill(
    model_id: int,
    st: StudioDep,
    x_mm: XQuery = 0.0,
    y_mm: YQuery = 0.0,
    yaw_deg: YawQuery = 0.0,
) -> Response:
    """The skill file (``docs/skills.md``) of a ready model with the jack at the pose
    ``x_mm``, ``y_mm``, ``yaw_deg`` (offsets from the default pose, as ``PUT /api/fixture``
    takes them; all 0 by default). 422 for an offset outside the fixture's range; 404 for
    an unknown model; 409 for one not ready."""
    pose = FixturePose.from_mm_deg(x_mm, y_mm, yaw_deg)
    return Response(
        models.skill_file(st, model_id, pose),
        media_type="application/octet-stream",
        headers={"Content-Disposition": f'attachment; filename="skill_{model_id:04d}.npz"'},
    )
