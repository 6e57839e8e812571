"""The suite's two habits in one place: waiting on a condition and running the CLI.

* :func:`wait_for` polls until a condition holds (never ``sleep`` and hope): it
  returns the value that satisfied it and fails with what it awaited and the last
  value (or error) it saw.
* :func:`run_cli` runs ``python -m app.cli ARGV`` as a real subprocess in the repo
  root (:func:`run_python` any Python command line there); :func:`run_main` calls
  ``app.cli.main(ARGV)`` in this process, for speed, with its output captured. The
  subprocesses give a :class:`subprocess.CompletedProcess`, :func:`run_main` a
  :class:`Ran` with the same ``returncode``, ``stdout`` and ``stderr`` (which unpacks
  as ``code, out, err``).
"""

from __future__ import annotations

import contextlib
import io
import subprocess
import sys
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any, NamedTuple, TypeVar

REPO = Path(__file__).resolve().parents[1]
T = TypeVar("T")


def wait_for(
    fn: Callable[[], T],
    pred: Callable[[T], Any] = bool,
    timeout: float = 60.0,
    period: float = 0.2,
    *,
    what: str = "",
    retry: type[BaseException] | tuple[type[BaseException], ...] = (),
) -> T:
    """Poll ``fn()`` every ``period`` s until ``pred(value)`` is true; the value.

    Errors of the ``retry`` types raised by ``fn`` or ``pred`` (for example
    ``httpx.TransportError`` while a server starts) count as "not yet". ``fn`` is
    called at least once and once more at the deadline; past it the test fails
    naming ``what`` it awaited and the last value or error.
    """
    deadline = time.monotonic() + timeout
    value: Any = None
    error: BaseException | None = None
    while True:
        try:
            value = fn()
            if pred(value):
                return value
            error = None
        except retry as e:
            error = e
        if time.monotonic() > deadline:
            last = f"last error: {error!r}" if error is not None else f"last value: {value!r}"
            awaited = f" for {what}" if what else ""
            raise AssertionError(f"timed out after {timeout:g} s waiting{awaited}; {last}"[:2000])
        time.sleep(period)


def run_python(*args: str, timeout: float = 600.0, **kw: Any) -> subprocess.CompletedProcess[str]:
    """``python ARGS`` in its own process in the repo root, text output captured;
    never raises on the exit code (``kw`` go to :func:`subprocess.run`, e.g. ``env``)."""
    return subprocess.run(
        [sys.executable, *args],
        cwd=kw.pop("cwd", REPO),
        capture_output=True,
        text=True,
        timeout=timeout,
        check=False,
        **kw,
    )


def run_cli(*argv: str, timeout: float = 600.0, **kw: Any) -> subprocess.CompletedProcess[str]:
    """``lfd-studio ARGV`` as a real ``python -m app.cli`` process (see :func:`run_python`)."""
    return run_python("-m", "app.cli", *argv, timeout=timeout, **kw)


class Ran(NamedTuple):
    """An in-process CLI call: its exit code and what it wrote."""

    returncode: int
    stdout: str
    stderr: str


def run_main(*argv: str) -> Ran:
    """``lfd-studio ARGV`` in this process (``app.cli.main``), its stdout and stderr
    captured: the exit code and both texts, as :func:`run_cli` gives them (a usage
    error's ``SystemExit`` becomes its exit code, as a process's would)."""
    from app.cli import main

    out, err = io.StringIO(), io.StringIO()
    with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
        try:
            code = main(list(argv))
        except SystemExit as exc:
            code = exc.code if isinstance(exc.code, int) else int(exc.code is not None)
    return Ran(code, out.getvalue(), err.getvalue())
