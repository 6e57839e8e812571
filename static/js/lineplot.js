// Our own small line plot on a canvas (force vs time, with bands, event markers and a
// hover readout), and the ticks it shares with the phase chart.

import { h } from "./dom.js";

/** Axis colours: Fx red, Fy green, Fz blue (the x/y/z convention of the 3D view). */
export const AXIS_COLORS = ["#d1495b", "#2e9e5b", "#2f6fd0"];

/** Ticks at 1/2/5 x 10^k steps covering [lo, hi], about `count` of them. */
export function niceTicks(lo, hi, count = 5) {
  if (!(hi > lo)) {
    const pad = Math.abs(lo) * 0.1 || 1;
    lo -= pad;
    hi += pad;
  }
  const raw = (hi - lo) / count;
  const mag = 10 ** Math.floor(Math.log10(raw));
  const step = [1, 2, 5, 10].map((m) => m * mag).find((s) => s >= raw) || 10 * mag;
  const ticks = [];
  for (let v = Math.ceil(lo / step) * step; v <= hi + step * 1e-9; v += step) ticks.push(Math.abs(v) < step * 1e-9 ? 0 : v);
  const digits = Math.max(0, -Math.floor(Math.log10(step) + 1e-9));
  return { ticks, step, digits, lo: Math.min(lo, ticks[0] ?? lo), hi: Math.max(hi, ticks[ticks.length - 1] ?? hi) };
}

/**
 * A line plot on a canvas. data: {x: number[], series: [{label, color, y: number[],
 * dash?: number[], lo?: number[], hi?: number[]}], markers?: [{x, label, color}]}.
 */
export class LinePlot {
  /**
   * @param {HTMLElement} host element the plot fills (its width; height from opts)
   * @param {{height?: number, xlabel?: string, ylabel?: string, title?: string}} opts
   */
  constructor(host, opts = {}) {
    this.opts = { height: 200, xlabel: "t [s]", ylabel: "", title: "", ...opts };
    this.canvas = h("canvas", { class: "plot", role: "img", "aria-label": this.opts.title || this.opts.ylabel });
    this.canvas.style.height = `${this.opts.height}px`;
    host.replaceChildren(this.canvas);
    this.data = null;
    this.hover = null;
    this.canvas.addEventListener("mousemove", (e) => {
      this.hover = e.offsetX;
      this.draw();
    });
    this.canvas.addEventListener("mouseleave", () => {
      this.hover = null;
      this.draw();
    });
    this.resizer = new ResizeObserver(() => this.draw());
    this.resizer.observe(this.canvas);
  }

  set(data) {
    this.data = data;
    this.draw();
  }

  _extent() {
    const { x, series } = this.data;
    let lo = Infinity;
    let hi = -Infinity;
    for (const s of series) {
      for (const arr of [s.y, s.lo, s.hi]) {
        if (!arr) continue;
        for (const v of arr) {
          if (Number.isFinite(v)) {
            if (v < lo) lo = v;
            if (v > hi) hi = v;
          }
        }
      }
    }
    if (!Number.isFinite(lo)) [lo, hi] = [-1, 1];
    const pad = (hi - lo) * 0.06 || 0.5;
    let x0 = x[0] ?? 0;
    const x1 = x[x.length - 1] ?? 1;
    if (x0 > 0 && x0 < 0.05 * (x1 - x0)) x0 = 0; // a recording that starts at one sample period
    return { x0, x1, y0: lo - pad, y1: hi + pad };
  }

