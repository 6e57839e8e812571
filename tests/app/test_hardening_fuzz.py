"""API fuzzing: schemathesis generates requests from the app's own OpenAPI schema.

One dedicated in-process app (real simulation thread, real SQLite in a
temporary folder, no viser) with a token, seeded with a session, two
scripted demonstrations, a model and a finished headless run. Every
operation of ``/openapi.json`` gets schema-valid ("positive") and
schema-violating ("negative") cases, a bounded number of each, in two passes:

1. **Without the token**: every change must be refused with 401 (and
   ``WWW-Authenticate: Bearer``), every read must answer as documented, and
   afterwards the store is exactly as before, every row of every table.
2. **With the token**: every operation for real. The fuzzer's own rows may
   come and go, but the seeded rows are never deleted (a DELETE of a seeded
   id is not sent) and must be byte-identical afterwards. Operations that
   start background work are bounded so the pass stays short on two cores:
   a valid body gets ``count: 1`` synthesis, at most 6 clusters / 8
   components with ``wait: false``, a headless run, a one-frequency
   experiment; the job lanes' own bounds (429 ``busy``) do the rest.

Both passes check: no 5xx, the status is one the schema documents, the
content type and the body match the schema, and schema-violating input is
refused with a 4xx.
"""

from __future__ import annotations

import hashlib
import time
from collections import Counter
from collections.abc import Callable, Iterator
from typing import Any

import pytest

schemathesis = pytest.importorskip("schemathesis")

from hypothesis import HealthCheck, Phase, given, settings  # noqa: E402
from hypothesis.errors import Unsatisfiable  # noqa: E402
from schemathesis import GenerationMode  # noqa: E402
from schemathesis import checks as st_checks  # noqa: E402
from schemathesis.python import asgi  # noqa: E402
from schemathesis.specs.openapi import checks as oa_checks  # noqa: E402

TOKEN = "fuzz-token-0123456789"
AUTH = {"Authorization": f"Bearer {TOKEN}"}
SEED_SESSION = "fuzz-seed"
#: Cases per operation and generation mode (positive, negative), per pass.
EXAMPLES = 20
CHECKS = [
    st_checks.not_a_server_error,
    oa_checks.status_code_conformance,
    oa_checks.content_type_conformance,
    oa_checks.response_headers_conformance,
    oa_checks.response_schema_conformance,
    oa_checks.negative_data_rejection,
]
_CHANGES = ("POST", "PUT", "PATCH", "DELETE")


class Fuzz:
    """The fuzzed app, its schema, the seeded ids and a requests client on the app."""

    def __init__(self, app: Any, schema: Any, client: Any) -> None:
        self.app = app
        self.schema = schema
        self.client = client
        self.seeded: dict[str, list[int]] = {}
        #: A seeded row for each path parameter name.
        self.pins: dict[str, int] = {}

    @property
    def studio(self) -> Any:
        return self.app.state.studio

    def start(self) -> None:
        """Start the app's lifespan if it is not running. (schemathesis' pytest plugin ends
        the lifespans it started at every test's teardown; the store stays on disk, so
        the next test finds a restarted studio over the same rows.)"""
        with asgi.get_client(self.app):
            pass
        assert self.studio is not None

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
    schema = schemathesis.openapi.from_asgi("/openapi.json", app)  # starts the lifespan
    try:
        with asgi.get_client(app) as client:
            fz = Fuzz(app, schema, client)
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
    session_id = fz.studio.store.sessions.by_name(SEED_SESSION)["id"]
    fz.pins = {
        "demo_id": demo_ids[0],
        "model_id": model["id"],
        "run_id": run["id"],
        "session_id": session_id,
        "job_id": job["id"],
    }


def _bounded(case: Any) -> None:
    """Keep a schema-valid request that starts background work small (see the docstring)."""
    body = case.body
    if not isinstance(body, dict) or case.method != "POST":
        return
    if case.path == "/api/demos/synthesize":
        body["count"] = 1
    elif case.path == "/api/models":
        body["wait"] = False
        body["clusters"] = min(int(body.get("clusters", 6)), 6)
        body["components"] = min(int(body.get("components", 8)), 8)
    elif case.path == "/api/runs":
        body["realtime"] = False
    elif case.path == "/api/experiments/vibration" and body.get("freqs_hz"):
        body["freqs_hz"] = body["freqs_hz"][:1]


