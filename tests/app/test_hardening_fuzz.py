"""API fuzzing: schemathesis' own engine runs its coverage, fuzzing and stateful phases
against the app's OpenAPI schema, with every default check.

One dedicated in-process app (real simulation thread, real SQLite in a
temporary folder, no viser) with a token, seeded with a session, two scripted
demonstrations, a model and a finished headless run. The engine is the one
``st run`` uses (probing, then the phases), over the ASGI app, in two passes:

1. **Without the token**: every change must be refused with 401 (and
   ``WWW-Authenticate: Bearer``), every read must answer as documented, and
   afterwards the store is exactly as before, every row of every table.
2. **With the token**: every operation for real. The fuzzer's own rows may
   come and go, but the seeded rows are never deleted (a DELETE of a seeded
   demonstration is answered 409 by the test's wrapper, see :class:`Bounded`)
   and must be byte-identical afterwards.

Path and body ids are drawn half of the time from the seeded rows (schemathesis
"dictionaries"), so the operations reach a real demonstration, model or run.
Operations that start background work are kept small by :class:`Bounded` so
the pass stays short on two cores (only values the schema allows are changed,
so a schema-violating body stays one). Every default check runs; the one
relaxation is written next to it in :data:`OPERATIONS`.
"""

from __future__ import annotations

import hashlib
import json
import time
from collections import Counter
from collections.abc import Iterator
from typing import Any

import pytest

from tests.app.conftest import make_client

schemathesis = pytest.importorskip("schemathesis")

