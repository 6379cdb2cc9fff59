// Teleop: drive by hand through the server's safety filter (op "teleop", docs/api.md). The Drive
// button (or T) arms it; then a joystick pad on the map (pointer and touch), W/A/S/D or the
// arrow keys (held = dead-man) and a gamepad's left stick (Gamepad API) give the command, which
// is sent every SEND_MS while held. Letting go sends one zero command at once; whatever happens
// to this page (a closed tab, a lost connection), the server stops the robot by itself
// TELEOP_VALID_S after the last command it received. What the server sent, and what limited it,
// is shown under the pad and drawn on the map (teleopLayer).
import { colors } from './colors.js';

export const SEND_MS = 100; // 10 Hz: five renewals inside the server's 0.5 s validity
export const TELEOP_VALID_S = 0.5; // [s] the server's validity of one command (kTeleopValidity)
export const SPEEDS = { slow: { v: 0.2, omega: 0.5 }, normal: { v: 0.5, omega: 1.0 }, fast: { v: 0.8, omega: 1.5 } };
const DEADZONE = 0.15; // gamepad sticks rest a little off centre

const KEYS = {
  w: [1, 0], arrowup: [1, 0], s: [-1, 0], arrowdown: [-1, 0],
  a: [0, 1], arrowleft: [0, 1], d: [0, -1], arrowright: [0, -1],
};

/** What the safety filter's limit names mean, for the operator. */
export const LIMIT_TEXT = {
  none: 'nothing: sent as asked',
  braking_bound: 'the braking distance to an obstacle',
  barrier: 'a barrier (CBF) row of an obstacle',
  recovery: 'recovery speed: the robot is inside z_safe',
  acceleration: 'the acceleration limit',
  speed_limit: 'max_speed or a speed zone',
  no_reverse: 'no reversing: max_reverse_speed = 0 (the laser cannot see behind)',
  yaw_rate: 'max_yaw_rate',
  infeasible: 'braking: no speed keeps the braking distance',
  fault: 'no fresh laser scan or odometry: stopped',
};

const fmt = (x) => (Number.isFinite(x) ? x.toFixed(2) : '–');

/**
 * parts: {button, speed (select), pad, knob, status}; conn: Connection; access: AccessState;
 * log(level, text).
 */
export class Teleop {
  armed = false;
  sent = 0; // teleop messages sent (tests)
  #p;
  #conn;
  #access;
  #log;
  #keys = new Set();
  #pad = null; // {pointerId, x, y} while the pad is held (x right, y forward, unit disc)
  #timer = 0;
  #moving = false; // the last command sent was not zero
  #lastError = '';

