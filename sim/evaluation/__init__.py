"""The force-state evaluation and the safety stop: force states, the vibration's
amplitude and frequency, the bounds the stop acts on, their parameters and kernels.

Imports the cell and control rooms only (it reads forces and deviations, never MuJoCo),
so it runs as well on recorded traces (:mod:`sim.evaluation.replay`).
"""

from sim.evaluation.config import EvaluationConfig as EvaluationConfig
from sim.evaluation.evaluator import Assessment as Assessment
from sim.evaluation.evaluator import ForceStateEvaluator as ForceStateEvaluator

__all__ = ["Assessment", "EvaluationConfig", "ForceStateEvaluator"]