from schemathesis.config import SchemathesisConfig  # noqa: E402
from schemathesis.engine import events  # noqa: E402
from schemathesis.engine import from_schema as engine_for  # noqa: E402
from schemathesis.python import asgi  # noqa: E402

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
      a headless run, a one-frequency experiment (each value is replaced only when
      the schema allows the one it replaces).
    * A DELETE of a seeded demonstration gets 409 ``conflict`` (documented) without
      reaching the app: the seeded rows stay.
    * Every answer's method, path, status and headers are logged for the asserts.
    """

    def __init__(self, app: Any) -> None:
        self.app = app
        self.kept: set[int] = set()
        self.log: list[tuple[str, str, int, dict[str, str]]] = []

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
                return
        if method == "POST" and path in _BOUNDS:
            receive = await _bounded_body(receive, _BOUNDS[path])
        status: list[int] = []

        async def logged(message: dict[str, Any]) -> None:
            if message["type"] == "http.response.start":
                status.append(message["status"])
                headers = {k.decode().lower(): v.decode() for k, v in message.get("headers", [])}
                self.log.append((method, path, message["status"], headers))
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


_BOUNDS = {
    "/api/demos/synthesize": _synth,
    "/api/models": _learn,
    "/api/runs": _run,
    "/api/experiments/vibration": _experiment,
}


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
        deadline = time.monotonic() + timeout
        while time.monotonic() < deadline:
            job = self.client.get(f"/api/jobs/{job_id}").json()
            if job["status"] not in ("queued", "running"):
                return job
            time.sleep(0.1)
        raise AssertionError(f"job {job_id} did not finish in {timeout} s")

    def idle(self, timeout: float = 240.0) -> None:
        """Wait until no job runs, stop a recording or a live run the fuzzer left going."""
        st = self.studio
        if st.sim.recording_id is not None:
            self.client.post("/api/recordings/stop", headers=AUTH)
        if st.runs.active is not None:
            self.client.post(f"/api/runs/{st.runs.active}/stop", headers=AUTH)
        deadline = time.monotonic() + timeout
        while any(j.active for j in st.jobs.list()) or st.runs.active is not None:
            assert time.monotonic() < deadline, [j.as_dict() for j in st.jobs.list() if j.active]
            time.sleep(0.2)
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


@pytest.fixture(scope="module")
def fuzz(tmp_path_factory: pytest.TempPathFactory) -> Iterator[Fuzz]:
    from app.server import create_app
    from app.settings import Settings

    data = tmp_path_factory.mktemp("fuzz")
    app = create_app(
        Settings(data_dir=data, port=0, viser_port=0, sample=False, token=TOKEN, viser=False)
    )
    # The app's lifespan runs in Starlette's test client, not in schemathesis' registry
    # (the engine ends the lifespans it knows at the end of every run).
    try:
        with make_client(app) as client:
            fz = Fuzz(app, client)
            _seed(fz)
            yield fz
    finally:
        asgi.shutdown_lifespans()


def _seed(fz: Fuzz) -> None:
    c = fz.client
    assert c.post("/api/sessions", json={"name": SEED_SESSION}, headers=AUTH).status_code == 201
    r = c.post(
        "/api/demos/synthesize", json={"session": SEED_SESSION, "count": 2, "seed": 4}, headers=AUTH
    )
    job = fz.wait_job(r.json()["id"])
    assert job["status"] == "done", job
    demo_ids = job["result"]["demo_ids"]
    body = {"demo_ids": demo_ids, "clusters": 6, "components": 8}
    model = c.post("/api/models", json=body, headers=AUTH).json()
    assert model["status"] == "ready", model
    r = c.post("/api/runs", json={"model_id": model["id"], "realtime": False}, headers=AUTH)
    assert r.status_code == 202, r.text
    fz.idle()
    run = c.get(f"/api/runs/{r.json()['id']}", params={"traces": "false"}).json()
    assert not run["active"], run
    fz.seeded = {"demos": demo_ids, "models": [model["id"]], "runs": [run["id"]]}
    fz.bounded.kept = set(demo_ids)
    session_id = fz.studio.store.sessions.by_name(SEED_SESSION)["id"]
    fz.pins = {
        "demo_id": demo_ids,
        "model_id": [model["id"]],
        "run_id": [run["id"]],
        "session_id": [session_id],
        "job_id": [job["id"]],
    }


def _config(fz: Fuzz, headers: dict[str, str]) -> SchemathesisConfig:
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
            "seed": SEED,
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

    def text(self, name: str) -> str:
        lines = [f"{name}: cases per phase {dict(self.cases)}; statuses {dict(self.statuses)}"]
        lines += sorted(set(self.failures))[:40]
        return "\n".join(lines)


def _engine(fz: Fuzz, headers: dict[str, str]) -> Report:
    """One ``st run``: probing, then the coverage, fuzzing and stateful phases."""
    schema = schemathesis.openapi.from_asgi(
        "/openapi.json", fz.bounded, config=_config(fz, headers)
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
    return report


def _assert_phases_ran(report: Report) -> None:
    for phase in PHASES:
        assert report.cases[phase] > 0, report.text(f"phase {phase} sent nothing")
    assert sum(report.cases.values()) >= 1000, report.text("too few cases")


def test_fuzz_without_the_token_changes_nothing(fuzz: Fuzz) -> None:
    fuzz.idle()
    before = snapshot(fuzz.studio.store)
    start = len(fuzz.bounded.log)
    report = _engine(fuzz, headers={})
    print(report.text("without the token"))
    assert not report.failures, report.text("without the token")
    _assert_phases_ran(report)
    # A change of a documented operation is 401; a method the path has no route for
    # is 405 with Allow (the schema says that much to anyone). Nothing else.
    changes = [e for e in fuzz.bounded.log[start:] if e[0] in _CHANGES]
    refused = Counter(status for _, _, status, _ in changes)
    assert refused[401] >= 100, refused
    for method, path, status, headers in changes:
        if status == 405:
            assert method not in headers["allow"].split(", "), (method, path, headers)
            continue
        assert status == 401, (method, path, status)
        assert headers.get("www-authenticate") == "Bearer", (method, path, headers)
    fuzz.idle()
    assert snapshot(fuzz.studio.store) == before


def test_fuzz_with_the_token_keeps_the_seeded_rows(fuzz: Fuzz) -> None:
    fuzz.idle()
    seeded = fuzz.seeded
    before = snapshot(fuzz.studio.store)
    report = _engine(fuzz, headers=AUTH)
    print(report.text("with the token"))
    assert not report.failures, report.text("with the token")
    _assert_phases_ran(report)
    assert report.statuses[200] + report.statuses[201] + report.statuses[202] >= 50, report.text(
        "with the token: too few accepted"
    )
    fuzz.idle()
    after = snapshot(fuzz.studio.store)
    for table, ids in seeded.items():
        for row_id in ids:
            assert after[table][row_id] == before[table][row_id], (table, row_id)
    seed_session = next(s for s in before["sessions"].values() if s["name"] == SEED_SESSION)
    assert after["sessions"][seed_session["id"]]["name"] == SEED_SESSION
    # The studio is still well: simulation alive, no failed store write, health answers.
    health = fuzz.client.get("/api/health").json()
    assert health["status"] == "ok", health
    assert fuzz.studio.writer.errors == 0, fuzz.studio.writer.last_error


def test_the_schema_documents_every_error_answer(fuzz: Fuzz) -> None:
    """The error answers are in the schema (what the fuzzer checks statuses against)."""
    paths = fuzz.client.get("/openapi.json").json()["paths"]
    for path, ops in paths.items():
        for method, op in ops.items():
            codes = set(op["responses"])
            assert {"404", "422", "503"} <= codes, (method, path)
            if method.upper() in _CHANGES:
                assert {"400", "401", "409", "413"} <= codes, (method, path)
            ref = op["responses"]["422"]["content"]["application/json"]["schema"]["$ref"]
            assert ref.endswith("/ErrorOut"), (method, path)
    assert "429" in paths["/api/models"]["post"]["responses"]
    assert "415" in paths["/api/demos"]["post"]["responses"]
