"""Soak: a real server under viewers, 50 Hz polling and repeated learn / execute cycles.

For about :data:`SOAK_S` seconds (loopback only, bounded in time and count):

* two viewer clients hold websockets to viser and keep reading the scene;
* one client polls ``GET /api/state`` at 50 Hz over keep-alive HTTP and,
  as a hand on the gizmo would, moves the held handle along a 2 cm circle at
  12.5 Hz (so the live scene changes and viser keeps sending it);
* the main thread repeats cycles of learning a model (2 demonstrations,
  6 phases, 8 components) and executing it headless (``realtime: false``).

Then: the simulation thread kept real time (simulated over wall seconds from
the server's own snapshots, over the whole soak; and the server's own
last-second ratio, sampled after every cycle), the server process's resident
memory stayed flat (VmRSS sampled after every cycle; the slope of a line
through the samples after a warm-up, extrapolated to 100 cycles), both
viewers kept receiving, every poll answered 200, and the log has no error.

The real-time goals are loose on purpose: the suite shares two cores with
other work, and there the headless runs' Python and the simulation thread
share one GIL. Measured on that machine (load average 4-6 from other jobs):
0.95-0.99 over a soak with the cycles, 0.995-1.0 with the same viewers and
polling but no cycles; a broken loop (a stalled or starved simulation
thread) reads far below either.
"""

from __future__ import annotations

import statistics
import threading
import time
from pathlib import Path
from typing import Any

import httpx
import numpy as np
import pytest

from app.commands.bench_serve import ViserClient
from tests.app.conftest import wait_job, wait_run

#: Wall time of the learn / execute cycles [s] (the whole test stays under ~3 min).
SOAK_S = 75.0
MAX_CYCLES = 200
MIN_CYCLES = 25
POLL_HZ = 50.0
#: Goals: sim/wall ratio over the whole soak and the median of the server's
#: last-second ratios; RSS growth per 100 cycles [MB].
MIN_RATIO = 0.90
MIN_MEDIAN_RATIO = 0.95
MAX_GROWTH_MB_PER_100 = 40.0


def rss_mb(pid: int) -> float:
    for line in Path(f"/proc/{pid}/status").read_text().splitlines():
        if line.startswith("VmRSS:"):
            return int(line.split()[1]) / 1024.0
    raise AssertionError("no VmRSS")


class Poller(threading.Thread):
    """``GET /api/state`` at 50 Hz and a handle move every 4th poll; keeps the latencies,
    failures and the first/last state."""

    def __init__(self, url: str) -> None:
        super().__init__(daemon=True, name="soak-poller")
        self.url = url
        self.latency_ms: list[float] = []
        self.failures: list[str] = []
        self.first: dict[str, Any] | None = None
        self.last: dict[str, Any] | None = None
        self.stop = threading.Event()

    def run(self) -> None:
        period = 1.0 / POLL_HZ
        with httpx.Client(base_url=self.url, timeout=10.0) as http:
            grab = http.post("/api/teach/grab").json()
            centre = np.asarray(grab["target"])
            next_at = time.perf_counter()
            n = 0
            while not self.stop.is_set():
                t0 = time.perf_counter()
                try:
                    r = http.get("/api/state")
                    if r.status_code != 200:
                        self.failures.append(f"{r.status_code} {r.text[:200]}")
                    else:
                        self.last = r.json()
                        self.first = self.first or self.last
                    self.latency_ms.append((time.perf_counter() - t0) * 1e3)
                    if n % 4 == 0:
                        a = np.pi * t0  # 0.5 Hz
                        handle = centre + 0.01 * np.array([np.cos(a) - 1.0, np.sin(a), 0.0])
                        m = http.post("/api/teach/move", json={"handle": handle.tolist()})
                        if m.status_code != 200:
                            self.failures.append(f"move {m.status_code} {m.text[:200]}")
                except httpx.HTTPError as exc:
                    self.failures.append(f"{type(exc).__name__}: {exc}")
                n += 1
                next_at += period
                time.sleep(max(0.0, next_at - time.perf_counter()))  # the poll's own rate


