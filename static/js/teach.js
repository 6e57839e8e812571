// Teaching with a device from the page: the gamepad, the SpaceMouse and the keyboard drive
// the same scaled haptic path as the 3-D view's gizmo (POST /api/teach/grab, move,
// release), under the same control lease (this page's seat, sent as X-Studio-Seat).
//
// Every SEND_MS the loop reads the devices and integrates a virtual handle [m] from
// their velocity (full deflection: `speed`, default 50 mm/s; fine: a fifth). Engaging
// (RB held, the SpaceMouse's left button, a move key) grabs: the server anchors the
// handle to the TCP target, and every move sets
//   target = target_at_hold + scale * (handle - handle_at_hold).
// Letting go releases (the clutch: the handle may then go anywhere without moving the
// robot). One request is in flight at a time (a move waits for the reply of the last,
// so a slow reply never queues stale positions). An input does not wait for the next
// pass: the SpaceMouse's reports and the keys run one at once, and so does a change of
// the gamepad (which has no events: its timestamp is watched every PAD_WATCH_MS), as
// does a reply that ends a pass missed while it was in flight; at most one send every
// MIN_GAP_MS (a tick of the simulation: a target sent faster would wait for it anyway).
// The replies carry the force that the rumble and the meter follow; latency figures:
// `stats()` (`lfd-studio bench teach` reads them). A page holds control while a device
// is engaged or it records (and gives it back then; a page that vanished loses it the
// server's lease time, 5 s, after its last request).

import { api, ApiError } from "./api.js";
import { findGamepad, GamepadDevice, KeyboardDevice } from "./devices.js";
import { Rumble } from "./rumble.js";
import { SpaceMouseDevice } from "./spacemouse.js";
import { state } from "./state.js";

/** The send interval of the handle moves [ms] (50 updates a second). */
export const SEND_MS = 20;
/** The handle's speed at full deflection [m/s] (the page's setting "speed mm/s"). */
export const SPEED = 0.05;
/** The haptic scale's steps (the same as the 3-D view's slider). */
export const SCALE_STEP = 0.05, SCALE_MIN = 0.05, SCALE_MAX = 5.0;
/** The least time between two sends [ms] (a pass run early waits for it). */
export const MIN_GAP_MS = 10;
/** How often the gamepad is looked at for a change between two passes [ms]. */
const PAD_WATCH_MS = 4;
/** How often the live state is read while nothing is engaged [ms]. */
const IDLE_POLL_MS = 200;

const stepScale = (s, dir) =>
  Math.min(SCALE_MAX, Math.max(SCALE_MIN, Math.round(s / SCALE_STEP + dir) * SCALE_STEP));

const pct = (a, q) => (a.length ? [...a].sort((x, y) => x - y)[Math.min(a.length - 1, Math.floor(q * a.length))] : null);

export class Teacher {
  constructor({ onChange } = {}) {
    this.seat = (crypto.randomUUID ? crypto.randomUUID() : `${Date.now()}-${Math.random()}`.replace(/\./g, ""))
      .replace(/[^A-Za-z0-9-]/g, "").slice(0, 36);
    this.gamepad = new GamepadDevice();
    this.keyboard = new KeyboardDevice();
    this.spacemouse = new SpaceMouseDevice();
    this.rumble = new Rumble(() => this.gamepad.actuator);
    this.keyboard.onInput = this.spacemouse.onInput = () => this.kick();
    this.missed = false; // a pass found a request in flight: run one when it ends
    this.early = null; // the timer of a pass run early
    this.padStamp = null; // the gamepad's timestamp at the last look
    this.onChange = onChange || (() => {});
    this.speed = SPEED;
    this.handle = [0, 0, 0];
    this.engagedBy = null; // the device kind holding the handle, or null
    this.held = false; // the server holds the handle for us
    this.blocked = new Set(); // devices refused or let go: wait until they disengage
    this.live = { scale: 1, force_magnitude: 0, force_fraction: 0, force_level: "ok", latch: false };
    this.control = { holder: null, yours: false };
    this.recording = null;
    this.error = null;
    this.busy = false;
    this.ops = [];
    this.last = performance.now();
    this.heldMove = [0, 0, 0]; // the engaged device's deflection at the last pass
    this.lastSent = 0;
    this.lastPoll = 0;
    this.sentStamp = 0;
    this.moves = 0;
    this.latency = { readToReply: [], inputToTarget: [], ticks: [] };
    this.runPhase = null;
  }

