// Execute panel: run a model under a disturbance (admittance on/off, real time or
// headless), live progress, outcome, events and force plots from the run's traces.

import { api, poll, qs } from "./api.js";
import { LineChart, forceSeries } from "./charts.js";
import { $, guarded, h, num, progressBar, showError, when, yesNo } from "./dom.js";
import { insideBadge, taughtText } from "./poses.js";
import { emit, on, state } from "./state.js";

let watching = null; // AbortController of the run being polled
let activeRun = null;
let charts = []; // the shown run's force and depth charts

const EVENT_COLORS = { disturbance: "#8a5cc2", classification: "#999", success: "#2e9e5b", stop: "#d1495b", aborted: "#d1495b" };

function modelOptions() {
  const sel = $("#run-model");
  const ready = state.models.filter((m) => m.status === "ready");
  sel.replaceChildren(...ready.map((m) => h("option", { value: m.id, selected: m.id === state.modelId }, `#${m.id} (${m.demo_ids.length} demos)`)));
  if (!ready.length) sel.append(h("option", { value: "" }, "no ready model: learn one first"));
  poseNote();
}

/** Where the chosen model was taught and whether the live jack lies inside that range. */
function poseNote() {
  const note = $("#run-pose");
  const m = state.models.find((x) => x.id === Number($("#run-model").value));
  if (!m || !m.poses) {
    note.hidden = true;
    return;
  }
  const p = m.poses;
  note.replaceChildren(`Model #${m.id}: ${p.task_parameterised ? "task-parameterised, " : ""}${taughtText(p)}`, insideBadge(p));
  note.hidden = false;
}

function disturbance() {
  const kind = document.querySelector('input[name="dist"]:checked').value;
  if (kind === "vibration") return { kind, amplitude_mm: Number($("#vib-amp").value), frequency_hz: Number($("#vib-freq").value) };
  if (kind === "shift") return { kind, shift_mm: Number($("#shift-mm").value) };
  return { kind: "none" };
}

/** "vibration 1 mm 1 Hz" from a run's params.disturbance. */
export function describeDisturbance(d) {
  if (!d || d.kind === "none") return "none";
  if (d.kind === "vibration") return `vibration ${d.amplitude_mm} mm ${d.frequency_hz} Hz`;
  return `shift ${d.shift_mm} mm`;
}

async function execute(event) {
  event.preventDefault();
  const btn = $("#run-btn");
  btn.disabled = true; // until the run ends (watch) or the API refuses it
  const id = Number($("#run-model").value);
  const body = {
    model_id: id || null,
    session: state.session,
    disturbance: disturbance(),
    admittance: $("#run-admittance").checked,
    realtime: $("#run-realtime").checked,
  };
  if ($("#run-keep").checked) body.keep_disturbance = true;
  const run = await guarded(null, $("#runs-error"), () => api("/api/runs", { json: body }));
  if (run) watch(run.id);
  else btn.disabled = false;
}

async function watch(runId) {
  if (watching) watching.abort();
  const ctl = new AbortController();
  watching = ctl;
  activeRun = runId;
  const view = $("#run-view");
  const bar = progressBar();
  const live = h("div", { class: "live" });
  view.replaceChildren(h("div", { class: "detail-head" }, h("h3", {}, `Run #${runId}`), h("span", { class: "muted", id: "run-status" }, "queued")), h("div", { class: "job" }, bar.el), live);
  view.hidden = false;
  const stop = $("#run-stop");
  stop.hidden = false;
  $("#run-btn").disabled = true;
  try {
    const info = await poll(
      () => api(`/api/runs/${runId}?traces=false`, { signal: ctl.signal }),
      (r) => !r.active,
      (r) => {
        $("#run-status").textContent = r.status;
        bar.set(r.progress, `${r.live?.phase ? `${r.live.phase} ` : ""}${Math.round(100 * r.progress)} %`);
        live.replaceChildren(...liveFacts(r));
      },
      { periodMs: 400, signal: ctl.signal },
    );
    stop.hidden = true;
    activeRun = null;
    await showRun(info.id, ctl.signal);
    loadRuns();
  } catch (err) {
    if (err.name !== "AbortError") showError($("#runs-error"), err);
  } finally {
    if (watching === ctl) {
      watching = null;
      activeRun = null;
      stop.hidden = true;
      $("#run-btn").disabled = false;
    }
  }
}

