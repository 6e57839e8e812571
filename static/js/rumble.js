// Force rumble on a gamepad's `vibrationActuator` ("dual-rumble": Chrome, Edge, Safari).
// While engaged the weak (high-frequency) motor plays |F| as a fraction of the warning
// level: 0 at rest, 1 at the warning. A new effect replaces the running one, so the
// level is renewed whenever it changes by a step, and before the effect runs out. A
// short strong pulse marks the latch's click, a force warning and a safety stop (the
// force level takes over again once it has played). Without an actuator nothing is
// played and nothing fails.

/** One continuous effect lasts this long [ms]; it is renewed before it ends. */
export const EFFECT_MS = 200;
/** The level is renewed when it changed by this much (of 0-1). */
export const LEVEL_STEP = 0.04;
/** The strong pulse: duration [ms] and magnitudes. */
export const PULSE = { duration: 120, strongMagnitude: 1, weakMagnitude: 1 };

const clamp01 = (v) => Math.max(0, Math.min(1, Number(v) || 0));

export class Rumble {
  /** @param {() => any} actuator the gamepad's vibrationActuator now, or null */
  constructor(actuator) {
    this.actuator = actuator;
    this.level = 0; // the weak magnitude now playing
    this.until = 0; // when the running effect ends (performance.now ms)
    this.pulseUntil = 0;
    this.played = 0;
  }

  play(params, now) {
    const act = this.actuator();
    if (!act) return false;
    try {
      const done = act.playEffect("dual-rumble", { startDelay: 0, ...params });
      if (done && typeof done.catch === "function") done.catch(() => {});
    } catch {
      return false; // a pad that refuses effects is a pad without rumble
    }
    this.played += 1;
    this.until = now + params.duration;
    return true;
  }

  /** The force felt while engaged: `fraction` = |F| / warning level. Not engaged: quiet. */
  update(engaged, fraction, now = performance.now()) {
    if (now < this.pulseUntil) return;
    const f = engaged ? clamp01(fraction) : 0;
    const level = f < LEVEL_STEP / 2 ? 0 : f; // free motion's noise is rest
    const changed = Math.abs(level - this.level) >= LEVEL_STEP || (level === 0) !== (this.level === 0);
    const ending = level > 0 && now >= this.until - EFFECT_MS / 4;
    if (!changed && !ending) return;
    if (level === 0) {
      if (this.level > 0) this.stop();
      this.level = 0;
      return;
    }
    if (this.play({ duration: EFFECT_MS, weakMagnitude: level, strongMagnitude: 0 }, now)) this.level = level;
  }

  /** A short strong pulse (the click, a warning, a stop). */
  pulse(now = performance.now()) {
    if (this.play({ ...PULSE }, now)) {
      this.pulseUntil = now + PULSE.duration;
      this.level = -1; // whatever the force is, renew it after the pulse
    }
  }

  stop() {
    const act = this.actuator();
    if (!act) return;
    try {
      if (typeof act.reset === "function") {
        const done = act.reset();
        if (done && typeof done.catch === "function") done.catch(() => {});
      } else {
        this.play({ duration: 1, weakMagnitude: 0, strongMagnitude: 0 }, performance.now());
      }
    } catch {
      /* no rumble: nothing to stop */
    }
  }
}
