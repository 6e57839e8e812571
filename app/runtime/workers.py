"""Worker processes: heavy jobs run outside the process of the live simulation thread.

A :class:`WorkerPool` keeps up to ``workers`` processes, started lazily when
work arrives, forked from a fork server that holds a built cell
(:mod:`app.runtime.fork_server`; the server has threads, so forking it is
unsafe): a worker is ready in 0.01 s of CPU (spawned, each imported our
packages and built its cell again, about 1.4 s). Each runs one task at a time,
a ``"module:function"`` called as ``fn(payload, ctx)`` with a
:class:`TaskContext` for progress and stop requests, and keeps what it builds
(its cell, resampled references) from task to task. Results and progress come
back over a pipe to the caller's process, which alone writes the store.

Faults: a worker that dies fails its task with :class:`WorkerDied` (the caller
decides whether to retry) and is replaced; a worker notices that its parent
died (SIGKILL) within half a second and exits, so no orphan keeps computing.
Tasks wait in a priority queue (lower first, then submission order), so a
learning job is not stuck behind a sweep's thousand queued cases.
"""

from __future__ import annotations

import heapq
import itertools
import logging
import os
import threading
import time
from collections import OrderedDict
from collections.abc import Callable
from concurrent.futures import Future
from concurrent.futures import TimeoutError as FutureTimeout
from dataclasses import dataclass, field
from multiprocessing.connection import Connection, wait
from typing import Any

from app.runtime import fork_server
from app.runtime.worker_main import TaskContext, call, worker_main

log = logging.getLogger("lfd_studio.workers")

__all__ = [
    "PoolClosed",
    "TaskContext",
    "TaskHandle",
    "WorkerDied",
    "WorkerPool",
    "default_workers",
    "run_task",
]

#: Consecutive workers dying before "ready" after which queued tasks fail instead.
_MAX_START_FAILURES = 3
#: Shared payload values (:meth:`WorkerPool.submit`) a worker keeps.
KEEP_SHARED = 4


def default_workers() -> int:
    """One worker per core this process may use."""
    try:
        return max(1, len(os.sched_getaffinity(0)))
    except AttributeError:  # pragma: no cover - not Linux
        return max(1, os.cpu_count() or 1)


class WorkerDied(RuntimeError):
    """The worker process running a task died (killed, out of memory, crashed)."""


class PoolClosed(RuntimeError):
    """The pool was closed before the task ran."""


@dataclass(eq=False)
class TaskHandle:
    """A submitted task: its future, and :meth:`abort` to ask it to stop."""

    id: int
    fn: str
    payload: Any
    priority: int
    on_progress: Callable[[Any], None] | None
    shared: dict[str, tuple[str, Any]] = field(default_factory=dict)
    future: Future[Any] = field(default_factory=Future)
    pool: WorkerPool | None = None
    worker: _Worker | None = None

    def abort(self) -> None:
        """Queued: dropped (its future is cancelled); running: the task's ``ctx.stopped()``
        turns true."""
        if self.pool is not None:
            self.pool._abort(self)  # noqa: SLF001 - the pool's own handle


@dataclass(eq=False)
class _Worker:
    proc: Any
    conn: Connection
    abort: Any
    ready: bool = False
    task: TaskHandle | None = None
    #: Keys of the shared values this worker holds, least recently used first.
    held: OrderedDict[str, None] = field(default_factory=OrderedDict)