  constructor(parts, conn, access, log) {
    this.#p = parts;
    this.#conn = conn;
    this.#access = access;
    this.#log = log;
    parts.button.addEventListener('click', () => this.setArmed(!this.armed));
    // A focused list would take the arrow keys (and W/S as type-ahead): hand them back at once.
    parts.speed?.addEventListener('change', () => parts.speed.blur());
    window.addEventListener('keydown', (e) => this.#key(e, true));
    window.addEventListener('keyup', (e) => this.#key(e, false));
    // A key released while the page had no focus never sends keyup: let go of everything.
    window.addEventListener('blur', () => this.#releaseAll());
    document.addEventListener('visibilitychange', () => { if (document.hidden) this.#releaseAll(); });
    const pad = parts.pad;
    pad.addEventListener('pointerdown', (e) => {
      if (!this.armed || this.#pad) return;
      e.preventDefault();
      pad.setPointerCapture(e.pointerId);
      this.#pad = { pointerId: e.pointerId, x: 0, y: 0 };
      this.#padMove(e);
    });
    pad.addEventListener('pointermove', (e) => this.#padMove(e));
    const up = (e) => {
      if (this.#pad?.pointerId !== e.pointerId) return;
      this.#pad = null;
      this.#drawKnob(0, 0);
      this.#tick();
    };
    pad.addEventListener('pointerup', up);
    pad.addEventListener('pointercancel', up);
    pad.addEventListener('lostpointercapture', up);
    this.setArmed(false);
  }

  /** Arms or disarms the inputs; disarming stops the robot (a zero command). */
  setArmed(armed) {
    this.armed = armed;
    this.#p.button.setAttribute('aria-pressed', String(armed));
    this.#p.pad.hidden = !armed;
    this.#p.status.hidden = !armed;
    if (!armed) this.#releaseAll();
    clearInterval(this.#timer);
    this.#timer = armed ? setInterval(() => this.#tick(), SEND_MS) : 0;
    this.#render(null);
  }

  /** The command the inputs ask for now [m/s, rad/s]: the pad, else the keys, else a gamepad. */
  command() {
    const max = SPEEDS[this.#p.speed?.value] ?? SPEEDS.normal;
    let fwd = 0, turn = 0;
    if (this.#pad) {
      fwd = this.#pad.y;
      turn = -this.#pad.x;
    } else if (this.#keys.size) {
      for (const k of this.#keys) {
        fwd += KEYS[k][0];
        turn += KEYS[k][1];
      }
      fwd = Math.max(-1, Math.min(1, fwd));
      turn = Math.max(-1, Math.min(1, turn));
    } else {
      const g = this.#gamepad();
      fwd = g.fwd;
      turn = g.turn;
    }
    return { v: fwd * max.v, omega: turn * max.omega };
  }

  /** Shows the server's view of teleop (state.teleop, or null when not driving by hand). */
  show(state) {
    this.#render(state?.teleop ?? null);
  }

  #key(e, down) {
    const k = e.key.toLowerCase();
    if (!(k in KEYS)) return;
    if (e.target instanceof HTMLInputElement || e.target instanceof HTMLSelectElement || e.ctrlKey || e.metaKey || e.altKey) return;
    if (!this.armed) return;
    e.preventDefault(); // arrows would scroll the page
    if (down) this.#keys.add(k);
    else this.#keys.delete(k);
    if (!down || !e.repeat) this.#tick(); // press and release act at once, not at the next tick
  }

  #releaseAll() {
    this.#keys.clear();
    this.#pad = null;
    this.#drawKnob(0, 0);
    this.#tick();
  }

  #padMove(e) {
    if (this.#pad?.pointerId !== e.pointerId) return;
    const r = this.#p.pad.getBoundingClientRect();
    const radius = r.width / 2;
    let x = (e.clientX - (r.left + radius)) / radius;
    let y = -(e.clientY - (r.top + r.height / 2)) / radius;
    const n = Math.hypot(x, y);
    if (n > 1) {
      x /= n;
      y /= n;
    }
    this.#pad.x = x;
    this.#pad.y = y;
    this.#drawKnob(x, y);
  }

  #drawKnob(x, y) {
    this.#p.knob.style.transform = `translate(calc(-50% + ${x * 40}px), calc(-50% + ${-y * 40}px))`;
  }

  #gamepad() {
    const pads = typeof navigator.getGamepads === 'function' ? navigator.getGamepads() : [];
    for (const g of pads ?? []) {
      if (!g?.connected || g.axes.length < 2) continue;
      const dz = (a) => (Math.abs(a) < DEADZONE ? 0 : (a - Math.sign(a) * DEADZONE) / (1 - DEADZONE));
      return { fwd: -dz(g.axes[1]), turn: -dz(g.axes[0]) };
    }
    return { fwd: 0, turn: 0 };
  }

  /** Sends the command if something is held, or one zero command right after letting go. */
  #tick() {
    const cmd = this.armed ? this.command() : { v: 0, omega: 0 };
    const moving = cmd.v !== 0 || cmd.omega !== 0;
    if (!moving && !this.#moving) return;
    this.#moving = moving;
    const why = this.#access.why('teleop');
    if (why) {
      this.#error(`teleop not sent: ${why}`);
      return;
    }
    if (!this.#conn.isOpen) return; // the server stops the robot itself within 0.5 s
    this.sent++;
    this.#conn.request('teleop', cmd).then(() => { this.#lastError = ''; }, (e) => this.#error(`teleop refused: ${e.message}`));
  }

  #error(text) {
    if (text === this.#lastError) return; // 10 Hz of the same refusal is one log line
    this.#lastError = text;
    this.#log('warn', text);
    this.#p.status.dataset.level = 'error';
    this.#p.status.textContent = text;
  }

  #render(t) {
    const el = this.#p.status;
    if (!this.armed) return;
    if (!t) {
      if (this.#lastError) return;
      el.dataset.level = 'idle';
      el.textContent = 'hold W/A/S/D, the arrows, the pad or a gamepad stick to drive; let go to stop';
      return;
    }
    const limited = t.limit && t.limit !== 'none';
    el.dataset.level = limited ? 'warn' : 'ok';
    el.dataset.limit = t.limit ?? 'none';
    const at = Array.isArray(t.obstacle) ? ` at (${fmt(t.obstacle[0])}, ${fmt(t.obstacle[1])})` : '';
    el.textContent = `asked v ${fmt(t.request?.v)} ω ${fmt(t.request?.omega)} → sent v ${fmt(t.command?.v)} ω ${fmt(t.command?.omega)}`
      + ` · limited by ${LIMIT_TEXT[t.limit] ?? t.limit}${at}`;
  }
}

/** The obstacle that limited the last teleop command, ringed on the map (above the robot: it is
 *  often right beside it), with a dashed line from the robot. */
export const teleopLayer = {
  name: 'teleop',
  draw(ctx, view, model) {
    const t = model.state?.teleop;
    const pose = model.state?.pose;
    if (!t || !Array.isArray(t.obstacle) || !pose) return;
    const o = view.worldToScreen(t.obstacle[0], t.obstacle[1]);
    const r = view.worldToScreen(pose.x, pose.y);
    view.applyScreenTo(ctx);
    ctx.strokeStyle = colors.teleopLimit;
    ctx.lineWidth = 2;
    ctx.setLineDash([5, 4]);
    ctx.beginPath();
    ctx.moveTo(r.x, r.y);
    ctx.lineTo(o.x, o.y);
    ctx.stroke();
    ctx.setLineDash([]);
    ctx.lineWidth = 3;
    ctx.beginPath();
    ctx.arc(o.x, o.y, 8, 0, 2 * Math.PI);
    ctx.stroke();
  },
};
