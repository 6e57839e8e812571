"""Fixtures for the studio API tests: real ``lfd-studio serve`` processes and an in-process app.

* :class:`ServerProcess` runs ``python -m app.cli serve --port 0 --viser-port 0
  --data DIR`` as a subprocess (its own session, output in a log file), reads
  the real URLs it prints, polls ``/api/health`` until it answers, and stops it
  with SIGTERM (then SIGKILL) or kills it with SIGKILL on purpose.
* ``inproc`` is one app for the whole test session, run with its lifespan
  through Starlette's test client (real simulation thread, real viser on an
  ephemeral port, real SQLite in a temporary folder), for the fast tests.
"""

from __future__ import annotations

import contextlib
import os
import re
import signal
import subprocess
import sys
import threading
import time
import warnings
from collections.abc import Callable, Iterator
from pathlib import Path
from typing import Any

import httpx
import pytest

from tests.support import REPO, wait_for

_URL = re.compile(r"studio:\s+(http://\S+?)/?\s*$", re.M)
_VISER = re.compile(r"3D view:\s+(http://\S+?)/?\s*$", re.M)


class ServerProcess:
    """One ``lfd-studio serve`` subprocess on free ports with its own data folder."""

    def __init__(
        self, data_dir: Path, log_path: Path, *, sample: bool = False, args: tuple[str, ...] = ()
    ) -> None:
        self.data_dir = data_dir
        self.log_path = log_path
        self.sample = sample
        self.args = args  # extra `serve` arguments, e.g. ("--lite",)
        self.proc: subprocess.Popen[bytes] | None = None
        self.url = ""
        self.viser_url = ""
        self.client: httpx.Client | None = None

    def start(self, timeout: float = 90.0) -> ServerProcess:
        env = {
            **os.environ,
            "LFD_STUDIO_SAMPLE": "1" if self.sample else "0",
            "PYTHONUNBUFFERED": "1",
        }
        env.pop("LFD_STUDIO_DATA", None)
        offset = self.log_path.stat().st_size if self.log_path.exists() else 0
        with self.log_path.open("ab") as log:
            self.proc = subprocess.Popen(
                [sys.executable, "-m", "app.cli", "serve", "--port", "0", "--viser-port", "0"]
                + ["--data", str(self.data_dir), *self.args],
                cwd=REPO,
                stdout=log,
                stderr=subprocess.STDOUT,
                env=env,
                start_new_session=True,
            )

        def printed() -> str:
            text = self.log_path.read_bytes()[offset:].decode(errors="replace")
            if not _URL.search(text) and self.proc is not None and self.proc.poll() is not None:
                raise RuntimeError(f"the server exited with {self.proc.returncode}:\n{text}")
            return text

        try:
            text = wait_for(printed, _URL.search, timeout, 0.1, what="the server to print its URL")
        except AssertionError:
            self.kill()
            raise
        url = _URL.search(text)
        assert url is not None
        self.url = url.group(1)
        viser = _VISER.search(text)
        self.viser_url = viser.group(1) if viser else ""
        self.client = httpx.Client(base_url=self.url, timeout=60.0)
        wait_for(
            lambda: self.http.get("/api/health").status_code,
            lambda code: code == 200,
            timeout,
            0.1,
            what="the server to answer /api/health",
            retry=httpx.TransportError,
        )
        return self

    @property
    def http(self) -> httpx.Client:
        assert self.client is not None, "start() the server first"
        return self.client

    def _close_client(self) -> None:
        if self.client is not None:
            self.client.close()
            self.client = None

    def terminate(self, timeout: float = 30.0) -> int:
        """SIGTERM, then SIGKILL after ``timeout``; returns the exit code."""
        self._close_client()
        if self.proc is None:
            return 0
        if self.proc.poll() is None:
            self.proc.send_signal(signal.SIGTERM)
            try:
                self.proc.wait(timeout)
            except subprocess.TimeoutExpired:
                self.proc.kill()
                self.proc.wait(10)
        code = int(self.proc.returncode)
        self.proc = None
        return code

    def kill(self) -> None:
        """SIGKILL: the process dies at once, mid-whatever."""
        self._close_client()
        if self.proc is not None and self.proc.poll() is None:
            self.proc.kill()
            self.proc.wait(10)
        self.proc = None

    def log(self) -> str:
        return self.log_path.read_text(errors="replace") if self.log_path.exists() else ""


