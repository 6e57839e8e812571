"""Access control: a token off loopback, 401 on every change without it, viser on the same
host, no CORS.

``127.0.0.2`` stands in for "not loopback": it is not one of the names the
studio treats as loopback (so it needs a token), yet it is an address of the
loopback interface, so nothing here is reachable from outside the machine.
"""

from __future__ import annotations

import os
import re
import signal
import socket
import subprocess
import sys
from collections.abc import Iterator
from pathlib import Path

import httpx
import pytest

from tests.support import REPO, run_cli, wait_for

TOKEN = "t0k3n-for-the-hardening-tests"
HOST = "127.0.0.2"
_URL = re.compile(r"studio:\s+(http://\S+?)/?\s*$", re.M)
_VISER = re.compile(r"3D view:\s+(http://\S+?)/?\s*$", re.M)


def _env(**extra: str) -> dict[str, str]:
    env = {**os.environ, "LFD_STUDIO_SAMPLE": "0", "PYTHONUNBUFFERED": "1", **extra}
    for name in ("LFD_STUDIO_DATA", "LFD_STUDIO_TOKEN"):
        if name not in extra:
            env.pop(name, None)
    return env


def serve_cmd(*args: str) -> list[str]:
    return [sys.executable, "-m", "app.cli", "serve", *args]


def run_serve(*args: str, env: dict[str, str] | None = None, timeout: float = 60.0):
    """``lfd-studio serve ARGS`` expected to exit by itself: (exit code, stdout, stderr)."""
    proc = run_cli("serve", *args, env=env or _env(), timeout=timeout)
    return proc.returncode, proc.stdout, proc.stderr


@pytest.fixture(scope="module")
def exposed(tmp_path_factory: pytest.TempPathFactory) -> Iterator[dict[str, str]]:
    """A real server on 127.0.0.2 with a token (from LFD_STUDIO_TOKEN)."""
    data = tmp_path_factory.mktemp("exposed")
    log_path = data.parent / f"{data.name}.log"
    with log_path.open("wb") as log:
        proc = subprocess.Popen(
            serve_cmd("--host", HOST, "--port", "0", "--viser-port", "0", "--data", str(data)),
            cwd=REPO,
            stdout=log,
            stderr=subprocess.STDOUT,
            env=_env(LFD_STUDIO_TOKEN=TOKEN),
            start_new_session=True,
        )
    try:

        def printed() -> str:
            text = log_path.read_text(errors="replace")
            assert _URL.search(text) or proc.poll() is None, text
            return text

        wait_for(printed, _URL.search, 90, 0.1, what="the server to print its URL")
        text = log_path.read_text(errors="replace")
        url, viser = _URL.search(text), _VISER.search(text)
        assert url is not None and viser is not None, text
        yield {
            "url": url.group(1),
            "viser": viser.group(1),
            "log": str(log_path),
            "pid": str(proc.pid),
        }
    finally:
        proc.send_signal(signal.SIGTERM)
        try:
            proc.wait(30)
        except subprocess.TimeoutExpired:
            proc.kill()
            proc.wait(10)


def _listening(pid: int, port: int) -> set[str]:
    """The addresses on which process ``pid`` listens on TCP ``port`` (from /proc: its
    socket inodes, matched in the network namespace's TCP tables; IPv6 as raw hex)."""
    inodes = set()
    for fd in Path(f"/proc/{pid}/fd").iterdir():
        try:
            target = os.readlink(fd)
        except OSError:
            continue
        if target.startswith("socket:["):
            inodes.add(target[8:-1])
    hosts = set()
    for table in ("tcp", "tcp6"):
        for line in Path(f"/proc/{pid}/net/{table}").read_text().splitlines()[1:]:
            fields = line.split()
            local, state, inode = fields[1], fields[3], fields[9]
            ip_hex, port_hex = local.split(":")
            if state == "0A" and inode in inodes and int(port_hex, 16) == port:
                v4 = table == "tcp"
                hosts.add(socket.inet_ntoa(bytes.fromhex(ip_hex)[::-1]) if v4 else f"[{ip_hex}]")
    return hosts


def test_a_non_loopback_bind_without_a_token_refuses_to_start(tmp_path):
    for host in ("0.0.0.0", HOST):
        code, out, err = run_serve("--host", host, "--port", "0", "--data", str(tmp_path / "d"))
        assert code == 2, (out, err)
        assert err.strip().count("\n") == 0, err  # one readable line
        assert "needs a token" in err and "--token" in err and "LFD_STUDIO_TOKEN" in err
        assert not (tmp_path / "d").exists()  # refused before the store is touched


