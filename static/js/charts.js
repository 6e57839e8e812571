// The page's line charts on uPlot (vendored: /static/vendor/uplot, a global `uPlot` loaded
// by index.html before the modules): force vs time with ±2σ bands, event markers, a live
// legend for hover values, drag to zoom (double-click resets). Each chart's host element
// carries what it shows in data attributes (data-chart, data-series, data-points,
// data-bands, data-markers) for the page's browser tests.

/** Axis colours: Fx red, Fy green, Fz blue (the x/y/z convention of the 3D view). */
export const AXIS_COLORS = ["#d1495b", "#2e9e5b", "#2f6fd0"];

const FONT = "11px system-ui, sans-serif";
const GRID = "#e6e8eb";
const INK = "#555";

/** The vendored uPlot constructor (a clear error when its script did not load). */
export function uPlotLib() {
  const lib = window.uPlot;
  if (!lib) throw new Error("uPlot did not load: /static/vendor/uplot/uPlot.iife.min.js is missing");
  return lib;
}

/** One uPlot axis in the page's style. */
export function axis(opts = {}) {
  return {
    stroke: INK,
    font: FONT,
    labelFont: FONT,
    labelSize: 16,
    grid: { stroke: GRID, width: 1 },
    ticks: { stroke: GRID, width: 1, size: 4 },
    ...opts,
  };
}

/** Number or null (uPlot's gap) for each value. */
const gapped = (arr) => arr.map((v) => (Number.isFinite(v) ? v : null));

const fmt = (digits) => (u, v) => (v == null ? "–" : v.toFixed(digits));

/**
 * Keep a uPlot instance as wide as its host: a ResizeObserver sets its size.
 * @param {HTMLElement} host
 * @param {() => any} chart the current uPlot instance (or null)
 * @param {number} height CSS pixels of plot and axes (the legend comes below)
 */
export function followWidth(host, chart, height) {
  let pending = false;
  const obs = new ResizeObserver(() => {
    if (pending) return;
    pending = true;
    requestAnimationFrame(() => {
      pending = false;
      const u = chart();
      const w = host.clientWidth;
      if (u && w && Math.abs(u.width - w) > 1) u.setSize({ width: w, height });
    });
  });
  obs.observe(host);
  return obs;
}

/**
 * A line chart. data: {x: number[], series: [{label, color, y: number[], dash?: number[],
 * width?: number, lo?: number[], hi?: number[]}], markers?: [{x, label, color}]}; a series
 * with lo/hi gets a filled band between them.
 */
export class LineChart {
  /**
   * @param {HTMLElement} host element the chart fills (its width; height from opts)
   * @param {{height?: number, xlabel?: string, ylabel?: string}} opts
   */
  constructor(host, opts = {}) {
    this.host = host;
    this.opts = { height: 200, xlabel: "t [s]", ylabel: "", ...opts };
    this.u = null;
    this.markers = [];
    host.classList.add("chart-host");
    host.replaceChildren();
    host.dataset.chart = "line";
    this.resizer = followWidth(host, () => this.u, this.opts.height);
  }

  set(data) {
    const uPlot = uPlotLib();
    if (this.u) this.u.destroy();
    const { x, series: lines, markers = [] } = data;
    const series = [{ label: this.opts.xlabel, value: fmt(2) }];
    const columns = [x];
    const bands = [];
    for (const s of lines) {
      columns.push(gapped(s.y));
      series.push({ label: s.label, stroke: s.color, width: s.width || 1.4, dash: s.dash || undefined, value: fmt(2), points: { show: false } });
    }
    // band edges after the lines: hidden from the legend and the cursor (class band-edge)
    lines.forEach((s, k) => {
      if (!s.lo || !s.hi) return;
      const hi = columns.push(gapped(s.hi)) - 1;
      const lo = columns.push(gapped(s.lo)) - 1;
      for (const edge of ["+2σ", "−2σ"]) series.push({ label: `${s.label} ${edge}`, class: "band-edge", stroke: "transparent", width: 0, points: { show: false }, value: fmt(2) });
      bands.push({ series: [hi, lo], fill: `${s.color}22`, _of: k + 1 });
    });
    const first = x[0];
    const last = x[x.length - 1];
    const opts = {
      width: this.host.clientWidth || 600,
      height: this.opts.height,
      series,
      bands: bands.map(({ series: pair, fill }) => ({ series: pair, fill })),
      scales: {
        x: {
          time: false,
          // a recording that starts at one sample period is shown from 0
          range: (u, min, max) => [min === first && first > 0 && first < 0.05 * (last - first) ? 0 : min, max > min ? max : min + 1],
        },
      },
      axes: [axis({ label: this.opts.xlabel, size: 24 }), axis({ label: this.opts.ylabel, size: 46 })],
      cursor: { drag: { x: true, y: false } },
      legend: { live: true, markers: { dash: (u, i) => (u.series[i].dash ? "dashed" : "solid") } },
      hooks: { draw: [(u) => this._overlay(u)] },
    };
    this.markers = markers;
    this.u = new uPlot(opts, columns, this.host);
    const ds = this.host.dataset;
    ds.series = JSON.stringify(lines.map((s) => s.label));
    ds.points = String(x.length);
    ds.bands = JSON.stringify(bands.map((b) => lines[b._of - 1].label));
    ds.markers = JSON.stringify(markers.map((m) => m.label || ""));
  }

  /** Drop the uPlot instance and stop following the host's width. */
  destroy() {
    this.resizer.disconnect();
    if (this.u) this.u.destroy();
    this.u = null;
  }

  /** Event markers (dashed lines with labels) and the zero line, as DOM over the plot. */
  _overlay(u) {
    let layer = u.over.querySelector(".chart-layer");
    if (!layer) {
      layer = document.createElement("div");
      layer.className = "chart-layer";
      u.over.append(layer);
    }
    const items = [];
    const [y0, y1] = [u.scales.y.min, u.scales.y.max];
    if (y0 < 0 && y1 > 0) {
      const zero = document.createElement("div");
      zero.className = "chart-zero";
      zero.style.top = `${Math.round(u.valToPos(0, "y"))}px`;
      items.push(zero);
    }
    const width = u.over.clientWidth;
    for (const mk of this.markers) {
      const at = u.valToPos(mk.x, "x");
      if (!(at >= -1 && at <= width + 1)) continue; // off the shown range (zoomed)
      const left = Math.min(Math.max(at, 0), width - 1);
      const line = document.createElement("div");
      line.className = "chart-marker";
      line.style.left = `${Math.round(left)}px`;
      line.style.borderColor = mk.color || "#999";
      line.title = `${mk.label || "event"} at ${mk.x.toFixed(2)} s`;
      if (mk.label) {
        const tag = document.createElement("span");
        tag.textContent = mk.label;
        tag.style.color = mk.color || "#777";
        if (left > width - 80) tag.classList.add("left");
        line.append(tag);
      }
      items.push(line);
    }
    layer.replaceChildren(...items);
  }
}

/** Force traces (n, 3) [N] as the three chart series, optionally dashed, with ±2σ bands. */
export function forceSeries(force, { suffix = "", dash = null, std = null, width } = {}) {
  return ["Fx", "Fy", "Fz"].map((name, k) => ({
    label: `${name}${suffix}`,
    color: AXIS_COLORS[k],
    y: force.map((f) => f[k]),
    dash,
    width,
    lo: std ? force.map((f, i) => f[k] - 2 * std[i][k]) : undefined,
    hi: std ? force.map((f, i) => f[k] + 2 * std[i][k]) : undefined,
  }));
}