function liveFacts(r) {
  const l = r.live;
  if (!l) return [];
  const facts = [["phase", l.phase || "–"]];
  if (l.classification !== undefined) facts.push(["classification", l.classification]);
  if (l.state) facts.push(["force state S", l.state.join(" ")]);
  if (l.rc) facts.push(["R_c", l.rc.map((v) => num(v, 2)).join(" ")]);
  if (l.amplitude_m) facts.push(["amplitude [mm]", l.amplitude_m.map((v) => num(v * 1e3, 2)).join(" ")]);
  if (l.frequency_hz) facts.push(["frequency [Hz]", l.frequency_hz.map((v) => num(v, 2)).join(" ")]);
  return facts.map(([k, v]) => h("span", { class: "fact" }, h("span", { class: "muted" }, `${k} `), v));
}

async function showRun(runId, signal) {
  const r = await api(`/api/runs/${runId}`, { signal });
  const view = $("#run-view");
  const o = r.outcome || {};
  const params = r.params || {};
  const badge = h("span", { class: `badge ${r.status}`, id: "run-outcome" }, r.status === "succeeded" ? "success" : r.status);
  const head = h("div", { class: "detail-head" }, h("h3", {}, `Run #${r.id}`), badge,
    h("span", { class: "muted" }, `model #${r.model_id}, ${describeDisturbance(params.disturbance)}, ${params.admittance === false ? "impedance only" : "admittance"}${params.realtime === false ? ", headless" : ""}`));
  const parts = [head];
  if (o.error) parts.push(h("p", { class: "error-inline" }, o.error));
  if (o.reason && !o.error) parts.push(h("p", { class: "muted" }, o.reason));
  if (o.outcome) parts.push(outcomeFacts(o));
  parts.push(eventsList(r.events || []));
  view.replaceChildren(...parts);
  view.hidden = false;
  if (r.traces && r.traces.t && r.traces.t.length) plots(view, r.traces, r.events || []);
}

function outcomeFacts(o) {
  const avg = o.avg_force_n || [];
  const rows = [
    ["success", yesNo(o.success)],
    ["stopped", o.stopped ? h("span", { class: "no" }, `yes${o.stop_s != null ? ` at ${num(o.stop_s, 2)} s` : ""}`) : "no"],
    ["peak |F|", `${num(o.peak_force_n, 2)} N`],
    ["average F (x, y, z)", `${avg.map((v) => num(v, 2)).join(", ")} N`],
    ["classification", o.classification ?? "–"],
    ["amplitude estimate", o.amplitude_estimate_m != null ? `${num(o.amplitude_estimate_m * 1e3, 2)} mm` : "–"],
    ["frequency estimate", o.frequency_estimate_hz != null ? `${num(o.frequency_estimate_hz, 2)} Hz` : "–"],
    ["final depth", o.final_depth_m != null ? `${num(o.final_depth_m * 1e3, 2)} mm` : "–"],
    ["latch", o.latch != null ? yesNo(o.latch) : "–"],
    ["duration", `${num(o.duration_s, 2)} s`],
  ];
  return h("dl", { class: "facts" }, rows.map(([k, v]) => [h("dt", {}, k), h("dd", {}, v)]).flat());
}

function eventsList(events) {
  if (!events.length) return h("p", { class: "muted" }, "No events.");
  return h(
    "details",
    { class: "events", open: events.length <= 8 },
    h("summary", {}, `Events (${events.length})`),
    h("ol", { id: "run-events" }, events.map((e) => h("li", {}, h("span", { class: "t" }, `${num(e.t, 2)} s`), h("span", { class: `kind ${e.kind}` }, e.kind), " ", e.reason))),
  );
}

