// The demonstrations panel's dataset buttons: export the session's demonstrations (or the
// selected ones) as LeRobot v3.0 (zip), robomimic HDF5, CSV or NPZ (zip), and import a
// zipped LeRobot dataset folder or a robomimic HDF5 file into the session.

import { ApiError, api, qs } from "./api.js";
import { $, guarded } from "./dom.js";
import { on, state } from "./state.js";
import { loadDemos, selectedDemoIds } from "./demos.js";

/** The import format of a file, by its name's ending (null: neither). */
const IMPORT_FORMATS = { zip: "lerobot", hdf5: "robomimic", h5: "robomimic" };

/** The current session's id (the dataset routes take ids, the page keeps the name). */
async function sessionId() {
  const sessions = await api("/api/sessions");
  const s = sessions.find((x) => x.name === state.session);
  if (!s) throw new ApiError(404, "not_found", `session ${state.session} no longer exists`);
  return s.id;
}

function say(text) {
  const slot = $("#dataset-status");
  slot.textContent = text || "";
  slot.hidden = !text;
}

const megabytes = (bytes) => `${(bytes / 1e6).toFixed(bytes < 1e5 ? 2 : 1)} MB`;

/** Download the chosen demonstrations (the selection, else all) in the chosen format. */
async function exportDataset(event) {
  event.preventDefault();
  say(null);
  await guarded($("#dataset-export-btn"), $("#demos-error"), async () => {
    const format = $("#dataset-format").value;
    const ids = selectedDemoIds();
    const params = new URLSearchParams({ format });
    for (const id of ids) params.append("demo_ids", String(id));
    const res = await fetch(`/api/sessions/${await sessionId()}/export?${params}`);
    if (!res.ok) {
      const err = await res.json().catch(() => ({}));
      throw new ApiError(res.status, err.error || `http_${res.status}`, err.detail || res.statusText);
    }
    const name = (res.headers.get("content-disposition") || "").match(/filename="([^"]+)"/);
    const blob = await res.blob();
    const link = document.createElement("a");
    link.href = URL.createObjectURL(blob);
    link.download = name ? name[1] : `${state.session}_${format}`;
    document.body.append(link);
    link.click();
    link.remove();
    setTimeout(() => URL.revokeObjectURL(link.href), 10000);
    const count = ids.length || state.demos.filter((d) => !d.recording).length;
    say(`Exported ${count} demonstration(s) as ${format}: ${link.download} (${megabytes(blob.size)})`);
  });
}

/** Import a dataset file: a .zip of a LeRobot folder, or a robomimic .hdf5 file. */
async function importDataset(file) {
  const ext = (file.name.split(".").pop() || "").toLowerCase();
  const format = IMPORT_FORMATS[ext];
  if (!format) {
    throw new ApiError(0, "unsupported_file",
      `${file.name} is not a dataset this studio imports: choose a .zip of a LeRobot v3.0 ` +
      "dataset folder or a robomimic .hdf5 file (single demonstrations: Import…)");
  }
  const body = await file.arrayBuffer();
  const added = await api(`/api/sessions/${await sessionId()}/import${qs({ format })}`, { body });
  await loadDemos();
  say(`Imported ${added.length} demonstration(s) from ${file.name} (${format})`);
}

function selectionLabel(ids) {
  $("#dataset-export-btn").textContent = ids.length ? `Export ${ids.length} selected` : "Export all";
}

export function initDatasets() {
  $("#dataset-export").addEventListener("submit", exportDataset);
  $("#dataset-file").addEventListener("change", async (e) => {
    const input = e.target;
    const file = input.files && input.files[0];
    if (!file) return;
    say(null);
    await guarded(null, $("#demos-error"), () => importDataset(file));
    input.value = "";
  });
  on("selection", selectionLabel);
  on("session", () => say(null));
}
