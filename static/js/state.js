// What the panels share: the current session, its demonstrations and models, and a tiny
// event bus ("session", "demos", "models", "model-selected") so panels stay decoupled.

const listeners = new Map();

export const state = {
  /** current session name */
  session: localStorage.getItem("lfd.session") || "sample",
  /** demonstrations of the session (GET /api/demos), oldest first */
  demos: [],
  /** models of the session (GET /api/models), oldest first */
  models: [],
  /** id of the model the runs and experiments panels execute */
  modelId: null,
};

export function on(event, fn) {
  if (!listeners.has(event)) listeners.set(event, []);
  listeners.get(event).push(fn);
}

export function emit(event, value) {
  for (const fn of listeners.get(event) || []) fn(value);
}

export function setSession(name) {
  state.session = name;
  localStorage.setItem("lfd.session", name);
  emit("session", name);
}

/** The display name of demonstration `id` ("#id" when it is not in this session). */
export function demoName(id) {
  const d = state.demos.find((x) => x.id === id);
  return d ? d.name : `#${id}`;
}
