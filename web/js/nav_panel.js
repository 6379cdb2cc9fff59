// Navigation feedback, as in Nav2's RViz panel: the goal, the current leg of the route, the
// distance remaining, elapsed time, an ETA, the recoveries of this goal, and why the robot is
// paused. From state.progress (server) and the pause events; the ETA divides the distance
// remaining by the rate it fell over the last few seconds.

const ETA_WINDOW_S = 5; // [s] the rate of progress is measured over this window
const MIN_RATE = 0.01; // [m/s] slower progress gives no ETA

const ROWS = [
  ['goal', 'goal'],
  ['leg', 'leg'],
  ['remaining', 'distance remaining'],
  ['elapsed', 'elapsed'],
  ['eta', 'ETA'],
  ['recoveries', 'recoveries'],
  ['reason', 'paused because'],
];

export const fmtDuration = (s) => {
  if (!Number.isFinite(s) || s < 0) return '–';
  const m = Math.floor(s / 60);
  const sec = Math.floor(s % 60);
  return m > 0 ? `${m} min ${String(sec).padStart(2, '0')} s` : `${s.toFixed(1)} s`;
};

/** Distance rate [m/s] from samples [{t, remaining}] over the last windowS (positive = closing). */
export function closingRate(samples, windowS = ETA_WINDOW_S) {
  if (samples.length < 2) return NaN;
  const last = samples[samples.length - 1];
  let first = samples[0];
  for (const s of samples) if (last.t - s.t <= windowS) { first = s; break; }
  const dt = last.t - first.t;
  return dt > 0.5 ? (first.remaining - last.remaining) / dt : NaN;
}

export class NavPanel {
  #dd = new Map();
  #samples = [];
  #goalKey = '';
  pauseReason = '';

  constructor(dl) {
    for (const [key, label] of ROWS) {
      const dt = document.createElement('dt');
      dt.textContent = label;
      dt.dataset.row = key;
      const dd = document.createElement('dd');
      dd.dataset.row = key;
      dd.textContent = '–';
      dl.append(dt, dd);
      this.#dd.set(key, [dt, dd]);
    }
  }

  #set(key, text, level = '') {
    const [, dd] = this.#dd.get(key);
    if (dd.textContent !== text) dd.textContent = text;
    if (dd.dataset.level !== level) dd.dataset.level = level;
  }

  /**
   * Pause and resume events (live or replayed): the reason for "paused". The navigator says
   * only "paused"; the access gate says why ("control lease of … ended …: robot paused").
   */
  onEvent(message, t) {
    const m = String(message);
    if (m === 'resumed' || /^goal (\d+ of \d+ )?reached|^mission complete|^navigation cancelled/.test(m)) {
      this.pauseReason = '';
    } else if (m === 'paused') {
      // An explanation that came with it (within 2 s) stays; otherwise an operator paused.
      if (!(this.pauseReason && Math.abs((t ?? 0) - (this.pauseT ?? -1e9)) < 2)) this.pauseReason = 'an operator paused the goal (Pause)';
      this.pauseT = t ?? 0;
    } else if (/paused/.test(m)) {
      this.pauseReason = m;
      this.pauseT = t ?? 0;
    }
  }

  update(s) {
    const p = s.progress;
    const paused = s.nav === 'paused';
    this.#set('reason', paused ? (this.pauseReason || 'paused (reason not known to this page)') : '–', paused ? 'warn' : '');
    if (!p || !s.goal) {
      this.#samples = [];
      for (const k of ['goal', 'leg', 'remaining', 'elapsed', 'eta', 'recoveries']) this.#set(k, '–');
      this.#set('goal', s.nav === 'reached' ? 'reached' : 'none');
      return;
    }
    const key = `${s.goal.x},${s.goal.y},${s.goal.yaw},${s.mission?.index}`;
    if (key !== this.#goalKey) {
      this.#goalKey = key;
      this.#samples = [];
    }
    const m = s.mission;
    const which = m && m.count > 1 ? `waypoint ${m.index + 1} of ${m.count} · ` : '';
    this.#set('goal', `${which}(${s.goal.x.toFixed(2)}, ${s.goal.y.toFixed(2)}) ${((s.goal.yaw * 180) / Math.PI).toFixed(0)}°`);
    this.#set('leg', p.route_count > 0 ? `${Math.min(p.route_index + 1, p.route_count)} of ${p.route_count}${p.recovery && p.recovery !== 'idle' ? ` · recovery: ${p.recovery}${p.recovery_step && p.recovery_step !== 'none' ? ` (${p.recovery_step.replaceAll('_', ' ')})` : ''}` : ''}` : 'waiting for a route');
    const rem = Number.isFinite(p.remaining) ? p.remaining : NaN;
    this.#set('remaining', Number.isFinite(rem) ? `${rem.toFixed(2)} m` : '–');
    this.#set('elapsed', fmtDuration(p.elapsed));
    if (Number.isFinite(rem) && Number.isFinite(s.t) && !paused) {
      this.#samples.push({ t: s.t, remaining: rem });
      while (this.#samples.length > 2 && s.t - this.#samples[0].t > 2 * ETA_WINDOW_S) this.#samples.shift();
    }
    const rate = closingRate(this.#samples);
    this.#set('eta', paused ? 'paused' : rate > MIN_RATE ? `${fmtDuration(rem / rate)} (at ${rate.toFixed(2)} m/s)` : '–');
    this.#set('recoveries', String(p.recoveries ?? 0), p.recoveries > 0 ? 'warn' : '');
  }
}
