// The studio's REST API: one fetch wrapper that turns every error into an ApiError
// carrying the server's `detail` (what was wrong and what is allowed).

export class ApiError extends Error {
  /**
   * @param {number} status HTTP status (0: the server could not be reached)
   * @param {string} code the API's machine-readable `error`
   * @param {string} detail the API's `detail`, shown to the user as is
   */
  constructor(status, code, detail) {
    super(detail);
    this.status = status;
    this.code = code;
    this.detail = detail;
  }
}

const TOKEN_KEY = "lfd.token";

/** The bearer token sent with every change (studios bound off loopback require one). */
export function setToken(token) {
  if (token) sessionStorage.setItem(TOKEN_KEY, token);
  else sessionStorage.removeItem(TOKEN_KEY);
}

export function hasToken() {
  return Boolean(sessionStorage.getItem(TOKEN_KEY));
}

/**
 * Call the API and return the decoded JSON (null for 204).
 * @param {string} path e.g. "/api/demos?session=sample"
 * @param {{method?: string, json?: any, body?: BodyInit, type?: string, signal?: AbortSignal,
 *          headers?: Record<string, string>}} [opts]
 */
export async function api(path, opts = {}) {
  const init = { method: opts.method || "GET", headers: { ...(opts.headers || {}) }, signal: opts.signal };
  if (opts.json !== undefined) {
    init.method = opts.method || "POST";
    init.headers["Content-Type"] = "application/json";
    init.body = JSON.stringify(opts.json);
  } else if (opts.body !== undefined) {
    init.method = opts.method || "POST";
    init.headers["Content-Type"] = opts.type || "application/octet-stream";
    init.body = opts.body;
  }
  const token = sessionStorage.getItem(TOKEN_KEY);
  if (token && init.method !== "GET") init.headers.Authorization = `Bearer ${token}`;
  let res;
  try {
    res = await fetch(path, init);
  } catch (err) {
    if (err.name === "AbortError") throw err;
    throw new ApiError(0, "unreachable", `the studio server did not answer (${err.message})`);
  }
  if (res.status === 204) return null;
  const text = await res.text();
  let data = null;
  try {
    data = text ? JSON.parse(text) : null;
  } catch {
    data = null;
  }
  if (!res.ok) {
    const detail = data && typeof data.detail === "string" ? data.detail : text || res.statusText;
    const code = data && data.error ? data.error : `http_${res.status}`;
    if (res.status === 401) window.dispatchEvent(new CustomEvent("lfd-unauthorized"));
    throw new ApiError(res.status, code, detail);
  }
  return data;
}

/** Query string from an object, leaving out null/undefined values. */
export function qs(params) {
  const q = new URLSearchParams();
  for (const [k, v] of Object.entries(params)) if (v !== null && v !== undefined) q.set(k, String(v));
  const s = q.toString();
  return s ? `?${s}` : "";
}

const sleep = (ms) => new Promise((r) => setTimeout(r, ms));

/**
 * Poll `fetchFn` every `periodMs` until `done(value)`; `onValue` sees every value.
 * Transient network errors are retried; API errors end the poll.
 * @returns the last value
 */
export async function poll(fetchFn, done, onValue, { periodMs = 500, signal } = {}) {
  for (;;) {
    if (signal && signal.aborted) throw new DOMException("stopped", "AbortError");
    let value;
    try {
      value = await fetchFn();
    } catch (err) {
      if (err instanceof ApiError && err.status === 0) {
        await sleep(periodMs * 2);
        continue;
      }
      throw err;
    }
    if (onValue) onValue(value);
    if (done(value)) return value;
    await sleep(periodMs);
  }
}

let openapi = null;

/**
 * Give every element with `data-help="Schema.field"` the OpenAPI description of that
 * request field as its tooltip (units and allowed range, straight from the server).
 */
export async function attachHelp(root = document) {
  const els = root.querySelectorAll("[data-help]");
  if (!els.length) return;
  try {
    openapi = openapi || (await api("/openapi.json"));
  } catch {
    return;
  }
  for (const el of els) {
    const [schema, prop] = el.dataset.help.split(".");
    const p = openapi.components?.schemas?.[schema]?.properties?.[prop];
    if (p && p.description) el.title = p.description;
  }
}
