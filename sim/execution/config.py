"""Parameters and result of a run (see :mod:`sim.execution.executor`)."""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Literal

from sim.control.admittance import AdmittanceConfig
from sim.errors import InvalidParameter
from sim.evaluation.config import EvaluationConfig
from sim.execution.record import RunRecord

Outcome = Literal["success", "failed", "stopped"]


@dataclass(frozen=True, kw_only=True)
class ExecutionConfig:
    """How a run executes (the paper's defaults: admittance on, R_c = 1).

    Attributes:
        admittance: admittance law parameters (eqs. 3 and 4).
        evaluation: force-state evaluation and safety limits.
        use_admittance: False runs the same reference with impedance only (baseline).
        adapt: let the classification adapt R_c per axis.
        record_rate: run record rate [Hz].
        approach_time: time to move to the reference's start [s].
        dwell: longest hold at the reference's end waiting for the latch [s].
        onset: "engaged" starts the disturbance once the plug is 1 mm in; "start"
            starts it with the run.
        onset_phase: with "engaged", a vibration's phase [rad] at the planned
            engagement (when the reference is 1 mm into the jack): the slide starts
            from rest ``onset_phase / (2 pi f)`` s earlier, so that trials meet the
            insertion at different points of the swing (a phase jump would slam the
            jack). None: the vibration starts at engagement, at phase 0.
        hold_time: hold after a stop before backing off [s].
        backoff_speed: [m/s]; backoff_distance: [m]; backoff_force: pause above it [N].
    """

    admittance: AdmittanceConfig = field(default_factory=AdmittanceConfig)
    evaluation: EvaluationConfig = field(default_factory=EvaluationConfig)
    use_admittance: bool = True
    adapt: bool = True
    record_rate: float = 100.0
    approach_time: float = 1.0
    dwell: float = 2.0
    onset: Literal["engaged", "start"] = "engaged"
    onset_phase: float | None = None
    hold_time: float = 0.3
    backoff_speed: float = 0.005
    backoff_distance: float = 0.008
    backoff_force: float = 6.0

    def __post_init__(self) -> None:
        if self.onset not in ("engaged", "start"):
            raise InvalidParameter(f"onset must be 'engaged' or 'start', got {self.onset!r}")
        if self.onset_phase is not None and not (
            math.isfinite(self.onset_phase) and 0.0 <= self.onset_phase < 2.0 * math.pi
        ):
            raise InvalidParameter(
                f"onset_phase must be within [0, 2 pi) rad, got {self.onset_phase}"
            )
        for name, lo, hi in (
            ("record_rate", 10.0, 1000.0),
            ("approach_time", 0.0, 10.0),
            ("dwell", 0.0, 30.0),
            ("hold_time", 0.0, 5.0),
            ("backoff_speed", 1e-4, 0.05),
            ("backoff_distance", 0.0, 0.05),
            ("backoff_force", 0.5, 100.0),
        ):
            v = getattr(self, name)
            if not (math.isfinite(v) and lo <= v <= hi):
                raise InvalidParameter(f"{name} must be within [{lo:g}, {hi:g}], got {v}")


@dataclass(frozen=True, kw_only=True)
class ExecutionResult:
    """Outcome and record of a run."""

    outcome: Outcome
    record: RunRecord
    summary: dict[str, object]
