"""A run that ends stops its disturbance (unless asked to keep it), and ``POST
/api/fixture/stop`` stops a kept vibration at its next zero crossing, without a jolt.

Real-time runs in the in-process app's live cell (real MuJoCo, real HTTP through
Starlette's client); the fixture's offset and the force on the seated plug are
sampled from ``GET /api/state`` after the run.
"""

from __future__ import annotations

import math
import time
from typing import Any

import numpy as np
import pytest

from app.live.fixture import rest_time, steps_until
from sim.cell.disturbance import Disturbance
from tests.app.conftest import wait_run
from tests.support import wait_for

#: Not the paper's frequencies: the stop must hold for any vibration the cell makes.
FREQ_HZ, AMP_MM = 1.7, 0.8


def _run(client: Any, model_id: int, **extra: Any) -> dict[str, Any]:
    body = {
        "model_id": model_id,
        "disturbance": {"kind": "vibration", "amplitude_mm": AMP_MM, "frequency_hz": FREQ_HZ},
        "force": True,
        **extra,
    }
    r = client.post("/api/runs", json=body)
    assert r.status_code in (201, 202), r.text
    run = wait_run(client, r.json()["id"], timeout=180)
    assert run["status"] in ("succeeded", "failed", "stopped"), run
    return run


def _sample(client: Any, seconds: float) -> tuple[np.ndarray, np.ndarray]:
    """Fixture offsets [mm] and force magnitudes [N] over ``seconds`` of the cell's time
    (not wall time: on a loaded machine the paced loop can fall behind, and a wall-time
    window then holds less than the periods it was meant to)."""
    offsets, forces = [], []
    s = client.get("/api/state").json()
    end = s["sim_time"] + seconds
    while s["sim_time"] < end:
        offsets.append(s["fixture_offset_mm"])
        forces.append(s["force_magnitude"])
        time.sleep(0.02)  # a sample every 20 ms over the window (ended by the cell's time)
        s = client.get("/api/state").json()
    return np.array(offsets), np.array(forces)


@pytest.fixture
def idle(inproc: tuple[Any, Any]) -> Any:
    client, _ = inproc
    wait_for(lambda: client.get("/api/state").json(), lambda s: s["mode"] == "idle", 120)
    yield client
    client.post("/api/teach/reset")


def test_a_run_that_ends_stops_its_vibration(idle: Any, trained: dict[str, Any]) -> None:
    client = idle
    _run(client, trained["model_id"])
    fx = wait_for(
        lambda: client.get("/api/fixture").json(), lambda f: f["kind"] == "none", timeout=2.0
    )
    assert not fx["moving"] and not fx["kept"] and fx["stops_at"] is None
    offsets, forces = _sample(client, 1.5)
    assert np.abs(offsets).max() < 0.05, offsets  # at rest at home (µm, not the 0.8 mm)
    assert forces.max() - forces.min() < 0.5, forces  # no spikes every period


def test_keep_disturbance_then_stop_it_at_a_zero_crossing(
    idle: Any, trained: dict[str, Any]
) -> None:
    client = idle
    run = _run(client, trained["model_id"], keep_disturbance=True)
    assert run["params"]["keep_disturbance"] is True
    fx = client.get("/api/fixture").json()
    assert fx["kind"] == "vibration" and fx["moving"] and fx["kept"], fx
    assert fx["frequency_hz"] == pytest.approx(FREQ_HZ)
    assert fx["amplitude_mm"] == pytest.approx(AMP_MM)
    offsets, shaken = _sample(client, 1.2)  # two periods
    assert np.ptp(offsets) > AMP_MM, offsets  # still shaking the jack...
    # ... against the seated plug: more than the 0.5 N a plug at rest stays within (the
    # test above; the peak is 0.9-1.1 N, depending on where the run left the plug)
    assert np.ptp(shaken) > 0.5, shaken

    t_asked = client.get("/api/state").json()["sim_time"]
    stop = client.post("/api/fixture/stop")
    t_answered = client.get("/api/state").json()["sim_time"]
    assert stop.status_code == 200, stop.text
    stops_at = stop.json()["stops_at"]
    # the first zero crossing after the stop took effect, which was between the two
    # reads (on a loaded machine the request can wait a few ticks to be applied); the
    # crossing can fall on the tick the stop was asked at, where the cell's clock (a sum
    # of 1 ms steps) and the crossing's time (onset + k half periods) differ by ~1e-12 s
    assert t_asked - 1e-6 <= stops_at <= t_answered + 0.5 / FREQ_HZ + 0.05
    wait_for(lambda: client.get("/api/fixture").json(), lambda f: f["kind"] == "none", timeout=2.0)
    offsets, _ = _sample(client, 0.3)  # the stop itself: no jump of the jack
    assert np.abs(offsets).max() < 0.1, offsets
    offsets, forces = _sample(client, 1.0)
    assert np.abs(offsets).max() < 0.05, offsets
    assert np.ptp(forces) < min(0.5, 0.25 * np.ptp(shaken)), (forces, shaken)
    # nothing left to stop: the same answer, no error
    again = client.post("/api/fixture/stop").json()
    assert again["kind"] == "none" and again["stops_at"] is None


def test_stop_is_refused_while_a_run_executes(idle: Any, trained: dict[str, Any]) -> None:
    client = idle
    body = {"model_id": trained["model_id"], "force": True}
    run_id = client.post("/api/runs", json=body).json()["id"]
    wait_for(lambda: client.get("/api/state").json(), lambda s: s["mode"] == "running", 30)
    r = client.post("/api/fixture/stop")
    assert r.status_code == 409 and "run" in r.json()["detail"]
    client.post(f"/api/runs/{run_id}/stop")
    wait_run(client, run_id, timeout=60)


@pytest.mark.parametrize(("freq", "onset", "now"), [(0.3, 0.0, 1.0), (4.7, 2.2, 9.05), (1.0, 5, 1)])
def test_rest_time_is_the_next_zero_crossing(freq: float, onset: float, now: float) -> None:
    dist = Disturbance(kind="vibration", amplitude=0.002, frequency=freq, onset=onset)
    t = rest_time(dist, now)
    assert t is not None and t >= now - 1e-12
    assert t - max(now, onset) <= 0.5 / freq + 1e-9
    assert abs(math.sin(2 * math.pi * freq * (t - onset))) < 1e-6
    assert dist.offset(t)[0] == pytest.approx(0.0, abs=1e-9)
    assert rest_time(Disturbance(kind="shift", shift=0.002), now) is None
    assert rest_time(Disturbance(), now) is None


def test_steps_until_lands_within_one_step() -> None:
    dt = 1e-3
    assert steps_until(None, 0.0, dt, 10) is None
    assert steps_until(1.0, 0.0, dt, 10) is None  # not in this chunk
    k = steps_until(0.0047, 0.0, dt, 10)
    assert k == 5 and 0.0 <= k * dt - 0.0047 < dt
    assert steps_until(-1.0, 0.0, dt, 10) == 0  # overdue: at once
