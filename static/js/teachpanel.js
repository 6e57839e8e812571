// The "Teach with a device" panel: which device is connected and engaged, who holds
// control, the live scale (a slider with the 3-D view's steps), the force meter the
// rumble follows, the SpaceMouse's connect button and the mapping's help card.
// The loop itself is teach.js; `window.lfdTeach` is its Teacher (figures: stats()).

import { $, h, num, showError } from "./dom.js";
import { loadDemos } from "./demos.js";
import { hidAvailable } from "./spacemouse.js";
import { SCALE_MAX, SCALE_MIN, SCALE_STEP, Teacher } from "./teach.js";

let teacher = null;

/** The page's Teacher (created on first use; its seat names this page). */
export function getTeacher() {
  if (!teacher) teacher = new Teacher({ onChange: render });
  return teacher;
}

const DEVICE_NAMES = { gamepad: "gamepad", spacemouse: "SpaceMouse", keyboard: "keyboard" };

function deviceLine(t) {
  const frames = t.frames || [];
  return frames.map((f) => {
    const engaged = t.engagedBy === f.kind && t.held;
    const label = f.kind === "keyboard" ? "keyboard" : f.connected ? `${DEVICE_NAMES[f.kind]}: ${f.name}` : `${DEVICE_NAMES[f.kind]}: none`;
    return h("span", {
      class: `device ${f.connected ? "on" : "off"}${engaged ? " engaged" : ""}`,
      dataset: { kind: f.kind, connected: f.connected ? "1" : "0", engaged: engaged ? "1" : "0" },
    }, label, engaged ? " · engaged" : "");
  });
}

let lastDraw = 0;

function render() {
  const t = teacher;
  const now = performance.now();
  if (!t || now - lastDraw < 100) return; // 10 redraws a second at most
  lastDraw = now;
  $("#teach-devices").replaceChildren(...deviceLine(t));
  const who = t.control.holder;
  $("#teach-control").textContent = t.control.yours ? "control: this page" : who ? `control: ${who} (you watch)` : "control: free";
  $("#teach-control").dataset.yours = t.control.yours ? "1" : "0";
  const scale = Number(t.live.scale) || 1;
  $("#teach-scale-value").textContent = `×${num(scale, 2)}`;
  if (document.activeElement !== $("#teach-scale")) $("#teach-scale").value = String(scale);
  const f = Math.max(0, Math.min(1, Number(t.live.force_fraction) || 0));
  const fill = $("#teach-force-fill");
  fill.style.width = `${(100 * f).toFixed(1)}%`;
  fill.className = `meter-fill ${t.live.force_level || "ok"}`;
  $("#teach-force").textContent = `${num(t.live.force_magnitude, 1)} N${t.live.latch ? " · latched" : ""}`;
  $("#teach-record").textContent = t.recording ? "● recording" : "";
  showError($("#teach-error"), t.error);
}

export function initTeach() {
  const t = getTeacher();
  window.lfdTeach = t;
  const slider = $("#teach-scale");
  Object.assign(slider, { min: String(SCALE_MIN), max: String(SCALE_MAX), step: String(SCALE_STEP) });
  slider.addEventListener("change", () => t.ops.push(() => t.setScale(Number(slider.value))));
  $("#teach-speed").addEventListener("change", (e) => {
    const mm = Number(e.target.value);
    if (mm > 0 && mm <= 200) t.speed = mm / 1000;
  });
  const connect = $("#hid-connect");
  connect.hidden = !hidAvailable();
  connect.addEventListener("click", async () => {
    try {
      if (await t.spacemouse.connect()) connect.textContent = "SpaceMouse connected";
    } catch (err) {
      showError($("#teach-error"), err);
    }
  });
  window.addEventListener("lfd-recorded", () => loadDemos());
  t.start();
}
