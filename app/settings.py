"""How the studio runs: :class:`Settings`, the one reader of every ``LFD_STUDIO_*`` variable.

A :class:`Settings` takes what it is given and reads the environment for the rest
(:data:`VARIABLES`, the table ``docs/settings.md`` shows), and checks its rules where
it is built, so every way to build the studio obeys them: a :class:`SettingsError`
(one line: which setting, what was wrong, what is allowed) instead of a studio that
starts open to the network. The ``read_*`` functions read one variable each for the
code that runs without a :class:`Settings` (the CLI's headless commands, the worker
processes' fork server).

Everything in ``app`` may import this module; it imports nothing of ours.
"""

from __future__ import annotations

import math
import os
from collections.abc import Mapping
from dataclasses import dataclass, field
from pathlib import Path

__all__ = [
    "DATA_ENV",
    "DEFAULT_DATA_DIR",
    "LOOPBACK",
    "MAX_STORE_ENV",
    "RAY_ADDRESS_ENV",
    "SAMPLE_ENV",
    "TOKEN_ENV",
    "VARIABLES",
    "WORKER_NICE_ENV",
    "Settings",
    "SettingsError",
    "Variable",
    "read_max_store_mb",
    "read_ray_address",
    "read_sample",
    "read_token",
    "read_worker_nice",
    "resolve_data_dir",
]

#: The store's folder when ``--data`` is not given.
DATA_ENV = "LFD_STUDIO_DATA"
#: The bearer token every change must carry (required off loopback).
TOKEN_ENV = "LFD_STUDIO_TOKEN"
#: Set to "0" to skip the sample session on first start (tests, benchmarks).
SAMPLE_ENV = "LFD_STUDIO_SAMPLE"
#: Optional cap on the store's size [MB] (a positive number).
MAX_STORE_ENV = "LFD_STUDIO_MAX_STORE_MB"
#: The Ray cluster a ``ray`` sweep joins when the sweep names none.
RAY_ADDRESS_ENV = "LFD_STUDIO_RAY_ADDRESS"
#: Set by the studio for its workers' fork server: the niceness it takes (internal).
WORKER_NICE_ENV = "LFD_STUDIO_WORKER_NICE"
#: Default data folder, relative to the working directory.
DEFAULT_DATA_DIR = "studio-data"
#: Host names that reach only this machine.
LOOPBACK = ("127.0.0.1", "localhost", "::1")
#: The ports a server may bind (0: any free one).
_PORTS = (0, 65535)


@dataclass(frozen=True, kw_only=True)
class Variable:
    """One environment variable: its name, its default, what it means, its rule."""

    name: str
    default: str
    meaning: str
    rule: str


#: Every ``LFD_STUDIO_*`` variable the studio reads (``docs/settings.md`` is this table).
VARIABLES: tuple[Variable, ...] = (
    Variable(
        name=DATA_ENV,
        default=f"./{DEFAULT_DATA_DIR}",
        meaning="the store's folder (SQLite file, lock); `--data` wins over it",
        rule="a folder path (`~` expanded); created at first start",
    ),
    Variable(
        name=TOKEN_ENV,
        default="(none)",
        meaning="the bearer token every change (POST, PUT, PATCH, DELETE) must carry; "
        "`--token` wins over it",
        rule="required when the host is not loopback (127.0.0.1, localhost, ::1)",
    ),
    Variable(
        name=SAMPLE_ENV,
        default="1",
        meaning="synthesise the `sample` session (6 demonstrations) on a store without any",
        rule="`0` skips it; any other value keeps it",
    ),
    Variable(
        name=MAX_STORE_ENV,
        default="(no cap)",
        meaning="cap on the store's size in megabytes: a write past it is refused "
        "(503 `store_full`) and rolled back",
        rule="a positive number of megabytes",
    ),
    Variable(
        name=RAY_ADDRESS_ENV,
        default="(a local Ray)",
        meaning="the Ray cluster a `ray` sweep joins when the sweep names none "
        "(`--ray-address`, the request's `ray_address`)",
        rule="an address Ray accepts (`auto`, `host:port`, `ray://...`)",
    ),
    Variable(
        name=WORKER_NICE_ENV,
        default="0",
        meaning="internal: set by the studio for its worker processes' fork server "
        "(the niceness they run at); not for users",
        rule="a whole number",
    ),
)


class SettingsError(ValueError):
    """A setting (argument or environment variable) breaks its rule; the message names
    it, what was given and what is allowed, on one line."""


def _environ(environ: Mapping[str, str] | None) -> Mapping[str, str]:
    return os.environ if environ is None else environ


def resolve_data_dir(
    arg: str | os.PathLike[str] | None = None, environ: Mapping[str, str] | None = None
) -> Path:
    """The data folder: ``arg`` (``--data``), else ``$LFD_STUDIO_DATA``, else ``./studio-data``.

    Returns an absolute path; ``~`` is expanded. Nothing is created here.
    """
    chosen = arg if arg not in (None, "") else _environ(environ).get(DATA_ENV) or DEFAULT_DATA_DIR
    return Path(chosen).expanduser().absolute()


