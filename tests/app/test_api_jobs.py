"""An API that never blocks: every request that starts work answers at once (202 with
``Location`` and the job's id), cold worker pool or not; ``?wait=true`` waits, bounded
by ``timeout_s``, for scripts.

The cold-pool test has its own in-process app on a fresh data folder (no worker process
started yet); the others use the session's in-process app and its trained model.
"""

from __future__ import annotations

import time
from pathlib import Path
from typing import Any

import numpy as np

from tests.app.conftest import app_in_process, wait_for, wait_job

WAIT = {"wait": "true"}


def _follow(client: Any, r: Any, timeout: float = 300.0) -> dict[str, Any]:
    """GET ``r``'s ``Location`` until the resource there is no longer in progress."""
    return wait_for(
        lambda: client.get(r.headers["location"]).json(),
        lambda out: out.get("status") not in ("queued", "running", "learning"),
        timeout,
    )


def test_learning_answers_at_once_with_a_cold_pool_and_learns_the_same_model(
    tmp_path: Path,
) -> None:
    from learning import LearnConfig, learn

    with app_in_process(tmp_path / "data") as (client, studio):
        job = client.post("/api/demos/synthesize", json={"count": 2, "seed": 5}).json()
        demo_ids = wait_job(client, job["id"], 300)["result"]["demo_ids"]
        assert studio.jobs.workers.pids == []  # synthesis ran in its lane: the pool is cold
        body = {"demo_ids": demo_ids, "clusters": 6, "components": 8}

        t0 = time.perf_counter()
        r = client.post("/api/models", json=body)
        answered = time.perf_counter() - t0
        print(f"POST /api/models answered in {answered:.3f} s with a cold pool")
        assert answered < 1.0, f"POST /api/models took {answered:.3f} s with a cold pool"
        assert r.status_code == 202, r.text
        model = r.json()
        assert r.headers["location"] == f"/api/models/{model['id']}"
        assert model["status"] == "learning" and isinstance(model["job_id"], int)
        assert client.get(f"/api/jobs/{model['job_id']}").json()["ref"] == {"model_id": model["id"]}

        assert _follow(client, r)["status"] == "ready"
        # The same model as learning them here, in this process, and as ?wait=true gives.
        demos = [studio.store.demonstrations.get(i)[1] for i in demo_ids]
        expected = learn(demos, config=LearnConfig(clusters=6, components=8, workers=1))
        waited = client.post("/api/models", json=body, params=WAIT)
        assert waited.status_code == 201 and waited.json()["status"] == "ready", waited.text
        assert "location" not in waited.headers
        for model_id in (model["id"], waited.json()["id"]):
            _, arrays = studio.store.models.load(model_id)
            for name, value in expected.to_arrays().items():
                np.testing.assert_array_equal(arrays[name], value, err_msg=name)


def test_wait_is_bounded_by_timeout_s(inproc: tuple[Any, Any], trained: dict[str, Any]) -> None:
    client, _ = inproc
    body = {"demo_ids": trained["demo_ids"], "clusters": 6, "components": 8}
    t0 = time.perf_counter()
    r = client.post("/api/models", json=body, params={**WAIT, "timeout_s": 0.05})
    assert time.perf_counter() - t0 < 1.0
    assert r.status_code == 202 and r.json()["status"] == "learning", r.text
    assert _follow(client, r)["status"] == "ready"
    for bad in (0, -1, 601, "soon"):
        r = client.post("/api/models", json=body, params={**WAIT, "timeout_s": bad})
        assert r.status_code == 422 and "timeout_s" in r.text, (bad, r.text)


def test_every_start_answers_202_with_location_and_waits_on_request(
    inproc: tuple[Any, Any], trained: dict[str, Any]
) -> None:
    client, _ = inproc
    model_id = trained["model_id"]
    synth = client.post("/api/demos/synthesize", json={"count": 1, "seed": 40})
    assert synth.status_code == 202, synth.text
    assert synth.headers["location"] == f"/api/jobs/{synth.json()['id']}"
    assert _follow(client, synth)["status"] == "done"
    waited = client.post("/api/demos/synthesize", json={"count": 1, "seed": 41}, params=WAIT)
    assert waited.status_code == 200 and waited.json()["status"] == "done", waited.text

    starts = [
        ("/api/runs", {"model_id": model_id, "realtime": False}, "/api/runs"),
        ("/api/experiments/vibration", {"model_id": model_id, "freqs_hz": [1.0], "trials": 1},
         "/api/experiments"),
        ("/api/sweeps", {"model_id": model_id, "grid": {"frequency_hz": [1.0]}}, "/api/sweeps"),
    ]  # fmt: skip
    for path, body, where in starts:
        r = client.post(path, json=body)
        assert r.status_code == 202, (path, r.text)
        out = r.json()
        assert out["status"] in ("queued", "running") and out["active"], (path, out)
        assert r.headers["location"] == f"{where}/{out['id']}", (path, r.headers)
        assert isinstance(out["job_id"], int), (path, out)
        assert not _follow(client, r)["active"]
        r = client.post(path, json=body, params=WAIT)
        assert r.status_code == 200 and not r.json()["active"], (path, r.text)
        assert r.json()["status"] == "succeeded", (path, r.json())
