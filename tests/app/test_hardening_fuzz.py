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

from collections import Counter
from collections.abc import Iterator

import pytest

pytest.importorskip("schemathesis")

from schemathesis.python import asgi  # noqa: E402

from tests.app.conftest import make_client  # noqa: E402
from tests.app.fuzz_harness import (  # noqa: E402
    _CHANGES,
    AUTH,
    SEED_SESSION,
    TOKEN,
    Fuzz,
    _assert_phases_ran,
    _engine,
    snapshot,
)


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
    model = c.post("/api/models", json=body, headers=AUTH, params={"wait": "true"}).json()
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