class WorkerPool:
    """Up to ``workers`` worker processes; see the module docstring.

    Args:
        workers: the most processes (default: one per core).
        nice: added to the workers' scheduling niceness (the server uses 10, so
            the live simulation thread keeps its core).
        warm: a ``"module:function"`` each worker calls once at start (builds its cell).
    """

    def __init__(self, workers: int | None = None, *, nice: int = 0, warm: str | None = None):
        self.size = max(1, int(workers or default_workers()))
        # the workers' niceness: this process's plus ``nice``
        self._nice, self._warm = os.nice(0) + max(0, int(nice)), warm
        self._ctx = fork_server.context(self._nice)
        self._lock = threading.Lock()
        self._queue: list[tuple[int, int, TaskHandle]] = []
        self._ids = itertools.count(1)
        self._workers: list[_Worker] = []
        self._closed = False
        self._start_failures = 0
        self._wake_r, self._wake_w = os.pipe()
        self._thread = threading.Thread(target=self._loop, name="lfd-worker-pool", daemon=True)
        self._thread.start()

    # -- the caller's side ---------------------------------------------------------

    def submit(
        self,
        fn: str,
        payload: Any,
        *,
        priority: int = 0,
        on_progress: Callable[[Any], None] | None = None,
        shared: dict[str, tuple[str, Any]] | None = None,
    ) -> TaskHandle:
        """Queue ``fn(payload, ctx)``; ``on_progress`` is called in the pool's thread.

        ``shared``: payload fields (``payload`` is then a dict) whose values many tasks
        share, as ``{field: (key, value)}``: a worker gets each value once (the first
        task it runs with ``key``) and keeps the last few, so a sweep's model crosses
        the pipe once per worker instead of once per case.
        """
        if shared and not isinstance(payload, dict):
            raise TypeError("shared payload fields need a dict payload")
        handle = TaskHandle(
            next(self._ids), fn, payload, priority, on_progress, dict(shared or {}), pool=self
        )
        with self._lock:
            if self._closed:
                raise PoolClosed("the worker pool is closed; no new work")
            heapq.heappush(self._queue, (priority, handle.id, handle))
        self._wake()
        return handle

    @property
    def nice(self) -> int:
        """The workers' scheduling niceness."""
        return self._nice

    @property
    def pids(self) -> list[int]:
        """Process ids of the live workers."""
        with self._lock:
            return [w.proc.pid for w in self._workers if w.proc.pid is not None]

    def busy_pids(self) -> list[int]:
        """Process ids of the workers running a task now."""
        with self._lock:
            return [w.proc.pid for w in self._workers if w.task is not None]

    def close(self, timeout: float = 10.0) -> None:
        """Fail queued tasks, stop running ones, end every worker. Idempotent."""
        with self._lock:
            if self._closed:
                return
            self._closed = True
            queued = [h for _, _, h in self._queue]
            self._queue.clear()
            workers = list(self._workers)
        for handle in queued:
            handle.future.set_exception(PoolClosed("the worker pool closed before the task ran"))
        for w in workers:
            if w.task is not None:
                w.abort.value = w.task.id
            try:
                w.conn.send(("stop",))
            except (OSError, ValueError):
                pass
        deadline = time.monotonic() + timeout
        for w in workers:
            w.proc.join(max(0.1, deadline - time.monotonic()))
            if w.proc.is_alive():
                w.proc.kill()
                w.proc.join(2.0)
        self._wake()
        self._thread.join(5.0)
        for w in workers:
            if w.task is not None and not w.task.future.done():
                w.task.future.set_exception(PoolClosed("the worker pool closed mid-task"))
        for fd in (self._wake_r, self._wake_w):
            try:
                os.close(fd)
            except OSError:
                pass

    def _abort(self, handle: TaskHandle) -> None:
        with self._lock:
            entry = next((e for e in self._queue if e[2] is handle), None)
            if entry is not None:
                self._queue.remove(entry)
                heapq.heapify(self._queue)
            elif handle.worker is not None and handle.worker.task is handle:
                handle.worker.abort.value = handle.id
        if entry is not None and handle.future.cancel():
            handle.future.set_running_or_notify_cancel()  # waiters see it done

    def _wake(self) -> None:
        try:
            os.write(self._wake_w, b"x")
        except OSError:
            pass

    # -- the pool's thread ------------------------------------------------------------

    def _loop(self) -> None:
        while True:
            with self._lock:
                if self._closed:
                    return
                self._spawn_needed()
                self._dispatch()
                workers = list(self._workers)
            objs: list[Any] = [self._wake_r]
            for w in workers:
                objs += [w.conn, w.proc.sentinel]
            try:
                ready = wait(objs, timeout=1.0)
            except OSError:
                return
            for obj in ready:
                if obj == self._wake_r:
                    os.read(self._wake_r, 4096)
                    continue
                for w in workers:
                    if obj is w.conn:
                        self._receive(w)
                    elif obj == w.proc.sentinel:
                        self._died(w)

    def _spawn_needed(self) -> None:
        """(Under the lock.) Start workers while queued tasks outnumber the free ones."""
        if self._start_failures >= _MAX_START_FAILURES:
            for _, _, h in self._queue:
                h.future.set_exception(WorkerDied("worker processes fail to start; see the log"))
            self._queue.clear()
            self._start_failures = 0
            return
        free = sum(1 for w in self._workers if w.task is None)
        while len(self._queue) > free and len(self._workers) < self.size:
            try:
                self._workers.append(self._spawn())
            except Exception:  # noqa: BLE001 - a pool thread that died would hang its callers
                log.exception("starting a worker process failed")
                self._start_failures += 1
                return
            free += 1

    def _spawn(self) -> _Worker:
        parent, child = self._ctx.Pipe()
        abort = self._ctx.RawValue("q", 0)
        proc = self._ctx.Process(
            target=worker_main,
            args=(child, abort, os.getpid(), self._nice, self._warm),
            name="lfd-worker",
            daemon=True,
        )
        proc.start()
        child.close()
        return _Worker(proc=proc, conn=parent, abort=abort)

    def _dispatch(self) -> None:
        """(Under the lock.) Hand queued tasks to ready, idle workers."""
        for w in self._workers:
            if not self._queue:
                return
            if w.ready and w.task is None:
                _, _, handle = heapq.heappop(self._queue)
                if not handle.future.set_running_or_notify_cancel():
                    continue
                w.task, handle.worker = handle, w
                try:
                    refs = self._send_shared(w, handle.shared)
                    w.conn.send(("task", handle.id, handle.fn, handle.payload, refs))
                except (OSError, ValueError) as exc:  # the worker just died: its sentinel says so
                    log.warning("sending a task to worker %s failed: %s", w.proc.pid, exc)

    @staticmethod
    def _send_shared(w: _Worker, shared: dict[str, tuple[str, Any]]) -> dict[str, str]:
        """(Under the lock.) Send ``w`` the shared values it lacks (and tell it which to
        forget beyond :data:`KEEP_SHARED`); the task's ``{field: key}``."""
        refs = {}
        for name, (key, value) in shared.items():
            if key in w.held:
                w.held.move_to_end(key)
            else:
                w.conn.send(("keep", key, value))
                w.held[key] = None
                while len(w.held) > KEEP_SHARED:
                    w.conn.send(("forget", w.held.popitem(last=False)[0]))
            refs[name] = key
        return refs

    def _receive(self, w: _Worker) -> None:
        try:
            msg = w.conn.recv()
        except (EOFError, OSError):
            return  # it died; the sentinel follows
        kind = msg[0]
        if kind == "ready":
            w.ready, self._start_failures = True, 0
            return
        task = w.task
        if task is None or msg[1] != task.id:
            return
        if kind == "progress":
            if task.on_progress is not None:
                try:
                    task.on_progress(msg[2])
                except Exception:  # noqa: BLE001 - a listener's bug must not stop the pool
                    log.exception("progress listener of task %d failed", task.id)
            return
        with self._lock:
            w.task, w.abort.value = None, 0
        if kind == "done":
            task.future.set_result(msg[2])
        else:
            task.future.set_exception(msg[2])

    def _died(self, w: _Worker) -> None:
        w.proc.join(0.1)
        code = w.proc.exitcode
        with self._lock:
            if w in self._workers:
                self._workers.remove(w)
            if not w.ready:
                self._start_failures += 1
        w.conn.close()
        task = w.task
        if task is not None and not task.future.done():
            task.future.set_exception(
                WorkerDied(
                    f"worker process {w.proc.pid} died (exit code {code}) while running "
                    f"task {task.id}"
                )
            )
        elif not w.ready:
            log.warning("worker process %s exited with %s before it was ready", w.proc.pid, code)


def run_task(
    pool: WorkerPool | None,
    fn: str,
    payload: Any,
    *,
    on_progress: Callable[[Any], None] | None = None,
    stop: threading.Event | None = None,
    priority: int = 0,
    shared: dict[str, tuple[str, Any]] | None = None,
) -> Any:
    """Run ``fn(payload, ctx)`` in ``pool`` and wait for its result (in this thread when
    ``pool`` is None); setting ``stop`` asks the task to stop (``ctx.stopped()``).

    Raises:
        WorkerDied: the worker process died; concurrent.futures.CancelledError: it was
            stopped before it started; whatever the task raised.
    """
    if pool is None:
        if shared:
            payload = {**payload, **{name: value for name, (_, value) in shared.items()}}
        return call(fn, payload, TaskContext(on_progress, None if stop is None else stop.is_set))
    handle = pool.submit(fn, payload, priority=priority, on_progress=on_progress, shared=shared)
    aborted = False
    while True:
        try:
            return handle.future.result(timeout=0.1)
        except FutureTimeout:
            if stop is not None and stop.is_set() and not aborted:
                handle.abort()
                aborted = True
