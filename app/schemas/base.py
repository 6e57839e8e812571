"""What every schema stands on: the body and reply bases, finite numbers, the ranges."""

from __future__ import annotations

from typing import Annotated, Any

from pydantic import (
    BaseModel,
    BeforeValidator,
    ConfigDict,
    Field,
    SerializerFunctionWrapHandler,
    Strict,
    WithJsonSchema,
    model_serializer,
)

#: A finite JSON number (an integer is one; a boolean or a string is not).
Finite = Annotated[float, Strict(), Field(allow_inf_nan=False)]


def _integral(value: Any) -> Any:
    """A float with no fractional part as the int it equals; anything else unchanged (the
    strict int check then refuses it)."""
    if type(value) is float and value.is_integer():
        return int(value)
    return value


#: A JSON integer: ``9`` or ``9.0`` (JSON Schema's ``integer`` is any number whose
#: fractional part is zero), never ``9.5``, ``true`` or ``"9"``.
Int = Annotated[int, BeforeValidator(_integral)]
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


#: The id of the job that works on a resource: present while the work goes on, absent
#: (never null) otherwise (:class:`WithJob`), so a client following it never reads
#: ``/api/jobs/null``.
JobId = Annotated[int | None, WithJsonSchema({"type": "integer", "minimum": 1})]


class WithJob(Out):
    """A response of a resource that work makes: its ``job_id`` (:data:`JobId`) is left
    out while no job works on it."""

    @model_serializer(mode="wrap")
    def _without_idle_job(self, handler: SerializerFunctionWrapHandler) -> dict[str, Any]:
        out = handler(self)
        if "job_id" in out and out["job_id"] is None:
            del out["job_id"]
        return out


class ErrorOut(BaseModel):
    error: str = Field(description="machine-readable code, e.g. 'invalid_request', 'not_found'")
    detail: str = Field(description="what was wrong and what is allowed")
