"""Fixture disturbances along the jack's y axis (base Y at yaw 0): none, vibration, or a shift."""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Literal

from sim.errors import InvalidParameter

DisturbanceKind = Literal["none", "vibration", "shift"]
KINDS: tuple[str, ...] = ("none", "vibration", "shift")
#: Allowed ranges: vibration amplitude [m], frequency [Hz], shift [m], onset [s].
AMPLITUDE_RANGE = (0.0, 0.005)
FREQUENCY_RANGE = (0.0, 5.0)
SHIFT_RANGE = (-0.01, 0.01)


@dataclass(frozen=True, kw_only=True)
class Disturbance:
    """What the fixture's slide actuator does.

    Attributes:
        kind: "none", "vibration" (``amplitude * sin(2 pi f (t - onset))``) or
            "shift" (a step of ``shift`` at ``onset``).
        amplitude: vibration amplitude [m], in (0, 5 mm].
        frequency: vibration frequency [Hz], in (0, 5].
        shift: step size [m], within +-10 mm.
        shift_time: how long the fixture takes to make the step [s] (minimum-jerk
            profile; a real slide has finite acceleration).
        onset: time the disturbance starts, on the cell's clock [s].
    """

    kind: DisturbanceKind = "none"
    amplitude: float = 0.0
    frequency: float = 0.0
    shift: float = 0.0
    shift_time: float = 0.2
    onset: float = 0.0

    def __post_init__(self) -> None:
        if self.kind not in KINDS:
            raise InvalidParameter(f"unknown disturbance kind {self.kind!r}; allowed: {KINDS}")
        for name in ("amplitude", "frequency", "shift", "shift_time", "onset"):
            if not math.isfinite(getattr(self, name)):
                raise InvalidParameter(f"disturbance {name} must be finite")
        if not 0.0 <= self.shift_time <= 5.0:
            raise InvalidParameter(f"shift_time must be within [0, 5] s, got {self.shift_time}")
        if self.onset < 0:
            raise InvalidParameter(f"onset must be >= 0 s, got {self.onset}")
        if self.kind == "vibration":
            lo, hi = AMPLITUDE_RANGE
            if not lo < self.amplitude <= hi:
                raise InvalidParameter(
                    f"vibration amplitude must be in ({lo * 1e3:g}, {hi * 1e3:g}] mm, "
                    f"got {self.amplitude * 1e3:g} mm"
                )
            lo, hi = FREQUENCY_RANGE
            if not lo < self.frequency <= hi:
                raise InvalidParameter(
                    f"vibration frequency must be in ({lo:g}, {hi:g}] Hz, got {self.frequency:g}"
                )
        if self.kind == "shift":
            lo, hi = SHIFT_RANGE
            if not lo <= self.shift <= hi:
                raise InvalidParameter(
                    f"shift must be within [{lo * 1e3:g}, {hi * 1e3:g}] mm, "
                    f"got {self.shift * 1e3:g}"
                )

    def offset(self, t: float) -> tuple[float, float, float]:
        """Slide position, velocity, acceleration along the jack's y at ``t`` [m, m/s, m/s^2]."""
        if self.kind == "none" or t < self.onset:
            return 0.0, 0.0, 0.0
        if self.kind == "shift":
            tau = (t - self.onset) / self.shift_time if self.shift_time > 0 else 1.0
            if tau >= 1.0:
                return self.shift, 0.0, 0.0
            s3, T = tau**3, self.shift_time
            pos = self.shift * s3 * (10 - 15 * tau + 6 * tau * tau)
            vel = self.shift * 30 * tau * tau * (1 - tau) ** 2 / T
            acc = self.shift * 60 * tau * (1 - tau) * (1 - 2 * tau) / (T * T)
            return pos, vel, acc
        w = 2.0 * math.pi * self.frequency
        s = w * (t - self.onset)
        a = self.amplitude
        return a * math.sin(s), a * w * math.cos(s), -a * w * w * math.sin(s)
