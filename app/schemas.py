"""The REST API's request and response schemas (pydantic), with units in every description.

Units: positions in metres, forces in newtons, times in seconds, except where
a field name says otherwise (``_mm``, ``_hz``). Vectors are JSON arrays in the
base frame, quaternions ``[w, x, y, z]``. Request bodies refuse unknown fields
and non-finite numbers (NaN, inf), so a typo or a NaN is a 422, never a
silent default. They are strict about JSON types: a number field takes a JSON
number (an integer is a number), never ``true`` or ``"1"``; an integer field
takes a JSON integer, a boolean field only ``true`` or ``false``. Every rule a
body is checked against is in its JSON Schema (ranges, distinct ids, the
values a disturbance kind needs), so a schema-valid body is refused only for
the state of the studio (404, 409, 429) or for what the schema cannot say
(documented on the operation).
"""

from __future__ import annotations

from typing import Annotated, Any, Literal

from pydantic import AfterValidator, BaseModel, ConfigDict, Field, Strict, model_validator
from pydantic_core import PydanticCustomError

from sim.haptic import SCALE_RANGE
from sim.recorder import RATE_RANGE

#: A finite JSON number (an integer is one; a boolean or a string is not).
Finite = Annotated[float, Strict(), Field(allow_inf_nan=False)]
#: Three finite numbers. (``strict=False`` only lets the JSON array become a tuple;
#: each item stays strict.)
Vec3 = Annotated[
    tuple[Finite, Finite, Finite], Field(strict=False, description="(x, y, z), base frame [m]")
]

#: Ranges accepted at the API (the packages check again).
MAX_CLUSTERS = 50
MAX_COMPONENTS = 64
MAX_SYNTH = 20
AMPLITUDE_MM = (0.0, 5.0)  # vibration amplitude, exclusive low end
FREQUENCY_HZ = (0.0, 5.0)  # vibration frequency, exclusive low end
SHIFT_MM = (-10.0, 10.0)
SESSION_DEFAULT = "sample"

SessionName = Annotated[
    str,
    Field(
        min_length=1,
        max_length=100,
        description="name of an existing session (see GET /api/sessions)",
    ),
]


class Body(BaseModel):
    """Base of every request body: unknown fields, NaN/inf and the wrong JSON type (a
    boolean or a string for a number, a number for a boolean) are refused."""

    model_config = ConfigDict(extra="forbid", allow_inf_nan=False, strict=True)


class Out(BaseModel):
    """Base of responses."""

    model_config = ConfigDict(extra="allow")


class ErrorOut(BaseModel):
    error: str = Field(description="machine-readable code, e.g. 'invalid_request', 'not_found'")
    detail: str = Field(description="what was wrong and what is allowed")


# -- sessions -----------------------------------------------------------------------


class SessionIn(Body):
    name: SessionName = Field(description="a new, unique session name (1-100 characters)")


class SessionOut(Out):
    id: int
    name: str
    created: float = Field(description="Unix time [s]")
    demonstrations: int
    models: int
    runs: int


# -- teaching -----------------------------------------------------------------------


class GrabIn(Body):
    handle: Vec3 | None = Field(
        default=None,
        description="handle (gizmo) position at the grab [m]; default: the TCP target",
    )


class MoveIn(Body):
    handle: Vec3 = Field(
        description="handle (gizmo) position [m]; the TCP target moves by scale times the "
        "handle's displacement since the grab"
    )


class ScaleIn(Body):
    scale: Finite = Field(
        ge=SCALE_RANGE[0],
        le=SCALE_RANGE[1],
        description=f"haptic scale, target metres per handle metre, within "
        f"[{SCALE_RANGE[0]}, {SCALE_RANGE[1]}]",
    )


class TeachOut(Out):
    held: bool = Field(description="the handle is held")
    scale: float = Field(description="haptic scale (target m per handle m)")
    target: list[float] = Field(description="TCP target (x, y, z) [m]")
    clipped: bool = Field(False, description="the last move was clipped to the workspace")
    queued_tick: int | None = Field(None, description="sim tick when the move was queued")
    applied_tick: int | None = Field(None, description="sim tick when it took effect")
    handle_to_target_ticks: int | None = Field(
        None, description="ticks (10 ms each) from queueing to effect"
    )


