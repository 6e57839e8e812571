"""The live cell: the simulation thread, the commands it applies, the snapshots it publishes.

:class:`SimThread` (:mod:`app.live.loop`) is the one owner of the live
cell's ``MjData``; its commands (:mod:`app.live.commands`) are queued from
any thread and applied between two ticks; :class:`Snapshot`
(:mod:`app.live.snapshot`) is what everyone else reads.
"""

from app.live.commands import RunListener
from app.live.loop import CHUNK_STEPS, RESYNC_LAG_S, SCENE_PERIOD_S, ScenePush, SimThread
from app.live.snapshot import MoveResult, Snapshot, Timings

__all__ = [
    "CHUNK_STEPS",
    "RESYNC_LAG_S",
    "SCENE_PERIOD_S",
    "MoveResult",
    "RunListener",
    "ScenePush",
    "SimThread",
    "Snapshot",
    "Timings",
]
