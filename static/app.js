// LfD Studio page: the embedded 3D view, the session bar and the panels. Plain ES
// modules, no build step; it talks only to this server's REST API.

import { api, attachHelp, hasToken, setToken } from "./js/api.js";
import { $, guarded, h, num, showError } from "./js/dom.js";
import { initDatasets } from "./js/datasets.js";
import { initDemos, loadDemos } from "./js/demos.js";
import { initExperiments, loadExperiments } from "./js/experiments.js";
import { initFixture, refreshFixture } from "./js/fixture.js";
import { initModels, loadModels } from "./js/models.js";
import { initRuns, loadRuns } from "./js/runs.js";
import { initSweeps, loadSweeps } from "./js/sweeps.js";
import { getTeacher, initTeach } from "./js/teachpanel.js";
import { on, setSession, state } from "./js/state.js";
import { activateSession, loadTasks, showSessionTask } from "./js/tasks.js";

let sampleWasPending = false;

const plural = (n, word) => `${n} ${word}${n === 1 ? "" : "s"}`;

async function loadSessions(select) {
  const sessions = await api("/api/sessions");
  if (!sessions.some((s) => s.name === state.session)) state.session = sessions.length ? sessions[0].name : "sample";
  const picker = $("#session-select");
  picker.replaceChildren(
    ...sessions.map((s) =>
      h("option", { value: s.name, selected: s.name === (select || state.session) },
        `${s.name} [${s.task}] (${plural(s.demonstrations, "demo")}, ${plural(s.models, "model")}, ${plural(s.runs, "run")})`),
    ),
  );
  sessionList = sessions;
  showSessionTask(current());
  return sessions;
}

let sessionList = [];
const current = () => sessionList.find((s) => s.name === state.session);

/** The session chosen: the live cell takes its task (409 while recording or running). */
async function chooseSession() {
  showSessionTask(current());
  try {
    await activateSession(current());
  } catch (err) {
    showError($("#session-error"), err);
  }
}

async function createSession(event) {
  event.preventDefault();
  const input = $("#session-name");
  await guarded(event.submitter, $("#session-error"), async () => {
    const task = $("#session-task").value || "rj45";
    const s = await api("/api/sessions", { json: { name: input.value.trim(), task } });
    input.value = "";
    await loadSessions(s.name);
    setSession(s.name);
  });
}

/** The health line: simulation state, real-time ratio, sample synthesis; the viewer URL. */
async function health(first) {
  let hlt;
  try {
    hlt = await api("/api/health");
  } catch (err) {
    $("#health").replaceChildren(h("span", { class: "dot bad" }), "server unreachable");
    return;
  }
  const sim = hlt.sim || {};
  const sample = hlt.sample || {};
  const parts = [h("span", { class: `dot ${hlt.status === "ok" ? "ok" : "bad"}` }), `sim ${sim.mode || "?"}`,
    h("span", { class: "muted" }, ` · real time ×${num(sim.ratio, 2)}`)];
  if (["pending", "running"].includes(sample.status)) {
    sampleWasPending = true;
    parts.push(h("span", { class: "warn" }, ` · synthesising sample demonstrations ${Math.round(100 * (sample.progress || 0))} %`));
  } else if (sampleWasPending) {
    sampleWasPending = false;
    if (state.session === "sample") loadDemos();
  }
  $("#health").replaceChildren(...parts);
  refreshFixture(sim.mode);
  if (first) {
    viewer(hlt.urls && hlt.urls.viser);
    if (hlt.auth_required && !hasToken()) $("#token-form").hidden = false;
  }
}

/** The viewer beside the panels (default) or across the page ("Full width"). */
function setWide(on) {
  $(".layout").classList.toggle("wide", on);
  $("#viewer-wide").setAttribute("aria-pressed", String(on));
  $("#viewer-wide").textContent = on ? "Beside the panels" : "Full width";
  localStorage.setItem("lfd.viewerWide", on ? "1" : "0");
}

/** The embedded view connects its websocket on /embed/<seat>: the viewer collapses its
 * panel, and the view sits in this page's control seat (its devices drive while it holds). */
export function embedUrl(url, seat) {
  const u = new URL(url);
  const ws = `${u.protocol === "https:" ? "wss" : "ws"}://${u.host}/embed/${seat}`;
  return `${u.origin}${u.pathname}?websocket=${ws}`;
}

function viewer(url) {
  const frame = $("#viewer");
  const note = $("#viewer-note");
  if (!url) {
    frame.hidden = true;
    note.textContent = "The 3D view is not running on this server.";
    note.hidden = false;
    $("#viewer-link").hidden = true;
    return;
  }
  frame.src = embedUrl(url, getTeacher().seat);
  $("#viewer-link").href = url;
}

async function main() {
  initFixture();
  initTeach();
  initDemos();
  initDatasets();
  initModels();
  initRuns();
  initExperiments();
  initSweeps();
  $("#session-create").addEventListener("submit", createSession);
  $("#session-select").addEventListener("change", (e) => setSession(e.target.value));
  $("#viewer-wide").addEventListener("click", () => setWide(!$(".layout").classList.contains("wide")));
  setWide(localStorage.getItem("lfd.viewerWide") === "1");
  // a studio bound off loopback needs its token on every change: ask once, again on a 401
  $("#token-form").addEventListener("submit", (e) => {
    e.preventDefault();
    setToken($("#token-input").value.trim());
    $("#token-input").value = "";
    $("#token-form").hidden = hasToken();
  });
  window.addEventListener("lfd-unauthorized", () => {
    setToken(null);
    $("#token-form").hidden = false;
  });
  const refreshSessions = () => loadSessions().catch((err) => showError($("#session-error"), err));
  on("session", () => refreshSessions().then(chooseSession));
  on("demos", refreshSessions);
  on("models", refreshSessions);
  on("runs", refreshSessions);
  await health(true);
  setInterval(() => health(false), 2000);
  try {
    await loadTasks();
    await loadSessions();
    await chooseSession();
  } catch (err) {
    showError($("#session-error"), err);
  }
  await Promise.all([loadDemos(), loadModels()]);
  await Promise.all([loadRuns(), loadExperiments(), loadSweeps()]);
  attachHelp();
  document.body.dataset.ready = "1";
}

main();
