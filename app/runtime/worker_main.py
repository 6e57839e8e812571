"""The worker process's side of :mod:`app.runtime.workers`: its main loop and the
:class:`TaskContext` a task sees. Imports nothing of ours (a spawned worker starts fast)."""

from __future__ import annotations

import importlib
import os
import pickle
import signal
import threading
import time
from collections.abc import Callable
from multiprocessing.connection import Connection
from typing import Any

__all__ = ["TaskContext", "call", "nice_to", "single_threaded_blas", "worker_main"]


class TaskContext:
    """What a task sees of its caller: :meth:`progress` and :meth:`stopped`."""

    def __init__(
        self, send: Callable[[Any], None] | None, stopped: Callable[[], bool] | None
    ) -> None:
        self._send, self._stopped = send, stopped

    def progress(self, data: Any) -> None:
        """Report progress (any picklable value; the caller's ``on_progress`` gets it)."""
        if self._send is not None:
            self._send(data)

    def stopped(self) -> bool:
        """Whether the caller asked this task to stop (poll it between steps)."""
        return self._stopped is not None and self._stopped()


def call(fn_path: str, payload: Any, ctx: TaskContext) -> Any:
    module, _, name = fn_path.partition(":")
    return getattr(importlib.import_module(module), name)(payload, ctx)


def single_threaded_blas() -> None:
    """One BLAS / OpenMP thread in this process (a pool runs one worker per core: two
    workers whose BLAS pools spin on each other's core ran each case 1.9 times slower on
    a 2-core machine). Python threads (the learning's DTW pool) are not affected."""
    for var in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS"):
        os.environ.setdefault(var, "1")  # for libraries loaded after this
    from threadpoolctl import threadpool_limits  # pyright: ignore[reportMissingTypeStubs]

    threadpool_limits(limits=1)  # for those already loaded


def _watch_parent(pool_pid: int) -> None:
    """End this worker when its parent ends: the pool's process, or the fork server that
    forked it (which exits when the pool's process does)."""
    parent = os.getppid()
    if parent != pool_pid:
        try:
            os.kill(pool_pid, 0)
        except OSError:  # the pool's process is gone already
            os._exit(0)
    while True:
        time.sleep(0.5)
        if os.getppid() != parent:
            os._exit(0)


def _picklable(exc: BaseException) -> BaseException:
    try:
        pickle.loads(pickle.dumps(exc))
    except Exception:  # noqa: BLE001 - anything that does not travel becomes a RuntimeError
        return RuntimeError(f"{type(exc).__name__}: {exc}")
    return exc


def nice_to(target: int) -> None:
    """Lower this process's priority to niceness ``target`` (never raises it)."""
    now = os.nice(0)
    if target > now:
        os.nice(target - now)


def worker_main(conn: Connection, abort: Any, pool_pid: int, nice: int, warm: str | None):
    """A worker process: run tasks until told to stop or the parent goes away."""
    signal.signal(signal.SIGINT, signal.SIG_IGN)  # Ctrl-C is the parent's to handle
    nice_to(nice)
    single_threaded_blas()
    threading.Thread(target=_watch_parent, args=(pool_pid,), daemon=True).start()
    if warm is not None:
        call(warm, None, TaskContext(None, None))
    single_threaded_blas()  # again: the libraries the warm-up loaded
    conn.send(("ready", os.getpid()))
    held: dict[str, Any] = {}  # shared payload values, by key (the pool says which)
    while True:
        try:
            msg = conn.recv()
        except (EOFError, OSError):
            return
        if msg[0] == "keep":
            held[msg[1]] = msg[2]
            continue
        if msg[0] == "forget":
            held.pop(msg[1], None)
            continue
        if msg[0] != "task":
            return
        _, task_id, fn, payload, refs = msg
        if refs:
            payload = {**payload, **{name: held[key] for name, key in refs.items()}}

        def send(data: Any, task_id: int = task_id) -> None:
            conn.send(("progress", task_id, data))

        ctx = TaskContext(send, lambda task_id=task_id: abort.value == task_id)
        try:
            result = call(fn, payload, ctx)
        except BaseException as exc:  # noqa: BLE001 - reported to the caller
            conn.send(("failed", task_id, _picklable(exc)))
            continue
        try:
            conn.send(("done", task_id, result))
        except (pickle.PicklingError, TypeError, AttributeError) as exc:
            conn.send(("failed", task_id, RuntimeError(f"the result does not pickle: {exc}")))
