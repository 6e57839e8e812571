"""``lfd-studio bench serve``: the live server under a browser-like load.

Starts a real ``lfd-studio serve`` process on free ports with a temporary
store (sample session off), connects a websocket client to viser (it
receives the scene at 30 Hz), grabs the handle and for ``duration`` seconds
polls ``GET /api/state`` at 50 Hz while sending ``POST /api/teach/move`` at
25 Hz (a 2 cm circle at 0.5 Hz, as a hand on the gizmo would), then reads the
server's own figures from ``/api/diagnostics`` and stops it with SIGTERM.

Figures (one JSON object):
    realtime_ratio: simulated over wall seconds during the load, both clocks
        read from the server's snapshots (goal >= 0.99).
    state_p50_ms / state_p95_ms / state_max_ms: round trip of ``GET /api/state``
        over keep-alive HTTP (goal: p95 < 5).
    handle_to_target_ticks: the largest number of 10 ms simulation ticks from
        a move's arrival to the target it sets being in force (goal <= 2), with
        its p95; move_p95_ms: the round trip of a move (it answers once applied).
    scene_push_ms: p95 CPU time of one frame's ``update_from_mjdata`` (goal < 3),
        pushed at 30 Hz by the scene's own thread (the work that holds the GIL);
        scene_push_wall_ms: its p95 wall time (waits for other threads included);
        scene_sim_thread_ms: p95 of the simulation thread's own share of a frame
        (copying the poses for the scene).
    tick_p95_ms: the cost of one 10 ms tick of the simulation thread; resyncs:
        how often it fell more than 100 ms behind the wall clock.
    viser_messages / viser_bytes: what the websocket client received.
"""

from __future__ import annotations

import argparse
import asyncio
import math
import os
import re
import signal
import subprocess
import sys
import tempfile
import threading
import time
from pathlib import Path
from typing import Any

import numpy as np

from app.commands._report import print_figures
from app.settings import SAMPLE_ENV

DURATION_S = 20.0
POLL_HZ = 50.0
MOVE_HZ = 25.0
GOALS = {"realtime_ratio": 0.99, "state_p95_ms": 5.0, "handle_to_target_ticks": 2, "scene_ms": 3.0}
_URL = re.compile(r"studio:\s+(http://\S+?)/?\s*$", re.M)
_VISER = re.compile(r"3D view:\s+http://([^/:\s]+):(\d+)", re.M)


def _start_server(
    data: Path, log: Path, timeout: float = 90.0, args: tuple[str, ...] = ()
) -> tuple[Any, str, int]:
    """``lfd-studio serve [args]`` on free ports, sample session off: (process, its
    URL, the viser port), once it has printed both."""
    env = {**os.environ, SAMPLE_ENV: "0", "PYTHONUNBUFFERED": "1"}
    cmd = [sys.executable, "-m", "app.cli", "serve", "--port", "0", "--viser-port", "0", *args]
    with log.open("wb") as out:
        proc = subprocess.Popen(
            [*cmd, "--data", str(data)], stdout=out, stderr=subprocess.STDOUT, env=env
        )
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        text = log.read_text(errors="replace")
        url, viser = _URL.search(text), _VISER.search(text)
        if url and viser:
            return proc, url.group(1), int(viser.group(2))
        if proc.poll() is not None:
            raise RuntimeError(f"the server exited with {proc.returncode}:\n{text}")
        time.sleep(0.1)
    proc.kill()
    raise RuntimeError("the server did not start in time")


class ViserClient:
    """A websocket client in its own thread that counts what viser sends."""

    def __init__(self, port: int) -> None:
        self.port = port
        self.messages = 0
        self.bytes = 0
        self.error: str | None = None
        self._stop = threading.Event()
        self._thread = threading.Thread(target=lambda: asyncio.run(self._run()), daemon=True)

    async def _run(self) -> None:
        import viser
        import websockets

        try:
            async with websockets.connect(
                f"ws://127.0.0.1:{self.port}",
                subprotocols=[f"viser-v{viser.__version__}"],  # type: ignore[list-item]
                max_size=None,
            ) as ws:
                while not self._stop.is_set():
                    try:
                        msg = await asyncio.wait_for(ws.recv(), timeout=0.5)
                    except TimeoutError:
                        continue
                    self.messages += 1
                    self.bytes += len(msg)
        except Exception as exc:  # noqa: BLE001 - reported in the figures
            self.error = f"{type(exc).__name__}: {exc}"

    def start(self) -> None:
        self._thread.start()

    def stop(self) -> None:
        self._stop.set()
        self._thread.join(5.0)


