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
"""

from app.services.core import Core, SampleStatus
from app.services.studio import Studio

__all__ = ["Core", "SampleStatus", "Studio"]
