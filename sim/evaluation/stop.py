"""The safety stop: whether a run must stop, from one tick's assessment and force.

The invariant: the controller sees the plug, not the jack, and the plug may sit anywhere
within its play in the hole, so no estimate made from the plug's motion can resolve the
jack's amplitude finer than the play across the opening (``2 * clearance``). The
resolution band is therefore ``[limit, limit + band]`` with ``band`` the play across
(:meth:`~sim.evaluation.config.EvaluationConfig.resolved`): a vibration of ``limit`` or
less never stops a run, one of ``limit + band`` or more always does, within a period of
reaching the part; the estimate's threshold is the band's middle, so either error must
exceed half the play.

What is judged per axis is the larger of the trusted estimate (trust >= 1) and the
certain lower bound (``amplitude_floor``): a bound is never below the jack's amplitude
less the play, so it may stop a run mid-swing, before any estimate is trusted.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from sim.evaluation.config import EvaluationConfig
from sim.evaluation.evaluator import Assessment

__all__ = ["StopDecision", "judged_amplitude", "stop_decision"]

_AXES = "xyz"


@dataclass(frozen=True, kw_only=True)
class StopDecision:
    """Why a run stops.

    Attributes:
        kind: "force" (|F| above the force limit) or "amplitude" (the judged vibration
            amplitude above the threshold).
        reason: one line for the run's events, in the user's units.
        amplitude: the largest judged amplitude at the stop [m] (along ``axis``).
        axis: the jack's axis the amplitude was judged along (0 x, 1 y, 2 z).
        force: the largest |F| of the tick [N].
    """

    kind: str
    reason: str
    amplitude: float
    axis: int
    force: float


def judged_amplitude(a: Assessment) -> np.ndarray:
    """(3,) the amplitude the stop judges per axis [m]: the trusted estimate (trust >= 1)
    or the certain lower bound, whichever is larger."""
    return np.maximum(np.where(a.trust >= 1, a.amplitude, 0.0), a.amplitude_floor)


def stop_decision(
    config: EvaluationConfig, a: Assessment, tick_peak_force: float
) -> StopDecision | None:
    """The stop this tick calls for, or None: the force first (``tick_peak_force``, the
    largest |F| [N] of the tick's control-rate samples, above ``force_limit``), then the
    judged amplitude above :attr:`EvaluationConfig.amplitude_threshold` (``config``
    resolved against the cell)."""
    judged = judged_amplitude(a)
    ax = int(np.argmax(judged))
    amp = float(judged[ax])
    if tick_peak_force > config.force_limit:
        return StopDecision(
            kind="force",
            reason=f"force {tick_peak_force:.1f} N above the limit {config.force_limit:g} N",
            amplitude=amp,
            axis=ax,
            force=tick_peak_force,
        )
    if amp > config.amplitude_threshold:
        return StopDecision(
            kind="amplitude",
            reason=(
                f"vibration amplitude {amp * 1e3:.2f} mm along {_AXES[ax]} of the jack above "
                f"the limit {config.amplitude_limit * 1e3:g} mm"
            ),
            amplitude=amp,
            axis=ax,
            force=tick_peak_force,
        )
    return None