@pytest.fixture
def server(tmp_path: Path) -> Iterator[Callable[..., ServerProcess]]:
    """Factory: ``server(data_dir=None, sample=False)`` starts a real server process;
    every one started is stopped at teardown."""
    started: list[ServerProcess] = []

    def start(data_dir: Path | None = None, *, sample: bool = False) -> ServerProcess:
        data = data_dir or tmp_path / "data"
        proc = ServerProcess(data, tmp_path / f"server{len(started)}.log", sample=sample)
        started.append(proc)
        return proc.start()

    yield start
    for proc in started:
        proc.terminate()


def kill_busy(
    busy_pids: Callable[[], list[int]],
    times: int,
    killed: list[int],
    stop: threading.Event | None = None,
    timeout: float = 120.0,
) -> None:
    """SIGKILL a process that ``busy_pids()`` says is running a case, ``times`` times
    (each time a fresh one), appending each pid to ``killed``; gives up on ``stop`` or
    after ``timeout`` s per kill."""
    for _ in range(times):
        try:
            busy = wait_for(
                lambda: [p for p in busy_pids() if p not in killed],
                lambda b: b or (stop is not None and stop.is_set()),
                timeout,
                0.02,
                what="a fresh busy process",
            )
        except AssertionError:
            continue  # gave up on this one: the caller's checks count the kills
        if busy:
            time.sleep(0.1)  # mid-case (a whole insertion takes about a second or more)
            os.kill(busy[0], signal.SIGKILL)
            killed.append(busy[0])


def wait_job(http: Any, job_id: int, timeout: float = 120.0) -> dict[str, Any]:
    job = wait_for(
        lambda: http.get(f"/api/jobs/{job_id}").json(),
        lambda j: j["status"] not in ("queued", "running"),
        timeout,
    )
    assert job["status"] == "done", job
    return job


def small_model(http: Any, seed: int) -> tuple[list[int], int]:
    """Synthesise two scripted demonstrations (seeds ``seed``...) over REST and learn a
    small model from them (6 phases, 8 components); ``(demo_ids, model_id)``."""
    job = http.post("/api/demos/synthesize", json={"count": 2, "seed": seed}).json()
    demo_ids = wait_job(http, job["id"])["result"]["demo_ids"]
    learn = {"demo_ids": demo_ids, "clusters": 6, "components": 8}
    r = http.post("/api/models", json=learn, params={"wait": "true"})
    assert r.status_code == 201 and r.json()["status"] == "ready", r.text
    return demo_ids, int(r.json()["id"])


def wait_run(http: Any, run_id: int, timeout: float = 120.0) -> dict[str, Any]:
    return wait_for(
        lambda: http.get(f"/api/runs/{run_id}", params={"traces": "false"}).json(),
        lambda r: not r["active"],
        timeout,
        period=0.3,
    )


def wait_samples(http: Any, n: int = 2, timeout: float = 10.0) -> int:
    """Wait until the recording under way holds ``n`` samples (a demonstration needs at
    least 2, 10 ms apart at 100 Hz); the count."""
    return wait_for(
        lambda: http.get("/api/recordings").json().get("samples", 0),
        lambda count: count >= n,
        timeout,
        0.02,
        what=f"the recording to take {n} samples",
    )


def make_client(app: Any, **kwargs: Any) -> Any:
    """Starlette's test client (runs the app's lifespan), without its httpx deprecation noise."""
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        from fastapi.testclient import TestClient
    return TestClient(app, **kwargs)


@contextlib.contextmanager
def app_in_process(data: Path) -> Iterator[tuple[Any, Any]]:
    """``(client, studio)`` of an in-process app on the data folder ``data`` (sample off,
    free ports)."""
    from app.server import create_app
    from app.settings import Settings

    app = create_app(Settings(data_dir=data, port=0, viser_port=0, sample=False))
    with make_client(app, raise_server_exceptions=False) as client:
        yield client, app.state.studio


@pytest.fixture(scope="session")
def inproc(tmp_path_factory: pytest.TempPathFactory) -> Iterator[tuple[Any, Any]]:
    """``(client, studio)`` of one in-process app for the whole session (sample off)."""
    with app_in_process(tmp_path_factory.mktemp("inproc")) as pair:
        yield pair


@pytest.fixture(scope="session")
def trained(inproc: tuple[Any, Any]) -> dict[str, Any]:
    """Two scripted demonstrations and a model learned from them, in the in-process app."""
    client, _ = inproc
    demo_ids, model_id = small_model(client, seed=10)
    return {"demo_ids": demo_ids, "model_id": model_id}


@pytest.fixture
def store(tmp_path: Path) -> Iterator[Any]:
    """A store on a fresh data folder (``tmp_path / "data"``)."""
    from app.store import Store

    with Store.open(tmp_path / "data") as s:
        yield s


@pytest.fixture
def session(store: Any) -> int:
    """The store's default session."""
    return store.sessions.ensure()