def _placeholder(path: str) -> str:
    return re.sub(r"\{[^}]+\}", "1", path)


def test_every_change_without_the_token_is_401_and_changes_nothing(exposed):
    url = exposed["url"]
    assert url.startswith(f"http://{HOST}:")
    with httpx.Client(base_url=url, timeout=30) as http:
        health = http.get("/api/health").json()
        assert health["auth_required"] is True  # what the page asks for the token on
        before = http.get("/api/diagnostics").json()["store"]
        paths = http.get("/openapi.json").json()["paths"]
        changes = [
            (method.upper(), _placeholder(path))
            for path, ops in paths.items()
            for method in ops
            if method.upper() in ("POST", "PUT", "PATCH", "DELETE")
        ]
        assert len(changes) >= 15
        for auth in (None, "Bearer wrong", f"bearer {TOKEN}x", TOKEN):
            headers = {"content-type": "application/json"}
            if auth is not None:
                headers["authorization"] = auth
            for method, path in changes:
                r = http.request(method, path, content=b'{"name": "intruder"}', headers=headers)
                assert r.status_code == 401, (auth, method, path, r.text)
                assert r.json()["error"] == "unauthorized"
                assert "Authorization: Bearer <token>" in r.json()["detail"]
                assert r.headers["www-authenticate"] == "Bearer"
        # Checked before the size: a huge body without the token is still a 401.
        r = http.post("/api/teach/move", content=b"x" * (2 * 1024 * 1024), headers=headers)
        assert r.status_code == 401
        assert http.get("/api/diagnostics").json()["store"] == before
        # Reads need no token; changes with it work.
        for path in ("/api/state", "/api/sessions", "/api/demos", "/api/runs", "/docs"):
            assert http.get(path).status_code == 200, path
        ok = {"authorization": f"Bearer {TOKEN}"}
        r = http.post("/api/sessions", json={"name": "with the token"}, headers=ok)
        assert r.status_code == 201, r.text
        r = http.post("/api/teach/move", content=b"x" * (2 * 1024 * 1024), headers=ok)
        assert r.status_code == 413  # with the token, the size limit answers


def test_viser_binds_the_same_host_and_the_exposure_is_said(exposed):
    viser = httpx.URL(exposed["viser"])
    assert viser.host == HOST and viser.port is not None
    with socket.create_connection((HOST, viser.port), timeout=5):
        pass  # listening on the studio's host...
    # ...and only there: the server's own listening sockets on that port (another
    # process of the machine may well hold the same port number on 127.0.0.1)
    assert _listening(int(exposed["pid"]), viser.port) == {HOST}
    log = Path(exposed["log"]).read_text(errors="replace")
    assert f"warning: {HOST} is not loopback" in log
    assert "the 3D view has no authentication" in log


def test_a_declared_oversized_body_is_refused_before_it_is_read(exposed):
    """A raw request announcing 100 MB (and sending none of it) is answered at once."""
    url = httpx.URL(exposed["url"])
    with socket.create_connection((url.host, url.port), timeout=10) as sock:
        sock.sendall(
            b"POST /api/demos HTTP/1.1\r\nHost: x\r\nContent-Type: text/csv\r\n"
            + f"Authorization: Bearer {TOKEN}\r\n".encode()
            + b"Content-Length: 100000000\r\n\r\n"
        )
        reply = b""
        while b"at most" not in reply:  # headers and body may come in separate segments
            part = sock.recv(65536)
            if not part:
                break
            reply += part
    reply = reply.decode(errors="replace")
    assert reply.startswith("HTTP/1.1 413"), reply
    assert "at most 67108864 are accepted" in reply


def test_cors_is_closed(inproc):
    """No Access-Control-* header, to a preflight or to a simple request from another origin:
    a page elsewhere cannot read the API (nor send it JSON) from a browser."""
    client, _ = inproc
    origin = {"origin": "http://evil.example"}
    preflight = client.options(
        "/api/sessions",
        headers={
            **origin,
            "access-control-request-method": "POST",
            "access-control-request-headers": "content-type, authorization",
        },
    )
    assert preflight.status_code in (400, 404, 405)
    for r in (preflight, client.get("/api/health", headers=origin)):
        assert not [h for h in r.headers if h.lower().startswith("access-control-")], r.headers