  headers() {
    return { "X-Studio-Seat": this.seat };
  }

  start() {
    setInterval(() => this.tick(), SEND_MS);
    setInterval(() => this.watchPad(), PAD_WATCH_MS);
  }

  /** A pass at once when the gamepad's input changed (its timestamp moved). */
  watchPad() {
    const pad = findGamepad();
    const stamp = pad ? pad.timestamp : null;
    if (stamp === this.padStamp) return;
    this.padStamp = stamp;
    if (stamp !== null) this.kick();
  }

  /** One pass of the loop: read the devices, integrate the handle, send what is due. */
  tick() {
    const now = performance.now();
    // a held device moves the handle by its speed times the time held, also across a
    // late pass (a busy machine); a longer gap (a tab that slept) is not motion
    const dt = Math.min(0.5, (now - this.last) / 1000);
    this.last = now;
    const frames = [this.spacemouse.read(now), this.gamepad.read(now), this.keyboard.read(now)];
    for (const f of frames) {
      if (!f.engage) this.blocked.delete(f.kind);
      for (const p of f.presses) this.press(p, f);
    }
    const active = frames.find((f) => f.kind === this.engagedBy && f.engage && !this.blocked.has(f.kind))
      || frames.find((f) => f.engage && !this.blocked.has(f.kind));
    if (active && this.engagedBy === null) this.engage(active.kind);
    else if (!active && this.engagedBy !== null) this.disengage();
    if (active && this.engagedBy !== null) { // from the engagement on (the grab anchors there)
      // a deflection that changed within this pass (its stamp) counts from that moment:
      // the one held before it until then, the new one after (a late pass neither
      // credits a new deflection with the time before it nor drops the old one's)
      const changed = active.stamp > now - 1000 * dt && active.stamp <= now;
      const after = changed ? (now - active.stamp) / 1000 : dt;
      const v = this.speed;
      for (let i = 0; i < 3; i++) {
        this.handle[i] += v * (active.move[i] * after + this.heldMove[i] * (dt - after));
      }
      this.heldMove = active.move.slice();
    } else this.heldMove = [0, 0, 0];
    this.frames = frames;
    this.rumble.update(this.held, this.live.force_fraction, now);
    if (this.busy) this.missed = true;
    else if (now - this.lastSent < MIN_GAP_MS) this.kick(); // too soon: once the gap allows
    else this.send(now, active);
  }

  /** Run a pass now (an input came, a reply ended a wait), or once MIN_GAP_MS allows. */
  kick() {
    if (this.busy) {
      this.missed = true;
      return;
    }
    if (this.early !== null) return;
    const wait = this.lastSent + MIN_GAP_MS - performance.now();
    this.early = setTimeout(() => {
      this.early = null;
      if (this.busy) this.missed = true;
      else this.tick();
    }, Math.max(0, wait));
  }

  press(p, frame) {
    if (p === "release") {
      this.blocked.add(frame.kind);
      if (frame.kind === "spacemouse") this.spacemouse.disengage();
      if (this.engagedBy === frame.kind) this.disengage();
    } else if (p === "record") this.ops.push(() => this.toggleRecording(frame.kind));
    else if (p === "scaleUp" || p === "scaleDown") {
      this.ops.push(() => this.setScale(stepScale(this.live.scale, p === "scaleUp" ? 1 : -1)));
    }
  }

  engage(kind) {
    this.engagedBy = kind;
    const anchor = this.handle.slice(); // the handle at the engagement
    this.ops.push(async () => {
      if (this.engagedBy !== kind) return;
      await this.takeControl(); // free, or ours already (renewed); 409 names the holder
      this.apply(await api("/api/teach/grab", { json: { handle: anchor }, headers: this.headers() }));
      this.held = this.engagedBy === kind;
    });
    this.onChange();
  }

  disengage() {
    const wasHeld = this.held || this.engagedBy !== null;
    this.engagedBy = null;
    this.held = false;
    if (wasHeld) this.ops.push(async () => {
      if (this.engagedBy !== null || !this.control.yours) return;
      this.apply(await api("/api/teach/release", { method: "POST", headers: this.headers() }));
      if (!this.recording) await this.giveBack(); // the next teacher may take it (not while recording)
    });
    this.onChange();
  }

  async giveBack() {
    this.control = await api("/api/teach/control", { method: "DELETE", headers: this.headers() });
  }

  async takeControl() {
    this.control = await api("/api/teach/control", { json: { seat: this.seat, name: `page ${this.seat.slice(0, 4)}` } });
  }

