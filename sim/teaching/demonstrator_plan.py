"""What a scripted demonstration will do: the ranges it draws from, one drawn plan, the hand.

:class:`DemonstratorConfig` holds the ranges (uniform draws), :func:`draw_plan`
draws one demonstration's choices (:class:`DemonstrationPlan`) and
:func:`hand_noise` the hand's tremor and drift, all from one seeded
``numpy.random.Generator`` in a fixed order (so that a seed gives the same
demonstration). Lateral quantities (detour, aim error, residual) are drawn in
the jack's frame; :mod:`sim.teaching.demonstrator` turns them with the jack. SI units.
"""

from __future__ import annotations

from dataclasses import dataclass, replace

import numpy as np

from sim.cell.task import Task
from sim.errors import InvalidParameter

Range = tuple[float, float]


@dataclass(frozen=True, kw_only=True)
class DemonstratorConfig:
    """Ranges the demonstrator draws from (uniformly) for each demonstration; SI units.

    Speeds are ``base * tempo * U(1 - jitter, 1 + jitter)`` clipped to their range;
    ``tempo`` is drawn once per demonstration (a slow or a quick person).

    Attributes:
        update_period: handle update period [s] (whole physics steps).
        tempo: overall speed factor. jitter: per-phase relative speed spread.
        reaction: wait before grabbing [s].
        approach_speed: (base, lo, hi) mean speed of the approach [m/s].
        approach_height: goal of the approach above the mouth [m].
        detour: largest lateral bulge of the approach path [m].
        aim_error: lateral miss at the end of the approach [m].
        overshoot: how far the approach passes its goal [m]; correction_time: back [s].
        clutch_probability, clutch_time [s], coarse_scale, fine_scale: clutching.
        clutch_back: fraction of the handle's travel the hand brings back while released.
        align_height: height above the mouth where the plug is aligned [m].
        align_speed: (base, lo, hi) [m/s]; align_overshoot: relative lateral overshoot.
        align_residual: largest lateral error left after aligning [m].
        pause_probability, pause [s]: a hesitation above the mouth.
        descend_speed, entry_speed, body_speed, seat_speed: (base, lo, hi) [m/s] down to
            1 mm above the mouth, through the chamfer (2 mm), the body, the last 2 mm.
        press: target depth below the floor at the end [m]; hold_end [s]; after_release [s].
        tremor_frequency [Hz]; tremor_amplitude: at the TCP target with the coarse scale [m].
        drift: standard deviation of the slow drift at the target, coarse scale [m];
            drift_bandwidth [Hz].
        retries: re-attempts if the plug is not latched after the hold.
        max_duration: longest demonstration the hand's noise is drawn for [s].
    """

    update_period: float = 0.004
    tempo: Range = (0.9, 1.6)
    jitter: float = 0.2
    reaction: Range = (0.1, 0.4)
    approach_speed: tuple[float, float, float] = (0.03, 0.015, 0.06)
    approach_height: Range = (0.008, 0.015)
    detour: float = 0.012
    aim_error: Range = (0.001, 0.0025)
    overshoot: Range = (0.001, 0.003)
    correction_time: Range = (0.25, 0.5)
    clutch_probability: float = 0.5
    clutch_time: Range = (0.3, 0.7)
    coarse_scale: Range = (0.8, 1.5)
    fine_scale: Range = (0.25, 0.5)
    clutch_back: Range = (0.6, 1.0)
    align_height: Range = (0.003, 0.005)
    align_speed: tuple[float, float, float] = (0.004, 0.002, 0.008)
    align_overshoot: Range = (0.1, 0.5)
    align_residual: float = 0.0004
    pause_probability: float = 0.5
    pause: Range = (0.3, 0.8)
    descend_speed: tuple[float, float, float] = (0.008, 0.005, 0.012)
    entry_speed: tuple[float, float, float] = (0.003, 0.002, 0.0045)
    body_speed: tuple[float, float, float] = (0.006, 0.004, 0.009)
    seat_speed: tuple[float, float, float] = (0.003, 0.0018, 0.0035)
    press: Range = (0.0015, 0.003)
    hold_end: Range = (0.25, 0.6)
    after_release: Range = (0.1, 0.3)
    tremor_frequency: Range = (8.0, 12.0)
    tremor_amplitude: Range = (0.0002, 0.0004)
    drift: float = 0.0002
    drift_bandwidth: float = 0.3
    retries: int = 2
    max_duration: float = 40.0

    def __post_init__(self) -> None:
        for name, value in self.__dict__.items():
            vals = np.atleast_1d(np.asarray(value, dtype=np.float64))
            if not np.all(np.isfinite(vals)) or np.any(vals < 0):
                raise InvalidParameter(f"{name} must be finite and >= 0, got {value}")
            if isinstance(value, tuple) and not value[-2] <= value[-1]:
                raise InvalidParameter(f"{name} must end with a range lo <= hi, got {value}")
        if not 0.001 <= self.update_period <= 0.02:
            raise InvalidParameter(
                f"update_period must be within [1, 20] ms, got {self.update_period}"
            )
        for name in ("clutch_probability", "pause_probability"):
            if getattr(self, name) > 1.0:
                raise InvalidParameter(f"{name} must be within [0, 1]")
        if not (10.0 <= self.max_duration <= 600.0 and self.retries <= 10):
            raise InvalidParameter("max_duration must be within [10, 600] s and retries <= 10")
        if self.tempo[0] <= 0 or any(getattr(self, k)[1] <= 0 for k in _SPEEDS):
            raise InvalidParameter("tempo and the speeds' lower bounds must be > 0")


