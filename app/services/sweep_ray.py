"""The ``ray`` sweep backend: cases as tasks on Ray actors, one actor per CPU.

Each actor builds its cell once (like a pool worker) and runs
:func:`app.services.worker_tasks.sweep_case`; the model goes to the object
store once (``ray.put``) and each actor rebuilds it once and keeps its
reference per jack pose.
With an address (``ray_address``, else ``$LFD_STUDIO_RAY_ADDRESS``; ``auto``
as Ray defines it) the sweep joins that cluster, whose nodes must have
lfd-studio installed (``pip install 'lfd-studio[ray]'``); without one a local
Ray starts for the run and stops after it: the actors are killed at once and the
cluster's own processes are stopped on a background thread (about 1.4 s, most of
it Ray waiting on its autoscaler monitor), so the rows are out while Ray winds down;
the next start waits for that (:func:`wait_stopped`), and so does the interpreter's
exit. An actor that dies costs its case one retry on a fresh actor; a stop kills
the actors (running cases end at once).
"""

from __future__ import annotations

import contextlib
import importlib.util
import logging
import os
import threading
from collections import deque
from collections.abc import Iterator
from typing import Any

from app.services.sweep_run import ATTEMPTS, CaseDone, SweepRun
from app.services.workers import TaskContext, default_workers
from sim.errors import InvalidParameter
from sim.sweep import Case, error_row

__all__ = ["ADDRESS_ENV", "available", "local_cluster", "run_ray", "wait_stopped"]

#: The environment variable naming the Ray cluster to join.
ADDRESS_ENV = "LFD_STUDIO_RAY_ADDRESS"

_log = logging.getLogger(__name__)
#: The thread stopping the local Ray of the last run (at most one).
_stopping: list[threading.Thread] = []
_stopping_lock = threading.Lock()
#: How every Ray this module starts or joins logs: warnings only, workers' output not
#: forwarded to the driver.
_QUIET: dict[str, Any] = {"log_to_driver": False, "logging_level": logging.WARNING}


def available() -> bool:
    """Whether the ``ray`` extra is installed."""
    return importlib.util.find_spec("ray") is not None


def require() -> None:
    """Raise :class:`InvalidParameter` naming the extra when ``ray`` is missing."""
    if not available():
        raise InvalidParameter(
            "the ray backend needs the ray package: pip install 'lfd-studio[ray]'; "
            "or use backend 'process' (the default) or 'serial'"
        )


class _SweepActor:
    """A Ray actor holding one cell (the class is made remote in :func:`run_ray`)."""

    def __init__(self) -> None:
        from app.services import worker_tasks
        from app.services.worker_main import single_threaded_blas

        single_threaded_blas()  # one CPU per actor, as for a pool's worker
        worker_tasks.warm()
        single_threaded_blas()

    def run(self, model: Any, case: dict[str, Any]) -> Any:
        from app.services import worker_tasks

        payload = {"model": model, "case": case}
        return worker_tasks.sweep_case(payload, TaskContext(None, None))

    def pid(self) -> int:
        return os.getpid()


def wait_stopped() -> None:
    """Return once the local Ray of an earlier run has stopped (at once if none is
    stopping); call it before ``ray.init`` outside this module."""
    with _stopping_lock:
        while _stopping:
            _stopping.pop().join()


def _stop_in_background() -> None:
    """Stop the local Ray this module started, on a (non-daemon) thread."""
    import ray

    def stop() -> None:
        try:
            ray.shutdown()
        except Exception:  # a failed stop must not hide the sweep's result
            _log.exception("stopping the local Ray failed")

    with _stopping_lock:
        thread = threading.Thread(target=stop, name="lfd-ray-shutdown")
        thread.start()
        _stopping.append(thread)


def _start_local(num_cpus: int) -> None:
    import ray

    ray.init(num_cpus=num_cpus, include_dashboard=False, **_QUIET)


@contextlib.contextmanager
def local_cluster(num_cpus: int) -> Iterator[None]:
    """A local Ray of ``num_cpus`` for the block, stopped after it; a sweep inside joins
    it, as it would a running cluster (``ray_address``). Waits for an earlier run's
    local Ray to stop first."""
    import ray

    wait_stopped()
    _start_local(num_cpus)
    try:
        yield
    finally:
        ray.shutdown()


def _connect(run: SweepRun) -> bool:
    """Join or start Ray; True when this call started it (and must shut it down)."""
    import ray

    wait_stopped()
    if ray.is_initialized():
        return False
    address = run.ray_address or os.environ.get(ADDRESS_ENV) or None
    if address:
        ray.init(address=address, **_QUIET)
    else:
        _start_local(run.workers or default_workers())
    return True


def run_ray(run: SweepRun) -> list[dict[str, Any]]:
    """Run ``run.cases`` on Ray; the rows of the finished cases (any order)."""
    require()
    import ray
    from ray.exceptions import RayActorError, RayTaskError

    started = _connect(run)
    actor_cls = ray.remote(num_cpus=1, max_restarts=0)(_SweepActor)
    actors: list[Any] = []
    rows: list[dict[str, Any]] = []
    try:
        n = run.workers or max(1, int(ray.cluster_resources().get("CPU", 1)))
        n = min(n, max(1, len(run.cases)))
        model_ref = ray.put(run.model)
        actors = [actor_cls.remote() for _ in range(n)]
        idle, queue = list(actors), deque((case, 1) for case in run.cases)
        inflight: dict[Any, tuple[Any, Case, int]] = {}
        while queue or inflight:
            if run.stopped():
                break
            while idle and queue:
                actor = idle.pop()
                case, attempt = queue.popleft()
                ref = actor.run.remote(model_ref, case.as_dict())
                inflight[ref] = (actor, case, attempt)
            ready, _ = ray.wait(list(inflight), num_returns=1, timeout=0.1)
            for ref in ready:
                actor, case, attempt = inflight.pop(ref)
                try:
                    row, compute_s = ray.get(ref)
                except RayActorError as exc:  # the actor's process died
                    fresh = actor_cls.remote()
                    actors.append(fresh)
                    idle.append(fresh)
                    if attempt < ATTEMPTS:
                        queue.appendleft((case, attempt + 1))
                        continue
                    reason = f"the worker died {attempt} times running this case ({exc})"
                    row = error_row(case, reason)
                    run.emit(CaseDone(row=row, compute_s=0.0, attempts=attempt), rows)
                    continue
                except RayTaskError as exc:
                    idle.append(actor)
                    cause = exc.cause if exc.cause is not None else exc
                    row = error_row(case, f"{type(cause).__name__}: {cause}")
                    run.emit(CaseDone(row=row, compute_s=0.0, attempts=attempt), rows)
                    continue
                idle.append(actor)
                run.emit(CaseDone(row=row, compute_s=compute_s, attempts=attempt), rows)
    finally:
        for actor in actors:
            ray.kill(actor)
        if started:
            _stop_in_background()
    return rows
