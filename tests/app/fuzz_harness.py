"""The API fuzz's harness (``test_hardening_fuzz.py`` has the passes and their module
docstring says what they check): the bounds on background work, the app under test
with its seeded rows, the engine's configuration and its report."""

from __future__ import annotations

import hashlib
import json
import re
import time
from collections import Counter
from typing import Any
from urllib.parse import parse_qsl, urlencode

import pytest

schemathesis = pytest.importorskip("schemathesis")

from schemathesis.config import SchemathesisConfig  # noqa: E402
from schemathesis.engine import events  # noqa: E402
from schemathesis.engine import from_schema as engine_for  # noqa: E402

from tests.support import wait_for  # noqa: E402

TOKEN = "fuzz-token-0123456789"
AUTH = {"Authorization": f"Bearer {TOKEN}"}
SEED_SESSION = "fuzz-seed"
#: Fuzzing-phase cases per operation (the coverage phase enumerates its own set),
#: stateful steps per scenario; the same seed every time (deterministic).
EXAMPLES = 8
STEPS = 8
SEED = 20240514
_CHANGES = ("POST", "PUT", "PATCH", "DELETE")
#: The phases the suite requires (probing and the examples phase run too; the
#: schema has no examples, so the latter has nothing to send).
PHASES = ("coverage", "fuzzing", "stateful")

#: Per-operation check settings; each with its reason.
OPERATIONS: list[dict[str, Any]] = [
    {
        # The JSON import body's schema says every field and shape, but two rules are
        # beyond JSON Schema: all arrays have the same number of samples, and t
        # strictly increases. They are in the body's description and the 422 is
        # documented on the operation; a schema-valid body that breaks them is
        # refused with 422 invalid_demonstration, which this check must accept.
        "include-path": "/api/demos",
        "include-method": "POST",
        "checks": {
            "positive_data_acceptance": {
                "expected-statuses": ["2xx", "3xx", "401", "403", "404", "409", "422", "429"],
            }
        },
    },
]


class Bounded:
    """ASGI wrapper the fuzzer talks to (the app's lifespan is run by the fixture).

    * A schema-valid request that starts background work is made small: synthesis
      ``count: 1``, learning ``wait: false`` with at most 6 clusters / 8 components,
      a headless run, a one-frequency experiment, a sweep of at most two values per
      axis and two random samples (each value is replaced only when the schema allows
      the one it replaces; a sweep only when its whole body is schema-valid), and
      ``?wait=true`` on any of them becomes ``wait=false``: the answers are the
      never-blocking ones, and the fuzzer's work stays short.
    * A DELETE of a seeded demonstration gets 409 ``conflict`` (documented) without
      reaching the app: the seeded rows stay.
    * Every answer's method, path, status and headers are logged for the asserts, and
      how long each request took to answer (:attr:`seconds`, the same order).
    """

    def __init__(self, app: Any) -> None:
        self.app = app
        self.kept: set[int] = set()
        self.log: list[tuple[str, str, int, dict[str, str]]] = []
        #: Per logged answer: seconds from the request to its response's start.
        self.seconds: list[float] = []

    async def __call__(self, scope: dict[str, Any], receive: Any, send: Any) -> None:
        if scope["type"] == "lifespan":  # the fixture runs the app's own lifespan
            while True:
                message = await receive()
                await send({"type": message["type"] + ".complete"})
                if message["type"] == "lifespan.shutdown":
                    return
        if scope["type"] != "http":
            await self.app(scope, receive, send)
            return
        method, path = scope["method"], scope["path"]
        if method == "DELETE" and path.startswith("/api/demos/"):
            tail = path.rsplit("/", 1)[-1]
            if tail.isdigit() and int(tail) in self.kept and _authorised(scope):
                await _conflict(send, f"demonstration {tail} is kept by the fuzz test")
                self.log.append((method, path, 409, {}))
                self.seconds.append(0.0)
                return
        if method == "POST" and (path in _BOUNDS or _RESUME.fullmatch(path)):
            scope = {**scope, "query_string": _no_wait(scope.get("query_string", b""))}
        if method == "POST" and path in _BOUNDS:
            receive = await _bounded_body(receive, _BOUNDS[path])
        started = time.perf_counter()  # the app's answer, not this wrapper's bounding

        async def logged(message: dict[str, Any]) -> None:
            if message["type"] == "http.response.start":
                headers = {k.decode().lower(): v.decode() for k, v in message.get("headers", [])}
                self.log.append((method, path, message["status"], headers))
                self.seconds.append(time.perf_counter() - started)
            await send(message)

        await self.app(scope, receive, logged)


def _authorised(scope: dict[str, Any]) -> bool:
    return dict(scope.get("headers") or ()).get(b"authorization") == AUTH["Authorization"].encode()


