"""``lfd-studio bench sweep``: sweep throughput per backend, and the live cell under load.

Learns the sample model (six scripted demonstrations), draws one seeded
random design of ``--cases`` cases (vibration amplitude 0.5-2 mm, frequency
0.5-2 Hz, controller, force limit) and runs it on ``serial``, ``process`` and
``ray`` (null without the ``ray`` extra). Then, unless ``--no-live``, starts a
real server, learns there, and runs a process sweep plus a second learning job
from the server while the ``bench serve`` load (state polls at 50 Hz, handle
moves at 25 Hz, a viser client) measures the live cell's real-time ratio.

Figures (one JSON object):
    cases; serial_cases_per_s, process_cases_per_s, ray_cases_per_s (each with
        its wall time until the last row, pool start-up included; ray: a local Ray
        started for the run, as without ``--ray-address``: its start is timed, its stop
        runs after the last row on a background thread, as in a sweep);
        process_speedup, ray_vs_process.
    <backend>_first_row_s: from the start until the first row (start-up: a pool's fork
        server, Ray's start and its actors' imports and cells); <backend>_compute_ms_per_case:
        the simulation of one case on that backend (mean; the machine's other load shows
        here, not in the overhead).
    ray_joined_cases_per_s, ray_joined_vs_process: the same on a local cluster that
        is already running (as ``--ray-address`` joins one): the actors' start is
        timed, the cluster's start and stop are not.
    rows_identical: every backend gave the same rows (ray: when it ran).
    compute_ms_per_case: the simulation of one case (mean, in the workers).
    overhead_ms_per_case: a process case's cost beyond its simulation:
        ``workers * wall / cases - compute`` (start-up, transfer, scheduling).
    live_realtime_ratio: the live cell's sim/wall ratio while the process sweep and a
        learning job ran inside the server (goal >= 0.995); live_cases_done: its cases;
        live_realtime_ratio_without_jobs: the same load just before (the machine's baseline).
    load_avg_1m: the machine's 1-minute load average before and after (the speed-ups
        need the cores to themselves: run it on a quiet machine).
    machine_scaling: what the machine itself gives the same number of processes: the
        wall time of one pure-Python loop over that of ``workers`` copies run at once,
        times ``workers`` (2.0 on two free cores; a virtual machine whose cores share
        a physical one reads less, and ``process_speedup`` cannot exceed it).
"""

from __future__ import annotations

import argparse
import contextlib
import os
import tempfile
import time
from pathlib import Path
from typing import Any

from app.commands._report import print_figures

GOALS = {"process_speedup": 1.8, "ray_vs_process": 0.85, "overhead_ms": 50.0, "live": 0.995}
LIVE_CASES = 12
#: Seconds of the same load before the jobs start (the baseline ratio).
IDLE_S = 8.0


def _design(cases: int, start_s: float) -> dict[str, Any]:
    return {
        "random": {
            "amplitude_mm": {"min": 0.5, "max": 2.0},
            "frequency_hz": {"min": 0.5, "max": 2.0},
            "controller": ["admittance", "impedance"],
            "force_limit_n": {"min": 15.0, "max": 40.0},
        },
        "samples": cases,
        "seed": 13,
        "start_s": start_s,
    }


def _backends(model: Any, design: Any, workers: int) -> dict[str, Any]:
    from app.runtime import sweep_ray
    from app.runtime.sweep_backends import run_cases
    from app.runtime.sweep_run import CaseDone, SweepRun

    out: dict[str, Any] = {}
    for backend in ("serial", "process", "ray", "ray_joined"):
        if backend.startswith("ray") and not sweep_ray.available():
            out[backend] = None
            continue
        compute: list[float] = []
        first: list[float] = []

        def on_row(
            done: CaseDone, compute: list[float] = compute, first: list[float] = first
        ) -> None:
            compute.append(done.compute_s)
            if not first:
                first.append(time.perf_counter())

        joined = backend == "ray_joined"
        # joined: a cluster started before the timed part and stopped after it, what a
        # sweep joining a running one with --ray-address sees
        with sweep_ray.local_cluster(workers) if joined else contextlib.nullcontext():
            t0 = time.perf_counter()
            rows = run_cases(
                "ray" if joined else backend,
                SweepRun(model=model, cases=design.cases(), on_row=on_row, workers=workers),
            )
            wall = time.perf_counter() - t0
        out[backend] = {
            "rows": rows,
            "wall_s": wall,
            "compute_s": sum(compute) / len(compute),
            "first_row_s": first[0] - t0,
        }
    return out


