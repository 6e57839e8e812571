"""Teaching in one import: haptic input, force feedback, recording, the scripted demonstrator.

The browser gizmo, the REST API and the scripted demonstrator all go through
the same path::

    handle pose --HapticMapping--> Cell.set_target --impedance--> MuJoCo
    Cell state --force_feedback--> arrow, colour, warning
    Recorder.advance (steps the cell) --> Demonstration (+ on_chunk streaming)

Example (a headless teaching session, as the server's simulation thread runs it):

    >>> cell = Cell()
    >>> haptic = HapticMapping(cell, HapticConfig(scale=0.5))
    >>> recorder = Recorder(cell, RecorderConfig(rate=100.0), haptic=haptic)
    >>> recorder.start(source="gizmo")
    >>> haptic.grab([0.0, 0.0, 0.0])
    >>> haptic.move([0.0, 0.0, -0.02])   # the TCP target goes 1 cm down
    >>> recorder.advance(500)            # 0.5 s of physics, 50 samples
    >>> feedback = force_feedback(cell.state())
    >>> demo = recorder.stop()           # complete=False: not inserted yet
"""

from __future__ import annotations

from sim.demonstrator import (
    DemonstrationPlan,
    DemonstratorConfig,
    ScriptedDemonstrator,
    synthesize,
    synthesize_many,
)
from sim.feedback import (
    LEVELS,
    FeedbackThresholds,
    ForceFeedback,
    force_feedback,
    force_level,
    force_levels,
)
from sim.haptic import SCALE_RANGE, HandleNotHeld, HapticConfig, HapticMapping
from sim.recorder import RATE_RANGE, ChunkCallback, Recorder, RecorderConfig

__all__ = [
    "LEVELS",
    "RATE_RANGE",
    "SCALE_RANGE",
    "ChunkCallback",
    "DemonstrationPlan",
    "DemonstratorConfig",
    "FeedbackThresholds",
    "ForceFeedback",
    "HandleNotHeld",
    "HapticConfig",
    "HapticMapping",
    "Recorder",
    "RecorderConfig",
    "ScriptedDemonstrator",
    "force_feedback",
    "force_level",
    "force_levels",
    "synthesize",
    "synthesize_many",
]
