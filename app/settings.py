"""How the studio runs: :class:`Settings` and the environment variables it reads.

Everything in ``app`` may import this module; it imports nothing of ours.
"""

from __future__ import annotations

import os
from dataclasses import dataclass, field
from pathlib import Path

__all__ = ["LOOPBACK", "SAMPLE_ENV", "TOKEN_ENV", "Settings"]

#: Set to "0" to skip the sample session on first start (tests, benchmarks).
SAMPLE_ENV = "LFD_STUDIO_SAMPLE"
#: The bearer token every change must carry (required off loopback).
TOKEN_ENV = "LFD_STUDIO_TOKEN"
#: Host names that reach only this machine.
LOOPBACK = ("127.0.0.1", "localhost", "::1")


@dataclass(frozen=True, kw_only=True)
class Settings:
    """How the studio runs.

    Attributes:
        data_dir: the store's folder.
        host: the interface both servers bind; port / viser_port: their ports (0: any).
        lite: light 3-D rendering (no shadows, no environment map).
        token: bearer token every mutating request must carry (required off loopback).
        sample: synthesise the sample session on a store without demonstrations.
        viser: start the 3-D view (off only for tooling without a network).
    """

    data_dir: Path
    host: str = "127.0.0.1"
    port: int = 8000
    viser_port: int = 8080
    lite: bool = False
    token: str | None = None
    sample: bool = field(default_factory=lambda: os.environ.get(SAMPLE_ENV, "1") != "0")
    viser: bool = True

    @property
    def loopback(self) -> bool:
        return self.host in LOOPBACK

    @property
    def display_host(self) -> str:
        """The host to print in URLs (a wildcard bind is reached through loopback)."""
        return "127.0.0.1" if self.host in ("0.0.0.0", "") else self.host  # noqa: S104
