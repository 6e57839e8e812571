"""The runtime the services hand their heavy work to: worker processes and sweep backends.

* :mod:`~app.runtime.workers`: :class:`~app.runtime.workers.WorkerPool`, lazily started
  worker processes forked from :mod:`~app.runtime.fork_server` (warmed by
  :mod:`~app.runtime.worker_preload`); :mod:`~app.runtime.worker_main` is the worker's
  side of the pipe and :mod:`~app.runtime.worker_tasks` what runs in it.
* :mod:`~app.runtime.sweep_run`: one sweep as a backend gets it;
  :mod:`~app.runtime.sweep_backends` runs it serially, on a process pool or on Ray
  (:mod:`~app.runtime.sweep_ray`).

The services (:mod:`app.services`) keep the domain (what a run, a model or a sweep is,
the store, the job lanes) and use this room; it never imports them, a front door or
the store. Importing the package imports none of its modules: a worker process imports
:mod:`~app.runtime.worker_main` and :mod:`~app.runtime.worker_tasks` alone.
"""
