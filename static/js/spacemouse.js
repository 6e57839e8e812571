// A 3Dconnexion SpaceMouse over WebHID (Chromium 89+, a secure context such as
// localhost, and a user gesture to connect: the page's "Connect SpaceMouse" button).
// Input reports: id 1 is the translation, three little-endian int16 (x, y, z; newer
// models append the rotation in the same report, older ones send it as id 2, which is
// not used); id 3 the buttons, a bitmask (bit 0 the left button, bit 1 the right).
// The left button toggles the engagement (the clutch: press again to let go, move the
// cap back, press to re-grab), the right one starts and stops a recording.
// Frames as in devices.js.

import { deadZone } from "./devices.js";

/** 3Dconnexion's USB vendor ids (the old Logitech-made models and the current ones). */
export const VENDORS = [0x046d, 0x256f];
/** Raw counts at full deflection (the cap's travel reads about ±350). */
export const FULL_SCALE = 350;
const TRANSLATION = 1, BUTTONS = 3;

/** WebHID is there (Chromium), so the page can offer the connect button. */
export const hidAvailable = () => typeof navigator !== "undefined" && Boolean(navigator.hid);

export class SpaceMouseDevice {
  constructor() {
    this.kind = "spacemouse";
    this.device = null;
    this.raw = [0, 0, 0];
    this.buttons = 0;
    this.engaged = false;
    this.presses = new Set();
    this.stamp = 0;
    this.onReport = (e) => this.report(e);
    this.onInput = () => {}; // the teaching loop's hook: a report came
  }

  get connected() {
    return Boolean(this.device && this.device.opened !== false);
  }

  /** Ask for a SpaceMouse (call from a click: WebHID needs the user's gesture). */
  async connect() {
    if (!hidAvailable()) throw new Error("this browser has no WebHID (use Chrome or Edge)");
    const devices = await navigator.hid.requestDevice({ filters: VENDORS.map((vendorId) => ({ vendorId })) });
    const device = devices && devices[0];
    if (!device) return false;
    if (!device.opened) await device.open();
    if (this.device) this.device.removeEventListener("inputreport", this.onReport);
    this.device = device;
    device.addEventListener("inputreport", this.onReport);
    return true;
  }

  /** One HID input report (`reportId`, `data`: a DataView without the id byte). */
  report(e) {
    const d = e.data;
    this.stamp = e.timeStamp || performance.now();
    if (e.reportId === TRANSLATION && d.byteLength >= 6) {
      this.raw = [d.getInt16(0, true), d.getInt16(2, true), d.getInt16(4, true)];
    } else if (e.reportId === BUTTONS && d.byteLength >= 1) {
      const now = d.getUint8(0);
      const pressedNow = now & ~this.buttons;
      if (pressedNow & 1) {
        this.engaged = !this.engaged;
        if (!this.engaged) this.presses.add("release");
      }
      if (pressedNow & 2) this.presses.add("record");
      this.buttons = now;
    }
    this.onInput();
  }

  read() {
    const presses = this.presses;
    this.presses = new Set();
    const n = (v) => deadZone(Math.max(-1, Math.min(1, v / FULL_SCALE)));
    const [x, y, z] = this.raw;
    return {
      kind: this.kind,
      connected: this.connected,
      name: this.device ? this.device.productName || "SpaceMouse" : "SpaceMouse",
      engage: this.connected && this.engaged,
      // the cap pushed away from the operator reads -y, pressed down +z
      move: [n(x), -n(y), -n(z)],
      stamp: this.stamp,
      presses,
    };
  }

  /** The teaching loop let go (B, a refusal): the next left press engages again. */
  disengage() {
    this.engaged = false;
  }
}