# -- state --------------------------------------------------------------------------


class StateOut(Out):
    tick: int = Field(description="10 ms simulation ticks since start")
    sim_time: float = Field(description="cell time since its last reset [s]")
    sim_clock: float = Field(description="simulated seconds since the server started [s]")
    mode: Literal["idle", "teaching", "recording", "running"]
    tcp_position: list[float] = Field(description="plug tip (x, y, z), base frame [m]")
    tcp_quat: list[float] = Field(description="plug orientation (w, x, y, z)")
    tcp_velocity: list[float] = Field(description="linear [m/s] (3) then angular [rad/s] (3)")
    target: list[float] = Field(description="commanded TCP position [m]")
    force: list[float] = Field(description="force of the environment on the plug [N]")
    torque: list[float] = Field(description="torque on the plug about the sensor [N m]")
    force_magnitude: float = Field(description="|force| [N]")
    force_level: Literal["ok", "caution", "limit"]
    force_warning: bool
    fixture_pose: dict[str, float] = Field(
        description="the jack's pose: x_mm, y_mm, yaw_deg offsets from its default pose"
    )
    fixture_offset: float = Field(
        description="fixture slide position along the jack's own y axis from its pose [m]"
    )
    fixture_offset_mm: float
    depth: float = Field(description="insertion depth [m] (0 outside the jack)")
    depth_mm: float
    latch: bool = Field(description="the latch has snapped behind the lip")
    latch_angle: float = Field(description="latch tab angle [rad]")
    success: bool = Field(description="full depth with the latch engaged")
    held: bool
    scale: float
    recording: dict[str, Any] | None = Field(
        description="{demo_id, samples, rate_hz, duration_s} while recording"
    )
    run: dict[str, Any] | None = Field(
        description="live run: {run_id, phase, progress, state S, changes H, classification, "
        "rc, amplitude_m, frequency_hz}"
    )
    realtime: dict[str, float] = Field(
        description="{ratio: sim/wall time over the last second, resyncs, lag_ms}"
    )
    wall: float = Field(description="server monotonic clock at the snapshot [s]")


# -- recordings ------------------------------------------------------------------------


class RecordingStartIn(Body):
    session: SessionName = SESSION_DEFAULT
    name: str | None = Field(None, min_length=1, max_length=100, description="display name")
    rate_hz: Finite = Field(
        100.0,
        ge=RATE_RANGE[0],
        le=RATE_RANGE[1],
        description=f"recording rate [Hz], within [{RATE_RANGE[0]:g}, {RATE_RANGE[1]:g}]",
    )
    source: Literal["rest", "gizmo"] = Field("rest", description="who drives the handle")


# -- demonstrations -------------------------------------------------------------------


class DemoOut(Out):
    id: int
    session_id: int
    name: str
    status: Literal["recording", "complete", "incomplete"]
    complete: bool
    recording: bool
    recovered: bool = Field(description="assembled from streamed chunks after a crash")
    created: float = Field(description="Unix time [s]")
    finished: float | None
    samples: int
    duration_s: float
    peak_force_n: float
    success: bool
    source: str | None
    rate: float | None = Field(description="recording rate [Hz]")
    scale: float | None
    seed: int | None


class SynthesizeIn(Body):
    session: SessionName = SESSION_DEFAULT
    count: int = Field(6, ge=1, le=MAX_SYNTH, description=f"demonstrations, 1 to {MAX_SYNTH}")
    seed: int = Field(0, ge=0, le=2**31 - 1, description="seed of the first; then seed+1, ...")
    rate_hz: Finite = Field(
        100.0, ge=RATE_RANGE[0], le=RATE_RANGE[1], description="recording rate [Hz]"
    )
    fixture_poses: list[FixturePoseIn] | None = Field(
        None,
        min_length=1,
        max_length=MAX_SYNTH,
        description="jack poses, cycled over the demonstrations (default: where the live "
        "jack stands)",
    )


