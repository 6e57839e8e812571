"""The ``ray`` sweep backend: cases as tasks on Ray actors, one actor per CPU.

Each actor builds its cell once (like a pool worker) and runs
:func:`app.runtime.worker_tasks.sweep_case`; the model goes to the object
store once (``ray.put``) and each actor rebuilds it once and keeps its
reference per jack pose.
With an address (``ray_address``: the caller's, which defaults to
``$LFD_STUDIO_RAY_ADDRESS`` through :mod:`app.settings`; ``auto`` as Ray defines it)
the sweep joins that cluster, whose nodes must have
lfd-studio installed (``pip install 'lfd-studio[ray]'``); without one a local
Ray starts for the run and stops after it: the actors are killed at once and the
cluster's own processes are stopped on a background thread (about 1.4 s, most of
it Ray waiting on its autoscaler monitor), so the rows are out while Ray winds down;
the next start waits for that (:func:`wait_stopped`), and so does the interpreter's
exit. Each actor has :data:`QUEUED_PER_ACTOR` cases queued, so it never waits on the
driver between two; once fewer cases are left than would fill every actor's queue,
each gets one at a time, so an actor that is done early takes the last ones instead
of waiting while they sit queued behind another's running case. An actor that dies
costs the case it ran one retry on a fresh actor (the cases queued behind it go back
to the queue as they were); a stop kills the actors (running cases end at once).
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

from app.runtime.sweep_run import ATTEMPTS, CaseDone, SweepRun
from app.runtime.workers import TaskContext, default_workers
from sim.errors import InvalidParameter
from sim.experiments.sweep import Case, error_row

__all__ = [
    "QUEUED_PER_ACTOR",
    "available",
    "local_cluster",
    "run_ray",
    "wait_stopped",
]

_log = logging.getLogger(__name__)
#: The thread stopping the local Ray of the last run (at most one).
_stopping: list[threading.Thread] = []
_stopping_lock = threading.Lock()
#: Cases queued on each actor at once: the next one waits in the actor when a case ends,
#: so no actor idles for the round trip to the driver and back.
QUEUED_PER_ACTOR = 2
#: How long a case of an actor that died may take to report how it ended [s].
_DEAD_GET_S = 10.0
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
        from app.runtime import worker_tasks
        from app.runtime.worker_main import single_threaded_blas

        single_threaded_blas()  # one CPU per actor, as for a pool's worker
        worker_tasks.warm()
        single_threaded_blas()

    def run(self, model: Any, case: dict[str, Any]) -> Any:
        from app.runtime import worker_tasks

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


def _start_local(num_cpus: int, nice_offset: int = 0) -> None:
    """Start a local Ray whose workers run ``nice_offset`` below this process (Ray adds
    its ``worker_niceness`` to what they inherit), as a pool's workers would. Ray's own
    default puts them 15 below this process, behind every other process: on this 2-core
    machine a case then took 9-32% longer on the actors than on a pool's workers in the
    same run (four runs, 18% on average); at the pool's niceness -14% to +21% (five
    runs, 8% on average: the machine's run-to-run noise is as large as the gap)."""
    import ray

    ray.init(
        num_cpus=num_cpus,
        include_dashboard=False,
        _system_config={"worker_niceness": nice_offset},
        **_QUIET,
    )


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
    address = run.ray_address
    if address:
        ray.init(address=address, **_QUIET)
    else:
        _start_local(run.workers or default_workers(), run.nice_offset())
    return True


def _outcome(ref: Any, case: Case, attempt: int) -> CaseDone | Exception:
    """The finished case of ``ref`` (a failed case is an error row), or the error that
    says its actor died before it finished."""
    import ray
    from ray.exceptions import GetTimeoutError, RayActorError, RayTaskError

    try:
        row, compute_s = ray.get(ref, timeout=_DEAD_GET_S)
    except (RayActorError, GetTimeoutError) as exc:
        return exc
    except RayTaskError as exc:
        cause = exc.cause if exc.cause is not None else exc
        row = error_row(case, f"{type(cause).__name__}: {cause}")
        return CaseDone(row=row, compute_s=0.0, attempts=attempt)
    return CaseDone(row=row, compute_s=compute_s, attempts=attempt)


def _settle_dead(
    run: SweepRun,
    refs: deque[Any],
    inflight: dict[Any, tuple[Case, int]],
    queue: deque[tuple[Case, int]],
    rows: list[dict[str, Any]],
) -> None:
    """The cases of an actor that died, oldest first: those it finished count; the one it
    was running costs an attempt (retried, or an error row after :data:`ATTEMPTS`); those
    queued behind it never started and go back to the queue as they were."""
    lost: tuple[Case, int, Exception] | None = None
    behind: list[tuple[Case, int]] = []
    for ref in refs:
        case, attempt = inflight.pop(ref)
        if lost is not None:
            behind.append((case, attempt))
            continue
        done = _outcome(ref, case, attempt)
        if isinstance(done, CaseDone):
            run.emit(done, rows)
        else:
            lost = (case, attempt, done)
    queue.extendleft(reversed(behind))
    if lost is None:
        return
    case, attempt, exc = lost
    if attempt < ATTEMPTS:
        queue.appendleft((case, attempt + 1))
        return
    reason = f"the worker died {attempt} times running this case ({exc})"
    run.emit(CaseDone(row=error_row(case, reason), compute_s=0.0, attempts=attempt), rows)


def run_ray(run: SweepRun) -> list[dict[str, Any]]:
    """Run ``run.cases`` on Ray; the rows of the finished cases (any order)."""
    require()
    import ray

    started = _connect(run)
    actor_cls = ray.remote(num_cpus=1, max_restarts=0)(_SweepActor)
    actors: list[Any] = []
    rows: list[dict[str, Any]] = []
    try:
        n = run.workers or max(1, int(ray.cluster_resources().get("CPU", 1)))
        n = min(n, max(1, len(run.cases)))
        model_ref = ray.put(run.model)
        actors = [actor_cls.remote() for _ in range(n)]
        # each actor's cases in flight, oldest (the one it runs) first
        load: dict[Any, deque[Any]] = {actor: deque() for actor in actors}
        queue = deque((case, 1) for case in run.cases)
        inflight: dict[Any, tuple[Case, int]] = {}
        while queue or inflight:
            if run.stopped():
                break
            depth = QUEUED_PER_ACTOR if len(queue) >= QUEUED_PER_ACTOR * len(load) else 1
            for actor, refs in load.items():
                while len(refs) < depth and queue:
                    case, attempt = queue.popleft()
                    ref = actor.run.remote(model_ref, case.as_dict())
                    inflight[ref] = (case, attempt)
                    refs.append(ref)
            ready, _ = ray.wait(list(inflight), num_returns=1, timeout=0.1)
            for ref in ready:
                actor = next((a for a, refs in load.items() if ref in refs), None)
                if actor is None:  # settled with its actor's death
                    continue
                outcome = _outcome(ref, *inflight[ref])
                if not isinstance(outcome, CaseDone):  # the actor's process died
                    fresh = actor_cls.remote()
                    actors.append(fresh)
                    load[fresh] = deque()
                    _settle_dead(run, load.pop(actor), inflight, queue, rows)
                    continue
                del inflight[ref]
                load[actor].remove(ref)
                run.emit(outcome, rows)
    finally:
        for actor in actors:
            ray.kill(actor)
        if started:
            _stop_in_background()
    return rows
