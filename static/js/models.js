// Models panel: learn from the selected demonstrations (with progress), the models of the
// session, and one model's quality report, per-phase durations and expected force.

import { ApiError, api, poll, qs } from "./api.js";
import { LineChart, forceSeries } from "./charts.js";
import { phaseChart, phaseOutliers } from "./phasechart.js";
import { $, guarded, h, num, progressBar, showError, when } from "./dom.js";
import { selectedDemoIds } from "./demos.js";
import { insideBadge, posesCell, posesSentence, taughtText } from "./poses.js";
import { demoName, emit, on, state } from "./state.js";

let phaseMode = "stacked";
let shown = null; // the model whose detail is shown
let refChart = null; // the expected-force chart of the shown model

export async function loadModels() {
  try {
    state.models = await api(`/api/models${qs({ session: state.session })}`);
  } catch (err) {
    state.models = [];
    showError($("#models-error"), err);
  }
  const ready = state.models.filter((m) => m.status === "ready");
  if (!ready.some((m) => m.id === state.modelId)) state.modelId = ready.length ? ready[ready.length - 1].id : null;
  renderTable();
  emit("models", state.models);
  if (shown && !state.models.some((m) => m.id === shown.id)) {
    shown = null;
    $("#model-detail").hidden = true;
  }
}

function renderTable() {
  const rows = state.models.map((m) => {
    const dry = m.dry_run;
    const tr = h(
      "tr",
      { dataset: { id: m.id }, class: shown && shown.id === m.id ? "current" : null, title: "click for its quality report" },
      h("td", {}, `#${m.id}`),
      h("td", {}, when(m.finished || m.created)),
      h("td", { class: "num" }, m.demo_ids.length),
      h("td", { class: "num" }, m.params?.clusters ?? "–"),
      h("td", { class: "num" }, m.params?.components ?? "–"),
      posesCell(m),
      h("td", {}, h("span", { class: `status ${m.status}` }, m.status)),
      h("td", {}, dry ? h("span", { class: dry.safe ? "yes" : "no" }, dry.safe ? "safe" : "unsafe") : "–"),
    );
    tr.addEventListener("click", () => showModel(m.id));
    return tr;
  });
  $("#models-table tbody").replaceChildren(...rows);
  $("#models-table").hidden = rows.length === 0;
  $("#models-empty").hidden = rows.length > 0;
}

function updateSelection(ids) {
  const n = ids.length;
  $("#learn-selection").textContent = n ? `${n} demonstration${n === 1 ? "" : "s"} selected` : "select demonstrations to learn from";
}

async function learn(event) {
  event.preventDefault();
  const btn = $("#learn-btn");
  const box = $("#learn-progress");
  await guarded(btn, $("#models-error"), async () => {
    const body = {
      session: state.session,
      demo_ids: selectedDemoIds(),
      clusters: Number($("#learn-clusters").value),
      components: Number($("#learn-components").value),
      wait: false,
    };
    let model = await api("/api/models", { json: body });
    const bar = progressBar();
    box.replaceChildren(h("span", {}, `Learning model #${model.id}`), bar.el);
    box.hidden = false;
    btn.disabled = true;
    try {
      model = await poll(
        () => api(`/api/models/${model.id}?reference=false`),
        (m) => m.status !== "learning",
        (m) => m.progress && bar.set(m.progress.fraction, `${m.progress.stage} ${Math.round(100 * m.progress.fraction)} %`),
        { periodMs: 300 },
      );
    } finally {
      box.hidden = true;
    }
    await loadModels();
    if (model.status !== "ready") throw new ApiError(422, `model_${model.status}`, model.error || `model #${model.id} is ${model.status}`);
    state.modelId = model.id;
    emit("models", state.models);
    await showModel(model.id);
  });
}

async function showModel(id) {
  const box = $("#model-detail");
  await guarded(null, $("#models-error"), async () => {
    const m = await api(`/api/models/${id}?rate_hz=25`);
    shown = m;
    if (m.status === "ready") {
      state.modelId = m.id;
      emit("model-selected", m.id);
    }
    renderTable();
    box.replaceChildren(...detail(m));
    box.hidden = false;
    if (m.reference) referencePlot(m.reference);
  });
}