  draw() {
    const c = this.canvas;
    const dpr = window.devicePixelRatio || 1;
    const w = c.clientWidth;
    const hgt = this.opts.height;
    if (!w) return;
    c.width = Math.round(w * dpr);
    c.height = Math.round(hgt * dpr);
    const g = c.getContext("2d");
    g.setTransform(dpr, 0, 0, dpr, 0, 0);
    g.clearRect(0, 0, w, hgt);
    g.font = "11px system-ui, sans-serif";
    const m = { l: 46, r: 10, t: 20, b: 30 }; // legend and title in the top margin
    const pw = w - m.l - m.r;
    const ph = hgt - m.t - m.b;
    if (this.opts.title) {
      g.fillStyle = "#333";
      g.fillText(this.opts.title, m.l, 13);
    }
    if (!this.data || !this.data.x.length) {
      g.fillStyle = "#888";
      g.fillText("no data", m.l + pw / 2 - 20, m.t + ph / 2);
      return;
    }
    const e = this._extent();
    const xt = niceTicks(e.x0, e.x1, Math.max(3, Math.floor(pw / 70)));
    const yt = niceTicks(e.y0, e.y1, Math.max(3, Math.floor(ph / 40)));
    const x0 = e.x0;
    const x1 = e.x1 > e.x0 ? e.x1 : e.x0 + 1;
    const [y0, y1] = [yt.lo, yt.hi];
    const X = (v) => m.l + ((v - x0) / (x1 - x0)) * pw;
    const Y = (v) => m.t + ph - ((v - y0) / (y1 - y0)) * ph;

    // grid and axes
    g.strokeStyle = "#e6e8eb";
    g.lineWidth = 1;
    g.fillStyle = "#555";
    g.textAlign = "right";
    for (const v of yt.ticks) {
      const y = Math.round(Y(v)) + 0.5;
      g.beginPath();
      g.moveTo(m.l, y);
      g.lineTo(m.l + pw, y);
      g.stroke();
      g.fillText(v.toFixed(yt.digits), m.l - 5, y + 3);
    }
    g.textAlign = "center";
    for (const v of xt.ticks) {
      if (v < x0 - 1e-9 || v > x1 + 1e-9) continue;
      const x = Math.round(X(v)) + 0.5;
      g.beginPath();
      g.moveTo(x, m.t);
      g.lineTo(x, m.t + ph);
      g.stroke();
      g.fillText(v.toFixed(xt.digits), x, m.t + ph + 13);
    }
    g.fillText(this.opts.xlabel, m.l + pw / 2, hgt - 3);
    if (this.opts.ylabel) {
      g.save();
      g.translate(11, m.t + ph / 2);
      g.rotate(-Math.PI / 2);
      g.fillText(this.opts.ylabel, 0, 0);
      g.restore();
    }
    if (y0 < 0 && y1 > 0) {
      g.strokeStyle = "#c4c8cd";
      g.beginPath();
      g.moveTo(m.l, Math.round(Y(0)) + 0.5);
      g.lineTo(m.l + pw, Math.round(Y(0)) + 0.5);
      g.stroke();
    }

    g.save();
    g.beginPath();
    g.rect(m.l, m.t, pw, ph);
    g.clip();
    const { x, series, markers = [] } = this.data;
    for (const mk of markers) {
      const px = Math.round(X(mk.x)) + 0.5;
      g.strokeStyle = mk.color || "#999";
      g.setLineDash([3, 3]);
      g.beginPath();
      g.moveTo(px, m.t);
      g.lineTo(px, m.t + ph);
      g.stroke();
      g.setLineDash([]);
    }
    for (const s of series) {
      if (!s.lo || !s.hi) continue;
      g.fillStyle = s.color;
      g.globalAlpha = 0.13;
      g.beginPath();
      for (let i = 0; i < x.length; i++) g.lineTo(X(x[i]), Y(s.hi[i]));
      for (let i = x.length - 1; i >= 0; i--) g.lineTo(X(x[i]), Y(s.lo[i]));
      g.closePath();
      g.fill();
      g.globalAlpha = 1;
    }
    for (const s of series) {
      g.strokeStyle = s.color;
      g.lineWidth = s.width || 1.4;
      g.setLineDash(s.dash || []);
      g.beginPath();
      let pen = false;
      for (let i = 0; i < x.length; i++) {
        const v = s.y[i];
        if (!Number.isFinite(v)) {
          pen = false;
          continue;
        }
        if (pen) g.lineTo(X(x[i]), Y(v));
        else g.moveTo(X(x[i]), Y(v));
        pen = true;
      }
      g.stroke();
      g.setLineDash([]);
    }
    g.restore();

    // marker labels along the top edge
    g.textAlign = "left";
    for (const mk of markers) {
      if (!mk.label) continue;
      g.fillStyle = mk.color || "#777";
      g.fillText(mk.label, Math.min(X(mk.x) + 3, m.l + pw - g.measureText(mk.label).width), m.t + 10);
    }

    this._legend(g, series, m.l + pw, 2);
    if (this.hover !== null && this.hover >= m.l && this.hover <= m.l + pw) this._readout(g, X, Y, m, ph, pw);
  }

  _legend(g, series, right, top) {
    g.textAlign = "left";
    let xx = right;
    const items = series.filter((s) => s.label);
    const widths = items.map((s) => g.measureText(s.label).width + 24);
    xx -= widths.reduce((a, b) => a + b, 0);
    items.forEach((s, k) => {
      g.strokeStyle = s.color;
      g.lineWidth = 2;
      g.setLineDash(s.dash || []);
      g.beginPath();
      g.moveTo(xx, top + 8);
      g.lineTo(xx + 16, top + 8);
      g.stroke();
      g.setLineDash([]);
      g.fillStyle = "#333";
      g.fillText(s.label, xx + 19, top + 12);
      xx += widths[k];
    });
  }

  _readout(g, X, Y, m, ph, pw) {
    const { x, series } = this.data;
    const { x0, x1 } = this._extent();
    const tv = x0 + ((this.hover - m.l) / pw) * (x1 - x0);
    let i = 0;
    let lo = 0;
    let hi = x.length - 1;
    while (lo < hi) {
      const mid = (lo + hi) >> 1;
      if (x[mid] < tv) lo = mid + 1;
      else hi = mid;
    }
    i = lo > 0 && Math.abs(x[lo - 1] - tv) < Math.abs(x[lo] - tv) ? lo - 1 : lo;
    const px = X(x[i]);
    g.strokeStyle = "#555";
    g.lineWidth = 1;
    g.beginPath();
    g.moveTo(px + 0.5, m.t);
    g.lineTo(px + 0.5, m.t + ph);
    g.stroke();
    const lines = [`t = ${x[i].toFixed(2)} s`, ...series.filter((s) => s.label).map((s) => `${s.label} ${Number(s.y[i]).toFixed(2)}`)];
    const bw = Math.max(...lines.map((l) => g.measureText(l).width)) + 10;
    const bx = px + bw + 8 > m.l + pw ? px - bw - 6 : px + 6;
    g.fillStyle = "rgba(255,255,255,0.92)";
    g.strokeStyle = "#bbb";
    g.fillRect(bx, m.t + 20, bw, lines.length * 14 + 6);
    g.strokeRect(bx + 0.5, m.t + 20.5, bw, lines.length * 14 + 6);
    g.fillStyle = "#222";
    g.textAlign = "left";
    lines.forEach((l, k) => g.fillText(l, bx + 5, m.t + 34 + k * 14));
  }
}

/** Force traces (n, 3) [N] as the three plot series, optionally dashed, with bands. */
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
