// Sweep panel: map the selected model's robustness over two axes (a grid), follow the
// sweep while it fills in, and draw two heatmaps: the outcome and the mean |FY|.

import { api, poll, qs } from "./api.js";
import { $, guarded, h, num, progressBar, showError } from "./dom.js";
import { on, state } from "./state.js";

const AXES = {
  amplitude_mm: ["vibration amplitude [mm]", 0.5, 2, 4],
  frequency_hz: ["vibration frequency [Hz]", 0.5, 2, 4],
  shift_mm: ["step shift [mm]", -4, 4, 5],
  k_adm_n_per_m: ["K_adm [N/m]", 50, 400, 4],
  rc: ["R_c", 0.3, 1.5, 4],
  rc_vibration: ["R_c on vibration", 0.2, 1, 4],
  force_limit_n: ["force limit [N]", 10, 40, 4],
  jack_x_mm: ["jack offset X [mm]", -30, 30, 5],
  jack_y_mm: ["jack offset Y [mm]", -30, 30, 5],
  jack_yaw_deg: ["jack yaw [deg]", -15, 15, 5],
};
const OUTCOME_COLOURS = { success: "#2e9d55", stopped: "#e39b25", failed: "#c8423b", error: "#888" };
let watching = null;

function axisPicker(id, chosen) {
  const d = AXES[chosen];
  return h("span", { class: "sweep-axis", style: "display:inline-flex;gap:0.2rem;align-items:center" },
    h("select", { id: `${id}-name`, "aria-label": `${id} axis`, onchange: (e) => pickDefaults(id, e.target.value) },
      ...Object.entries(AXES).map(([k, v]) => h("option", { value: k, selected: k === chosen }, v[0]))),
    h("input", { id: `${id}-min`, type: "number", value: d[1], step: "any", class: "w4", "aria-label": `${id} from` }),
    "–",
    h("input", { id: `${id}-max`, type: "number", value: d[2], step: "any", class: "w4", "aria-label": `${id} to` }),
    h("input", { id: `${id}-num`, type: "number", value: d[3], min: 1, step: 1, class: "w3", "aria-label": `${id} points` }),
  );
}

/** The chosen axis' default span (from, to, points) in its picker. */
function pickDefaults(id, name) {
  const [, lo, hi, n] = AXES[name];
  $(`#${id}-min`).value = lo;
  $(`#${id}-max`).value = hi;
  $(`#${id}-num`).value = n;
}

function gridAxis(id) {
  return [$(`#${id}-name`).value,
    { min: Number($(`#${id}-min`).value), max: Number($(`#${id}-max`).value), num: Number($(`#${id}-num`).value) }];
}

async function start(event) {
  event.preventDefault();
  await guarded($("#sweep-btn"), $("#sweep-error"), async () => {
    const [xn, xs] = gridAxis("sweep-x");
    const [yn, ys] = gridAxis("sweep-y");
    const sweep = await api("/api/sweeps", {
      json: { model_id: state.modelId, session: state.session, grid: { [xn]: xs, [yn]: ys },
        backend: $("#sweep-backend").value, start_s: Number($("#sweep-start").value) },
    });
    await follow(sweep.id);
  });
}

async function follow(id) {
  if (watching) watching.abort();
  const ctl = new AbortController();
  watching = ctl;
  const bar = progressBar();
  $("#sweep-progress").replaceChildren(h("span", {}, `Sweep #${id}`), bar.el,
    h("button", { type: "button", id: "sweep-stop", onclick: () => api(`/api/sweeps/${id}/stop`, { method: "POST" }).catch((e) => showError($("#sweep-error"), e)) }, "Stop"));
  $("#sweep-progress").hidden = false;
  try {
    const sweep = await poll(
      () => api(`/api/sweeps/${id}`, { signal: ctl.signal }),
      (s) => !s.active,
      (s) => { bar.set(s.progress, `${s.done}/${s.cases} cases`); show(s); },
      { periodMs: 800, signal: ctl.signal },
    );
    show(sweep);
  } catch (err) {
    if (err.name !== "AbortError") showError($("#sweep-error"), err);
  } finally {
    if (watching === ctl) {
      watching = null;
      $("#sweep-progress").hidden = true;
    }
  }
}

/** Cells of the grid over the sweep's first two axes: {xs, ys, cell(x, y) -> row}. */
function grid(sweep) {
  const [xa, ya] = sweep.axes;
  const values = (a) => (a === undefined ? [null] : [...new Set((sweep.design.grid || {})[a] || [])]);
  const xs = values(xa);
  const ys = values(ya);
  const rows = new Map((sweep.rows || []).map((r) => [`${r.params[xa]}|${ya === undefined ? null : r.params[ya]}`, r]));
  return { xa, ya, xs, ys, cell: (x, y) => rows.get(`${x}|${y}`) };
}

