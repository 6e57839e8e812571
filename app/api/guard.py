"""The request guard: bearer auth on changes, then the body size limits.

Pure ASGI middleware (not ``@app.middleware``): it adds microseconds, not a
task per request, to the 50 Hz state polls.
"""

from __future__ import annotations

import hmac
import re

from starlette.types import ASGIApp, Message, Receive, Scope, Send

from app import limits
from app.api.errors import allowed_methods, error_json
from app.errors import PayloadTooLarge, Unauthorized

__all__ = ["Guard"]

#: The paths whose bodies may reach app.limits.MAX_UPLOAD (others: MAX_BODY).
UPLOAD_PATHS = ("/api/demos",)
#: Dataset uploads (``POST /api/sessions/{id}/import``) may reach it too.
_UPLOAD_PATTERN = re.compile(r"/api/sessions/[^/]+/import")


class Guard:
    """Pure ASGI middleware: with a token, bearer auth on changes (401, checked first, so
    a request without the token learns nothing else; only a method the path has no
    route for gets its 405 with ``Allow``, which the public schema says anyway), then
    the body size limits (413: a declared ``Content-Length`` at once, a chunked body
    while it arrives). No CORS
    headers are ever added: browsers keep other origins' pages out. (Pure ASGI, not
    ``@app.middleware``: it adds microseconds, not a task per request, to the 50 Hz
    state polls.)"""

    def __init__(self, app: ASGIApp, token: str | None) -> None:
        self.app = app
        self.token = None if token is None else f"Bearer {token}".encode()

    async def __call__(self, scope: Scope, receive: Receive, send: Send) -> None:
        if scope["type"] != "http":
            await self.app(scope, receive, send)
            return
        headers = dict(scope.get("headers") or ())
        changes = scope.get("method") not in ("GET", "HEAD", "OPTIONS")
        if self.token is not None and changes and not _not_allowed(scope):
            if not hmac.compare_digest(headers.get(b"authorization", b""), self.token):
                exc: Exception = Unauthorized(
                    "this studio needs its token on every change: send the header "
                    "'Authorization: Bearer <token>' (see --token / LFD_STUDIO_TOKEN)"
                )
                await error_json(exc)(scope, receive, send)
                return
        path = str(scope.get("path", ""))
        upload = path in UPLOAD_PATHS or _UPLOAD_PATTERN.fullmatch(path) is not None
        limit = limits.MAX_UPLOAD if upload else limits.MAX_BODY
        declared = headers.get(b"content-length", b"")
        if declared.isdigit() and int(declared) > limit:
            exc = PayloadTooLarge(
                f"the body has {int(declared)} bytes; at most {limit} are accepted here"
            )
            await error_json(exc)(scope, receive, send)
            return
        if changes and not upload and not declared and b"transfer-encoding" in headers:
            body = await _read_body(receive, limit)
            if body is None:
                exc = PayloadTooLarge(f"the body is larger than {limit} bytes, the most accepted")
                await error_json(exc)(scope, receive, send)
                return
            receive = _replay(body, receive)
        await self.app(scope, receive, send)


def _not_allowed(scope: Scope) -> bool:
    """A known path with a method it has no route for: the router answers 405 with
    ``Allow`` (what the public schema says anyway), with or without the token."""
    app = scope.get("app")
    routes = getattr(getattr(app, "router", None), "routes", None)
    if not routes:
        return False
    allowed = allowed_methods(routes, dict(scope))
    return bool(allowed) and scope.get("method") not in allowed


async def _read_body(receive: Receive, limit: int) -> bytes | None:
    """A chunked request body, or None as soon as it passes ``limit`` bytes."""
    chunks, size = [], 0
    while True:
        message = await receive()
        if message["type"] != "http.request":
            return b"".join(chunks)
        chunk = message.get("body", b"")
        size += len(chunk)
        if size > limit:
            return None
        chunks.append(chunk)
        if not message.get("more_body", False):
            return b"".join(chunks)


def _replay(body: bytes, receive: Receive) -> Receive:
    """A ``receive`` that hands the app ``body`` at once, then defers to ``receive``."""
    sent = False

    async def replay() -> Message:
        nonlocal sent
        if sent:
            return await receive()
        sent = True
        return {"type": "http.request", "body": body, "more_body": False}

    return replay