  /** Send the next queued operation, else the handle move (or a lease renewal, a poll). */
  send(now, active) {
    let job = null;
    if (this.ops.length) job = this.ops.shift();
    else if (this.held && active) job = () => this.move(now, active);
    else if (!this.held && now - this.lastPoll >= IDLE_POLL_MS) job = () => this.poll();
    if (!job) return;
    this.busy = true;
    this.lastSent = now;
    Promise.resolve()
      .then(job)
      .then(() => { if (!this.blocked.size) this.error = null; }) // a refusal shows while held
      .catch((err) => this.fail(err))
      .finally(() => {
        this.busy = false;
        this.onChange();
        if (this.missed) {
          this.missed = false;
          this.kick();
        }
      });
  }

  async move(tRead, frame) {
    const body = { handle: this.handle.slice() };
    const fresh = frame.stamp > this.sentStamp ? frame.stamp : null;
    this.sentStamp = Math.max(this.sentStamp, frame.stamp);
    const r = await api("/api/teach/move", { json: body, headers: this.headers() });
    const tReply = performance.now();
    this.moves += 1;
    this.apply(r);
    const lat = this.latency;
    lat.readToReply.push(tReply - tRead);
    if (fresh !== null && tReply - fresh < 1000) lat.inputToTarget.push(tReply - fresh);
    if (r.handle_to_target_ticks !== null) lat.ticks.push(r.handle_to_target_ticks);
    for (const a of Object.values(lat)) if (a.length > 2000) a.splice(0, a.length - 2000);
  }

  async poll() {
    this.lastPoll = performance.now();
    const s = await api("/api/state");
    this.recording = s.recording;
    const phase = s.run ? s.run.phase : null;
    if (phase === "hold" && this.runPhase !== "hold") this.rumble.pulse(); // a stop
    this.runPhase = phase;
    this.apply(s);
    if (this.recording && this.control.yours) await this.takeControl(); // keep it while recording
    else this.control = await api("/api/teach/control", { headers: this.headers() });
  }

  /** A reply's force and latch: the meter, and the pulses at the click and the warning. */
  apply(r) {
    const prev = this.live;
    if (r.latch && !prev.latch) {
      this.latchAt = performance.now();
      this.rumble.pulse(); // the click
    }
    else if (r.force_level === "limit" && prev.force_level !== "limit") this.rumble.pulse();
    this.live = { ...prev, ...r };
    if (r.held === false && this.held) this.held = false; // released by the server (a reset)
  }

  async setScale(scale) {
    await this.takeControl();
    this.apply(await api("/api/teach/scale", { method: "PUT", json: { scale }, headers: this.headers() }));
    if (this.engagedBy === null && !this.recording) await this.giveBack();
  }

  async toggleRecording(kind) {
    await this.takeControl();
    if (this.recording) {
      const demo = await api("/api/recordings/stop", { method: "POST", headers: this.headers() });
      this.recording = null;
      this.lastDemo = demo;
      if (this.engagedBy === null) await this.giveBack();
      window.dispatchEvent(new CustomEvent("lfd-recorded", { detail: demo }));
    } else {
      const rec = await api("/api/recordings/start", { json: { session: state.session, source: kind }, headers: this.headers() });
      this.recording = { demo_id: rec.id };
    }
  }

  fail(err) {
    this.error = err;
    if (err instanceof ApiError && err.status === 409) {
      // refused: not ours (another page holds control), a run, or released meanwhile
      if (this.engagedBy) this.blocked.add(this.engagedBy);
      if (this.engagedBy === "spacemouse") this.spacemouse.disengage();
      this.engagedBy = null;
      this.held = false;
      api("/api/teach/control", { headers: this.headers() }).then((c) => { this.control = c; }).catch(() => {});
    }
  }

  /** Nothing queued or in flight (the server has seen every operation so far). */
  settled() {
    return !this.busy && this.ops.length === 0;
  }

  /** Latency figures [ms]: device read to reply, device input to TCP target, ticks. */
  stats() {
    const l = this.latency;
    const fig = (a) => ({ count: a.length, median: pct(a, 0.5), p95: pct(a, 0.95), max: a.length ? Math.max(...a) : null });
    return {
      send_ms: SEND_MS, moves: this.moves, read_to_reply_ms: fig(l.readToReply),
      input_to_target_ms: fig(l.inputToTarget), handle_to_target_ticks: fig(l.ticks),
    };
  }
}