function fyColour(v, max) {
  const t = Math.max(0, Math.min(1, v / (max || 1)));
  return `hsl(${250 - 190 * t}, 70%, ${30 + 35 * t}%)`;
}

function heatmap(g, title, colour) {
  const cw = Math.max(26, Math.floor(360 / g.xs.length));
  const ch = Math.max(20, Math.floor(200 / g.ys.length));
  const left = 52, bottom = 30;
  const canvas = h("canvas", { width: left + cw * g.xs.length + 8, height: ch * g.ys.length + bottom + 18, class: "heatmap", style: "background:#fff;border:1px solid #ddd", "aria-label": title });
  const ctx = canvas.getContext("2d");
  ctx.font = "11px sans-serif";
  ctx.fillStyle = "#333";
  ctx.fillText(title, left, 12);
  g.ys.forEach((y, i) => {
    const top = 18 + (g.ys.length - 1 - i) * ch;
    ctx.fillStyle = "#333";
    ctx.fillText(y === null ? "" : num(y, 2), 2, top + ch / 2 + 4);
    g.xs.forEach((x, j) => {
      const r = g.cell(x, y);
      ctx.fillStyle = r ? colour(r) : "#eee";
      ctx.fillRect(left + j * cw, top, cw - 1, ch - 1);
    });
  });
  ctx.fillStyle = "#333";
  g.xs.forEach((x, j) => ctx.fillText(num(x, 2), left + j * cw + 2, 18 + g.ys.length * ch + 12));
  ctx.fillText(`${g.xa} →   ${g.ya ?? ""} ↑`, left, 18 + g.ys.length * ch + 26);
  return canvas;
}

function show(sweep) {
  const g = grid(sweep);
  const fys = (sweep.rows || []).map((r) => (r.mean_abs_force_n ? r.mean_abs_force_n[1] : 0));
  const maxFy = Math.max(0.01, ...fys);
  const counts = Object.entries(sweep.outcomes || {}).map(([k, v]) => `${k} ${v}`).join(", ");
  $("#sweep-view").replaceChildren(
    h("div", { class: "detail-head" }, h("h3", {}, `Sweep #${sweep.id}`),
      h("span", { class: `badge ${sweep.status}` }, sweep.status),
      h("span", { class: "muted" }, `model #${sweep.model_id}, ${sweep.done}/${sweep.cases} cases on ${sweep.backend}${counts ? ` · ${counts}` : ""}`),
      h("a", { href: `/api/sweeps/${sweep.id}/data?format=csv`, download: "" }, "CSV")),
    h("div", { class: "heatmaps", style: "display:flex;flex-wrap:wrap;gap:1rem;margin-top:0.5rem" },
      heatmap(g, "outcome (green success, orange stopped, red failed)", (r) => OUTCOME_COLOURS[r.outcome] || "#888"),
      heatmap(g, `mean |FY| [N] (max ${num(maxFy, 2)})`, (r) => (r.mean_abs_force_n ? fyColour(r.mean_abs_force_n[1], maxFy) : "#888"))),
  );
}

export async function loadSweeps() {
  try {
    const sweeps = await api(`/api/sweeps${qs({ session: state.session })}`);
    const active = sweeps.find((s) => s.active);
    if (active && !watching) follow(active.id);
    else if (!$("#sweep-view").children.length && sweeps.length) show(await api(`/api/sweeps/${sweeps[sweeps.length - 1].id}`));
  } catch (err) {
    showError($("#sweep-error"), err);
  }
}

export function initSweeps() {
  const panel = $("#sweep-panel");
  panel.replaceChildren(
    h("header", { class: "panel-head" },
      h("h2", { id: "sweep-title" }, "Robustness sweep ", h("span", { class: "muted" }, "(where the skill holds)")),
      h("form", { id: "sweep-form", class: "inline tools", novalidate: true },
        h("label", {}, "x ", axisPicker("sweep-x", "amplitude_mm")),
        h("label", {}, "y ", axisPicker("sweep-y", "frequency_hz")),
        h("label", {}, "from ", h("input", { id: "sweep-start", type: "number", value: 0, min: 0, step: 0.5, class: "w3", "aria-label": "skip the reference's first seconds" }), " s"),
        h("select", { id: "sweep-backend", "aria-label": "backend" }, ...["process", "serial", "ray"].map((b) => h("option", { value: b }, b))),
        h("button", { type: "submit", id: "sweep-btn" }, "Run sweep"))),
    h("div", { id: "sweep-error", class: "error", role: "alert", hidden: true }),
    h("div", { id: "sweep-progress", class: "job", hidden: true }),
    h("div", { id: "sweep-view" }),
  );
  $("#sweep-form").addEventListener("submit", start);
  on("session", () => {
    if (watching) watching.abort();
    $("#sweep-view").replaceChildren();
    loadSweeps();
  });
}
