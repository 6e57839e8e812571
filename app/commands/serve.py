"""``lfd-studio serve``: the studio in one process (REST API, live simulation, 3-D view).

Opens the store first (a store that cannot be opened is one readable line and
exit code 2), binds the API port, then runs uvicorn with the app of
:func:`app.server.create_app`; Ctrl-C or SIGTERM stop it cleanly (an
executing run ends ``stopped``, an open recording is kept, every queued write
lands). Port 0 picks a free port; the URLs printed are the real ones.

Off loopback it refuses to start without a token, and says once started that
the 3-D view's port has no authentication. ``LFD_STUDIO_MAX_STORE_MB`` caps
the store's size: a write past it is refused with a 503 ``store_full`` (and
rolled back) instead of filling the disk. Every rule is :class:`~app.settings.Settings`'
(a broken one is one line and exit code 2, before the store is touched).
"""

from __future__ import annotations

import argparse
import logging
import signal
import socket
import sys

from app.server import create_app
from app.settings import Settings, SettingsError, resolve_data_dir
from app.store import Store, StoreError


def _fail(message: str) -> int:
    print(f"lfd-studio: error: {message}", file=sys.stderr, flush=True)
    return 2


def _bind(host: str, port: int) -> socket.socket:
    family = socket.AF_INET6 if ":" in host else socket.AF_INET
    # IPPROTO_TCP explicitly: asyncio sets TCP_NODELAY only on sockets that say so (a
    # keep-alive client would otherwise wait 40 ms for delayed ACKs on every response).
    sock = socket.socket(family, socket.SOCK_STREAM, socket.IPPROTO_TCP)
    sock.setsockopt(socket.SOL_SOCKET, socket.SO_REUSEADDR, 1)
    try:
        sock.bind((host, port))
        sock.listen(128)
    except OSError:
        sock.close()
        raise
    sock.set_inheritable(True)
    return sock


def _announce(st: object, data_dir: object) -> None:
    from app.services import Studio

    assert isinstance(st, Studio)
    rec = st.store.recovery
    lines = [
        f"LfD Studio is running (store: {st.store.path})",
        f"  studio:   {st.api_url}",
        f"  API docs: {st.api_url}docs",
        f"  3D view:  {st.viser_url or '(off)'}",
    ]
    if rec:
        lines.append(
            f"  recovered after a crash: {len(rec.demonstrations)} recording(s) kept as "
            f"incomplete demonstrations, {len(rec.models)} model(s) and {len(rec.runs)} "
            "run(s) marked interrupted"
        )
    if not st.settings.loopback:
        lines.append(
            f"  warning: {st.settings.host} is not loopback. The REST API needs the token for "
            "every change, but the 3D view has no authentication: anyone who reaches its port "
            "can watch and use its panel and gizmo (see docs/security.md)"
        )
    if st.sample.status != "skipped":
        lines.append("  first start: synthesising the 'sample' session (6 demonstrations)")
    lines.append("Press Ctrl-C to stop.")
    print("\n".join(lines), flush=True)


def main(args: argparse.Namespace) -> int:
    import uvicorn

    logging.basicConfig(level=logging.WARNING, format="%(levelname)s %(name)s: %(message)s")
    try:
        settings = Settings(
            data_dir=resolve_data_dir(args.data),
            host=args.host,
            port=args.port,
            viser_port=args.viser_port,
            lite=bool(args.lite),
            **({"token": args.token} if args.token else {}),
        )
    except SettingsError as exc:
        return _fail(str(exc))
    data_dir = settings.data_dir
    try:
        store = Store.open(data_dir, max_bytes=settings.max_store_bytes)
    except StoreError as exc:
        return _fail(str(exc))
    try:
        sock = _bind(args.host, args.port)
    except OSError as exc:
        store.close()
        return _fail(f"cannot listen on {args.host}:{args.port}: {exc.strerror or exc}")
    app = create_app(settings, store=store)
    app.state.port = sock.getsockname()[1]
    app.state.on_ready = lambda st: _announce(st, data_dir)
    config = uvicorn.Config(
        app,
        log_level="warning",
        access_log=False,
        lifespan="on",
        timeout_graceful_shutdown=10,
    )
    server = uvicorn.Server(config)
    # uvicorn handles SIGINT/SIGTERM itself (graceful shutdown) and then re-raises the
    # signal to the handler that was installed before it: ours just notes it, so a clean
    # shutdown ends with exit code 0.
    caught: list[int] = []
    previous = {
        sig: signal.signal(sig, lambda s, _f: caught.append(s))
        for sig in (signal.SIGINT, signal.SIGTERM)
    }
    try:
        server.run(sockets=[sock])
    finally:
        for sig, handler in previous.items():
            signal.signal(sig, handler)
        sock.close()
        if not store.closed:
            store.close()
    if not server.started:
        return _fail("the studio did not start (see the messages above)")
    print("LfD Studio stopped.", flush=True)
    return 0