def config_for_task(task: Task, base: DemonstratorConfig | None = None) -> DemonstratorConfig:
    """``base`` (the defaults) with the task's plan: its approach height, and its base
    speeds through the chamfer, the body and the seat (each range scaled with its base)."""
    cfg = base or DemonstratorConfig()
    p = task.plan
    speeds = {}
    for name in ("entry_speed", "body_speed", "seat_speed"):
        b, lo, hi = getattr(cfg, name)
        k = getattr(p, name) / b
        speeds[name] = (b * k, lo * k, hi * k) if k != 1.0 else (b, lo, hi)
    return replace(cfg, approach_height=p.approach_height, **speeds)


@dataclass(frozen=True, kw_only=True)
class DemonstrationPlan:
    """The random choices of one demonstration (drawn by :func:`draw_plan`); SI units."""

    tempo: float
    reaction: float
    approach_speed: float
    approach_height: float
    detour: tuple[float, float]
    aim_error: tuple[float, float]
    overshoot: float
    correction_time: float
    clutch: bool
    clutch_time: float
    clutch_back: float
    coarse_scale: float
    fine_scale: float
    align_height: float
    align_speed: float
    align_overshoot: float
    align_residual: tuple[float, float]
    pause: float
    descend_speed: float
    entry_speed: float
    body_speed: float
    seat_speed: float
    press: float
    hold_end: float
    after_release: float
    tremor_frequency: float
    tremor_amplitude: float

    def summary(self) -> dict[str, object]:
        """JSON-ready values (stored in the demonstration's metadata)."""
        return {k: (list(v) if isinstance(v, tuple) else v) for k, v in self.__dict__.items()}


def _planar(rng: np.random.Generator, lo: float, hi: float) -> tuple[float, float]:
    """A lateral vector with a uniform direction and a length in [lo, hi] [m]."""
    a, r = rng.uniform(0.0, 2.0 * np.pi), rng.uniform(lo, hi)
    return float(r * np.cos(a)), float(r * np.sin(a))


#: Plan values drawn uniformly from the config's range of the same name, and the speeds.
_UNIFORM = tuple(
    "approach_height overshoot clutch_time clutch_back coarse_scale fine_scale align_height "
    "align_overshoot press hold_end after_release tremor_frequency tremor_amplitude".split()
)
_SPEEDS = tuple(
    "approach_speed align_speed descend_speed entry_speed body_speed seat_speed".split()
)


def draw_plan(rng: np.random.Generator, cfg: DemonstratorConfig) -> DemonstrationPlan:
    """Draw one demonstration's choices from ``cfg`` with ``rng``."""
    tempo = float(rng.uniform(*cfg.tempo))
    values = {k: float(rng.uniform(*getattr(cfg, k))) for k in _UNIFORM}
    for k in _SPEEDS:
        base, lo, hi = getattr(cfg, k)
        factor = tempo * rng.uniform(1.0 - cfg.jitter, 1.0 + cfg.jitter)
        values[k] = float(np.clip(base * factor, lo, hi))
    pause = float(rng.uniform(*cfg.pause)) if rng.random() < cfg.pause_probability else 0.0
    return DemonstrationPlan(
        tempo=tempo,
        reaction=float(rng.uniform(*cfg.reaction)) / tempo,
        correction_time=float(rng.uniform(*cfg.correction_time)) / tempo,
        clutch=bool(rng.random() < cfg.clutch_probability),
        pause=pause,
        detour=_planar(rng, 0.2 * cfg.detour, cfg.detour),
        aim_error=_planar(rng, *cfg.aim_error),
        align_residual=_planar(rng, 0.0, cfg.align_residual),
        **values,
    )


def _smooth_noise(
    rng: np.random.Generator, shape: tuple[int, ...], dt: float, bandwidth: float
) -> np.ndarray:
    """Gaussian low-pass noise along axis 0 with unit standard deviation."""
    white = rng.standard_normal(shape)
    freqs = np.fft.rfftfreq(shape[0], dt)
    gain = np.exp(-0.5 * (freqs / bandwidth) ** 2).reshape(-1, *([1] * (len(shape) - 1)))
    out = np.fft.irfft(np.fft.rfft(white, axis=0) * gain, n=shape[0], axis=0)
    return out / out.std(axis=0)


def hand_noise(
    rng: np.random.Generator, plan: DemonstrationPlan, cfg: DemonstratorConfig, dt: float
) -> np.ndarray:
    """The hand's tremor plus drift (n, 3) in handle space [m], one row per update.

    Tremor: ``a(t) sin(2 pi f(t) t + phi)`` per axis, ``f`` wandering +-0.3 Hz around
    the plan's frequency, the envelope ``a`` by +-25 %, vertical at 60 %. Drift:
    low-pass noise below ``drift_bandwidth``. Both are divided by the coarse
    scale, so that they have the configured size at the target with that scale.
    """
    n = int(cfg.max_duration / dt) + 1
    freq = plan.tremor_frequency + 0.3 * _smooth_noise(rng, (n, 1), dt, 0.5)
    phase = 2.0 * np.pi * np.cumsum(freq, axis=0) * dt + rng.uniform(0.0, 2.0 * np.pi, 3)
    env = np.clip(1.0 + 0.25 * _smooth_noise(rng, (n, 3), dt, 0.5), 0.3, None)
    weights = np.array([1.0, 1.0, 0.6]) * rng.uniform(0.8, 1.2, 3)
    tremor = plan.tremor_amplitude * weights * env * np.sin(phase)
    drift = cfg.drift * _smooth_noise(rng, (n, 3), dt, cfg.drift_bandwidth)
    return (tremor + drift) / plan.coarse_scale
