"""Parameters of the force-state evaluation and the safety stop (:mod:`sim.evaluation`)."""

from __future__ import annotations

import math
from dataclasses import dataclass, replace
from typing import NamedTuple, TypeVar

import numpy as np

from sim.errors import InvalidParameter

__all__ = ["STOP_LIMITS", "EvaluationConfig", "StopLimit", "params_of"]

_P = TypeVar("_P")


class StopLimit(NamedTuple):
    """One of the safety stop's limits as a user sets it: the config field it writes,
    its name in an error, its unit, the factor to SI and the range allowed."""

    field: str
    label: str
    unit: str
    scale: float
    low: float
    high: float


#: The safety stop's user-facing limits, by their names in the REST API, the CLI and the
#: sweep axes (:meth:`EvaluationConfig.with_limits`); the one place their ranges live.
STOP_LIMITS: dict[str, StopLimit] = {
    "force_limit_n": StopLimit("force_limit", "force limit", "N", 1.0, 1.0, 200.0),
    "amplitude_limit_mm": StopLimit("amplitude_limit", "amplitude limit", "mm", 1e-3, 0.1, 5.0),
    "amplitude_band_mm": StopLimit("amplitude_band", "amplitude band", "mm", 1e-3, 0.0, 2.0),
}


@dataclass(frozen=True, kw_only=True)
class EvaluationConfig:
    """Parameters of the force-state evaluation.

    Attributes:
        band_min: (3,) smallest band half-width per axis [N].
        band_sigma: band half-width in standard deviations of the expected force.
        window: sliding window for the mean force [s].
        history: span over which H counts state changes [s].
        period: evaluation tick [s].
        vibration_changes: H at or above which swings count as vibration.
        min_state_time: how long a new force state must hold before it counts [s].
        translation_hold: how long a one-sided state must last to be translation [s].
        amplitude_limit: vibration amplitude at or below which a run never stops [m]
            (paper: 1 mm).
        amplitude_band: width of the resolution band above the limit [m]: at or above
            ``amplitude_limit + amplitude_band`` a run always stops; the estimate's
            threshold is the band's middle. None (the default): the part's play across
            its opening, ``2 * clearance`` (:mod:`sim.evaluation.stop` says why).
        force_limit: force magnitude that stops the run [N].
        reversal: smallest retreat from an extreme that confirms a reversal [m].
        reversal_fraction: the retreat must also be this fraction of the swing.
        settle: a motion that makes no new extreme for this long without reversing
            has settled (a shift) [s].
        baseline_time: time constant with which a quiet tracker's baseline follows the
            deviation [s].
        pre_contact_speed: slowest mean speed [m/s] from the reference's last crossing to
            the part's first contact for a motion's rise to be timed from the crossing
            (:mod:`sim.evaluation.swing`).
        slow_rise: rise time from which a first excursion is judged from the reference [s]
            (a quarter period of 0.45 Hz; the plug crosses the play before it moves, so
            the first rise of 1 mm at 0.3 Hz, 0.83 s, was timed as 0.745 s).
        follow_rise: rise time from which an extreme that came at least twice as long
            after the one before (half a period) is judged from the reference [s].
        swing_min: a reversal with at least this swing (peak to peak) is a vibration [m].
        small_swing: smaller swings count as vibration when regular, from this size [m].
        regular: relative tolerance for two swings (and half periods) to agree.
        extreme_ratio: an extreme at least this fraction as far from the reference as
            the newest is an extreme of the vibration (:mod:`sim.evaluation.half_swing`).
        contact_force: |F| [N] that shows the plug touches something; the swing
            tracker runs only within ``contact_hold`` s of such a sample (in free
            motion the deviation is the arm's own tracking error, not the fixture's).
        clearance: the hole's designed clearance per side [m]: the plug's swing may fall
            short of the jack's by about this (the contact fit's sanity check), and the
            default resolution band is twice it. None (the default): the cell's
            (:meth:`resolved` with ``CellGeometry.clearance``; a run does this).
        fit_force: |F| along a lateral axis [N] above which a deviation sample counts
            as the plug touching a wall (the contact fit's first band,
            :mod:`sim.evaluation._contact_kernel`).
        fit_min_hz: lowest frequency of the first band's grid [Hz] (an edge of the
            grid is never trusted, so the band serves from just above it: from about
            2 Hz, where the plug floats between the walls; with its force threshold a
            fit at 1.5 Hz read 1.0 mm as 1.11 mm: the second band serves below).
        fit_max_hz: highest frequency of the first band's grid [Hz].
        fit_memory: the fit's forgetting time in periods of each grid frequency,
        fit_memory_min: and at least this long [s].
        fit_points: smallest forgetting-weighted number of wall points to fit (one
            point per control-rate sample in contact),
        fit_wall_points: and on each wall (its offset is a free parameter).
        fit_rms: largest residual [m] of a trusted fit.
        fit_sigma: floor of the residual [m] that scales its amplitude's uncertainty.
        fit_k: the fit's lower bound is its amplitude minus this many standard deviations.
        low_fit_min_hz: lowest frequency of the contact fit's second band [Hz] (1.4-2 Hz,
            where the plug is dragged by one wall, then the other; its edge is never
            trusted either),
        low_fit_max_hz: and its highest [Hz] (band 0 takes over above it).
        low_fit_force: the second band's ``fit_force`` [N]: above the latch tab's spring
            push (0.3-0.8 N while pressed), which holds the plug at no fixed gap.
        low_fit_ratio: the second band's bound holds for every grid frequency whose
            residual is within this factor of the best's (its first contacts leave the
            frequency open); band 0 uses its best frequency alone.
        drag_force: the least push of a wall [N] at a swing's extreme that places the
            part at the wall's gap there (:mod:`sim.evaluation.drag`). None (the
            default): :meth:`resolved` for the hole, ``contact_force`` where nothing but
            the walls pushes the part, infinite (the rule off) where a latch does: its
            spring tab pushes the part at no fixed gap, and a part pressed against the
            wall through the tab sits at the tab's compression, not at the clearance.
        wall_friction: the friction coefficient of the part on its hole's surfaces: a
            push along an axis counts as a wall's only beyond what friction on the
            contact force's other components could make (a floor's friction drags the
            part with it at no gap); :meth:`resolved` takes the task's.
        impact_window: how long after a swing's extreme [s] a wall's push against the
            motion counts as the part having hit the wall ahead there (the wrist
            sensor's lag, a few control steps).
    """

    band_min: tuple[float, float, float] = (0.15, 0.15, 1.0)
    band_sigma: float = 0.0
    window: float = 0.05
    history: float = 2.0
    period: float = 0.01
    vibration_changes: int = 3
    min_state_time: float = 0.05
    translation_hold: float = 0.3
    amplitude_limit: float = 0.001
    amplitude_band: float | None = None
    force_limit: float = 25.0
    reversal: float = 0.00005
    reversal_fraction: float = 0.5
    settle: float = 1.5
    baseline_time: float = 0.5
    pre_contact_speed: float = 0.25e-3
    slow_rise: float = 0.55
    follow_rise: float = 0.14
    swing_min: float = 0.0003
    small_swing: float = 0.00015
    regular: float = 0.35
    extreme_ratio: float = 0.5
    contact_force: float = 0.05
    contact_hold: float = 1.0
    clearance: float | None = None
    fit_force: float = 0.3
    fit_min_hz: float = 1.8
    fit_max_hz: float = 6.0
    fit_memory: float = 1.0
    fit_memory_min: float = 0.4
    fit_points: float = 6.0
    fit_wall_points: float = 2.0
    fit_rms: float = 0.00004
    fit_sigma: float = 0.00003
    fit_k: float = 2.0
    low_fit_min_hz: float = 1.3
    low_fit_max_hz: float = 2.6
    low_fit_force: float = 1.0
    low_fit_ratio: float = 1.25
    drag_force: float | None = None
    wall_friction: float = 0.3
    impact_window: float = 0.02

    @classmethod
    def with_limits(
        cls,
        *,
        force_limit_n: float | None = None,
        amplitude_limit_mm: float | None = None,
        amplitude_band_mm: float | None = None,
    ) -> EvaluationConfig:
        """The defaults with the safety stop's user-facing limits replaced where given
        (None keeps the default): the force limit [N], the amplitude limit [mm] and the
        resolution band's width above it [mm] (``amplitude_limit``, ``amplitude_band``;
        None keeps the play across the opening), each within
        its :data:`STOP_LIMITS` range. Raises :class:`InvalidParameter` naming the value
        in those units."""
        asked = {
            "force_limit_n": force_limit_n,
            "amplitude_limit_mm": amplitude_limit_mm,
            "amplitude_band_mm": amplitude_band_mm,
        }
        given: dict[str, float] = {}
        for name, v in asked.items():
            if v is None:
                continue
            lim = STOP_LIMITS[name]
            if not (isinstance(v, int | float) and math.isfinite(v) and lim.low <= v <= lim.high):
                raise InvalidParameter(
                    f"the {lim.label} must be within [{lim.low:g}, {lim.high:g}] {lim.unit}, "
                    f"got {v}"
                )
            given[lim.field] = float(v) * lim.scale
        return replace(cls(), **given)

    def resolved(
        self, clearance: float, *, latch: bool = True, friction: float | None = None
    ) -> EvaluationConfig:
        """This configuration for a part with ``clearance`` [m] per side in its hole
        (``latch``: a spring tab also pushes it there; ``friction``: its coefficient
        there, None keeps ``wall_friction``): ``clearance`` filled in where None, the
        resolution band where None as the play across the opening, ``2 * clearance``,
        and ``drag_force`` where None. Raises :class:`InvalidParameter` for a clearance
        outside [0, 5] mm."""
        if not (math.isfinite(clearance) and 0.0 <= clearance <= 0.005):
            raise InvalidParameter(f"clearance must be within [0, 0.005] m, got {clearance}")
        c = self.clearance if self.clearance is not None else float(clearance)
        drag = self.drag_force
        if drag is None:
            drag = math.inf if latch else self.contact_force
        mu = self.wall_friction if friction is None else float(friction)
        return replace(
            self, clearance=c, amplitude_band=self._band(c), drag_force=drag, wall_friction=mu
        )

    @property
    def wall_drag_force(self) -> float:
        """``drag_force`` [N]; before :meth:`resolved`, as for a hole with a latch."""
        return math.inf if self.drag_force is None else self.drag_force

    def _band(self, clearance: float | None) -> float | None:
        """The band's width [m]: the one set, else the play across (``2 * clearance``),
        None while neither is known."""
        if self.amplitude_band is not None or clearance is None:
            return self.amplitude_band
        return 2.0 * clearance

    @property
    def amplitude_threshold(self) -> float:
        """Estimate [m] above which the run stops: the resolution band's middle. Raises
        :class:`InvalidParameter` where the band is the play and the clearance is not yet
        known (:meth:`resolved` first)."""
        band = self._band(self.clearance)
        if band is None:
            raise InvalidParameter(
                "the resolution band is the part's play: resolve the evaluation against the "
                "cell first (EvaluationConfig.resolved(clearance))"
            )
        return self.amplitude_limit + 0.5 * band

    def __post_init__(self) -> None:
        b = np.asarray(self.band_min, dtype=np.float64)
        if b.shape != (3,) or not np.all(np.isfinite(b)) or np.any(b <= 0) or np.any(b > 50):
            raise InvalidParameter(f"band_min must be 3 values in (0, 50] N, got {self.band_min}")
        checks = {
            "band_sigma": (self.band_sigma, 0.0, 10.0),
            "window": (self.window, 1e-3, 1.0),
            "history": (self.history, 0.1, 10.0),
            "period": (self.period, 1e-3, 0.1),
            "translation_hold": (self.translation_hold, 0.0, 5.0),
            "min_state_time": (self.min_state_time, 0.0, 1.0),
            "amplitude_limit": (self.amplitude_limit, 1e-5, 0.01),
            "force_limit": (self.force_limit, 1.0, 200.0),
            "reversal": (self.reversal, 1e-6, 0.002),
            "reversal_fraction": (self.reversal_fraction, 0.0, 1.0),
            "settle": (self.settle, 0.1, 10.0),
            "baseline_time": (self.baseline_time, 0.01, 10.0),
            "pre_contact_speed": (self.pre_contact_speed, 0.0, 1.0),
            "slow_rise": (self.slow_rise, 0.05, 10.0),
            "follow_rise": (self.follow_rise, 0.01, 10.0),
            "swing_min": (self.swing_min, 1e-5, 0.01),
            "small_swing": (self.small_swing, 1e-6, 0.01),
            "regular": (self.regular, 0.0, 1.0),
            "extreme_ratio": (self.extreme_ratio, 0.0, 1.0),
            "contact_force": (self.contact_force, 0.0, 50.0),
            "contact_hold": (self.contact_hold, 0.0, 10.0),
            "fit_force": (self.fit_force, 0.0, 50.0),
            "fit_min_hz": (self.fit_min_hz, 0.05, 20.0),
            "fit_max_hz": (self.fit_max_hz, 0.1, 50.0),
            "fit_memory": (self.fit_memory, 0.1, 10.0),
            "fit_memory_min": (self.fit_memory_min, 0.0, 10.0),
            "fit_points": (self.fit_points, 4.0, 1000.0),
            "fit_wall_points": (self.fit_wall_points, 1.0, 1000.0),
            "fit_rms": (self.fit_rms, 0.0, 0.005),
            "fit_sigma": (self.fit_sigma, 0.0, 0.005),
            "fit_k": (self.fit_k, 0.0, 10.0),
            "low_fit_min_hz": (self.low_fit_min_hz, 0.05, 20.0),
            "low_fit_max_hz": (self.low_fit_max_hz, 0.1, 50.0),
            "low_fit_force": (self.low_fit_force, 0.0, 50.0),
            "low_fit_ratio": (self.low_fit_ratio, 1.0, 10.0),
            "wall_friction": (self.wall_friction, 0.0, 2.0),
            "impact_window": (self.impact_window, 0.0, 0.2),
        }
        optional = (("amplitude_band", 0.0, 0.005), ("clearance", 0.0, 0.005))
        drag = () if self.drag_force == math.inf else (("drag_force", 0.0, 50.0),)
        for name, lo, hi in (*optional, *drag):
            v = getattr(self, name)
            if v is not None:
                checks[name] = (v, lo, hi)
        for name, (v, lo, hi) in checks.items():
            if not (isinstance(v, int | float) and math.isfinite(v) and lo <= v <= hi):
                raise InvalidParameter(f"{name} must be within [{lo:g}, {hi:g}], got {v}")
        if self.fit_max_hz < 2.0 * self.fit_min_hz:
            raise InvalidParameter("fit_max_hz must be at least twice fit_min_hz")
        if self.low_fit_max_hz < 2.0 * self.low_fit_min_hz:
            raise InvalidParameter("low_fit_max_hz must be at least twice low_fit_min_hz")
        if self.window > self.history:
            raise InvalidParameter("window must not be longer than history")
        if not 1 <= self.vibration_changes <= 100:
            raise InvalidParameter(
                f"vibration_changes must be within [1, 100], got {self.vibration_changes}"
            )


def params_of(cls: type[_P], config: EvaluationConfig, **derived: object) -> _P:
    """A kernel's parameter tuple ``cls`` (a NamedTuple) from ``config``: each field the
    config field of its name as a float, except those ``derived`` gives."""
    fields = cls._fields  # type: ignore[attr-defined]
    values = {f: derived[f] if f in derived else float(getattr(config, f)) for f in fields}
    return cls(**values)