async def _conflict(send: Any, detail: str) -> None:
    body = json.dumps({"error": "conflict", "detail": detail}).encode()
    headers = [(b"content-type", b"application/json"), (b"content-length", str(len(body)).encode())]
    await send({"type": "http.response.start", "status": 409, "headers": headers})
    await send({"type": "http.response.body", "body": body})


def _is_int(v: Any) -> bool:
    return isinstance(v, int) and not isinstance(v, bool)


def _synth(body: dict[str, Any]) -> None:
    if _is_int(body.get("count")) and 1 <= body["count"] <= 20:
        body["count"] = 1
    elif "count" not in body:
        body["count"] = 1


def _learn(body: dict[str, Any]) -> None:
    if body.get("wait", True) is True:
        body["wait"] = False
    for key, top in (("clusters", 6), ("components", 8)):
        if _is_int(body.get(key)) and top < body[key] <= 64:
            body[key] = top
        elif key not in body:
            body[key] = top


def _run(body: dict[str, Any]) -> None:
    if body.get("realtime", True) is True:
        body["realtime"] = False


def _experiment(body: dict[str, Any]) -> None:
    freqs = body.get("freqs_hz")
    if isinstance(freqs, list) and 1 < len(freqs) <= 10:
        body["freqs_hz"] = freqs[:1]
    elif "freqs_hz" not in body:
        body["freqs_hz"] = [1.0]


def _sweep(body: dict[str, Any]) -> None:
    if not _SWEEP_VALID(body):
        return
    if _is_int(body.get("samples")):
        body["samples"] = min(body["samples"], 2)
    for spec in (body.get("grid") or {}).values():
        if isinstance(spec, list):
            del spec[2:]
        elif isinstance(spec, dict):
            spec["num"] = min(spec["num"], 2)


def _sweep_validator() -> Any:
    from jsonschema import Draft202012Validator

    from app.schemas import SweepIn

    return Draft202012Validator(SweepIn.model_json_schema()).is_valid


_SWEEP_VALID = _sweep_validator()
_RESUME = re.compile(r"/api/sweeps/[^/]+/resume")
#: Query values FastAPI reads as true (pydantic's lax booleans).
_TRUE = {"1", "on", "t", "true", "y", "yes"}

_BOUNDS = {
    "/api/demos/synthesize": _synth,
    "/api/models": _learn,
    "/api/runs": _run,
    "/api/experiments/vibration": _experiment,
    "/api/sweeps": _sweep,
}


def _no_wait(query: bytes) -> bytes:
    """``query`` with ``wait`` set to false where it asks to wait (other values stay)."""
    pairs = parse_qsl(query.decode("latin-1"), keep_blank_values=True)
    kept = [(k, "false" if k == "wait" and v.lower() in _TRUE else v) for k, v in pairs]
    return urlencode(kept).encode("latin-1")


async def _bounded_body(receive: Any, bound: Any) -> Any:
    """``receive`` replaying the body, bounded when it is a JSON object."""
    chunks = []
    while True:
        message = await receive()
        chunks.append(message.get("body", b""))
        if not message.get("more_body", False):
            break
    raw = b"".join(chunks)
    try:
        body = json.loads(raw) if raw else None
    except ValueError:
        body = None
    if isinstance(body, dict):
        bound(body)
        raw = json.dumps(body).encode()
    sent = False

    async def replay() -> dict[str, Any]:
        nonlocal sent
        if sent:
            return await receive()
        sent = True
        return {"type": "http.request", "body": raw, "more_body": False}

    return replay


class Fuzz:
    """The fuzzed app, the wrapper the fuzzer calls, the seeded ids and a client."""

    def __init__(self, app: Any, client: Any) -> None:
        self.app = app
        self.bounded = Bounded(app)
        self.client = client
        self.seeded: dict[str, list[int]] = {}
        #: Seeded ids by path parameter name (drawn half of the time).
        self.pins: dict[str, list[int]] = {}

    @property
    def studio(self) -> Any:
        return self.app.state.studio

    def wait_job(self, job_id: int, timeout: float = 180.0) -> dict[str, Any]:
        return wait_for(
            lambda: self.client.get(f"/api/jobs/{job_id}").json(),
            lambda job: job["status"] not in ("queued", "running"),
            timeout,
            0.1,
            what=f"job {job_id} to finish",
        )

    def idle(self, timeout: float = 240.0) -> None:
        """Wait until no job runs, stop a recording or a live run the fuzzer left going."""
        st = self.studio
        if st.sim.recording_id is not None:
            self.client.post("/api/recordings/stop", headers=AUTH)
        if st.runs.active is not None:
            self.client.post(f"/api/runs/{st.runs.active}/stop", headers=AUTH)
        for sweep in st.store.sweeps.list():
            if sweep["active"]:
                self.client.post(f"/api/sweeps/{sweep['id']}/stop", headers=AUTH)
        wait_for(
            lambda: ([j.as_dict() for j in st.jobs.list() if j.active], st.runs.active),
            lambda busy: not busy[0] and busy[1] is None,
            timeout,
            0.2,
            what="no job or run active (the active jobs, the active run)",
        )
        st.writer.call(lambda: None)  # every queued write has landed


