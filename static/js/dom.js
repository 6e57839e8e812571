// Small DOM helpers: element builder, number formats, error and status slots.

import { ApiError } from "./api.js";

/**
 * Build an element: h("td", {class: "num"}, "1.23"). Attributes starting with "on" are
 * listeners; `dataset` is an object; null/false children are skipped.
 */
export function h(tag, attrs = {}, ...children) {
  const el = document.createElement(tag);
  for (const [k, v] of Object.entries(attrs || {})) {
    if (v === null || v === undefined || v === false) continue;
    if (k.startsWith("on") && typeof v === "function") el.addEventListener(k.slice(2), v);
    else if (k === "dataset") Object.assign(el.dataset, v);
    else if (k === "class") el.className = v;
    else if (v === true) el.setAttribute(k, "");
    else el.setAttribute(k, String(v));
  }
  for (const c of children.flat()) {
    if (c === null || c === undefined || c === false) continue;
    el.append(c instanceof Node ? c : document.createTextNode(String(c)));
  }
  return el;
}

export const $ = (sel, root = document) => root.querySelector(sel);

/** Fixed-point text, "–" for a missing value. */
export function num(v, digits = 2) {
  return v === null || v === undefined || Number.isNaN(v) ? "–" : Number(v).toFixed(digits);
}

export function yesNo(v) {
  return h("span", { class: v ? "yes" : "no" }, v ? "yes" : "no");
}

export function when(unixSeconds) {
  if (!unixSeconds) return "–";
  const d = new Date(unixSeconds * 1000);
  return d.toLocaleString(undefined, { month: "short", day: "numeric", hour: "2-digit", minute: "2-digit" });
}

/** Show an error in a panel's error slot: the API's detail, its code and status below. */
export function showError(slot, err) {
  slot.replaceChildren();
  if (!err) {
    slot.hidden = true;
    return;
  }
  if (err.name === "AbortError") return;
  const detail = err instanceof ApiError ? err.detail : String(err.message || err);
  const meta = err instanceof ApiError && err.status ? `${err.status} ${err.code}` : "error";
  slot.append(
    h("span", { class: "error-meta" }, meta),
    h("span", { class: "error-detail" }, detail),
    h("button", { class: "link", type: "button", "aria-label": "dismiss", onclick: () => showError(slot, null) }, "×"),
  );
  slot.hidden = false;
}

/**
 * Run `fn` with `button` disabled and the panel's error slot cleared first; an error
 * lands in the slot. Returns fn's value or undefined on error.
 */
export async function guarded(button, slot, fn) {
  if (button) button.disabled = true;
  showError(slot, null);
  try {
    return await fn();
  } catch (err) {
    showError(slot, err);
    return undefined;
  } finally {
    if (button) button.disabled = false;
  }
}

/** A progress bar element with a label; returns {el, set(fraction, text)}. */
export function progressBar() {
  const fill = h("div", { class: "progress-fill" });
  const label = h("span", { class: "progress-label" });
  const el = h("div", { class: "progress", role: "progressbar", "aria-valuemin": 0, "aria-valuemax": 100 }, fill, label);
  return {
    el,
    set(fraction, text) {
      const pct = Math.max(0, Math.min(1, fraction || 0)) * 100;
      fill.style.width = `${pct}%`;
      el.setAttribute("aria-valuenow", pct.toFixed(0));
      label.textContent = text ?? `${pct.toFixed(0)} %`;
    },
  };
}

/** A button that asks for a second click within 4 s before `action` runs. */
export function confirmButton(text, confirmText, action, attrs = {}) {
  let armed = null;
  const btn = h("button", { type: "button", class: "small danger-quiet", ...attrs }, text);
  btn.addEventListener("click", async () => {
    if (!armed) {
      btn.textContent = confirmText;
      btn.classList.add("armed");
      armed = setTimeout(() => {
        armed = null;
        btn.textContent = text;
        btn.classList.remove("armed");
      }, 4000);
      return;
    }
    clearTimeout(armed);
    armed = null;
    btn.textContent = text;
    btn.classList.remove("armed");
    await action();
  });
  return btn;
}
