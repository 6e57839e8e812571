// The live jack (fixture): its pose panel (x, y, yaw fields with the allowed range, Apply,
// Default), the pose and the disturbance in the top bar, and the stop button there.
// GET /api/fixture is read with every health poll; a changed pose emits "fixture".

import { api } from "./api.js";
import { $, guarded, num, showError } from "./dom.js";
import { emit, state } from "./state.js";

const FIELDS = [
  ["x_mm", "#pose-x"],
  ["y_mm", "#pose-y"],
  ["yaw_deg", "#pose-yaw"],
];
let dirty = false; // the fields hold what the user typed, not the live pose
let lastKey = null;

const signed = (v, d = 1) => `${v >= 0 ? "+" : "−"}${num(Math.abs(v), d)}`;

/** "x +20.0 mm, y −15.0 mm, yaw +10.0°" of a pose in mm/deg. */
export function poseText(p) {
  return `x ${signed(p.x_mm)} mm, y ${signed(p.y_mm)} mm, yaw ${signed(p.yaw_deg)}°`;
}

/** Why the jack cannot move now (simulation mode from /api/health), or null. */
function busy(mode) {
  if (mode === "running") return "A run is executing: the jack moves again when it ends.";
  if (mode === "recording") return "A recording is under way: stop it before moving the jack.";
  return null;
}

/** Read the live fixture and redraw the top bar and the pose panel; `mode` is the
 * simulation's mode ("running", "recording", ...) from the health poll. */
export async function refreshFixture(mode) {
  let fx;
  try {
    fx = await api("/api/fixture");
  } catch {
    return;
  }
  state.fixture = fx;
  topBar(fx);
  panel(fx, mode);
  const key = `${fx.x_mm},${fx.y_mm},${fx.yaw_deg}`;
  if (lastKey !== null && key !== lastKey) emit("fixture", fx);
  lastKey = key;
}

function topBar(fx) {
  let text = "fixture: at rest";
  if (fx.kind === "vibration") {
    text = `fixture: vibrating ${num(fx.amplitude_mm, 1)} mm at ${num(fx.frequency_hz, 2)} Hz`;
    if (fx.stops_at !== null) text += " · stopping at its next zero crossing";
    else if (fx.kept) text += " · kept after the run";
  } else if (fx.kind === "shift") {
    text = `fixture: shifted ${fx.shift_mm >= 0 ? "+" : ""}${num(fx.shift_mm, 1)} mm${fx.moving ? " (moving)" : " (held; Reset cell moves it home)"}`;
  }
  const box = $("#fixture");
  $("#fixture-text").textContent = text;
  const pose = $("#fixture-pose");
  pose.textContent = fx.default ? "jack: default pose" : `jack: ${poseText(fx)}`;
  pose.classList.toggle("moved", !fx.default);
  box.dataset.kind = fx.kind;
  box.classList.toggle("moving", fx.moving);
  box.hidden = false;
  $("#fixture-stop").hidden = !(fx.kind === "vibration" && fx.stops_at === null);
}

function panel(fx, mode) {
  const r = fx.range || {};
  $("#pose-range").textContent = `allowed: x and y within ±${num(r.x_mm, 0)} mm, yaw within ±${num(r.yaw_deg, 0)}° of the default pose`;
  for (const [key, sel] of FIELDS) {
    const input = $(sel);
    const lim = key === "yaw_deg" ? r.yaw_deg : r[key];
    if (lim !== undefined) {
      input.min = String(-lim);
      input.max = String(lim);
    }
    if (!dirty && document.activeElement !== input) input.value = num(fx[key], 1);
  }
  $("#pose-live").textContent = fx.default ? "The jack stands at its default pose." : `The jack stands at ${poseText(fx)}.`;
  const why = busy(mode);
  $("#pose-fields").disabled = Boolean(why);
  const note = $("#pose-busy");
  note.textContent = why || "";
  note.hidden = !why;
}

/** The body PUT /api/fixture gets: the typed numbers (an empty field is sent as null,
 * so that the API names it). */
function typedPose() {
  const body = {};
  for (const [key, sel] of FIELDS) {
    const v = $(sel).value.trim();
    body[key] = v === "" ? null : Number(v);
  }
  return body;
}

async function move(body, button) {
  await guarded(button, $("#pose-error"), async () => {
    const fx = await api("/api/fixture", { method: "PUT", json: body });
    dirty = false;
    state.fixture = fx;
    await refreshFixture(null);
  });
}

async function stopDisturbance(event) {
  await guarded(event.target, $("#session-error"), async () => {
    await api("/api/fixture/stop", { method: "POST" });
    await refreshFixture(null);
  });
}

export function initFixture() {
  $("#pose-form").addEventListener("submit", (e) => {
    e.preventDefault();
    move(typedPose(), $("#pose-apply"));
  });
  $("#pose-default").addEventListener("click", (e) => {
    for (const [, sel] of FIELDS) $(sel).value = "0.0";
    move({ x_mm: 0, y_mm: 0, yaw_deg: 0 }, e.target);
  });
  for (const [, sel] of FIELDS) $(sel).addEventListener("input", () => {
    dirty = true;
    showError($("#pose-error"), null);
  });
  $("#fixture-stop").addEventListener("click", stopDisturbance);
}