def _digest(arrays: dict[str, Any]) -> str:
    h = hashlib.sha256()
    for name in sorted(arrays):
        h.update(name.encode())
        h.update(memoryview(arrays[name]).tobytes())
    return h.hexdigest()


def snapshot(store: Any) -> dict[str, Any]:
    """Every row of every table, with digests of the arrays, keyed by table and id."""
    demos = {}
    for info in store.demonstrations.list():
        if info["recording"]:
            demos[info["id"]] = info
        else:
            _, demo = store.demonstrations.get(info["id"])
            demos[info["id"]] = {**info, "arrays": _digest(demo.arrays())}
    models = {}
    for info in store.models.list():
        arrays = store.models.load(info["id"])[1] if info["status"] == "ready" else {}
        models[info["id"]] = {**info, "arrays": _digest(arrays)}
    runs = {
        info["id"]: {
            **info,
            "events": store.runs.events(info["id"]),
            "traces": _digest(store.runs.traces(info["id"])),
        }
        for info in store.runs.list()
    }
    sessions = {s["id"]: s for s in store.sessions.list()}
    return {
        "sessions": sessions,
        "demos": demos,
        "models": models,
        "runs": runs,
        "counts": store.counts(),
    }


def _config(fz: Fuzz, headers: dict[str, str], seed: int) -> SchemathesisConfig:
    pins = fz.pins
    parameters: dict[str, Any] = {}
    for name in pins:
        parameters[f"path.{name}"] = {"dictionary": name, "probability": 0.5}
    parameters["body.model_id"] = {"dictionary": "model_id", "probability": 0.5}
    parameters["query.session"] = {"dictionary": "session", "probability": 0.5}
    dictionaries: dict[str, Any] = {n: {"values": v} for n, v in pins.items()}
    dictionaries["session"] = {"values": [SEED_SESSION]}
    return SchemathesisConfig.from_dict(
        {
            "seed": seed,
            "workers": 1,
            "continue-on-failure": True,
            "headers": headers,
            "generation": {"max-examples": EXAMPLES, "deterministic": True, "database": "none"},
            "phases": {"stateful": {"max-steps": STEPS}},
            "dictionaries": dictionaries,
            "parameters": parameters,
            "operations": OPERATIONS,
        }
    )


class Report:
    """What one engine run did: cases per phase, failures, and the answers logged."""

    def __init__(self) -> None:
        self.cases: Counter[str] = Counter()
        self.failures: list[str] = []
        self.statuses: Counter[int] = Counter()
        #: The slowest answers: (seconds, method, path, status), slowest first.
        self.slowest: list[tuple[float, str, str, int]] = []

    def text(self, name: str) -> str:
        lines = [f"{name}: cases per phase {dict(self.cases)}; statuses {dict(self.statuses)}"]
        lines += [f"slowest: {s:.3f} s {m} {p} -> {c}" for s, m, p, c in self.slowest[:5]]
        lines += sorted(set(self.failures))[:40]
        return "\n".join(lines)


def _engine(fz: Fuzz, headers: dict[str, str], seed: int = SEED) -> Report:
    """One ``st run``: probing, then the coverage, fuzzing and stateful phases."""
    schema = schemathesis.openapi.from_asgi(
        "/openapi.json", fz.bounded, config=_config(fz, headers, seed)
    )
    report = Report()
    start = len(fz.bounded.log)
    for event in engine_for(schema).execute():
        if isinstance(event, events.ScenarioFinished):
            report.cases[event.phase.value] += len(event.recorder.cases)
            for checks in event.recorder.checks.values():
                for check in checks:
                    if check.status.name == "FAILURE":
                        info = check.failure_info
                        message = info.failure.message if info is not None else ""
                        code = info.code_sample if info is not None else ""
                        report.failures.append(
                            f"[{event.phase.value}] {event.label} {check.name}: {message}"
                            f"\n    reproduce: {code[:600]}"
                        )
        elif isinstance(event, events.NonFatalError):
            report.failures.append(f"[error] {event.label}: {event.info}")
        elif isinstance(event, events.FatalError | events.Interrupted):
            report.failures.append(f"[fatal] {event!r}")
    report.statuses.update(status for _, _, status, _ in fz.bounded.log[start:])
    timed = zip(fz.bounded.seconds[start:], fz.bounded.log[start:], strict=True)
    report.slowest = sorted(((s, m, p, c) for s, (m, p, c, _) in timed), reverse=True)[:20]
    return report


def _assert_phases_ran(report: Report) -> None:
    for phase in PHASES:
        assert report.cases[phase] > 0, report.text(f"phase {phase} sent nothing")
    assert sum(report.cases.values()) >= 1000, report.text("too few cases")
