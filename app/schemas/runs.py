"""Runs and the vibration experiment: what to execute, under which disturbance."""

from __future__ import annotations

from typing import Annotated, Any, Literal

from pydantic import ConfigDict, Field, model_validator

from app.schemas.base import (
    AMPLITUDE_MM,
    FREQUENCY_HZ,
    SHIFT_MM,
    Body,
    Finite,
    Int,
    JobId,
    SessionName,
    WithJob,
)
from sim.evaluation.config import STOP_LIMITS

_FORCE, _AMP, _BAND = (
    STOP_LIMITS[k] for k in ("force_limit_n", "amplitude_limit_mm", "amplitude_band_mm")
)

# -- runs ------------------------------------------------------------------------------


def _disturbance_kinds(schema: dict[str, Any]) -> None:
    """The values each kind needs, in the JSON Schema (the validator below checks the
    same): a vibration a positive amplitude and frequency, a shift a non-zero step."""
    schema["anyOf"] = [
        {
            "title": "none",
            "properties": {"kind": {"const": "none"}},
        },
        {
            "title": "vibration",
            "required": ["kind", "amplitude_mm", "frequency_hz"],
            "properties": {
                "kind": {"const": "vibration"},
                "amplitude_mm": {"exclusiveMinimum": AMPLITUDE_MM[0]},
                "frequency_hz": {"exclusiveMinimum": FREQUENCY_HZ[0]},
            },
        },
        {
            "title": "shift",
            "required": ["kind", "shift_mm"],
            "properties": {
                "kind": {"const": "shift"},
                "shift_mm": {"not": {"const": 0}},
            },
        },
    ]


class DisturbanceIn(Body):
    """The fixture's motion during a run. ``kind`` says which fields matter: a
    ``vibration`` needs ``amplitude_mm`` and ``frequency_hz`` both in (0, 5], a
    ``shift`` a non-zero ``shift_mm`` within [-10, 10]; the others are ignored."""

    model_config = ConfigDict(json_schema_extra=_disturbance_kinds)

    kind: Literal["none", "vibration", "shift"] = Field("none", description="fixture motion")
    amplitude_mm: Finite = Field(
        0.0,
        ge=0.0,
        le=AMPLITUDE_MM[1],
        description="vibration amplitude [mm], in (0, 5] for a vibration",
    )
    frequency_hz: Finite = Field(
        0.0,
        ge=0.0,
        le=FREQUENCY_HZ[1],
        description="vibration frequency [Hz], in (0, 5] for a vibration",
    )
    shift_mm: Finite = Field(
        0.0,
        ge=SHIFT_MM[0],
        le=SHIFT_MM[1],
        description="step shift along Y [mm], within +-10; non-zero for a shift",
    )

    @model_validator(mode="after")
    def _kind_needs_values(self) -> DisturbanceIn:
        if self.kind == "vibration" and not (self.amplitude_mm > 0 and self.frequency_hz > 0):
            raise ValueError(
                "a vibration needs amplitude_mm in (0, 5] and frequency_hz in (0, 5], got "
                f"amplitude_mm={self.amplitude_mm:g}, frequency_hz={self.frequency_hz:g}"
            )
        if self.kind == "shift" and self.shift_mm == 0:
            raise ValueError("a shift needs a non-zero shift_mm within [-10, 10]")
        return self


def _no_disturbance() -> DisturbanceIn:
    return DisturbanceIn.model_validate({})


class RunIn(Body):
    model_id: Int = Field(description="a ready model")
    session: SessionName | None = Field(None, description="default: the model's session")
    disturbance: DisturbanceIn = Field(default_factory=_no_disturbance)
    admittance: bool = Field(True, description="admittance control (false: impedance only)")
    realtime: bool = Field(
        True, description="execute in the live cell in real time (false: headless, fast)"
    )
    force: bool = Field(False, description="execute even if the dry run finds it unsafe")
    force_limit_n: Finite | None = Field(
        None,
        ge=_FORCE.low,
        le=_FORCE.high,
        description=f"safety stop above this force [N], {_FORCE.low:g} to {_FORCE.high:g} "
        "(default 25)",
    )
    amplitude_limit_mm: Finite | None = Field(
        None,
        ge=_AMP.low,
        le=_AMP.high,
        description="vibration amplitude [mm] at or below which the run never stops, "
        f"{_AMP.low:g} to {_AMP.high:g} (default 1.0, the paper's)",
    )
    amplitude_band_mm: Finite | None = Field(
        None,
        ge=_BAND.low,
        le=_BAND.high,
        description="width of the resolution band above the amplitude limit [mm], "
        f"{_BAND.low:g} to {_BAND.high:g} (default: the part's play across its opening, "
        "2 x clearance per side; 0.4 for RJ45): at or above limit + band the run always "
        "stops; docs/stop-table.md gives the measured record for the default",
    )
    keep_disturbance: bool = Field(
        False,
        description="a real-time run only: keep the fixture's vibration going after the run "
        "ends (default: it stops at its next zero crossing; POST /api/fixture/stop later)",
    )


class RunOut(WithJob):
    id: int
    session_id: int
    model_id: int | None
    kind: Literal["run", "experiment"]
    params: dict[str, Any]
    status: Literal["queued", "running", "succeeded", "failed", "stopped", "interrupted"]
    active: bool
    progress: float = Field(description="0 to 1")
    outcome: dict[str, Any] | None
    created: float
    started: float | None
    finished: float | None
    events: Any = Field(description="the events (GET one run) or their number (lists)")
    job_id: JobId = Field(
        None,
        description="the job that executes it headless (GET /api/jobs/{id}; while it "
        "works); null for a real-time run (the live cell executes it)",
    )
    live: dict[str, Any] | None = Field(None, description="live evaluation while executing")
    traces: Any = None


class VibrationIn(Body):
    model_id: Int = Field(description="a ready model")
    session: SessionName | None = Field(None, description="default: the model's session")
    freqs_hz: list[Annotated[Finite, Field(gt=FREQUENCY_HZ[0], le=FREQUENCY_HZ[1])]] = Field(
        default_factory=lambda: [0.5, 1.0, 1.5],
        min_length=1,
        max_length=10,
        description="vibration frequencies [Hz], each in (0, 5]",
    )
    amplitude_mm: Finite = Field(
        1.0, gt=AMPLITUDE_MM[0], le=AMPLITUDE_MM[1], description="amplitude [mm], in (0, 5]"
    )
    trials: Int = Field(
        4,
        ge=1,
        le=10,
        description="insertions per frequency and controller, each with its own seeded "
        "vibration phase at onset (the paper's Table 1 averages 4); 1 to 10",
    )
