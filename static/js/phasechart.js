// Per-phase durations per demonstration on uPlot bars (stacked per demonstration or
// grouped per phase: the paper's Figure 2 idea), and which phases ran long. The chart's
// host carries data-chart, data-series and data-bars (the bar segments uPlot drew).

import { axis, followWidth, uPlotLib } from "./charts.js";
import { h } from "./dom.js";

/** Twelve distinguishable phase colours (K-means phases in time order). */
export const PHASE_COLORS = [
  "#4e79a7", "#f28e2b", "#59a14f", "#e15759", "#76b7b2", "#edc948",
  "#b07aa1", "#ff9da7", "#9c755f", "#bab0ac", "#3b8bb0", "#a0cb6b",
];

const phaseColor = (k) => PHASE_COLORS[k % PHASE_COLORS.length];

/** Demonstration d of D as a shade of blue, dark (first) to light (last). */
function demoShade(d, D) {
  return `hsl(212, 45%, ${30 + (50 * d) / Math.max(1, D - 1)}%)`;
}

const seconds = (u, v) => (v == null ? "–" : `${v.toFixed(2)} s`);

/**
 * Per-phase durations per demonstration, drawn by uPlot into `host` (replacing what was
 * there); the chart follows the host's width. Returns the uPlot instance.
 * @param {HTMLElement} host
 * @param {number[][]} durations (D, K) seconds, demonstration d, phase k
 * @param {string[]} names D labels
 * @param {"stacked"|"grouped"} mode stacked: one bar per demonstration, split by phase;
 *   grouped: one group per phase, a bar per demonstration
 */
export function phaseChart(host, durations, names, mode) {
  const uPlot = uPlotLib();
  const D = durations.length;
  const K = D ? durations[0].length : 0;
  const drawn = new Map(); // "series:index" -> drawn, from the bars builder's `each`
  const each = (u, si, i) => drawn.set(`${si}:${i}`, true);
  const spec = mode === "grouped" ? grouped(uPlot, durations, names, D, K, each) : stacked(uPlot, durations, names, D, K, each);
  const box = h("div", { class: "chart-host phase-plot" });
  host.replaceChildren(h("figure", { class: "chart" }, box));
  box.dataset.chart = `phase-${mode === "grouped" ? "grouped" : "stacked"}`;
  box.dataset.series = JSON.stringify(spec.series.slice(1).map((s) => s.label));
  const { data, overlay, ...rest } = spec;
  const opts = {
    width: host.clientWidth || 640,
    cursor: { points: { show: false }, drag: { x: false, y: false }, x: false, y: false },
    legend: { live: true },
    ...rest,
    hooks: {
      draw: [
        (u) => {
          box.dataset.bars = String(drawn.size);
          if (overlay) overlay(u);
        },
      ],
    },
  };
  const u = new uPlot(opts, data, box);
  followWidth(box, () => u, spec.height);
  return u;
}

/** One horizontal bar per demonstration (top to bottom), its phases end to end. */
function stacked(uPlot, durations, names, D, K, each) {
  const rows = [...Array(D).keys()];
  const cum = [rows.map(() => 0)];
  for (let k = 0; k < K; k++) cum.push(rows.map((d) => cum[k][d] + durations[d][k]));
  const totals = cum[K];
  const top = Math.max(...totals, 1e-3) * 1.04;
  const splits = () => rows;
  const series = [{ label: "demonstration", value: (u, v) => (v == null ? "–" : names[v] ?? "–") }];
  for (let k = 0; k < K; k++) {
    series.push({
      label: `${k + 1}`,
      fill: phaseColor(k),
      stroke: phaseColor(k),
      width: 0,
      points: { show: false },
      value: seconds,
      paths: uPlot.paths.bars({
        size: [0.75, 18],
        each,
        disp: { y0: { unit: 3, values: () => cum[k] }, y1: { unit: 3, values: () => cum[k + 1] } },
      }),
    });
  }
  return {
    height: 56 + D * 22,
    series,
    data: [rows, ...Array.from({ length: K }, (_, k) => durations.map((r) => r[k]))],
    scales: { x: { time: false, ori: 1, dir: -1, range: [-0.5, D - 0.5] }, y: { ori: 0, range: [0, top] } },
    axes: [
      axis({ scale: "x", side: 3, size: 112, splits, values: (u, s) => s.map((d) => names[d] ?? ""), grid: { show: false } }),
      axis({ scale: "x", side: 1, size: 44, splits, values: (u, s) => s.map((d) => `${totals[d].toFixed(1)} s`), grid: { show: false }, ticks: { show: false } }),
      axis({ scale: "y", side: 2, size: 24, label: "time in phase [s], phases 1..K in order" }),
    ],
  };
}

/** One group per phase (its colour strip below), a bar per demonstration in each. */
function grouped(uPlot, durations, names, D, K, each) {
  const phases = [...Array(K).keys()];
  const w = 0.84 / Math.max(1, D);
  const series = [{ label: "phase", value: (u, v) => (v == null ? "–" : `${v + 1}`) }];
  for (let d = 0; d < D; d++) {
    series.push({
      label: names[d],
      fill: demoShade(d, D),
      stroke: demoShade(d, D),
      width: 0,
      points: { show: false },
      value: seconds,
      fillTo: () => 0,
      paths: uPlot.paths.bars({
        each,
        disp: { x0: { unit: 3, values: () => phases.map((k) => k - 0.42 + d * w) }, size: { unit: 3, values: () => [w * 0.88] } },
      }),
    });
  }
  const overlay = (u) => {
    let layer = u.over.querySelector(".chart-layer");
    if (!layer) {
      layer = h("div", { class: "chart-layer" });
      u.over.append(layer);
    }
    const unit = u.valToPos(1, "x") - u.valToPos(0, "x");
    layer.replaceChildren(
      ...phases.map((k) => {
        const strip = h("div", { class: "phase-key" });
        strip.style.left = `${Math.round(u.valToPos(k - 0.44, "x"))}px`;
        strip.style.width = `${Math.max(1, Math.round(unit * 0.88))}px`;
        strip.style.background = phaseColor(k);
        return strip;
      }),
    );
  };
  return {
    height: 200,
    series,
    data: [phases, ...durations.map((r) => r.slice())],
    scales: { x: { time: false, range: [-0.5, K - 0.5] }, y: { range: (u, min, max) => [0, Math.max(max, 1e-3) * 1.08] } },
    axes: [
      axis({ label: "phase", size: 28, splits: () => phases, values: (u, s) => s.map((k) => k + 1), grid: { show: false } }),
      axis({ label: "[s]", size: 40 }),
    ],
    overlay,
  };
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
