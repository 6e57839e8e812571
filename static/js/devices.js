// Teaching devices read by the page: a gamepad (W3C standard mapping) and the keyboard.
// (The SpaceMouse, over WebHID, is in spacemouse.js.) Every device gives, each time the
// teaching loop reads it, one frame:
//   {kind, connected, name, engage, move: [x, y, z] in -1..1, stamp, presses: Set}
// `engage` is the haptic hold (the clutch), `move` the handle's velocity as a fraction
// of the full speed (base frame: +x right, +y away from the operator, +z up), `stamp`
// the time of the device's last input change (performance.now() ms), `presses` the
// buttons pressed since the last read: "record", "release", "scaleUp", "scaleDown".

/** Stick deflections below this are zero; above it they are rescaled to reach 1 at full. */
export const DEAD_ZONE = 0.1;

/** `v` with the dead zone removed: 0 within ±`dz`, rising linearly to ±1 at ±1. */
export function deadZone(v, dz = DEAD_ZONE) {
  const a = Math.abs(v || 0);
  return a <= dz ? 0 : (Math.sign(v) * Math.min(1, (a - dz) / (1 - dz)));
}

// W3C standard mapping: buttons and axes the studio reads.
const A = 0, B = 1, RB = 5, DPAD_UP = 12, DPAD_DOWN = 13;
const LEFT_X = 0, LEFT_Y = 1, RIGHT_Y = 3;
/** A held d-pad steps the scale again after this long, then at this period [ms]. */
const REPEAT_DELAY_MS = 400, REPEAT_MS = 150;

const pressed = (pad, i) => Boolean(pad.buttons[i] && (pad.buttons[i].pressed || pad.buttons[i].value > 0.5));

/** The first connected gamepad (polled: `gamepadconnected` never fires for some pads). */
export function findGamepad() {
  const pads = typeof navigator.getGamepads === "function" ? navigator.getGamepads() : [];
  for (const pad of pads || []) if (pad && pad.connected !== false) return pad;
  return null;
}

/** Repeats a held button: true on the press, then after REPEAT_DELAY_MS every REPEAT_MS. */
class Repeater {
  constructor() {
    this.next = null;
  }

  step(down, now) {
    if (!down) {
      this.next = null;
      return false;
    }
    if (this.next === null) {
      this.next = now + REPEAT_DELAY_MS;
      return true;
    }
    if (now < this.next) return false;
    this.next = now + REPEAT_MS;
    return true;
  }
}

/** A gamepad: RB held engages; sticks move; A records; B releases; d-pad steps the scale. */
export class GamepadDevice {
  constructor() {
    this.kind = "gamepad";
    this.was = { a: false, b: false };
    this.up = new Repeater();
    this.down = new Repeater();
    this.pad = null;
  }

  read(now = performance.now()) {
    const pad = findGamepad();
    this.pad = pad;
    const presses = new Set();
    if (!pad) return { kind: this.kind, connected: false, engage: false, move: [0, 0, 0], stamp: 0, presses };
    const a = pressed(pad, A), b = pressed(pad, B);
    if (a && !this.was.a) presses.add("record");
    if (b && !this.was.b) presses.add("release");
    this.was = { a, b };
    if (this.up.step(pressed(pad, DPAD_UP), now)) presses.add("scaleUp");
    if (this.down.step(pressed(pad, DPAD_DOWN), now)) presses.add("scaleDown");
    const ax = pad.axes || [];
    return {
      kind: this.kind,
      connected: true,
      name: pad.id || "gamepad",
      engage: pressed(pad, RB),
      // stick up is a negative axis value: up is +y (left stick) and +z (right stick)
      move: [deadZone(ax[LEFT_X]), -deadZone(ax[LEFT_Y]), -deadZone(ax[RIGHT_Y])],
      stamp: pad.timestamp || 0,
      presses,
    };
  }

  /** The pad's rumble motor (`vibrationActuator`), or null. */
  get actuator() {
    const pad = this.pad;
    return pad && pad.vibrationActuator && typeof pad.vibrationActuator.playEffect === "function"
      ? pad.vibrationActuator : null;
  }
}

/** Keys that move the handle: [axis, direction]. */
const MOVE_KEYS = {
  KeyD: [0, 1], KeyA: [0, -1], KeyW: [1, 1], KeyS: [1, -1], KeyE: [2, 1], KeyQ: [2, -1],
};
/** Shift moves this fraction of the full speed (fine). */
export const FINE = 0.2;
/** The keyboard stays engaged this long after its last move key is let go [ms], so a
 * change of key does not release and re-grab. */
const KEY_GRACE_MS = 250;

const typing = (el) => el && (el.isContentEditable || ["INPUT", "SELECT", "TEXTAREA"].includes(el.tagName)
  && !["range", "checkbox", "radio", "button"].includes(el.type));

/** The keyboard: a move key held engages (W/S y, A/D x, E/Q z, Shift fine); R records,
 * Escape releases, ] and [ step the scale. Keys typed into a text field are left alone. */
export class KeyboardDevice {
  constructor(target = window) {
    this.kind = "keyboard";
    this.down = new Set();
    this.fine = false;
    this.presses = new Set();
    this.stamp = 0;
    this.lastMove = -Infinity;
    this.onInput = () => {}; // the teaching loop's hook: a key changed
    target.addEventListener("keydown", (e) => this.key(e, true));
    target.addEventListener("keyup", (e) => this.key(e, false));
    target.addEventListener("blur", () => this.down.clear());
  }

  key(e, isDown) {
    if (typing(e.target)) return;
    this.fine = e.shiftKey;
    this.stamp = e.timeStamp || performance.now();
    if (e.code in MOVE_KEYS) {
      if (isDown) this.down.add(e.code);
      else this.down.delete(e.code);
      e.preventDefault();
      if (!e.repeat) this.onInput();
      return;
    }
    if (!isDown || e.repeat) return;
    const press = { KeyR: "record", Escape: "release", BracketRight: "scaleUp", BracketLeft: "scaleDown" }[e.code];
    if (press) this.presses.add(press);
  }

  read(now = performance.now()) {
    const move = [0, 0, 0];
    for (const code of this.down) move[MOVE_KEYS[code][0]] += MOVE_KEYS[code][1];
    const f = this.fine ? FINE : 1;
    if (this.down.size) this.lastMove = now;
    const presses = this.presses;
    this.presses = new Set();
    return {
      kind: this.kind,
      connected: true,
      name: "keyboard",
      engage: now - this.lastMove <= KEY_GRACE_MS,
      move: move.map((v) => Math.max(-1, Math.min(1, v)) * f),
      stamp: this.stamp,
      presses,
    };
  }
}
