"""The services both front doors share (REST routes and the viser panel; the CLI too).

A route or a button callback parses its input, calls one of these and shapes
the reply; no logic lives in either front door. Services never import a
front door (:mod:`app.api`, :mod:`app.viewer`, :mod:`app.commands`).

* :mod:`~app.services.core` / :mod:`~app.services.studio`: the running studio's parts.
* :mod:`~app.services.jobs`: the store writer and the bounded job lanes.
* :mod:`~app.services.recordings`, :mod:`~app.services.runs`: the stateful services.
* :mod:`~app.services.demos`, :mod:`~app.services.models`,
  :mod:`~app.services.experiments`, :mod:`~app.services.sample`,
  :mod:`~app.services.system`: operations on the store and the cell.

The worker processes and the sweep backends they use live in their own room,
:mod:`app.runtime`. Importing the package imports none of them (the studio's web stack
and the learning pipeline would double a worker's start-up).
"""

from __future__ import annotations

import importlib
from typing import TYPE_CHECKING, Any

if TYPE_CHECKING:
    from app.services.core import Core, SampleStatus
    from app.services.studio import Studio

__all__ = ["Core", "SampleStatus", "Studio"]
_LAZY = {
    "Core": "app.services.core",
    "SampleStatus": "app.services.core",
    "Studio": "app.services.studio",
}


def __getattr__(name: str) -> Any:
    if name in _LAZY:
        return getattr(importlib.import_module(_LAZY[name]), name)
    raise AttributeError(f"module 'app.services' has no attribute {name!r}")
