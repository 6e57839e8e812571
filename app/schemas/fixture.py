"""The live jack's pose and state."""

from __future__ import annotations

from typing import Annotated, Any, Literal

from pydantic import AfterValidator, Field
from pydantic_core import PydanticCustomError

from app.schemas.base import Body, Out

# -- the jack's pose ---------------------------------------------------------------------

#: Allowed offsets of the jack from its default pose (sim.cell.fixture checks again).
FIXTURE_XY_MM = 60.0
FIXTURE_YAW_DEG = 30.0


def _within(limit: float, unit: str) -> Any:
    """A float field in [-limit, limit] (in the schema as minimum/maximum) whose error
    names the whole range."""

    def check(value: float) -> float:
        if not -limit <= value <= limit:
            raise PydanticCustomError(
                "out_of_range",
                "must be within -{limit} to {limit} {unit}",
                {"limit": f"{limit:g}", "unit": unit},
            )
        return value

    return Annotated[
        float,
        Field(json_schema_extra={"minimum": -limit, "maximum": limit}),
        AfterValidator(check),
    ]


class FixturePoseIn(Body):
    """The jack's pose in the table plane, as offsets from its default pose."""

    x_mm: _within(FIXTURE_XY_MM, "mm") = Field(0.0, description="x offset, -60 to 60 [mm]")  # type: ignore[valid-type]
    y_mm: _within(FIXTURE_XY_MM, "mm") = Field(0.0, description="y offset, -60 to 60 [mm]")  # type: ignore[valid-type]
    yaw_deg: _within(FIXTURE_YAW_DEG, "deg") = Field(  # type: ignore[valid-type]
        0.0, description="rotation about the base z axis through the mouth, -30 to 30 [deg]"
    )


class FixtureOut(Out):
    """Where the live jack stands and what its disturbance does now."""

    x_mm: float = Field(description="x offset from the default pose [mm]")
    y_mm: float = Field(description="y offset from the default pose [mm]")
    yaw_deg: float = Field(description="yaw from the default pose [deg]")
    default: bool = Field(description="the jack stands at its default pose")
    mouth: list[float] = Field(description="the mouth's centre, base frame [m]")
    axis: list[float] = Field(description="the jack's y axis (vibration, shift), base frame")
    range: dict[str, float] = Field(description="allowed |offset|: x_mm, y_mm, yaw_deg")
    kind: Literal["none", "vibration", "shift"] = Field(description="the fixture's disturbance")
    amplitude_mm: float = Field(description="vibration amplitude [mm]")
    frequency_hz: float = Field(description="vibration frequency [Hz]")
    shift_mm: float = Field(description="shift step [mm]")
    moving: bool = Field(description="the fixture moves now (a vibration, or a shift under way)")
    stops_at: float | None = Field(
        description="cell time [s] the vibration stops at (its next zero crossing), when asked"
    )
    kept: bool = Field(description="a run that ended kept it going (keep_disturbance)")
    offset_mm: float = Field(description="the slide's offset along the jack's y axis [mm]")
