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

from typing import Any, Literal

from pydantic import Field

from app.schemas.base import (  # noqa: F401 - part of this module's API
    AMPLITUDE_MM,
    FREQUENCY_HZ,
    MAX_CLUSTERS,
    MAX_COMPONENTS,
    MAX_SYNTH,
    SESSION_DEFAULT,
    SHIFT_MM,
    Body,
    ErrorOut,
    Finite,
    Int,
    JobId,
    Out,
    SessionName,
    Vec3,
    WithJob,
)
from app.schemas.fixture import (  # noqa: F401 - part of this module's API
    FIXTURE_XY_MM,
    FIXTURE_YAW_DEG,
    FixtureOut,
    FixturePoseIn,
)
from app.schemas.runs import (  # noqa: F401 - part of this module's API
    DisturbanceIn,
    RunIn,
    RunOut,
    VibrationIn,
)
from app.schemas.sweeps import (  # noqa: F401 - part of this module's API
    SWEEP_DESIGN_FIELDS,
    SweepBackend,
    SweepIn,
    SweepOut,
)
from sim.teaching.haptic import SCALE_RANGE
from sim.teaching.recorder import RATE_RANGE

# -- sessions -----------------------------------------------------------------------


class SessionIn(Body):
    name: SessionName = Field(description="a new, unique session name (1-100 characters)")
    task: str = Field(
        "rj45",
        min_length=1,
        max_length=100,
        description="its assembly task: a built-in or user-defined task's name (GET /api/tasks)",
    )


class SessionOut(Out):
    id: int
    name: str
    task: str = Field(description="the session's assembly task (GET /api/tasks/{name})")
    created: float = Field(description="Unix time [s]")
    demonstrations: int
    models: int
    runs: int


class ActiveOut(Out):
    session_id: int = Field(description="the session being taught")
    task: str = Field(description="its task, which the live cell now holds")
    rebuilt: bool = Field(description="the live cell was rebuilt (it held another task)")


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


class ControlIn(Body):
    seat: str = Field(
        min_length=8,
        max_length=64,
        pattern=r"^[A-Za-z0-9-]+$",
        description="the page's seat (a random id it keeps for its lifetime)",
    )
    name: str | None = Field(
        None, min_length=1, max_length=60, description="how other pages name this one"
    )


class ControlOut(Out):
    holder: str | None = Field(description="who holds control; null when it is free")
    yours: bool = Field(description="the seat of this request holds it")
    ttl_s: float = Field(description="a page's lease lapses this long after its last request [s]")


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
    force_magnitude: float = Field(0.0, description="|force| on the plug [N]")
    force_fraction: float = Field(
        0.0, description="|force| over the warning level (1 at the warning), for a gauge"
    )
    force_level: Literal["ok", "caution", "limit"] = "ok"
    latch: bool = Field(False, description="the latch has snapped behind the lip")
    tick: int = Field(0, description="the simulation tick of this answer")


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
    force_fraction: float = Field(
        description="|force| over the warning level (1 at the warning), for a gauge"
    )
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
    source: Literal["rest", "gizmo", "gamepad", "spacemouse", "keyboard"] = Field(
        "rest", description="who drives the handle (the page's devices name themselves)"
    )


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
    task: str = Field("rj45", description="the assembly task it was recorded in")
    seed: int | None


class SynthesizeIn(Body):
    session: SessionName = SESSION_DEFAULT
    count: Int = Field(6, ge=1, le=MAX_SYNTH, description=f"demonstrations, 1 to {MAX_SYNTH}")
    seed: Int = Field(0, ge=0, le=2**31 - 1, description="seed of the first; then seed+1, ...")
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
    demo_ids: list[Int] = Field(
        min_length=2,
        max_length=50,
        json_schema_extra={"uniqueItems": True},
        description="ids of 2 to 50 distinct demonstrations to learn from",
    )
    clusters: Int = Field(
        10, ge=1, le=MAX_CLUSTERS, description=f"K-means phases, 1 to {MAX_CLUSTERS}"
    )
    components: Int = Field(
        12, ge=1, le=MAX_COMPONENTS, description=f"Gaussian components, 1 to {MAX_COMPONENTS}"
    )
    allow_incomplete: bool = Field(
        False, description="also learn from demonstrations marked incomplete"
    )
    wait: bool = Field(
        False,
        description="the same as ?wait=true: answer when the model is learned (201), "
        "within timeout_s; false (default): at once (202)",
    )
    task_frames: Literal["auto", "on", "off"] = Field(
        "auto",
        description="task-parameterised GMM over the start and jack frames: 'on', 'off', or "
        "'auto' (on when the demonstrations were taught at more than one jack pose)",
    )


class ModelOut(WithJob):
    id: int
    session_id: int
    status: Literal["learning", "ready", "failed", "interrupted"]
    demo_ids: list[int]
    params: dict[str, Any]
    error: str | None
    created: float
    finished: float | None
    job_id: JobId = Field(
        None, description="the job that learns it (GET /api/jobs/{id}; while it works)"
    )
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
