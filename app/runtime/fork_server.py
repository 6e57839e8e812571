"""The fork server the worker pools' processes come from (``forkserver`` start method).

A fresh interpreter, started by this process on its first worker, that imports
:data:`PRELOAD` (:mod:`app.runtime.worker_preload`: our packages, numba's kernels, a
built cell) and then forks every worker of this process's pools. It takes the first
pool's niceness (:data:`app.settings.WORKER_NICE_ENV`, read by the preload) so that
its warm-up is niced as the workers are. Where there is no fork server, workers are spawned.
"""

from __future__ import annotations

import multiprocessing as mp
import os
from typing import Any

from app.settings import WORKER_NICE_ENV

__all__ = ["PRELOAD", "context"]

#: What the fork server imports before it forks the first worker.
PRELOAD = "app.runtime.worker_preload"
_nice: list[int] = []


def context(nice: int) -> Any:
    """The multiprocessing context for a pool whose workers run at niceness ``nice``."""
    if not _nice:  # this process's first pool (not one a parent process had)
        _nice.append(nice)
        os.environ[WORKER_NICE_ENV] = str(nice)  # the fork server's warm-up niceness
    if "forkserver" not in mp.get_all_start_methods():
        return mp.get_context("spawn")  # pragma: no cover - not Linux or macOS
    ctx = mp.get_context("forkserver")
    ctx.set_forkserver_preload([PRELOAD])  # read once: when the fork server starts
    return ctx
