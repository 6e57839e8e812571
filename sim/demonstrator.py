"""A scripted, human-like demonstrator that drives the haptic input (never the target).

Like a person at the gizmo it grabs the handle, moves the plug from the home
pose down towards the jack along a curved path with an overshoot and a
correction, may clutch (release, bring the hand back, switch from a coarse to
a fine scale, grab again), aligns above the mouth by eye, may pause, and
pushes the plug in at a steady pace, slowing where contact comes (the mouth's
chamfer, the floor), holds, and lets go. If the plug is not latched after the
hold it lifts, re-aligns and pushes again (at most ``retries`` times).

Everything random comes from ``numpy.random.default_rng(seed)``: the tempo of
the whole demonstration and each phase's speed, the approach path, the aim
error, the overshoot, whether it clutches or pauses, the hand's tremor (8 to
12 Hz, 0.2 to 0.4 mm amplitude at the TCP target with the coarse scale, less
after a clutch to the fine scale; the compliant controller passes about a
tenth of it to the TCP itself, ~0.02 mm rms) and a slow drift. Tremor and
drift live in the hand: the mapping scales them like any other motion.
Positions are (3,) base frame [m].
"""

from __future__ import annotations

from collections.abc import Iterator
from dataclasses import dataclass, replace

import numpy as np

from sim.cell import Cell
from sim.demonstration import Demonstration
from sim.errors import InvalidParameter
from sim.haptic import HapticConfig, HapticMapping
from sim.recorder import ChunkCallback, Recorder, RecorderConfig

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


def _minjerk(n: int) -> np.ndarray:
    """(n,) minimum-jerk progress from 0 (exclusive) to 1 (inclusive)."""
    tau = np.arange(1, n + 1) / n
    return tau**3 * (10.0 - 15.0 * tau + 6.0 * tau**2)


