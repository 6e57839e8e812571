// Per-phase durations per demonstration as an SVG bar chart (stacked per demonstration
// or grouped per phase: the paper's Figure 2 idea), and which phases ran long.

import { h } from "./dom.js";
import { niceTicks } from "./lineplot.js";

/** Twelve distinguishable phase colours (K-means phases in time order). */
export const PHASE_COLORS = [
  "#4e79a7", "#f28e2b", "#59a14f", "#e15759", "#76b7b2", "#edc948",
  "#b07aa1", "#ff9da7", "#9c755f", "#bab0ac", "#3b8bb0", "#a0cb6b",
];

const SVG = "http://www.w3.org/2000/svg";

function s(tag, attrs = {}, ...children) {
  const el = document.createElementNS(SVG, tag);
  for (const [k, v] of Object.entries(attrs)) el.setAttribute(k, String(v));
  for (const c of children) el.append(c instanceof Node ? c : document.createTextNode(String(c)));
  return el;
}

/**
 * Per-phase durations per demonstration as an SVG chart.
 * @param {number[][]} durations (D, K) seconds, demonstration d, phase k
 * @param {string[]} names D labels
 * @param {"stacked"|"grouped"} mode stacked: one bar per demonstration, split by phase;
 *   grouped: one group per phase, a bar per demonstration
 * @param {number} width pixels
 */
export function phaseChart(durations, names, mode, width = 640) {
  const D = durations.length;
  const K = D ? durations[0].length : 0;
  return mode === "grouped" ? _grouped(durations, names, D, K, width) : _stacked(durations, names, D, K, width);
}

function _stacked(durations, names, D, K, width) {
  const m = { l: 112, r: 44, t: 8, b: 34 };
  const row = 22;
  const height = m.t + m.b + D * row;
  const totals = durations.map((r) => r.reduce((a, b) => a + b, 0));
  const ticks = niceTicks(0, Math.max(...totals, 1e-3), 6);
  const pw = width - m.l - m.r;
  const X = (v) => m.l + (v / ticks.hi) * pw;
  const svg = s("svg", { viewBox: `0 0 ${width} ${height}`, width, height, class: "phase-chart", role: "img" });
  svg.append(s("title", {}, "Per-phase durations per demonstration (stacked)"));
  for (const v of ticks.ticks) {
    svg.append(s("line", { x1: X(v), x2: X(v), y1: m.t, y2: height - m.b, class: "grid" }));
    svg.append(s("text", { x: X(v), y: height - m.b + 14, "text-anchor": "middle", class: "tick" }, v.toFixed(ticks.digits)));
  }
  svg.append(s("text", { x: m.l + pw / 2, y: height - 4, "text-anchor": "middle", class: "axis-label" }, "time in phase [s], phases 1..K in order"));
  durations.forEach((r, d) => {
    const y = m.t + d * row + 3;
    svg.append(s("text", { x: m.l - 6, y: y + 12, "text-anchor": "end", class: "tick" }, names[d]));
    let acc = 0;
    r.forEach((dur, k) => {
      const rect = s("rect", { x: X(acc), y, width: Math.max(0, X(acc + dur) - X(acc)), height: row - 6, fill: PHASE_COLORS[k % PHASE_COLORS.length] });
      rect.append(s("title", {}, `${names[d]}, phase ${k + 1}: ${dur.toFixed(2)} s`));
      svg.append(rect);
      acc += dur;
    });
    svg.append(s("text", { x: X(acc) + 4, y: y + 12, class: "tick" }, `${acc.toFixed(1)} s`));
  });
  return h("figure", { class: "chart" }, svg, _phaseLegend(K));
}

function _grouped(durations, names, D, K, width) {
  const m = { l: 40, r: 10, t: 10, b: 34 };
  const height = 200;
  const pw = width - m.l - m.r;
  const ph = height - m.t - m.b;
  const max = Math.max(...durations.flat(), 1e-3);
  const ticks = niceTicks(0, max, 4);
  const Y = (v) => m.t + ph - (v / ticks.hi) * ph;
  const gw = pw / K;
  const bw = Math.max(1, (gw - 6) / D);
  const svg = s("svg", { viewBox: `0 0 ${width} ${height}`, width, height, class: "phase-chart", role: "img" });
  svg.append(s("title", {}, "Per-phase durations per demonstration (grouped by phase)"));
  for (const v of ticks.ticks) {
    svg.append(s("line", { x1: m.l, x2: width - m.r, y1: Y(v), y2: Y(v), class: "grid" }));
    svg.append(s("text", { x: m.l - 5, y: Y(v) + 3, "text-anchor": "end", class: "tick" }, v.toFixed(ticks.digits)));
  }
  for (let k = 0; k < K; k++) {
    const gx = m.l + k * gw + 3;
    svg.append(s("rect", { x: gx - 2, y: height - m.b + 2, width: gw - 2, height: 3, fill: PHASE_COLORS[k % PHASE_COLORS.length] }));
    svg.append(s("text", { x: gx + (gw - 6) / 2, y: height - m.b + 16, "text-anchor": "middle", class: "tick" }, k + 1));
    for (let d = 0; d < D; d++) {
      const v = durations[d][k];
      const rect = s("rect", { x: gx + d * bw, y: Y(v), width: Math.max(0.5, bw - 1), height: Y(0) - Y(v), fill: demoShade(d, D) });
      rect.append(s("title", {}, `phase ${k + 1}, ${names[d]}: ${v.toFixed(2)} s`));
      svg.append(rect);
    }
  }
  svg.append(s("text", { x: m.l + pw / 2, y: height - 3, "text-anchor": "middle", class: "axis-label" }, "phase"));
  svg.append(s("text", { x: 10, y: m.t + ph / 2, transform: `rotate(-90 10 ${m.t + ph / 2})`, "text-anchor": "middle", class: "axis-label" }, "[s]"));
  const keys = names.map((n, d) => h("span", { class: "key" }, h("i", { style: `background:${demoShade(d, D)}` }), n));
  return h("figure", { class: "chart" }, svg, h("figcaption", { class: "legend grouped" }, keys));
}

/** Demonstration d of D as a shade of blue, dark (first) to light (last). */
function demoShade(d, D) {
  return `hsl(212, 45%, ${30 + (50 * d) / Math.max(1, D - 1)}%)`;
}

function _phaseLegend(K) {
  return h(
    "figcaption",
    { class: "legend" },
    Array.from({ length: K }, (_, k) => h("span", { class: "key" }, h("i", { style: `background:${PHASE_COLORS[k % PHASE_COLORS.length]}` }), `${k + 1}`)),
  );
}

/**
 * The phases that ran long: for each demonstration, the phase in which it spent the most
 * time beyond that phase's median over all demonstrations (the Figure 2 reading).
 * @returns [{d, k, seconds, ratio}] with `seconds` beyond the median (ratio null when
 *   the median is ~0), largest first
 */
export function phaseOutliers(durations) {
  const K = durations[0]?.length || 0;
  const med = [];
  for (let k = 0; k < K; k++) {
    const col = durations.map((r) => r[k]).sort((a, b) => a - b);
    const n = col.length;
    med.push(n % 2 ? col[(n - 1) / 2] : (col[n / 2 - 1] + col[n / 2]) / 2);
  }
  const out = durations.map((r, d) => {
    let best = { d, k: 0, seconds: -Infinity, ratio: null };
    r.forEach((v, k) => {
      if (v - med[k] > best.seconds) best = { d, k, seconds: v - med[k], ratio: med[k] > 0.05 ? v / med[k] : null };
    });
    return best;
  });
  return out.sort((a, b) => b.seconds - a.seconds);
}