function plots(view, tr, events) {
  const markers = events.filter((e) => e.kind !== "classification").map((e) => ({ x: e.t, label: e.kind, color: EVENT_COLORS[e.kind] || "#777" }));
  const f = h("div", { id: "run-force-plot" });
  const p = h("div", { id: "run-depth-plot" });
  view.append(
    h("div", { class: "plot-box" }, h("div", { class: "plot-title" }, h("span", {}, "Force on the plug: measured (solid) and expected (dashed), 100 Hz traces")), f),
    h("div", { class: "plot-box" }, h("div", { class: "plot-title" }, h("span", {}, "Insertion depth and fixture offset")), p),
  );
  for (const c of charts) c.destroy();
  const force = new LineChart(f, { height: 220, ylabel: "force [N]" });
  force.set({ x: tr.t, series: [...forceSeries(tr.force), ...forceSeries(tr.expected_force, { suffix: " exp", dash: [4, 3], width: 1 })], markers });
  const depth = new LineChart(p, { height: 150, ylabel: "[mm]" });
  depth.set({
    x: tr.t,
    series: [
      { label: "depth", color: "#333", y: tr.depth.map((v) => v * 1e3) },
      { label: "fixture Y", color: "#8a5cc2", y: tr.fixture.map((v) => v * 1e3) },
    ],
    markers,
  });
  charts = [force, depth];
}

export async function loadRuns() {
  try {
    const runs = await api(`/api/runs${qs({ session: state.session })}`);
    const rows = runs.slice().reverse().map((r) => {
      const tr = h(
        "tr",
        { dataset: { id: r.id }, title: "click to show this run" },
        h("td", {}, `#${r.id}`),
        h("td", {}, when(r.started || r.created)),
        h("td", {}, r.model_id ? `#${r.model_id}` : "–"),
        h("td", {}, describeDisturbance(r.params?.disturbance)),
        h("td", {}, r.params?.admittance === false ? "impedance" : "admittance"),
        h("td", {}, h("span", { class: `status ${r.status}` }, r.status)),
        h("td", { class: "num" }, num(r.outcome?.peak_force_n, 2)),
      );
      tr.addEventListener("click", () => (r.active ? watch(r.id) : guarded(null, $("#runs-error"), () => showRun(r.id))));
      return tr;
    });
    $("#runs-table tbody").replaceChildren(...rows);
    $("#runs-count").textContent = `(${runs.length})`;
    const active = runs.find((r) => r.active);
    if (active && activeRun !== active.id) watch(active.id);
    else if (!active && !watching && $("#run-view").hidden && runs.length) showRun(runs[runs.length - 1].id).catch((err) => showError($("#runs-error"), err));
    emit("runs", runs);
  } catch (err) {
    showError($("#runs-error"), err);
  }
}

export function initRuns() {
  $("#run-form").addEventListener("submit", execute);
  $("#run-stop").addEventListener("click", () =>
    guarded($("#run-stop"), $("#runs-error"), () => activeRun && api(`/api/runs/${activeRun}/stop`, { method: "POST" })),
  );
  $("#run-model").addEventListener("change", (e) => {
    state.modelId = Number(e.target.value) || null;
    poseNote();
    emit("model-chosen", state.modelId);
  });
  // typing in a disturbance's fields chooses that disturbance
  for (const [input, kind] of [["#vib-amp", "vibration"], ["#vib-freq", "vibration"], ["#shift-mm", "shift"]]) {
    $(input).addEventListener("focus", () => {
      document.querySelector(`input[name="dist"][value="${kind}"]`).checked = true;
    });
  }
  on("models", modelOptions);
  on("model-selected", modelOptions);
  on("session", () => {
    if (watching) watching.abort();
    $("#run-view").hidden = true;
    loadRuns();
  });
}
