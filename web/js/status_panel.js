// Status panel: one row per concern, each with a level (ok/warn/error) that says what is wrong.

const ROWS = [
  ['connection', 'server'],
  ['telemetry', 'state stream'],
  ['estop', 'emergency stop'],
  ['nav', 'navigation'],
  ['localization', 'localization'],
  ['mode', 'controller mode'],
  ['qp', 'QP'],
  ['clearance', 'min clearance'],
  ['base', 'base'],
  ['laser', 'laser'],
  ['loop', 'control loop'],
];

const fixed = (v, digits) => (Number.isFinite(v) ? v.toFixed(digits) : '–');
const LOC_LEVEL = { ok: 'ok', converging: 'warn', lost: 'error' };
const NAV_LEVEL = { idle: '', planning: 'ok', driving: 'ok', paused: 'warn', reached: 'ok', failed: 'error', estop: 'error' };

function deviceText(d, extra) {
  if (!d || typeof d !== 'object') return ['no report', 'warn'];
  const faults = Array.isArray(d.faults) ? d.faults.map(String) : [];
  const link = String(d.link ?? '?');
  const parts = [`link ${link}`, ...extra(d)];
  if (faults.length) parts.push(`faults: ${faults.join(', ')}`);
  return [parts.join(' · '), link !== 'ok' || faults.length ? 'error' : 'ok'];
}

export class StatusPanel {
  #dd = new Map();
  #lastOverruns = null;

  constructor(dl) {
    for (const [key, label] of ROWS) {
      const dt = document.createElement('dt');
      dt.textContent = label;
      const dd = document.createElement('dd');
      dd.dataset.row = key;
      dd.textContent = '–';
      dl.append(dt, dd);
      this.#dd.set(key, dd);
    }
  }

  set(key, text, level = '') {
    const dd = this.#dd.get(key);
    if (dd.textContent !== text) dd.textContent = text;
    if (dd.dataset.level !== level) dd.dataset.level = level;
  }

  setConnection(status, hello) {
    if (status === 'connected' && hello) {
      this.set('connection', `connected · ${hello.server ?? 'safenav'} · role ${hello.role ?? '?'}`, 'ok');
    } else {
      this.set('connection', status, 'error');
    }
  }

  /** Telemetry age [s] since the last state frame; called on a timer. */
  setAge(seq, ageS, stale) {
    if (seq == null) this.set('telemetry', 'no state received yet', 'warn');
    else this.set('telemetry', stale ? `stale: nothing for ${ageS.toFixed(1)} s (seq ${seq})` : `live · seq ${seq}`, stale ? 'error' : 'ok');
  }

  /** The localization row: state, confidence, position spread (docs/ui.md). */
  setLocalization(l) {
    if (!l || l.state === 'off') {
      this.set('localization', 'off (odometry from the initial pose)', '');
      return;
    }
    const c = l.covariance ?? {};
    const sigma = Math.sqrt(Math.max(c.xx ?? 0, c.yy ?? 0, 0));
    const parts = [l.degraded ? 'ok, slowed' : l.state, `confidence ${fixed(l.confidence, 2)}`, `σ ${fixed(sigma, 2)} m`];
    if (l.reason) parts.push(l.reason);
    this.set('localization', parts.join(' · '), LOC_LEVEL[l.state] ?? 'warn');
  }

  setState(s) {
    const estop = s.estop?.engaged;
    this.set('estop', estop ? `ENGAGED${s.estop.reason ? ': ' + s.estop.reason : ''}` : 'released', estop ? 'error' : 'ok');
    const m = s.mission;
    const mission = m && m.count > 0 ? ` · mission ${Math.min(m.index + 1, m.count)}/${m.count}` : '';
    if (s.fault) {
      // A device fault paused the goal: only the operator's resume drives on (docs/safety.md).
      this.set('nav', `${s.nav ?? '?'}${mission} · ${s.fault}: fix it, then press resume`, 'error');
    } else {
      this.set('nav', `${s.nav ?? '?'}${mission}`, NAV_LEVEL[s.nav] ?? 'warn');
    }
    this.setLocalization(s.localization);
    this.set('mode', `${s.mode ?? '?'} · V1 ${fixed(s.V1, 3)}`);
    const qpOk = String(s.qp?.status ?? '').toLowerCase() === 'optimal';
    const control = s.control_status ? ` · control ${s.control_status}` : '';
    // A QP that is not solved while idle is expected (nothing to solve); while driving it is a fault.
    const navigating = ['planning', 'driving'].includes(s.nav);
    // Outside driving the controller does not run: its last status would read as a fault.
    if (s.nav === 'driving' || qpOk) {
      this.set('qp', `${s.qp?.status ?? '?'} · ${fixed(s.qp?.solve_us, 1)} µs${control}`, qpOk ? 'ok' : navigating ? 'error' : '');
    } else {
      this.set('qp', `not running (${s.nav ?? '?'})`, '');
    }
    const margin = Number.isFinite(s.min_clearance) && Number.isFinite(s.z_safe) ? s.min_clearance - s.z_safe : NaN;
    this.set('clearance', `${fixed(s.min_clearance, 2)} m (z_safe ${fixed(s.z_safe, 2)} m)`,
      !Number.isFinite(margin) ? '' : margin < 0 ? 'error' : margin < 0.1 ? 'warn' : 'ok');
    const [baseText, baseLevel] = deviceText(s.devices?.base, (d) =>
      [d.mode ? String(d.mode) : null, Number.isFinite(d.battery_voltage) ? `battery ${d.battery_voltage.toFixed(1)} V` : null].filter(Boolean));
    this.set('base', baseText, baseLevel);
    const [laserText, laserLevel] = deviceText(s.devices?.laser, (d) => (d.model ? [String(d.model)] : []));
    this.set('laser', laserText, laserLevel);
    const overruns = s.loop?.overruns;
    const rising = this.#lastOverruns !== null && overruns > this.#lastOverruns;
    this.#lastOverruns = Number.isFinite(overruns) ? overruns : null;
    const cycle = Number.isFinite(s.loop?.last_cycle_ms) ? ` · cycle ${s.loop.last_cycle_ms.toFixed(2)} ms` : '';
    this.set('loop', `${fixed(s.loop?.period_ms, 0)} ms${cycle} · ${Number.isFinite(overruns) ? overruns : '?'} overruns`, rising ? 'warn' : 'ok');
  }
}