/** Download the model as a skill file for a robot, with the jack where the live one stands. */
async function downloadSkill(m, button) {
  await guarded(button, $("#models-error"), async () => {
    const fx = await api("/api/fixture");
    const pose = { x_mm: fx.x_mm, y_mm: fx.y_mm, yaw_deg: fx.yaw_deg };
    const res = await fetch(`/api/models/${m.id}/skill${qs(pose)}`);
    if (!res.ok) {
      const err = await res.json().catch(() => ({}));
      throw new ApiError(res.status, err.error || `http_${res.status}`, err.detail || res.statusText);
    }
    const name = (res.headers.get("content-disposition") || "").match(/filename="([^"]+)"/);
    const link = document.createElement("a");
    link.href = URL.createObjectURL(await res.blob());
    link.download = name ? name[1] : `skill_${m.id}.npz`;
    document.body.append(link);
    link.click();
    link.remove();
    setTimeout(() => URL.revokeObjectURL(link.href), 10000);
  });
}

function skillButton(m) {
  const title = "the skill file for `lfd-studio deploy`, with the jack where the live one stands";
  return h("button", { type: "button", id: "skill-download-btn", title, onclick: (e) => downloadSkill(m, e.currentTarget) }, "Download skill");
}

function detail(m) {
  const q = m.quality;
  const s = m.summary || {};
  const head = h(
    "div",
    { class: "detail-head" },
    h("h3", {}, `Model #${m.id}`),
    h(
      "span",
      { class: "muted" },
      `${m.demo_ids.length} demonstrations, ${m.params?.clusters} phases, ${m.params?.components} Gaussians`,
      s.duration_s ? `, reference ${num(s.duration_s, 2)} s` : "",
      q ? `, time base of ${demoName(m.demo_ids[q.reference])}` : "",
    ),
  );
  if (m.status === "ready") head.append(skillButton(m));
  if (m.status !== "ready" || !q) {
    return [head, h("p", { class: m.status === "failed" ? "error-inline" : "muted" }, m.error || `status: ${m.status}`)];
  }
  return [head, summaryCards(m, q), perDemoTable(m, q), phaseBlock(m, q), h("div", { class: "plot-box" },
    h("div", { class: "plot-title" }, h("span", {}, "Expected force along the reference (GMR mean, band ±2σ)")),
    h("div", { id: "reference-plot" }))];
}

function card(label, value, note, cls) {
  return h("div", { class: `card ${cls || ""}` }, h("div", { class: "card-label" }, label), h("div", { class: "card-value" }, value), note ? h("div", { class: "card-note" }, note) : null);
}

function summaryCards(m, q) {
  const jerkDemos = q.rms_jerk_demos;
  const medJerk = [...jerkDemos].sort((a, b) => a - b)[Math.floor(jerkDemos.length / 2)];
  const outliers = q.outlier_indices.map((k) => demoName(m.demo_ids[k]));
  const dry = m.dry_run || {};
  const t = m.summary?.timings || {};
  const total = Object.values(t).reduce((a, b) => a + b, 0);
  return h(
    "div",
    { class: "cards", id: "quality-report" },
    card("RMS position error", `${num(q.mean_rms_position_error_m * 1e3, 2)} mm`, "mean over demonstrations (aligned)"),
    card("RMS force error", `${num(q.mean_rms_force_error_n, 2)} N`, "mean over demonstrations (aligned)"),
    card("RMS jerk", `${num(q.rms_jerk_reference, 2)} m/s³`, `demos: median ${num(medJerk, 2)}; ${q.reference_smoother_than_all ? "smoother than every demo" : "not smoother than all demos"}`, q.reference_smoother_than_all ? "good" : "bad"),
    card("Outliers (DTW)", outliers.length ? outliers.join(", ") : "none", `threshold ${num(q.outlier_threshold, 2)} per sample`, outliers.length ? "warn" : "good"),
    card("Dry run", dry.safe ? "safe" : "unsafe", dry.safe ? `clearance ${num(dry.min_clearance_mm, 3)} mm, max ${num(dry.max_predicted_force_n, 2)} N` : (dry.reasons || []).join("; "), dry.safe ? "good" : "bad"),
    card("Learning time", `${num(total, 2)} s`, Object.entries(t).map(([k, v]) => `${k} ${num(v, 2)}`).join(", ")),
    m.poses ? posesCard(m.poses) : null,
  );
}

/** The card on the jack's poses: taught where, task-parameterised or not, live inside. */
function posesCard(p) {
  const c = card("Jack poses", p.task_parameterised ? "task-parameterised" : "plain (base frame)", null, p.live_inside ? "good" : "bad");
  c.id = "model-poses";
  c.append(h("div", { class: "card-note" }, taughtText(p)), h("div", { class: "card-note" }, insideBadge(p)), h("div", { class: "card-note" }, posesSentence(p)));
  return c;
}