@pytest.mark.slow
def test_soak_viewers_polling_and_learn_execute_cycles(server):
    srv = server()
    http = srv.http
    assert srv.proc is not None
    pid = srv.proc.pid
    job = http.post("/api/demos/synthesize", json={"count": 2, "seed": 21}).json()
    demo_ids = wait_job(http, job["id"])["result"]["demo_ids"]
    learn = {"demo_ids": demo_ids, "clusters": 6, "components": 8}

    port = int(srv.viser_url.rstrip("/").rsplit(":", 1)[1])
    viewers = [ViserClient(port), ViserClient(port)]
    poller = Poller(srv.url)
    for t in (*viewers, poller):
        t.start()
    resyncs0 = http.get("/api/diagnostics").json()["sim"]["resyncs"]
    rss: list[float] = []
    ratios: list[float] = []
    outcomes: list[str] = []
    t0 = time.monotonic()
    try:
        while time.monotonic() - t0 < SOAK_S and len(rss) < MAX_CYCLES:
            model = http.post("/api/models", json=learn, params={"wait": "true"})
            assert model.status_code == 201 and model.json()["status"] == "ready", model.text
            r = http.post("/api/runs", json={"model_id": model.json()["id"], "realtime": False})
            assert r.status_code == 202, r.text
            outcomes.append(wait_run(http, r.json()["id"], timeout=60)["status"])
            rss.append(rss_mb(pid))
            ratios.append(http.get("/api/health").json()["sim"]["ratio"])
        seen = [v.messages for v in viewers]
        time.sleep(1.0)  # a second passes on purpose: a live viewer gets messages in it
        stalled = [v.messages <= s for v, s in zip(viewers, seen, strict=True)]
    finally:
        poller.stop.set()
        for v in viewers:
            v.stop()
        poller.join(10)
    diag = http.get("/api/diagnostics").json()

    cycles = len(rss)
    first, last = poller.first, poller.last
    assert first is not None and last is not None
    ratio = (last["sim_clock"] - first["sim_clock"]) / (last["wall"] - first["wall"])
    warmup = min(10, cycles // 4)
    x = np.arange(cycles)[warmup:]
    slope = float(np.polyfit(x, np.asarray(rss[warmup:]), 1)[0]) if x.size > 2 else 0.0
    growth = slope * 100.0
    polls = len(poller.latency_ms)
    p95 = float(np.percentile(poller.latency_ms, 95)) if polls else float("nan")
    figures = {
        "cycles": cycles,
        "outcomes": {k: outcomes.count(k) for k in set(outcomes)},
        "realtime_ratio": round(ratio, 4),
        "ratio_median": round(statistics.median(ratios), 4) if ratios else None,
        "ratio_min": round(min(ratios), 4) if ratios else None,
        "resyncs": diag["sim"]["resyncs"] - resyncs0,
        "rss_mb": [round(rss[0], 1), round(statistics.median(rss), 1), round(rss[-1], 1)],
        "rss_growth_mb_per_100_cycles": round(growth, 1),
        "polls": polls,
        "poll_hz": round(polls / (time.monotonic() - t0), 1),
        "state_p95_ms": round(p95, 2),
        "viewer_messages": [v.messages for v in viewers],
        "viewer_mb": [round(v.bytes / 1e6, 1) for v in viewers],
        "viewer_errors": [v.error for v in viewers],
        "viewers_stalled": stalled,
    }
    print(f"soak: {figures}")
    assert cycles >= MIN_CYCLES, figures
    assert not poller.failures, poller.failures[:5]
    assert all(v.error is None for v in viewers), [v.error for v in viewers]
    assert all(v.messages > 100 for v in viewers), figures
    assert not any(stalled), figures
    assert ratio >= MIN_RATIO, figures
    assert figures["ratio_median"] >= MIN_MEDIAN_RATIO, figures
    assert growth <= MAX_GROWTH_MB_PER_100, figures
    assert diag["sim"]["errors"] == 0 and diag["writer"]["errors"] == 0, diag
    log = srv.log()
    for bad in ("Traceback", "ERROR", "CRITICAL"):
        assert bad not in log, log[-3000:]