class JobOut(Out):
    id: int
    kind: str
    ref: dict[str, Any]
    status: Literal["queued", "running", "done", "failed", "cancelled"]
    stage: str
    progress: float = Field(description="0 to 1")
    result: Any = None
    error: str | None = None
    error_code: str | None = None
    created: float
    started: float | None
    finished: float | None


# -- models ----------------------------------------------------------------------------


class LearnIn(Body):
    session: SessionName | None = Field(
        None, description="session of the model (default: that of the first demonstration)"
    )
    demo_ids: list[int] = Field(
        min_length=2,
        max_length=50,
        json_schema_extra={"uniqueItems": True},
        description="ids of 2 to 50 distinct demonstrations to learn from",
    )
    clusters: int = Field(
        10, ge=1, le=MAX_CLUSTERS, description=f"K-means phases, 1 to {MAX_CLUSTERS}"
    )
    components: int = Field(
        12, ge=1, le=MAX_COMPONENTS, description=f"Gaussian components, 1 to {MAX_COMPONENTS}"
    )
    allow_incomplete: bool = Field(
        False, description="also learn from demonstrations marked incomplete"
    )
    wait: bool = Field(
        True, description="answer when the model is learned (201); false: at once (202)"
    )
    task_frames: Literal["auto", "on", "off"] = Field(
        "auto",
        description="task-parameterised GMM over the start and jack frames: 'on', 'off', or "
        "'auto' (on when the demonstrations were taught at more than one jack pose)",
    )


class ModelOut(Out):
    id: int
    session_id: int
    status: Literal["learning", "ready", "failed", "interrupted"]
    demo_ids: list[int]
    params: dict[str, Any]
    error: str | None
    created: float
    finished: float | None
    progress: dict[str, Any] | None = Field(None, description="{stage, fraction} while learning")
    summary: dict[str, Any] | None = Field(
        None, description="{samples, duration_s [s], demos, reference (index), timings [s]}"
    )
    quality: dict[str, Any] | None = Field(None, description="the learning quality report")
    dry_run: dict[str, Any] | None = Field(
        None, description="force-field dry run: {safe, reasons, min_clearance_mm, ...}"
    )
    reference: dict[str, Any] | None = Field(
        None,
        description="reference trajectory decimated to rate_hz: {rate_hz, t [s], position "
        "(n,3) [m], position_cov (n,3,3) [m^2], force (n,3) expected force [N], "
        "force_cov (n,3,3) [N^2]}",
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
    model_id: int = Field(description="a ready model")
    session: SessionName | None = Field(None, description="default: the model's session")
    disturbance: DisturbanceIn = Field(default_factory=_no_disturbance)
    admittance: bool = Field(True, description="admittance control (false: impedance only)")
    realtime: bool = Field(
        True, description="execute in the live cell in real time (false: headless, fast)"
    )
    force: bool = Field(False, description="execute even if the dry run finds it unsafe")
    force_limit_n: Finite | None = Field(
        None,
        ge=1.0,
        le=200.0,
        description="safety stop above this force [N], 1 to 200 (default 25)",
    )
    keep_disturbance: bool = Field(
        False,
        description="a real-time run only: keep the fixture's vibration going after the run "
        "ends (default: it stops at its next zero crossing; POST /api/fixture/stop later)",
    )


class RunOut(Out):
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
    live: dict[str, Any] | None = Field(None, description="live evaluation while executing")
    traces: Any = None


class VibrationIn(Body):
    model_id: int = Field(description="a ready model")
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
    trials: int = Field(
        4,
        ge=1,
        le=10,
        description="insertions per frequency and controller, each with its own seeded "
        "vibration phase at onset (the paper's Table 1 averages 4); 1 to 10",
    )


# -- the jack's pose ---------------------------------------------------------------------

#: Allowed offsets of the jack from its default pose (sim.fixture checks again).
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


SynthesizeIn.model_rebuild()  # its fixture_poses refer to FixturePoseIn, defined above
