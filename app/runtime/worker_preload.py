"""Imported once by the worker pool's fork server (:mod:`app.runtime.workers`).

The fork server is a fresh interpreter (no threads) that imports this module and
then forks every worker of the process's pools. What it holds here, each worker
starts with: our packages imported, numba's kernels loaded, and the cell built
(:func:`app.runtime.worker_tasks.warm`), so a worker is ready in a fraction of a
second instead of importing and building all of that again (about 1.4 s of CPU).
It takes the workers' niceness first (the first pool's, :data:`~app.settings.WORKER_NICE_ENV`)
and one BLAS thread, as in every worker
(:func:`~app.runtime.worker_main.single_threaded_blas`), before numpy loads.
"""

from __future__ import annotations

import logging

from app.runtime.worker_main import nice_to, single_threaded_blas
from app.settings import read_worker_nice

nice_to(read_worker_nice())
single_threaded_blas()

try:
    from app.runtime import worker_tasks

    worker_tasks.warm()
except Exception:  # noqa: BLE001 - each worker then builds what it needs itself
    logging.getLogger("lfd_studio.workers").exception("the worker fork server's warm-up failed")
