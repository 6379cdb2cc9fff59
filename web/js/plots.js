// Live plots (uPlot) of the last 30 s, 2 min or 10 min (11 min kept; pause, drag to zoom, charts
// chosen by checkbox): v and ω (measured and commanded), minimum clearance against
// z_safe, the CLF value V1, and the QP solve time. Samples go into columnar Float64Arrays; each
// redraw hands uPlot contiguous subarray views via setData (no per-sample objects).
import uPlot from '/vendor/uplot/uPlot.esm.js';
import { SeriesBuffer } from './series_buffer.js';

export const WINDOWS_S = [30, 120, 600]; // [s] visible history the operator may choose
const HISTORY_S = 660; // [s] kept: the longest window and a margin
const MAX_RATE_HZ = 50; // fastest state subscription: sizes the buffers
const REDRAW_MS = 100; // plots redraw at most at 10 Hz: enough for the eye, cheap on 2 cores
const REDRAW_LONG_MS = 1000; // ... and once a second for a window of minutes

const num = (v) => (Number.isFinite(v) ? v : NaN);
const axis = (extra = {}) => ({ stroke: '#8d97a5', grid: { stroke: '#ffffff12', width: 1 }, ticks: { stroke: '#ffffff20', width: 1 }, size: 42, ...extra });
const line = (label, stroke, extra = {}) => ({ label, stroke, width: 1.5, points: { show: false }, spanGaps: false, ...extra });

/** [min, max] of the finite samples of the series on scale `key` (NaN marks a gap: an absent
 * clearance, no obstacle in range). uPlot's own min/max would be NaN as soon as one sample is. */
export function finiteExtent(data, series, key) {
  let min = Infinity, max = -Infinity;
  for (let i = 1; i < series.length; i++) {
    if (series[i].scale !== key || series[i].show === false) continue;
    const col = data[i];
    if (!col) continue;
    for (let j = 0; j < col.length; j++) {
      const v = col[j];
      if (v < min) min = v; // comparisons with NaN are false: gaps are skipped
      if (v > max) max = v;
    }
  }
  return [min, max];
}

/** y range covering the data and at least [lo, hi], so a flat zero line is not drawn at 0..100. */
const atLeast = (lo, hi) => (u, dataMin, dataMax, key) => {
  const [min, max] = finiteExtent(u.data, u.series, key);
  const a = Number.isFinite(min) ? Math.min(min, lo) : lo;
  const b = Number.isFinite(max) ? Math.max(max, hi) : hi;
  const pad = 0.08 * (b - a);
  return [a === 0 ? 0 : a - pad, b + pad];
};

const CHARTS = [
  {
    title: 'velocity: v [m/s], ω [rad/s]',
    short: 'velocity',
    series: [line('v', '#3b82f6', { scale: 'v' }), line('v cmd', '#93c5fd', { scale: 'v', dash: [4, 3] }),
      line('ω', '#f59e0b', { scale: 'w' }), line('ω cmd', '#fcd34d', { scale: 'w', dash: [4, 3] })],
    axes: [axis(), axis({ scale: 'v' }), axis({ scale: 'w', side: 1, grid: { show: false } })],
    scales: { v: { range: atLeast(-0.1, 0.3) }, w: { range: atLeast(-0.5, 0.5) } },
    pick: (s) => [num(s.velocity?.v), num(s.command?.v), num(s.velocity?.omega), num(s.command?.omega)],
  },
  {
    title: 'min clearance vs z_safe [m]',
    short: 'clearance',
    series: [line('clearance', '#22c55e', { scale: 'm' }), line('z_safe', '#e100ff', { scale: 'm', dash: [6, 4] })],
    axes: [axis(), axis({ scale: 'm' })],
    scales: { m: { range: atLeast(0, 0.5) } },
    pick: (s) => [num(s.min_clearance), num(s.z_safe)],
  },
  {
    title: 'V1 (CLF)',
    short: 'V1',
    series: [line('V1', '#06b6d4', { scale: 'V' })],
    axes: [axis(), axis({ scale: 'V' })],
    scales: { V: { range: atLeast(0, 0.1) } },
    pick: (s) => [num(s.V1)],
  },
  {
    title: 'QP solve time [µs]',
    short: 'QP time',
    series: [line('solve', '#a78bfa', { scale: 'us' })],
    axes: [axis(), axis({ scale: 'us' })],
    scales: { us: { range: atLeast(0, 10) } },
    pick: (s) => [num(s.qp?.solve_us)],
  },
];

