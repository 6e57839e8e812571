"""Teaching: the scaled haptic mapping, force feedback, the recorder, the recorded
demonstration and the scripted demonstrator with its plan.

Imports the cell and control rooms only.
"""

from sim.teaching.demonstration import Demonstration as Demonstration
from sim.teaching.demonstrator import synthesize as synthesize
from sim.teaching.demonstrator import synthesize_many as synthesize_many
from sim.teaching.haptic import HapticConfig as HapticConfig
from sim.teaching.haptic import HapticMapping as HapticMapping
from sim.teaching.recorder import Recorder as Recorder
from sim.teaching.recorder import RecorderConfig as RecorderConfig

__all__ = [
    "Demonstration",
    "HapticConfig",
    "HapticMapping",
    "Recorder",
    "RecorderConfig",
    "synthesize",
    "synthesize_many",
]
