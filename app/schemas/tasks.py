"""Schemas of the assembly tasks (``/api/tasks``): what a task shows of itself."""

from __future__ import annotations

from typing import Any

from pydantic import Field

from app.schemas.base import Out


class TaskSummaryOut(Out):
    name: str
    description: str
    part: str = Field(description="the part's shape: box or cylinder")
    part_mm: list[float] = Field(description="the part's width and height (or diameter) [mm]")
    hole_mm: list[float] = Field(description="the hole's opening across x and y [mm]")
    clearance_mm: float = Field(description="the largest clearance per side [mm]")
    band_mm: float = Field(description="the evaluation's band, the play across [mm]")
    depth_mm: float = Field(description="insertion depth [mm]")
    latch: bool
    detent: bool


class TaskOut(Out):
    name: str
    builtin: bool = Field(description="a built-in task (else one a user defined)")
    summary: TaskSummaryOut
    spec: dict[str, Any] = Field(
        description="the specification (mm, g, s), as POST /api/tasks takes it"
    )