def _run_pass(
    fz: Fuzz,
    *,
    headers: dict[str, str],
    extra: Callable[[Any, Any], None] | None = None,
    send: Callable[[Any, GenerationMode], bool] | None = None,
) -> tuple[Counter[str], dict[str, list[str]]]:
    """Every operation, positive then negative cases; returns (cases sent per operation,
    distinct failures per operation)."""
    sent: Counter[str] = Counter()
    failures: dict[str, list[str]] = {}
    statuses: Counter[tuple[str, int]] = Counter()

    def cases(operation: Any, mode: GenerationMode, pinned: dict[str, int]) -> Callable[[], None]:
        @settings(
            max_examples=EXAMPLES,
            deadline=None,
            database=None,
            derandomize=True,
            phases=[Phase.explicit, Phase.generate],
            suppress_health_check=list(HealthCheck),
        )
        @given(case=operation.as_strategy(generation_mode=mode, path_parameters=pinned or None))
        def one(case: Any) -> None:
            if send is not None and not send(case, mode):
                return
            sent[operation.label] += 1
            try:
                response = case.call_and_validate(headers=headers, checks=CHECKS)
                statuses[(operation.label, response.status_code)] += 1
                if extra is not None:
                    extra(case, response)
            except (Exception, BaseExceptionGroup) as exc:  # noqa: BLE001 - collected
                seen = failures.setdefault(operation.label, [])
                text = str(exc).strip() or repr(exc)
                first = text.splitlines()[0]
                if len(seen) < 3 and not any(first in s for s in seen):
                    seen.append(f"[{mode.value}] {first}\n{text[:1500]}")

        return one

    for result in fz.schema.get_all_operations():
        operation = result.ok()
        # Generated ids rarely name a row: also fuzz each operation on a seeded row
        # (its query and body), except a DELETE (the seeded rows stay).
        names = [p.name for p in operation.path_parameters]
        pins: list[dict[str, int]] = [{}]
        if names and all(n in fz.pins for n in names) and operation.method.upper() != "DELETE":
            pins.append({n: fz.pins[n] for n in names})
        for pinned in pins:
            for mode in (GenerationMode.POSITIVE, GenerationMode.NEGATIVE):
                try:
                    cases(operation, mode, pinned)()
                except Unsatisfiable:  # nothing to violate (negative mode, no parameters)
                    pass

    answered = Counter(code for (_, code), n in statuses.items() for _ in range(n))
    print(f"statuses: {dict(sorted(answered.items()))}")
    return sent, failures


def _report(name: str, sent: Counter[str], failures: dict[str, list[str]]) -> str:
    lines = [f"{name}: {sum(sent.values())} cases over {len(sent)} operations"]
    for label, items in failures.items():
        lines.append(f"== {label}")
        lines.extend(items)
    return "\n".join(lines)


def test_fuzz_without_the_token_changes_nothing(fuzz: Fuzz) -> None:
    fuzz.start()
    before = snapshot(fuzz.studio.store)

    def refused(case: Any, response: Any) -> None:
        if case.method.upper() in _CHANGES:
            assert response.status_code == 401, (case.method, case.path, response.text)
            assert response.headers.get("www-authenticate") == ["Bearer"]
            assert response.json()["error"] == "unauthorized"

    sent, failures = _run_pass(fuzz, headers={}, extra=refused)
    print(_report("without the token", sent, failures))
    assert not failures, _report("without the token", sent, failures)
    assert sum(sent.values()) >= 300
    fuzz.idle()
    assert snapshot(fuzz.studio.store) == before


def test_fuzz_with_the_token_keeps_the_seeded_rows(fuzz: Fuzz) -> None:
    fuzz.start()
    seeded = fuzz.seeded
    before = snapshot(fuzz.studio.store)

    def send(case: Any, mode: GenerationMode) -> bool:
        if case.method.upper() == "DELETE":
            demo_id = (case.path_parameters or {}).get("demo_id")
            if demo_id in seeded["demos"]:
                return False
        if mode is GenerationMode.POSITIVE:
            _bounded(case)
        return True

    sent, failures = _run_pass(fuzz, headers=AUTH, send=send)
    print(_report("with the token", sent, failures))
    assert not failures, _report("with the token", sent, failures)
    assert sum(sent.values()) >= 300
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
    fuzz.start()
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
