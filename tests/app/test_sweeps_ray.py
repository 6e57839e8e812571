"""The ``ray`` sweep backend under faults: an actor SIGKILLed mid-case costs that case one
retry, a second death records it as ``error`` with the reason, and the sweep finishes.

A real local Ray (started here, two CPUs, no dashboard), real actor processes found by
the title Ray gives a worker while it runs a method (``ray::_SweepActor.run``), real
SIGKILL. Skipped only when the ``ray`` extra is not installed (CI installs it).
"""

from __future__ import annotations

import contextlib
import os
import threading
from pathlib import Path

import pytest

from app.runtime.sweep_backends import run_cases
from app.runtime.sweep_run import CaseDone, SweepRun
from app.runtime.worker_tasks import sweep_model
from sim.experiments.sweep import SweepDesign
from tests.app.conftest import kill_busy

ray = pytest.importorskip("ray", reason="the ray extra is not installed")

#: The process title of a Ray actor process while it runs a sweep case.
RUNNING_TITLE = "ray::_SweepActor.run"
#: The sweep must finish within this, faults included [s] (it takes about 20 s).
NO_HANG_S = 240.0


@pytest.fixture(scope="module")
def local_ray():
    from app.runtime.sweep_ray import local_cluster

    with local_cluster(2):  # waits for a local Ray an earlier test's sweep started
        yield


def _parent(pid: int) -> int:
    try:
        stat = Path(f"/proc/{pid}/stat").read_text()
    except OSError:
        return 0
    return int(stat.rsplit(")", 1)[1].split()[1])  # the field after the state


def _ours(pid: int) -> bool:
    """Whether ``pid`` descends from this test process (our Ray, not another one)."""
    me = os.getpid()
    while pid > 1:
        pid = _parent(pid)
        if pid == me:
            return True
    return False


def _running_actor_pids() -> list[int]:
    """Process ids of our Ray's actors that are running a sweep case now."""
    pids = []
    for entry in Path("/proc").iterdir():
        if not entry.name.isdigit():
            continue
        try:
            cmdline = (entry / "cmdline").read_bytes()
        except OSError:
            continue
        if cmdline.startswith(RUNNING_TITLE.encode()) and _ours(int(entry.name)):
            pids.append(int(entry.name))
    return pids


def test_an_actor_killed_mid_case_costs_one_retry_then_an_error_row(local_ray, learned_model):
    model = sweep_model(learned_model)
    design = SweepDesign.from_dict({"grid": {"amplitude_mm": [0.5], "frequency_hz": [1.0, 1.5]}})
    killed: list[int] = []
    stop = threading.Event()
    niceness: set[int] = set()

    def busy() -> list[int]:
        pids = _running_actor_pids()
        for pid in pids:
            with contextlib.suppress(OSError):
                niceness.add(os.getpriority(os.PRIO_PROCESS, pid))
        return pids

    killer = threading.Thread(target=kill_busy, args=(busy, 2, killed, stop), daemon=True)
    attempts: dict[int, int] = {}
    got: list[list[dict]] = []

    def on_row(done: CaseDone) -> None:
        attempts[done.row["index"]] = done.attempts

    def sweep() -> None:
        run = SweepRun(model=model, cases=design.cases(), workers=1, on_row=on_row)
        got.append(run_cases("ray", run))

    runner = threading.Thread(target=sweep, daemon=True)
    killer.start()
    runner.start()
    runner.join(NO_HANG_S)
    stop.set()
    killer.join(5)
    assert not runner.is_alive(), f"the ray sweep did not finish within {NO_HANG_S} s"
    assert len(killed) == 2 and got, (killed, got)
    rows = got[0]
    assert [r["index"] for r in rows] == [0, 1]
    assert rows[0]["outcome"] == "error" and attempts[0] == 2, rows[0]
    assert "the worker died 2 times" in rows[0]["error"]
    assert rows[1]["outcome"] in ("success", "stopped", "failed") and attempts[1] == 1
    assert rows[1] == run_cases("serial", SweepRun(model=model, cases=[design.case(1)]))[0]
    assert not _running_actor_pids()  # the sweep's actors are gone
    # the actors ran at this process's niceness, as a pool's workers do (Ray's own is 15)
    assert niceness == {os.nice(0)}, niceness
