// Demonstrations panel: table, selection (for learning), force plot, download, import,
// delete and scripted synthesis.

import { ApiError, api, poll, qs } from "./api.js";
import { LineChart, forceSeries } from "./charts.js";
import { $, confirmButton, guarded, h, num, progressBar, showError, yesNo } from "./dom.js";
import { emit, on, state } from "./state.js";

const selected = new Set();
const dataCache = new Map();
let plotted = null;
let plot = null;

const CONTENT_TYPES = { json: "application/json", csv: "text/csv", npz: "application/octet-stream" };

/** Ids of the selected demonstrations, in table order. */
export function selectedDemoIds() {
  return state.demos.filter((d) => selected.has(d.id)).map((d) => d.id);
}

export async function loadDemos() {
  const errors = $("#demos-error");
  try {
    state.demos = await api(`/api/demos${qs({ session: state.session })}`);
  } catch (err) {
    state.demos = [];
    showError(errors, err);
  }
  const ids = new Set(state.demos.map((d) => d.id));
  for (const id of [...selected]) if (!ids.has(id)) selected.delete(id);
  if (plotted !== null && !ids.has(plotted)) {
    plotted = null;
    $("#demo-plot-box").hidden = true;
  }
  render();
  emit("demos", state.demos);
}

function render() {
  const body = $("#demos-table tbody");
  body.replaceChildren(...state.demos.map(row));
  $("#demos-count").textContent = state.demos.length ? `(${state.demos.length})` : "";
  $("#demos-empty").hidden = state.demos.length > 0;
  $("#demos-table").hidden = state.demos.length === 0;
  const all = $("#demos-all");
  all.checked = state.demos.length > 0 && selected.size === state.demos.length;
  all.indeterminate = selected.size > 0 && selected.size < state.demos.length;
  emit("selection", selectedDemoIds());
}

function row(d) {
  const box = h("input", { type: "checkbox", "aria-label": `select ${d.name}`, checked: selected.has(d.id) });
  box.addEventListener("click", (e) => e.stopPropagation());
  box.addEventListener("change", () => {
    if (box.checked) selected.add(d.id);
    else selected.delete(d.id);
    render();
  });
  const status = d.recording ? "recording" : d.complete ? "yes" : d.recovered ? "incomplete (recovered)" : "incomplete";
  const tr = h(
    "tr",
    { dataset: { id: d.id }, class: d.id === plotted ? "current" : null, title: "click to plot its force" },
    h("td", { class: "sel" }, box),
    h("td", { class: "name" }, d.name, h("span", { class: "muted id" }, ` #${d.id}`)),
    h("td", { class: "num" }, num(d.duration_s, 2)),
    h("td", { class: "num" }, d.samples),
    h("td", {}, yesNo(d.success)),
    h("td", { class: "num" }, num(d.peak_force_n, 2)),
    h("td", {}, h("span", { class: d.complete ? "yes" : "warn" }, status)),
    h(
      "td",
      { class: "links" },
      h("a", { href: `/api/demos/${d.id}/data?format=csv`, download: `demo_${d.id}.csv`, onclick: (e) => e.stopPropagation() }, "CSV"),
      " ",
      h("a", { href: `/api/demos/${d.id}/data?format=npz`, download: `demo_${d.id}.npz`, onclick: (e) => e.stopPropagation() }, "NPZ"),
    ),
    h("td", {}, deleteButton(d)),
  );
  tr.addEventListener("click", () => plotDemo(d.id));
  return tr;
}

function deleteButton(d) {
  const btn = confirmButton("Delete", "Confirm", async () => {
    await guarded(btn, $("#demos-error"), async () => {
      await api(`/api/demos/${d.id}`, { method: "DELETE" });
      selected.delete(d.id);
      dataCache.delete(d.id);
      await loadDemos();
    });
  }, { "aria-label": `delete ${d.name}` });
  btn.addEventListener("click", (e) => e.stopPropagation());
  return btn;
}