class ScriptedDemonstrator:
    """Drives ``haptic`` through one demonstration; iterate :meth:`updates` to run it.

    Example:
        >>> demo = ScriptedDemonstrator(haptic, seed=3)
        >>> for n in demo.updates():  # the handle was just moved
        ...     recorder.advance(n)   # or cell.advance(n): n physics steps
    """

    def __init__(
        self, haptic: HapticMapping, *, seed: int, config: DemonstratorConfig | None = None
    ) -> None:
        self.haptic = haptic
        self.cell: Cell = haptic.cell
        self.config = config or DemonstratorConfig()
        self.seed = int(seed)
        self.retries_used = 0  #: re-attempts the last run needed
        self._k, self._handle = 0, self.cell.target  # hand: update index, handle position [m]
        rng = np.random.default_rng(self.seed)
        self.plan: DemonstrationPlan = draw_plan(rng, self.config)
        dt_u = self.config.update_period
        self._steps = max(1, round(dt_u / self.cell.config.timestep))
        self._dt_u = self._steps * self.cell.config.timestep
        self._noise = hand_noise(rng, self.plan, self.config, self._dt_u)

    # -- the script ---------------------------------------------------------

    def updates(self) -> Iterator[int]:
        """Apply one handle update, then yield how many physics steps to advance."""
        p, cell, haptic = self.plan, self.cell, self.haptic
        self._k, self._handle = 0, cell.target  # the gizmo starts at the TCP
        self.retries_used = 0
        haptic.set_scale(p.coarse_scale)
        yield from self._wait(p.reaction)
        haptic.grab(self._handle)
        goal = cell.mouth_position() + np.array([*p.aim_error, p.approach_height])
        yield from self._move(self._approach_path(goal))
        yield from self._move(self._line(goal, p.correction_time))
        if p.clutch:
            travel = self._handle - haptic.anchor[1]  # type: ignore[index]
            haptic.release()
            yield from self._wait(p.clutch_time)
            self._handle = self._handle - p.clutch_back * travel  # the hand went back, unseen
            haptic.set_scale(p.fine_scale)
            haptic.grab(self._handle)
        for attempt in range(self.config.retries + 1):
            yield from self._align()
            if p.pause > 0.0 and attempt == 0:
                yield from self._move(self._line(cell.target, p.pause))
            yield from self._move(self._insert_path())
            yield from self._move(self._line(cell.target, p.hold_end))
            if cell.insertion()[3]:
                break
            self.retries_used = attempt + 1  # not latched: lift and try again
            lift = cell.target
            lift[2] = cell.mouth_position()[2] + p.align_height
            yield from self._move(self._line(lift, 1.0))
        haptic.release()
        yield from self._wait(p.after_release)

    # -- phases (target-space paths, (n, 3) [m] at the update rate) --------------

    def _approach_path(self, goal: np.ndarray) -> np.ndarray:
        p = self.plan
        start = self.cell.target
        delta = goal - start
        past = goal + p.overshoot * delta / np.linalg.norm(delta)
        length = float(np.linalg.norm(past - start)) + 0.5 * float(np.linalg.norm(p.detour))
        n = max(2, round(length / p.approach_speed / self._dt_u))
        s = _minjerk(n)[:, None]
        bulge = np.array([*p.detour, 0.0]) * np.sin(np.pi * s)
        return start + s * (past - start) + bulge

    def _line(self, goal: np.ndarray, duration: float) -> np.ndarray:
        start = self.cell.target
        n = max(1, round(duration / self._dt_u))
        return start + _minjerk(n)[:, None] * (np.asarray(goal) - start)

    def _align(self) -> Iterator[int]:
        """Look at the plug and the mouth, correct laterally (with an overshoot), then finely."""
        p, cell = self.plan, self.cell
        for overshoot in (p.align_overshoot, 0.0):
            goal_tcp = cell.mouth_position() + np.array([*p.align_residual, p.align_height])
            err = goal_tcp - cell.state().tcp_position
            err[:2] *= 1.0 + overshoot
            duration = max(0.3, float(np.linalg.norm(err)) / p.align_speed)
            yield from self._move(self._line(cell.target + err, duration))

    def _insert_path(self) -> np.ndarray:
        """Straight down from the current target to ``press`` below the floor, slower where
        contact comes: constant-speed legs, the speed smoothed over ``0.15`` s."""
        p, g, cell = self.plan, self.cell.geometry, self.cell
        start = cell.target
        z_mouth = cell.mouth_position()[2]
        legs = [  # (z at the end of the leg, speed [m/s])
            (z_mouth + 0.001, p.descend_speed),
            (z_mouth - 0.002, p.entry_speed),
            (z_mouth - g.depth + 0.003, p.body_speed),
            (z_mouth - g.depth - p.press, p.seat_speed),
        ]
        z0, v = start[2], []
        for z1, speed in legs:
            if z1 < z0:
                v.append(np.full(max(1, round((z0 - z1) / speed / self._dt_u)), speed))
                z0 = z1
        vel = np.concatenate(v)
        box = max(1, round(0.15 / self._dt_u))
        vel = np.convolve(np.pad(vel, box, mode="constant"), np.ones(box) / box, mode="same")
        vel = vel[vel > 1e-6 * vel.max()]
        z = start[2] - np.cumsum(vel) * (start[2] - z0) / vel.sum()
        path = np.repeat(start[None], z.shape[0], axis=0)
        path[:, 2] = z
        return path

    # -- the hand -----------------------------------------------------------

    def _wait(self, duration: float) -> Iterator[int]:
        """Hand off the handle (or idle): the robot holds its target."""
        for _ in range(max(1, round(duration / self._dt_u))):
            self._k += 1
            yield self._steps

    def _move(self, path: np.ndarray) -> Iterator[int]:
        """Move the hand so that the target follows ``path`` (plus the hand's tremor and drift)."""
        noise, last = self._noise, self._noise.shape[0] - 1
        # Handle positions: the path mapped back through the scale, plus the noise since now.
        handles = (
            self._handle - noise[min(self._k, last)] + (path - self.cell.target) / self.haptic.scale
        )
        move, steps = self.haptic.move, self._steps
        for i in range(path.shape[0]):
            self._k += 1
            self._handle = handles[i] + noise[min(self._k, last)]
            move(self._handle)
            yield steps


def synthesize(
    cell: Cell,
    seed: int,
    rate: float = 100.0,
    *,
    config: DemonstratorConfig | None = None,
    on_chunk: ChunkCallback | None = None,
) -> Demonstration:
    """Reset ``cell`` and record one scripted demonstration at ``rate`` Hz."""
    rec_config = RecorderConfig(rate=rate)  # validates the rate before anything moves
    cell.reset()
    haptic = HapticMapping(cell, HapticConfig())
    demonstrator = ScriptedDemonstrator(haptic, seed=seed, config=config)
    recorder = Recorder(cell, rec_config, on_chunk=on_chunk, haptic=haptic)
    recorder.start(source="scripted", seed=int(seed), meta={"plan": demonstrator.plan.summary()})
    for n in demonstrator.updates():
        recorder.advance(n)
    demo = recorder.stop()
    return replace(demo, meta={**demo.meta, "retries": demonstrator.retries_used})


def synthesize_many(
    count: int,
    seed: int = 0,
    rate: float = 100.0,
    *,
    config: DemonstratorConfig | None = None,
    cell: Cell | None = None,
) -> list[Demonstration]:
    """``count`` demonstrations with seeds ``seed, seed + 1, ...`` in one cell."""
    if not 1 <= int(count) <= 100:
        raise InvalidParameter(f"count must be within [1, 100], got {count}")
    cell = cell or Cell()
    return [synthesize(cell, seed + i, rate, config=config) for i in range(int(count))]
