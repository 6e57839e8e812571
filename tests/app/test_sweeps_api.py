"""``/api/sweeps`` on a real server: bad designs, progress, CSV, stop, SIGKILL and resume.

The sweep's cases run in the server's worker processes; every finished case is
written at once, so a SIGKILL keeps them, the next start marks the sweep
``interrupted`` and a resume runs only the missing cases.
"""

from __future__ import annotations

import time

import pytest

from tests.app.conftest import small_model
from tests.support import wait_for

GRID = {"amplitude_mm": [0.5, 2.0], "frequency_hz": [0.5, 1.0, 1.5, 2.0, 2.5, 3.0]}


def _model(http) -> int:
    return small_model(http, seed=3)[1]


def _sweep(http, sweep_id: int, **params) -> dict:
    return http.get(f"/api/sweeps/{sweep_id}", params=params).json()


@pytest.mark.parametrize(
    ("body", "says"),
    [
        ({"grid": {}}, "must name at least one axis; allowed axes: amplitude_mm"),
        ({"grid": {"jack_pose": [1]}}, "unknown axis 'jack_pose'"),
        ({"grid": {"amplitude_mm": [6.0]}}, "amplitude_mm must be in (0, 5] mm"),
        ({"random": {"frequency_hz": {"min": 0.5, "max": 2}}, "samples": 100_001}, "100000"),
        (
            {"grid": {"rc": {"min": 0, "max": 5, "num": 400}, "k_adm_n_per_m": list(range(300))}},
            "120000 cases; allowed: 1 to 100000",
        ),
        ({"grid": {"rc": [1]}, "backend": "gpu"}, "serial"),
    ],
)
def test_bad_designs_are_422_naming_what_is_allowed(inproc, body, says):
    client, studio = inproc
    before = studio.store.counts()
    r = client.post("/api/sweeps", json={"model_id": 1, **body})
    assert r.status_code == 422, r.text
    assert says in r.json()["detail"]
    assert studio.store.counts() == before


def test_sweep_progress_csv_stop_kill_and_resume(server):
    srv = server()
    http = srv.http
    model_id = _model(http)
    assert http.post("/api/sweeps", json={"model_id": 9999, "grid": GRID}).status_code == 404

    # Stop: within 2 s, the finished cases stay.
    sweep = http.post("/api/sweeps", json={"model_id": model_id, "grid": GRID})
    assert sweep.status_code == 202, sweep.text
    sid = sweep.json()["id"]
    assert sweep.json()["cases"] == 12 and sweep.json()["axes"] == ["amplitude_mm", "frequency_hz"]
    wait_for(lambda: _sweep(http, sid, rows="false"), lambda s: s["done"] >= 1, timeout=120)
    t0 = time.monotonic()
    assert http.post(f"/api/sweeps/{sid}/stop").status_code == 202
    stopped = wait_for(
        lambda: _sweep(http, sid), lambda s: not s["active"], timeout=10, period=0.05
    )
    assert time.monotonic() - t0 < 2.0
    assert stopped["status"] == "stopped" and 1 <= stopped["done"] < 12
    assert [r["index"] for r in stopped["rows"]] == sorted(r["index"] for r in stopped["rows"])
    assert http.post(f"/api/sweeps/{sid}/stop").status_code == 409
    time.sleep(1.0)  # time passes on purpose: a stopped sweep must not run a case in it
    assert _sweep(http, sid)["rows"] == stopped["rows"]  # nothing ran after the stop

    # SIGKILL mid-sweep: the finished cases stay; the next start says interrupted.
    sid2 = http.post("/api/sweeps", json={"model_id": model_id, "grid": GRID}).json()["id"]
    before = wait_for(lambda: _sweep(http, sid2), lambda s: s["done"] >= 2, timeout=120)
    srv.kill()
    srv2 = server(srv.data_dir)
    http2 = srv2.http
    assert http2.get("/api/health").json()["store"]["recovered"]["sweeps"] == [sid2]
    after = _sweep(http2, sid2)
    assert after["status"] == "interrupted" and not after["active"]
    kept = {r["index"]: r for r in after["rows"]}
    assert all(kept[r["index"]] == r for r in before["rows"])

    # Resume runs only the missing cases.
    assert http2.post(f"/api/sweeps/{sid2}/resume").status_code == 202
    done = wait_for(lambda: _sweep(http2, sid2), lambda s: not s["active"], timeout=180)
    assert done["status"] == "succeeded" and done["done"] == 12, done
    assert [r["index"] for r in done["rows"]] == list(range(12))
    assert all(done["rows"][i] == row for i, row in kept.items())
    assert {r["outcome"] for r in done["rows"]} <= {"success", "stopped", "failed"}
    assert http2.post(f"/api/sweeps/{sid2}/resume").status_code == 409

    csv = http2.get(f"/api/sweeps/{sid2}/data", params={"format": "csv"})
    assert csv.status_code == 200 and csv.headers["content-type"].startswith("text/csv")
    lines = csv.text.splitlines()
    assert lines[0].split(",")[:4] == ["index", "amplitude_mm", "frequency_hz", "outcome"]
    assert len(lines) == 13
    listed = http2.get("/api/sweeps").json()
    assert [s["id"] for s in listed] == [sid, sid2] and listed[0]["rows"] is None
