"""Sweeps: robustness maps over a stored model."""

from __future__ import annotations

from typing import Annotated, Any, Literal, cast

from pydantic import ConfigDict, Field, WithJsonSchema
from pydantic.config import JsonDict

from app.schemas.base import Body, Finite, Int, JobId, SessionName, WithJob
from app.schemas.sweep_design import DESIGN_ONE_OF, FIXED_SCHEMA, GRID_SCHEMA, RANDOM_SCHEMA
from sim.experiments.sweep_axes import AXES

# -- sweeps (robustness maps over a stored model) -----------------------------------------

SweepBackend = Literal["serial", "process", "ray"]
#: The design fields of a sweep body, as
#: :meth:`sim.experiments.sweep.SweepDesign.from_dict` reads them.
SWEEP_DESIGN_FIELDS = ("grid", "random", "samples", "fixed", "seed", "start_s")
#: Every axis of the registry with its allowed values (the schema lists them).
_AXES_TEXT = ", ".join(f"{a.name} {a.allowed()}" for a in AXES.values())


class SweepIn(Body):
    """A sweep: one headless execution of model ``model_id`` per case of the design:
    exactly one of ``grid`` or ``random`` (a random design with ``samples``, a grid
    without). Beyond the schema (422 ``invalid_parameter``): a random range's max is at
    least its min, an axis is not both swept and fixed, a case is a vibration or a
    shift (not both), and the design has at most 100,000 cases."""

    model_config = ConfigDict(json_schema_extra=cast("JsonDict", {"oneOf": DESIGN_ONE_OF}))

    model_id: Int = Field(description="a ready model")
    session: SessionName | None = Field(None, description="default: the model's session")
    grid: Annotated[dict[str, Any] | None, WithJsonSchema(GRID_SCHEMA)] = Field(
        None,
        description="grid design: axis -> list of values, or {min, max, num}; every "
        f"combination is a case (axes: {_AXES_TEXT})",
    )
    random: Annotated[dict[str, Any] | None, WithJsonSchema(RANDOM_SCHEMA)] = Field(
        None, description="random design: axis -> {min, max} or a list of choices"
    )
    samples: Int | None = Field(
        None, ge=1, le=100_000, description="random design: number of seeded cases"
    )
    fixed: Annotated[dict[str, Any] | None, WithJsonSchema(FIXED_SCHEMA)] = Field(
        None, description="axes held at one value"
    )
    seed: Int = Field(0, ge=0, le=2**31 - 1, description="the design's seed")
    start_s: Finite = Field(
        0.0, ge=0.0, le=60.0, description="skip the reference's first seconds [s]"
    )
    backend: SweepBackend = Field("process", description="serial, process (default) or ray")
    ray_address: str | None = Field(
        None, min_length=1, max_length=200, description="ray: the cluster to join ('auto')"
    )

    def design(self) -> dict[str, Any]:
        """The design fields that were given."""
        data = self.model_dump()
        return {k: data[k] for k in SWEEP_DESIGN_FIELDS if data[k] is not None}


class SweepOut(WithJob):
    id: int
    session_id: int
    model_id: int | None
    design: dict[str, Any]
    backend: str
    cases: int = Field(description="cases in the design")
    done: int = Field(description="cases finished (rows stored)")
    outcomes: dict[str, int] = Field(description="finished cases per outcome")
    progress: float = Field(description="0 to 1")
    status: Literal["queued", "running", "succeeded", "failed", "stopped", "interrupted"]
    active: bool
    error: str | None
    created: float
    started: float | None
    finished: float | None
    axes: list[str] = Field(description="the swept axes, in design order")
    job_id: JobId = Field(
        None, description="the job that runs it (GET /api/jobs/{id}; while it works)"
    )
    rows: list[dict[str, Any]] | None = Field(
        None,
        description="finished cases by index: params, outcome, classification, stop_s [s], "
        "peak_force_n [N], mean_abs_force_n (3) [N], amplitude_estimate_mm, duration_s [s]",
    )
