"""Background jobs (synthesis, learning, headless runs, experiments) and their progress."""

from __future__ import annotations

from typing import Any

from fastapi import APIRouter

from app.api.deps import StudioDep
from app.errors import Missing
from app.schemas import JobOut

router = APIRouter(prefix="/api/jobs", tags=["jobs"])


@router.get("", response_model=list[JobOut], summary="This server's jobs, oldest first")
def list_jobs(st: StudioDep) -> list[dict[str, Any]]:
    return [j.as_dict() for j in st.jobs.list()]


@router.get("/{job_id}", response_model=JobOut, summary="One job: status, stage, progress")
def get_job(job_id: int, st: StudioDep) -> dict[str, Any]:
    job = st.jobs.get(job_id)
    if job is None:
        raise Missing(
            f"job {job_id} not found; jobs live as long as the server process "
            "(their results are in the store: demonstrations, models, runs)"
        )
    return job.as_dict()