def _load(http: Any, duration: float) -> dict[str, Any]:
    """Poll the state at 50 Hz and move the handle at 25 Hz for ``duration`` seconds."""
    http.put("/api/teach/scale", json={"scale": 1.0})
    http.post("/api/teach/grab", json={"handle": [0.0, 0.0, 0.0]})
    first = http.get("/api/state").json()
    state_ms: list[float] = []
    move_ms: list[float] = []
    ticks: list[int] = []
    t0 = time.perf_counter()
    next_poll = next_move = t0
    while (now := time.perf_counter()) - t0 < duration:
        if now >= next_poll:
            s = time.perf_counter()
            r = http.get("/api/state")
            state_ms.append((time.perf_counter() - s) * 1e3)
            r.raise_for_status()
            next_poll += 1.0 / POLL_HZ
        if now >= next_move:
            phase = 2.0 * math.pi * 0.5 * (now - t0)
            handle = [0.02 * math.sin(phase), 0.02 * (1.0 - math.cos(phase)), 0.0]
            s = time.perf_counter()
            r = http.post("/api/teach/move", json={"handle": handle})
            move_ms.append((time.perf_counter() - s) * 1e3)
            r.raise_for_status()
            ticks.append(int(r.json()["handle_to_target_ticks"]))
            next_move += 1.0 / MOVE_HZ
        time.sleep(max(0.0, min(next_poll, next_move) - time.perf_counter()))
    last = http.get("/api/state").json()
    http.post("/api/teach/release")
    return {"first": first, "last": last, "state_ms": state_ms, "move_ms": move_ms, "ticks": ticks}


def measure(duration: float = DURATION_S) -> dict[str, Any]:
    import httpx

    with tempfile.TemporaryDirectory(prefix="lfd-bench-serve-") as tmp:
        data, log = Path(tmp) / "data", Path(tmp) / "server.log"
        proc, url, viser_port = _start_server(data, log)
        viewer = ViserClient(viser_port)
        try:
            with httpx.Client(base_url=url, timeout=30.0) as http:
                deadline = time.monotonic() + 60.0
                while True:
                    try:
                        if http.get("/api/health").status_code == 200:
                            break
                    except httpx.TransportError:
                        pass
                    if time.monotonic() > deadline:
                        raise RuntimeError("the server did not answer /api/health")
                    time.sleep(0.1)
                viewer.start()
                time.sleep(1.5)  # the initial scene burst, then steady 30 Hz poses
                got = _load(http, duration)
                diag = http.get("/api/diagnostics").json()
        finally:
            viewer.stop()
            proc.send_signal(signal.SIGTERM)
            try:
                proc.wait(30)
            except subprocess.TimeoutExpired:
                proc.kill()
    return _figures(got, diag, viewer, duration)


def _figures(got: dict[str, Any], diag: dict[str, Any], viewer: ViserClient, duration: float):
    first, last = got["first"], got["last"]
    wall = last["wall"] - first["wall"]
    ratio = (last["sim_clock"] - first["sim_clock"]) / wall
    state = np.array(got["state_ms"])
    moves = np.array(got["move_ms"])
    ticks = np.array(got["ticks"])
    sim = diag["sim"]
    push, share = sim["scene_push_ms"], sim["scene_handoff_ms"]
    out: dict[str, Any] = {
        "duration_s": round(duration, 2),
        "realtime_ratio": round(ratio, 4),
        "state_p50_ms": round(float(np.median(state)), 3),
        "state_p95_ms": round(float(np.percentile(state, 95)), 3),
        "state_max_ms": round(float(state.max()), 3),
        "state_polls": int(state.size),
        "state_poll_hz": round(state.size / duration, 1),
        "moves": int(moves.size),
        "move_p95_ms": round(float(np.percentile(moves, 95)), 3),
        "handle_to_target_ticks": int(ticks.max()),
        "handle_to_target_ticks_p95": round(float(np.percentile(ticks, 95)), 2),
        "scene_push_ms": push["p95_ms"],
        "scene_push_median_ms": push["median_ms"],
        "scene_push_wall_ms": sim["scene_push_wall_ms"]["p95_ms"],
        "scene_frames": push["count"],
        "scene_sim_thread_ms": share["p95_ms"],
        "tick_p95_ms": sim["tick_ms"]["p95_ms"],
        "resyncs": sim["resyncs"],
        "viser_messages": viewer.messages,
        "viser_bytes": viewer.bytes,
        "viser_error": viewer.error,
    }
    out["goals_met"] = bool(
        ratio >= GOALS["realtime_ratio"]
        and out["state_p95_ms"] < GOALS["state_p95_ms"]
        and out["handle_to_target_ticks"] <= GOALS["handle_to_target_ticks"]
        and out["scene_push_ms"] < GOALS["scene_ms"]
        and viewer.error is None
    )
    return out


def main(args: argparse.Namespace) -> int:
    print_figures(measure(), as_json=args.json)
    return 0
