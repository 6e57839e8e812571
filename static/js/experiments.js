// Vibration experiment panel: run Table 1 (admittance vs impedance at each frequency) for
// the selected model, follow its progress and show the rows.

import { api, poll, qs } from "./api.js";
import { $, guarded, h, num, progressBar, showError, when, yesNo } from "./dom.js";
import { on, state } from "./state.js";

let watching = null;

function parseFreqs(text) {
  // anything that is not a number is sent as is, so the API says what is allowed
  return text.split(/[,\s;]+/).filter(Boolean).map((s) => (Number.isFinite(Number(s)) ? Number(s) : s));
}

async function start(event) {
  event.preventDefault();
  await guarded($("#exp-btn"), $("#exp-error"), async () => {
    const exp = await api("/api/experiments/vibration", {
      json: {
        model_id: state.modelId,
        session: state.session,
        freqs_hz: parseFreqs($("#exp-freqs").value),
        amplitude_mm: Number($("#exp-amp").value),
      },
    });
    await follow(exp.id);
  });
}

async function follow(id) {
  if (watching) watching.abort();
  const ctl = new AbortController();
  watching = ctl;
  const box = $("#exp-progress");
  const bar = progressBar();
  box.replaceChildren(h("span", {}, `Experiment #${id}`), bar.el);
  box.hidden = false;
  const btn = $("#exp-btn");
  btn.disabled = true;
  try {
    const exp = await poll(
      () => api(`/api/experiments/${id}`, { signal: ctl.signal }),
      (e) => !e.active,
      (e) => bar.set(e.progress, `${e.live?.phase || e.status} ${Math.round(100 * e.progress)} %`),
      { periodMs: 600, signal: ctl.signal },
    );
    show(exp);
    loadExperiments();
  } catch (err) {
    if (err.name !== "AbortError") showError($("#exp-error"), err);
  } finally {
    if (watching === ctl) {
      watching = null;
      box.hidden = true;
      btn.disabled = false;
    }
  }
}

function show(exp) {
  const view = $("#exp-view");
  const p = exp.params || {};
  const head = h("div", { class: "detail-head" }, h("h3", {}, `Experiment #${exp.id}`),
    h("span", { class: `badge ${exp.status}` }, exp.status),
    h("span", { class: "muted" }, `model #${exp.model_id}, ${p.amplitude_mm} mm at ${(p.freqs_hz || []).join(", ")} Hz, ${when(exp.finished)}`));
  const o = exp.outcome || {};
  if (!o.rows) {
    view.replaceChildren(head, h("p", { class: "error-inline" }, o.error || `status: ${exp.status}`));
    return;
  }
  const rows = o.rows.map((r) =>
    h(
      "tr",
      { class: r.controller === "admittance" ? "adm" : null },
      h("td", { class: "num" }, num(r.freq_hz, 1)),
      h("td", {}, r.controller),
      h("td", { class: "num" }, num(r.avg_fx, 3)),
      h("td", { class: "num" }, num(r.avg_fy, 3)),
      h("td", { class: "num" }, num(r.avg_fz, 3)),
      h("td", { class: "num" }, num(r.peak_f, 2)),
      h("td", {}, yesNo(r.success)),
      h("td", {}, r.stopped ? h("span", { class: "no" }, "yes") : "no"),
      h("td", {}, r.classification ?? "–"),
    ),
  );
  const table = h(
    "table",
    { class: "data compact", id: "exp-table" },
    h("thead", {}, h("tr", {}, ["Freq [Hz]", "Controller", "avg Fx [N]", "avg Fy [N]", "avg Fz [N]", "peak |F| [N]", "Success", "Stopped", "Class"].map((t, i) => h("th", { class: i === 0 || (i >= 2 && i <= 5) ? "num" : null }, t)))),
    h("tbody", {}, rows),
  );
  view.replaceChildren(head, h("div", { class: "table-wrap" }, table),
    h("p", { class: "muted small" }, "Averages over the insertion; peak |F| over every 1 kHz control sample. Admittance rows are shaded."));
}

export async function loadExperiments() {
  try {
    const exps = await api(`/api/experiments${qs({ session: state.session })}`);
    const view = $("#exp-view");
    const active = exps.find((e) => e.active);
    if (active && !watching) follow(active.id);
    else if (!view.children.length) {
      const last = exps.filter((e) => e.status === "succeeded").pop();
      if (last) show(await api(`/api/experiments/${last.id}`));
    }
  } catch (err) {
    showError($("#exp-error"), err);
  }
}

function showModel() {
  $("#exp-model").textContent = state.modelId ? `model #${state.modelId}` : "no ready model";
}

export function initExperiments() {
  $("#exp-form").addEventListener("submit", start);
  on("models", showModel);
  on("model-selected", showModel);
  on("model-chosen", showModel);
  on("session", () => {
    if (watching) watching.abort();
    $("#exp-view").replaceChildren();
    loadExperiments();
  });
}