export class Plots {
  #charts = [];
  #lastT = -Infinity;
  #dirty = false;
  #timer = 0;
  #window = WINDOWS_S[0];
  #paused = false;
  #range = null; // [t0, t1] shown while paused or zoomed; null = the newest #window seconds
  #controls;

  /** controls: {pause (button), window (select), signals (container for chart checkboxes)}. */
  constructor(container, controls = {}) {
    this.#controls = controls;
    for (const [ci, def] of CHARTS.entries()) {
      const box = document.createElement('div');
      box.className = 'plot';
      const title = document.createElement('div');
      title.className = 'plot-title';
      title.textContent = def.title;
      const body = document.createElement('div');
      body.className = 'plot-body';
      box.append(title, body);
      container.append(box);
      box.dataset.chart = String(ci);
      const buffer = new SeriesBuffer(1 + def.series.length, MAX_RATE_HZ * HISTORY_S);
      const opts = {
        width: 200, height: 120,
        scales: { x: { time: false, range: () => this.#xRange() }, ...def.scales },
        series: [{ label: 't', value: (u, v) => (v == null ? '–' : `${(v - this.#lastT).toFixed(1)} s`) }, ...def.series],
        axes: [{
          ...def.axes[0],
          // Ticks counted back from now, whatever the absolute server time.
          splits: () => this.#splits(),
          values: (u, ticks) => ticks.map((v) => this.#tickLabel(v)),
        }, ...def.axes.slice(1)],
        legend: { show: true, live: false },
        // Drag across a plot zooms (all plots, and pauses them); "live" returns to the newest.
        cursor: { sync: { key: 'safenav' }, drag: { x: true, y: false, setScale: false } },
        hooks: {
          setSelect: [(u) => {
            if (u.select.width < 3) return;
            const a = u.posToVal(u.select.left, 'x');
            const b = u.posToVal(u.select.left + u.select.width, 'x');
            u.setSelect({ left: 0, width: 0, top: 0, height: 0 }, false);
            this.zoom(a, b);
          }],
        },
      };
      const chart = new uPlot(opts, buffer.since(-Infinity), body);
      this.#charts.push({ def, buffer, chart, body });
      new ResizeObserver(() => this.#fit(chart, body)).observe(body);
    }
    controls.pause?.addEventListener('click', () => (this.#paused ? this.live() : this.pause()));
    if (controls.window) {
      controls.window.replaceChildren(...WINDOWS_S.map((s) => {
        const o = document.createElement('option');
        o.value = String(s);
        o.textContent = s >= 120 ? `${s / 60} min` : `${s} s`;
        return o;
      }));
      controls.window.addEventListener('change', () => this.setWindow(Number(controls.window.value)));
    }
    if (controls.signals) {
      controls.signals.replaceChildren(...CHARTS.map((def, i) => {
        const label = document.createElement('label');
        const box = document.createElement('input');
        box.type = 'checkbox';
        box.checked = true;
        box.value = String(i);
        box.addEventListener('change', () => this.showChart(i, box.checked));
        label.append(box, ` ${def.short}`);
        label.title = `show the plot "${def.title}" (click a legend entry to hide one line)`;
        return label;
      }));
    }
    this.#syncControls();
  }

  #xRange() {
    return this.#range ?? [this.#lastT - this.#window, this.#lastT];
  }

  #splits() {
    const [a, b] = this.#xRange();
    const span = b - a;
    const step = [5, 10, 30, 60, 120, 300].find((s) => span / s <= 3.5) ?? 600; // at most 4 labels: narrow plots
    const out = [];
    for (let ago = Math.ceil((this.#lastT - b) / step) * step; this.#lastT - ago >= a; ago += step) out.push(this.#lastT - ago);
    return out.reverse();
  }

  #tickLabel(v) {
    const ago = v - this.#lastT;
    return Math.abs(ago) >= 120 ? `${(ago / 60).toFixed(0)} min` : `${Math.round(ago)} s`;
  }

  /** Visible window [s] (one of WINDOWS_S, or any positive number). Unpauses. */
  setWindow(seconds) {
    if (!(seconds > 0)) return;
    this.#window = seconds;
    this.live();
  }

  /** Freezes the plots (samples are still kept); the view then stays on what was shown. */
  pause() {
    this.#paused = true;
    this.#range = this.#xRange();
    this.#syncControls();
  }

  /** Back to the newest #window seconds, updating. */
  live() {
    this.#paused = false;
    this.#range = null;
    this.#syncControls();
    this.#dirty = true;
    this.#redraw();
  }

  /** Shows [t0, t1] (server time [s]) on every plot, paused. */
  zoom(t0, t1) {
    if (!(t1 > t0)) return;
    this.#paused = true;
    this.#range = [t0, t1];
    this.#syncControls();
    for (const c of this.#charts) c.chart.setData(c.buffer.since(t0));
  }

  get paused() { return this.#paused; }
  get window() { return this.#window; }
  /** The x range shown [t0, t1] and the oldest sample kept (server time [s]). */
  view() {
    const [t0, t1] = this.#xRange();
    const first = this.#charts[0]?.buffer.since(-Infinity)[0];
    return { t0, t1, lastT: this.#lastT, oldest: first?.length ? first[0] : null, samples: first?.length ?? 0 };
  }

  /** Shows or hides one chart (signal choice). */
  showChart(index, shown) {
    const c = this.#charts[index];
    if (!c) return;
    c.body.parentElement.hidden = !shown;
    if (shown) this.#fit(c.chart, c.body);
  }

  #syncControls() {
    const b = this.#controls.pause;
    if (b) {
      b.textContent = this.#paused ? 'Live' : 'Pause';
      b.setAttribute('aria-pressed', String(this.#paused));
      b.title = this.#paused ? 'Back to the newest samples, updating' : 'Freeze the plots (samples are still recorded); drag across a plot to zoom';
    }
  }

  /** Adds one state frame; a time going backwards (server restart) starts the history afresh. */
  push(state) {
    const t = state?.t;
    if (!Number.isFinite(t)) return;
    if (t < this.#lastT) for (const c of this.#charts) c.buffer.clear();
    this.#lastT = t;
    for (const c of this.#charts) c.buffer.push([t, ...c.def.pick(state)]);
    this.#dirty = true;
    if (this.#paused) return;
    if (!this.#timer) this.#timer = setTimeout(() => requestAnimationFrame(() => this.#redraw()), this.#window > 60 ? REDRAW_LONG_MS : REDRAW_MS);
  }

  /** Puts the server's kept samples (oldest first) before the live ones, so a reload gets its
   * history back; samples at or after the first live one are left out (the page has them). */
  loadHistory(states) {
    if (!Array.isArray(states) || states.length === 0) return;
    for (const c of this.#charts) {
      const live = c.buffer.since(-Infinity).map((col) => Array.from(col));
      const firstLive = live[0].length ? live[0][0] : Infinity;
      c.buffer.clear();
      for (const s of states) if (s.t < firstLive) c.buffer.push([s.t, ...c.def.pick(s)]);
      for (let j = 0; j < live[0].length; j++) c.buffer.push(live.map((col) => col[j]));
    }
    const newest = states[states.length - 1].t;
    if (!(newest <= this.#lastT)) this.#lastT = newest;
    this.#dirty = true;
    if (!this.#paused) this.#redraw();
  }

  #redraw() {
    this.#timer = 0;
    if (!this.#dirty || this.#paused) return;
    this.#dirty = false;
    for (const c of this.#charts) {
      if (c.body.parentElement.hidden) continue;
      c.chart.setData(c.buffer.since(this.#lastT - this.#window));
    }
  }

  /** The y range a chart shows now (tests, the browser console). */
  scaleRange(chartIndex, key) {
    const sc = this.#charts[chartIndex]?.chart.scales[key];
    return sc ? { min: sc.min, max: sc.max } : null;
  }

  #fit(chart, body) {
    const legend = chart.root.querySelector('.u-legend');
    const h = Math.max(60, body.clientHeight - (legend?.offsetHeight ?? 0) - 4);
    chart.setSize({ width: Math.max(100, body.clientWidth), height: h });
  }
}