def _live(design: dict[str, Any], duration: float) -> dict[str, Any]:
    """The live cell's real-time ratio while a sweep and a learning job run in the server."""
    import httpx

    from app.commands.bench_serve import ViserClient, _load, _start_server

    with tempfile.TemporaryDirectory(prefix="lfd-bench-sweep-") as tmp:
        proc, url, viser_port = _start_server(Path(tmp) / "data", Path(tmp) / "server.log")
        viewer = ViserClient(viser_port)
        try:
            with httpx.Client(base_url=url, timeout=120.0) as http:
                job = http.post("/api/demos/synthesize", json={"count": 6, "seed": 0}).json()
                while (j := http.get(f"/api/jobs/{job['id']}").json())["status"] in (
                    "queued",
                    "running",
                ):
                    time.sleep(0.5)
                ids = j["result"]["demo_ids"]
                model = http.post("/api/models", json={"demo_ids": ids}).json()
                viewer.start()
                time.sleep(1.5)
                idle = _load(http, IDLE_S)  # the same load without jobs: the baseline
                sweep = http.post("/api/sweeps", json={"model_id": model["id"], **design}).json()
                http.post("/api/models", json={"demo_ids": ids, "wait": False})
                got = _load(http, duration)
                info = http.get(f"/api/sweeps/{sweep['id']}", params={"rows": "false"}).json()
        finally:
            viewer.stop()
            proc.terminate()
            proc.wait(30)
    return {
        "ratio": _ratio(got),
        "idle_ratio": _ratio(idle),
        "cases_done": info["done"],
        "cases": info["cases"],
    }


def _ratio(got: dict[str, Any]) -> float:
    first, last = got["first"], got["last"]
    return (last["sim_clock"] - first["sim_clock"]) / (last["wall"] - first["wall"])


def _spin(n: int = 8_000_000) -> float:
    """Seconds of a pure-Python loop (no memory traffic to speak of)."""
    t0, acc = time.perf_counter(), 0
    for i in range(n):
        acc += i * i
    return time.perf_counter() - t0


def _machine_scaling(workers: int) -> float:
    """``workers`` x one loop's time / the wall time of ``workers`` loops at once."""
    from concurrent.futures import ProcessPoolExecutor

    one = min(_spin() for _ in range(2))
    with ProcessPoolExecutor(workers) as pool:
        list(pool.map(_spin, [1000] * workers))  # the workers are up before the timing
        t0 = time.perf_counter()
        list(pool.map(_spin, [8_000_000] * workers))
        wall = time.perf_counter() - t0
    return workers * one / wall


def measure(cases: int = 200, start_s: float = 0.0, live: bool = True) -> dict[str, Any]:
    from app.runtime.worker_tasks import sweep_model
    from app.runtime.workers import default_workers
    from learning import learn
    from sim.experiments.sweep import SweepDesign
    from sim.teaching.demonstrator import synthesize_many

    load_before = os.getloadavg()[0]
    model = sweep_model(learn(synthesize_many(6, seed=0)))
    design = SweepDesign.from_dict(_design(cases, start_s))
    workers = default_workers()
    got = _backends(model, design, workers)
    serial, proc, ray, joined = got["serial"], got["process"], got["ray"], got["ray_joined"]
    out: dict[str, Any] = {"cases": cases, "workers": workers, "start_s": start_s}
    for name, r in got.items():
        out[f"{name}_cases_per_s"] = None if r is None else round(cases / r["wall_s"], 3)
        out[f"{name}_wall_s"] = None if r is None else round(r["wall_s"], 2)
        out[f"{name}_first_row_s"] = None if r is None else round(r["first_row_s"], 2)
        out[f"{name}_compute_ms_per_case"] = None if r is None else round(r["compute_s"] * 1e3, 1)
    out["process_speedup"] = round(serial["wall_s"] / proc["wall_s"], 3)
    out["ray_vs_process"] = None if ray is None else round(proc["wall_s"] / ray["wall_s"], 3)
    out["ray_joined_vs_process"] = (
        None if joined is None else round(proc["wall_s"] / joined["wall_s"], 3)
    )
    same = serial["rows"] == proc["rows"] and all(
        r is None or r["rows"] == serial["rows"] for r in (ray, joined)
    )
    out["rows_identical"] = bool(same)
    compute = proc["compute_s"]
    out["compute_ms_per_case"] = round(compute * 1e3, 1)
    out["overhead_ms_per_case"] = round((workers * proc["wall_s"] / cases - compute) * 1e3, 1)
    out["serial_overhead_ms_per_case"] = round(
        (serial["wall_s"] / cases - serial["compute_s"]) * 1e3, 2
    )
    out["live_realtime_ratio"] = None
    if live:
        n = min(cases, LIVE_CASES)
        res = _live(_design(n, start_s), duration=float(os.environ.get("LFD_BENCH_LIVE_S", "20")))
        out["live_realtime_ratio"] = round(res["ratio"], 4)
        out["live_realtime_ratio_without_jobs"] = round(res["idle_ratio"], 4)
        out["live_cases_done"] = res["cases_done"]
    out["machine_scaling"] = round(_machine_scaling(workers), 2)
    # Other work on the machine slows the workers' simulation (not the overhead): say how busy.
    out["load_avg_1m"] = {"before": round(load_before, 2), "after": round(os.getloadavg()[0], 2)}
    out["goals"] = GOALS
    return out


def main(args: argparse.Namespace) -> int:
    print_figures(measure(args.cases, args.start_s, live=not args.no_live), as_json=args.json)
    return 0