def read_token(environ: Mapping[str, str] | None = None) -> str | None:
    """``$LFD_STUDIO_TOKEN``, None when unset or empty."""
    return _environ(environ).get(TOKEN_ENV) or None


def read_sample(environ: Mapping[str, str] | None = None) -> bool:
    """False when ``$LFD_STUDIO_SAMPLE`` is ``0``."""
    return _environ(environ).get(SAMPLE_ENV, "1") != "0"


def read_max_store_mb(environ: Mapping[str, str] | None = None) -> float | None:
    """``$LFD_STUDIO_MAX_STORE_MB`` as a number (None when unset or blank).

    Raises:
        SettingsError: it is not a number.
    """
    raw = _environ(environ).get(MAX_STORE_ENV, "").strip()
    if not raw:
        return None
    try:
        return float(raw)
    except ValueError:
        raise SettingsError(
            f"{MAX_STORE_ENV} must be a positive number of megabytes, got {raw!r}"
        ) from None


def read_ray_address(environ: Mapping[str, str] | None = None) -> str | None:
    """``$LFD_STUDIO_RAY_ADDRESS``, None when unset or empty."""
    return _environ(environ).get(RAY_ADDRESS_ENV) or None


def read_worker_nice(environ: Mapping[str, str] | None = None) -> int:
    """``$LFD_STUDIO_WORKER_NICE`` (0 when unset or not a whole number)."""
    try:
        return int(_environ(environ).get(WORKER_NICE_ENV, "0"))
    except ValueError:
        return 0


@dataclass(frozen=True, kw_only=True)
class Settings:
    """How the studio runs; what is not given comes from the environment
    (:data:`VARIABLES`), and the rules are checked here (:class:`SettingsError`).

    Attributes:
        data_dir: the store's folder (default ``$LFD_STUDIO_DATA``, else ``./studio-data``).
        host: the interface both servers bind; port / viser_port: their ports (0: any).
        lite: light 3-D rendering (no shadows, no environment map).
        token: bearer token every mutating request must carry (default
            ``$LFD_STUDIO_TOKEN``; required off loopback).
        sample: synthesise the sample session on a store without demonstrations
            (default: unless ``$LFD_STUDIO_SAMPLE`` is ``0``).
        viser: start the 3-D view (off only for tooling without a network).
        max_store_mb: cap on the store's size [MB] (default ``$LFD_STUDIO_MAX_STORE_MB``;
            None: no cap).
        ray_address: the Ray cluster a ``ray`` sweep joins when it names none (default
            ``$LFD_STUDIO_RAY_ADDRESS``; None: a local Ray).

    Raises:
        SettingsError: off loopback without a token, a port outside [0, 65535], both
            servers on one port, a store cap that is not a positive number.
    """

    data_dir: Path = field(default_factory=resolve_data_dir)
    host: str = "127.0.0.1"
    port: int = 8000
    viser_port: int = 8080
    lite: bool = False
    token: str | None = field(default_factory=read_token)
    sample: bool = field(default_factory=read_sample)
    viser: bool = True
    max_store_mb: float | None = field(default_factory=read_max_store_mb)
    ray_address: str | None = field(default_factory=read_ray_address)

    def __post_init__(self) -> None:
        object.__setattr__(self, "data_dir", Path(self.data_dir).expanduser().absolute())
        object.__setattr__(self, "token", self.token or None)
        object.__setattr__(self, "ray_address", self.ray_address or None)
        if not self.loopback and self.token is None:
            raise SettingsError(
                f"binding {self.host} (not loopback) needs a token: pass --token or set "
                f"{TOKEN_ENV} (Settings.token)"
            )
        for name, flag, port in (
            ("port", "--port", self.port),
            ("viser_port", "--viser-port", self.viser_port),
        ):
            if isinstance(port, bool) or not isinstance(port, int):
                raise SettingsError(f"{name} ({flag}) must be a whole number, got {port!r}")
            if not _PORTS[0] <= port <= _PORTS[1]:
                raise SettingsError(
                    f"{name} ({flag}) must be within [{_PORTS[0]}, {_PORTS[1]}], got {port}"
                )
        if self.viser and self.port == self.viser_port != 0:
            raise SettingsError(
                f"port and viser_port (--port, --viser-port) must differ: both servers bind "
                f"{self.host}, got {self.port} for both (0 picks a free port)"
            )
        mb = self.max_store_mb
        if mb is not None and not (math.isfinite(mb) and int(mb * 1e6) > 0):
            raise SettingsError(
                f"{MAX_STORE_ENV} (max_store_mb) must be a positive number of megabytes, got {mb!r}"
            )

    @property
    def loopback(self) -> bool:
        return self.host in LOOPBACK

    @property
    def display_host(self) -> str:
        """The host to print in URLs (a wildcard bind is reached through loopback)."""
        return "127.0.0.1" if self.host in ("0.0.0.0", "") else self.host  # noqa: S104

    @property
    def max_store_bytes(self) -> int | None:
        """:attr:`max_store_mb` in bytes (None: no cap)."""
        return None if self.max_store_mb is None else int(self.max_store_mb * 1e6)