async function plotDemo(id) {
  plotted = id;
  for (const tr of document.querySelectorAll("#demos-table tbody tr")) tr.classList.toggle("current", Number(tr.dataset.id) === id);
  const d = state.demos.find((x) => x.id === id);
  $("#demo-plot-box").hidden = false;
  $("#demo-plot-title").textContent = `Wrist force of ${d ? d.name : `#${id}`} (environment on the plug, base frame)`;
  plot = plot || new LineChart($("#demo-plot"), { height: 210, ylabel: "force [N]" });
  try {
    if (!dataCache.has(id)) dataCache.set(id, await api(`/api/demos/${id}/data?format=json`));
    if (plotted !== id) return;
    const { t, force } = dataCache.get(id).arrays;
    plot.set({ x: t, series: forceSeries(force) });
  } catch (err) {
    showError($("#demos-error"), err);
  }
}

async function importFile(file) {
  const ext = (file.name.split(".").pop() || "").toLowerCase();
  const type = CONTENT_TYPES[ext] || file.type || "application/octet-stream";
  const name = file.name.replace(/\.[^.]+$/, "").slice(0, 100) || null;
  const body = await file.arrayBuffer();
  const demo = await api(`/api/demos${qs({ session: state.session, name })}`, { body, type });
  await loadDemos();
  plotDemo(demo.id);
}

async function synthesize(event) {
  event.preventDefault();
  const btn = $("#synth-btn");
  const box = $("#synth-progress");
  await guarded(btn, $("#demos-error"), async () => {
    const body = { session: state.session, count: Number($("#synth-count").value), seed: Number($("#synth-seed").value) };
    const poses = parsePoses($("#synth-poses").value);
    if (poses) body.fixture_poses = poses;
    const job = await api("/api/demos/synthesize", { json: body });
    const bar = progressBar();
    box.replaceChildren(h("span", {}, "Synthesising"), bar.el);
    box.hidden = false;
    btn.disabled = true;
    try {
      const done = await poll(
        () => api(`/api/jobs/${job.id}`),
        (j) => !["queued", "running"].includes(j.status),
        (j) => bar.set(j.progress, `${j.stage || j.status}`),
      );
      if (done.status !== "done") throw new Error(done.error || `synthesis ${done.status}`);
    } finally {
      box.hidden = true;
      await loadDemos();
    }
  });
}

/**
 * The synthesis form's jack poses: "x,y,yaw; x,y,yaw" (mm, mm, deg) as
 * [{x_mm, y_mm, yaw_deg}, ...], or null when empty (the live pose). Numbers are sent as
 * typed, so the API names a value out of range.
 */
export function parsePoses(text) {
  const items = text.split(";").map((s) => s.trim()).filter(Boolean);
  if (!items.length) return null;
  return items.map((item, i) => {
    const v = item.split(",").map((s) => s.trim());
    if (v.length !== 3 || v.some((s) => s === "" || !Number.isFinite(Number(s)))) {
      throw new ApiError(0, "invalid_poses", `jack pose ${i + 1} (${JSON.stringify(item)}) must be three numbers x_mm,y_mm,yaw_deg; poses are separated by ';'`);
    }
    return { x_mm: Number(v[0]), y_mm: Number(v[1]), yaw_deg: Number(v[2]) };
  });
}

/** Next free seed: one past the largest seed in the session. */
function suggestSeed() {
  const seeds = state.demos.map((d) => d.seed).filter((s) => Number.isInteger(s));
  $("#synth-seed").value = seeds.length ? Math.max(...seeds) + 1 : 0;
}

export function initDemos() {
  $("#synth-form").addEventListener("submit", synthesize);
  $("#import-file").addEventListener("change", async (e) => {
    const input = e.target;
    const file = input.files && input.files[0];
    if (!file) return;
    await guarded(null, $("#demos-error"), () => importFile(file));
    input.value = "";
  });
  $("#demos-all").addEventListener("change", (e) => {
    if (e.target.checked) for (const d of state.demos) selected.add(d.id);
    else selected.clear();
    render();
  });
  on("session", () => {
    selected.clear();
    plotted = null;
    $("#demo-plot-box").hidden = true;
    loadDemos();
  });
  on("demos", suggestSeed);
}
