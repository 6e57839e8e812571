"""Background work: the store writer and bounded worker lanes with progress.

* :class:`StoreWriter`: one thread that performs store writes in the order
  they were submitted. The simulation thread hands it recording chunks and run
  events (``submit`` never blocks), so an fsync never stalls real time, and a
  recording's ``finish`` always lands after its last chunk.
* :class:`Jobs`: named lanes ("learn", "synth", "run", "experiment", "sweep"),
  each a small thread pool with a bounded queue; a lane that is full answers
  :class:`~app.errors.Busy` (nothing was started, no thread is added; retry
  after its ``retry_after_s``). Every :class:`Job` carries a stage and a
  progress fraction that the API reports while it works. A lane's thread
  only waits: the heavy part of learning, headless runs, experiments and
  sweeps runs in :attr:`Jobs.workers`, a pool of worker processes
  (:mod:`app.runtime.workers`), so that it never holds the GIL of the live
  simulation thread; the results come back here and this process writes them.

Lane threads that need a simulated cell (synthesis) use
:func:`app.runtime.worker_tasks.cell`, as the worker processes do: one
:class:`~sim.cell.core.Cell` per thread, never the live one.
"""

from __future__ import annotations

import itertools
import logging
import queue
import threading
import time
from collections.abc import Callable
from concurrent.futures import Future, ThreadPoolExecutor
from concurrent.futures import wait as wait_futures
from dataclasses import dataclass, field
from typing import Any

from app.errors import Busy, ServiceUnavailable, error_code, error_detail
from app.runtime.workers import WorkerPool

log = logging.getLogger("lfd_studio.jobs")

__all__ = ["Job", "Jobs", "StoreWriter", "wait_until"]

#: How often :func:`wait_until` asks again [s].
_POLL_S = 0.05


def wait_until(ended: Callable[[], bool], timeout: float) -> bool:
    """Ask ``ended()`` every 50 ms until it is true or ``timeout`` seconds have passed;
    returns its last answer (for work with no :class:`Job`, e.g. a real-time run)."""
    deadline = time.monotonic() + max(0.0, timeout)
    while not ended():
        left = deadline - time.monotonic()
        if left <= 0:
            return False
        time.sleep(min(_POLL_S, left))
    return True


class StoreWriter:
    """Runs submitted store writes one after another on a single thread."""

    def __init__(self) -> None:
        self._queue: queue.SimpleQueue[tuple[Callable[..., Any], tuple[Any, ...], Future[Any]]] = (
            queue.SimpleQueue()
        )
        self._closed = False
        self.errors = 0
        self.last_error: str | None = None
        self._thread = threading.Thread(target=self._run, name="lfd-store-writer", daemon=True)
        self._thread.start()

    def submit(self, fn: Callable[..., Any], *args: Any) -> Future[Any]:
        """Queue ``fn(*args)``; returns its future at once (never blocks)."""
        fut: Future[Any] = Future()
        if self._closed:
            fut.set_exception(ServiceUnavailable("the studio is shutting down; nothing is written"))
            return fut
        self._queue.put((fn, args, fut))
        return fut

    def call(self, fn: Callable[..., Any], *args: Any, timeout: float = 30.0) -> Any:
        """Queue ``fn(*args)`` behind every earlier write and wait for its result."""
        return self.submit(fn, *args).result(timeout)

    def _run(self) -> None:
        while True:
            fn, args, fut = self._queue.get()
            if fn is _STOP:
                fut.set_result(None)
                return
            try:
                fut.set_result(fn(*args))
            except BaseException as exc:  # noqa: BLE001 - reported through the future
                self.errors += 1
                self.last_error = f"{type(exc).__name__}: {exc}"
                log.warning("store write %s failed: %s", getattr(fn, "__name__", fn), exc)
                fut.set_exception(exc)

    def close(self, timeout: float = 30.0) -> None:
        """Perform every queued write, then stop the thread. Idempotent."""
        if self._closed:
            return
        fut: Future[Any] = Future()
        self._queue.put((_STOP, (), fut))
        self._closed = True
        self._thread.join(timeout)


def _STOP() -> None:  # noqa: N802 - sentinel
    """Sentinel telling the writer thread to stop."""


@dataclass(eq=False)
class Job:
    """One unit of background work and what the API reports about it.

    Attributes:
        id: unique within this server process.
        kind: the lane ("learn", "synth", "run", "experiment", "sweep").
        status: "queued", "running", "done", "failed" or "cancelled".
        stage: free text of the current stage; progress: 0 to 1.
        result: JSON-ready result once done; error: the message once failed.
        ref: what the job works on, e.g. {"model_id": 3}.
    """

    id: int
    kind: str
    ref: dict[str, Any] = field(default_factory=dict)
    status: str = "queued"
    stage: str = ""
    progress: float = 0.0
    result: Any = None
    error: str | None = None
    error_code: str | None = None
    created: float = field(default_factory=time.time)
    started: float | None = None
    finished: float | None = None
    stop_event: threading.Event = field(default_factory=threading.Event)
    future: Future[Any] | None = None

    def report(self, fraction: float, stage: str | None = None) -> None:
        """Progress from the worker (thread-safe: plain attribute writes)."""
        self.progress = min(1.0, max(0.0, float(fraction)))
        if stage is not None:
            self.stage = stage

    @property
    def active(self) -> bool:
        return self.status in ("queued", "running")

    def as_dict(self) -> dict[str, Any]:
        return {
            "id": self.id,
            "kind": self.kind,
            "ref": self.ref,
            "status": self.status,
            "stage": self.stage,
            "progress": round(self.progress, 4),
            "result": self.result,
            "error": self.error,
            "error_code": self.error_code,
            "created": self.created,
            "started": self.started,
            "finished": self.finished,
        }


