// Assembly tasks on the page: the task picker of "create a session" (from GET /api/tasks,
// with each task's dimensions), the current session's task, and the live cell following
// the session being taught (POST /api/sessions/{id}/activate rebuilds it for its task).

import { api } from "./api.js";
import { $, h } from "./dom.js";

let tasks = [];

const mm = (v) => `${Number(v).toFixed(2).replace(/\.?0+$/, "")}`;

/** One line of a task's dimensions: "box 11.7 × 8 mm into 12.1 × 8.4 mm, ±0.2 mm". */
export function taskLine(task) {
  const s = task.summary;
  const size = (a) => (s.part === "cylinder" ? `⌀${mm(a[0])}` : `${mm(a[0])} × ${mm(a[1])}`);
  const extra = s.latch ? ", latch" : s.detent ? ", detent" : "";
  return `${s.part} ${size(s.part_mm)} mm into ${size(s.hole_mm)} mm, ±${mm(s.clearance_mm)} mm${extra}`;
}

/** Fill the task picker (built-in tasks first, then the user's). */
export async function loadTasks() {
  tasks = await api("/api/tasks");
  const picker = $("#session-task");
  const chosen = picker.value || "rj45";
  picker.replaceChildren(
    ...tasks.map((t) =>
      h("option", { value: t.name, selected: t.name === chosen, title: t.summary.description },
        `${t.name}: ${taskLine(t)}`),
    ),
  );
  return tasks;
}

/** Show the task of `session` (an entry of GET /api/sessions) beside the session picker. */
export function showSessionTask(session) {
  const label = $("#session-task-label");
  if (!session) {
    label.textContent = "";
    return;
  }
  const task = tasks.find((t) => t.name === session.task);
  label.dataset.task = session.task;
  label.replaceChildren(
    h("strong", {}, `Task ${session.task}`),
    task ? h("span", { class: "muted" }, ` · ${taskLine(task)}`) : "",
  );
}

/** Teach in `session`: the live cell (and the 3-D view) holds its task afterwards. */
export async function activateSession(session) {
  if (!session) return null;
  const out = await api(`/api/sessions/${session.id}/activate`, { method: "POST" });
  document.body.dataset.liveTask = out.task;
  return out;
}