/** The jack moved: the list's inside/outside badges and the shown model's poses card. */
async function fixtureMoved() {
  await loadModels();
  const old = $("#model-poses");
  const m = shown && state.models.find((x) => x.id === shown.id);
  if (old && m && m.poses) old.replaceWith(posesCard(m.poses));
}

function perDemoTable(m, q) {
  const totals = q.phase_durations_s.map((r) => r.reduce((a, b) => a + b, 0));
  const rows = m.demo_ids.map((id, k) =>
    h(
      "tr",
      { class: q.outliers[k] ? "flagged" : null },
      h("td", {}, demoName(id), k === q.reference ? h("span", { class: "tag" }, "time base") : null),
      h("td", { class: "num" }, num(q.rms_position_error_m[k] * 1e3, 2)),
      h("td", { class: "num" }, num(q.rms_force_error_n[k], 2)),
      h("td", { class: "num" }, num(q.rms_jerk_demos[k], 2)),
      h("td", { class: "num" }, num(q.dtw_per_sample[k], 3)),
      h("td", { class: "num" }, num(totals[k], 2)),
      h("td", {}, q.outliers[k] ? h("span", { class: "no" }, "outlier") : ""),
    ),
  );
  return h(
    "div",
    { class: "table-wrap" },
    h(
      "table",
      { class: "data compact", id: "quality-table" },
      h("thead", {}, h("tr", {}, h("th", {}, "Demonstration"), h("th", { class: "num", title: "RMS distance of the reference from the aligned demonstration" }, "pos. err [mm]"),
        h("th", { class: "num", title: "RMS distance of the expected force from the aligned demonstration's force" }, "force err [N]"),
        h("th", { class: "num", title: "RMS jerk of the raw demonstration (reference: see the card above)" }, "jerk [m/s³]"),
        h("th", { class: "num", title: "DTW distance to the reference per sample (outliers are judged on it)" }, "DTW/sample"),
        h("th", { class: "num" }, "length [s]"), h("th", {}, ""))),
      h("tbody", {}, rows),
    ),
  );
}

function phaseBlock(m, q) {
  const names = m.demo_ids.map(demoName);
  const holder = h("div", { class: "phase-holder" });
  let chart = null;
  const draw = () => {
    if (chart) chart.destroy();
    chart = phaseChart(holder, q.phase_durations_s, names, phaseMode);
  };
  const toggle = h(
    "div",
    { class: "segmented", role: "group", "aria-label": "chart layout" },
    ["stacked", "grouped"].map((mode) =>
      h("button", { type: "button", class: mode === phaseMode ? "on" : null, onclick: (e) => {
        phaseMode = mode;
        for (const b of e.target.parentElement.children) b.classList.toggle("on", b === e.target);
        draw();
      } }, mode === "stacked" ? "per demonstration" : "per phase"),
    ),
  );
  const top = phaseOutliers(q.phase_durations_s).filter((o) => o.seconds >= 0.3).slice(0, 3);
  const longer = (o) => `phase ${o.k + 1}, +${num(o.seconds, 2)} s${o.ratio ? ` (${num(o.ratio, 1)}× the median)` : " (others barely visit it)"}`;
  const insight = top.length
    ? h("p", { class: "insight" }, "Longest beyond the median: ", top.map((o, i) => [i ? "; " : "", h("b", {}, names[o.d]), ` ${longer(o)}`]).flat())
    : h("p", { class: "insight" }, "Every demonstration spends about the median time in each phase.");
  requestAnimationFrame(draw);
  return h("div", { class: "phase-block", id: "phase-chart" },
    h("div", { class: "plot-title" }, h("span", {}, "Time per phase (K-means phases after SMMD-DTW; the paper's Figure 2)"), toggle),
    holder, insight);
}

function referencePlot(ref) {
  const std = ref.force_cov.map((c) => [Math.sqrt(c[0][0]), Math.sqrt(c[1][1]), Math.sqrt(c[2][2])]);
  if (refChart) refChart.destroy();
  refChart = new LineChart($("#reference-plot"), { height: 190, ylabel: "expected force [N]" });
  refChart.set({ x: ref.t, series: forceSeries(ref.force, { std }) });
}

export function initModels() {
  $("#learn-form").addEventListener("submit", learn);
  on("selection", updateSelection);
  on("session", () => {
    shown = null;
    $("#model-detail").hidden = true;
    loadModels();
  });
  on("demos", () => shown && showModel(shown.id));
  on("fixture", fixtureMoved);
  updateSelection([]);
}