#: Lanes: worker threads and how many jobs may wait behind them.
LANES: dict[str, tuple[int, int]] = {
    "learn": (1, 4),
    "synth": (1, 4),
    "run": (1, 0),
    "experiment": (1, 0),
    "sweep": (1, 2),
}


#: Finished jobs kept for ``GET /api/jobs`` (their results also live in the store).
KEEP_FINISHED = 200


class Jobs:
    """Bounded background lanes; see the module docstring.

    Attributes:
        workers: the worker processes the lanes hand their heavy work to (None: the
            work runs in the lane's thread), closed by :meth:`shutdown`.
    """

    def __init__(
        self, lanes: dict[str, tuple[int, int]] | None = None, *, workers: WorkerPool | None = None
    ) -> None:
        self.workers = workers
        self._lanes = dict(lanes or LANES)
        self._pools = {
            name: ThreadPoolExecutor(max_workers=workers, thread_name_prefix=f"lfd-{name}")
            for name, (workers, _) in self._lanes.items()
        }
        self._jobs: dict[int, Job] = {}
        self._ids = itertools.count(1)
        self._lock = threading.Lock()
        self._closed = False

    def submit(
        self, kind: str, fn: Callable[[Job], Any], *, ref: dict[str, Any] | None = None
    ) -> Job:
        """Run ``fn(job)`` in lane ``kind``; its return value becomes ``job.result``.

        Raises:
            Busy: the lane already has as many jobs as it can hold.
            ServiceUnavailable: the studio is shutting down.
        """
        with self._lock:
            self._check_room(kind)
            job = Job(id=next(self._ids), kind=kind, ref=dict(ref or {}))
            self._jobs[job.id] = job
            self._prune()
            job.future = self._pools[kind].submit(self._run, job, fn)
        return job

    def _prune(self) -> None:
        """Forget the oldest finished jobs beyond :data:`KEEP_FINISHED` (under the lock)."""
        done = [j.id for j in self._jobs.values() if not j.active]
        for job_id in done[: max(0, len(done) - KEEP_FINISHED)]:
            del self._jobs[job_id]

    def has_room(self, kind: str) -> bool:
        """Whether :meth:`submit` would accept a job in lane ``kind`` now."""
        try:
            self.check_room(kind)
        except (Busy, ServiceUnavailable):
            return False
        return True

    def check_room(self, kind: str) -> None:
        """Raise what :meth:`submit` would raise now in lane ``kind`` (Busy, ServiceUnavailable)."""
        with self._lock:
            self._check_room(kind)

    def _check_room(self, kind: str) -> None:
        """(Under the lock.) The lane's bound: ``workers`` running plus ``waiting`` queued."""
        if self._closed:
            raise ServiceUnavailable("the studio is shutting down; no new background work")
        workers, waiting = self._lanes[kind]
        busy = [j for j in self._jobs.values() if j.kind == kind and j.active]
        if len(busy) >= workers + waiting:
            running = sum(1 for j in busy if j.status == "running")
            raise Busy(
                f"busy: {len(busy)} {kind} job(s) queued or running ({running} running), at "
                f"most {workers + waiting}; retry later (job {busy[0].id} is the oldest)",
                retry_after_s=5,
            )

    def _run(self, job: Job, fn: Callable[[Job], Any]) -> Any:
        if job.stop_event.is_set():
            job.status, job.finished = "cancelled", time.time()
            return None
        job.status, job.started = "running", time.time()
        try:
            job.result = fn(job)
        except BaseException as exc:
            job.error_code, job.error = error_code(exc), error_detail(exc)
            job.status, job.finished = "failed", time.time()
            if job.error_code == "internal_error":
                log.error("%s job %d failed", job.kind, job.id, exc_info=exc)
            raise
        job.progress, job.status, job.finished = 1.0, "done", time.time()
        return job.result

    def get(self, job_id: int) -> Job | None:
        return self._jobs.get(job_id)

    @staticmethod
    def wait(job: Job, timeout: float) -> bool:
        """Wait until ``job`` has ended (done, failed or cancelled) or ``timeout`` seconds
        have passed; whether it has ended. Never raises what the job raised."""
        if job.future is not None:
            wait_futures([job.future], timeout=max(0.0, timeout))
        return not job.active and (job.future is None or job.future.done())

    def list(self, kind: str | None = None) -> list[Job]:
        with self._lock:
            return [j for j in self._jobs.values() if kind is None or j.kind == kind]

    def find(self, kind: str, **ref: Any) -> Job | None:
        """The newest job of ``kind`` whose ``ref`` has the given items."""
        for job in reversed(self.list(kind)):
            if all(job.ref.get(k) == v for k, v in ref.items()):
                return job
        return None

    def shutdown(self, timeout: float = 30.0) -> None:
        """Ask every job to stop, cancel queued ones, wait for running ones (bounded)."""
        with self._lock:
            self._closed = True
            jobs = list(self._jobs.values())
        for job in jobs:
            job.stop_event.set()
        deadline = time.monotonic() + timeout
        for pool in self._pools.values():
            pool.shutdown(wait=False, cancel_futures=True)
        for job in jobs:
            if job.future is not None and not job.future.done():
                try:
                    job.future.result(max(0.0, deadline - time.monotonic()))
                except BaseException:  # noqa: BLE001, S110 - already recorded on the job
                    pass
        if self.workers is not None:
            self.workers.close()
