// Emergency stop: the button and the Space key (anywhere on the page, even in a text field) send
// "estop" over the WebSocket; if the socket is down or no ack comes quickly, the same stop goes
// over HTTP (POST /api/v1/estop) too: a stop must get through by whichever path still works.
// Release is a deliberate click only (no key).

const ACK_WAIT_MS = 400; // then also try HTTP
export const ESTOP_KEY = ' ';

export class EstopControl {
  #button;
  #release;
  #conn;
  #log;
  #headers;
  #releaseWhy = ''; // why this page may not release the stop ('' = it may)
  #releaseLabel = 'Release';
  #connected = false;
  #reason = '';
  engaged = false;

  /** headers() gives extra HTTP headers for the fallback path (the bearer token, if signed in). */
  constructor(button, release, connection, log, { headers = () => ({}) } = {}) {
    this.#button = button;
    this.#release = release;
    this.#conn = connection;
    this.#log = log;
    this.#headers = headers;
    button.addEventListener('click', () => this.stop('operator: stop button'));
    release.addEventListener('click', () => this.#releaseStop());
    // Capture phase, before any focused control: Space must stop, not toggle a checkbox or scroll.
    const onKey = (e) => {
      if (e.key !== ESTOP_KEY) return;
      e.preventDefault();
      e.stopPropagation();
      if (e.type === 'keydown' && !e.repeat) this.stop('operator: Space key');
    };
    window.addEventListener('keydown', onKey, { capture: true });
    window.addEventListener('keyup', onKey, { capture: true });
  }

  /** Sends the stop by every path available; resolves true once one path confirmed it. */
  async stop(reason) {
    this.#button.classList.remove('failed');
    this.#button.classList.add('sent');
    setTimeout(() => this.#button.classList.remove('sent'), 600);
    const viaWs = this.#conn.isOpen
      ? this.#conn.request('estop', { reason }).then(() => true, (e) => { this.#log('error', `estop over WebSocket failed: ${e.message}`); return false; })
      : Promise.resolve(false);
    const quick = await Promise.race([viaWs, new Promise((r) => setTimeout(() => r(null), ACK_WAIT_MS))]);
    if (quick === true) return true;
    const viaHttp = await this.#httpStop(reason);
    const ok = viaHttp || (await viaWs);
    if (!ok) {
      this.#button.classList.add('failed');
      this.#log('error', 'EMERGENCY STOP NOT CONFIRMED by the server: use the hardware stop');
    }
    return ok;
  }

  async #httpStop(reason) {
    try {
      const r = await fetch('/api/v1/estop', { method: 'POST', headers: { 'content-type': 'application/json', ...this.#headers() }, body: JSON.stringify({ reason }) });
      if (r.ok) this.#log('warn', 'estop sent over HTTP (WebSocket did not confirm in time)');
      return r.ok;
    } catch (e) {
      this.#log('error', `estop over HTTP failed: ${e.message}`);
      return false;
    }
  }

  /**
   * Who may release: only the control holder (or whoever takes the free lease by releasing).
   * why = '' if this page may; label says who may, on the button itself.
   */
  setReleaseRule(why, label) {
    if (why === this.#releaseWhy && label === this.#releaseLabel) return;
    this.#releaseWhy = why;
    this.#releaseLabel = label;
    this.#renderRelease();
    if (this.engaged) this.show(this.engaged, this.#reason, this.#connected);
  }

  #renderRelease() {
    const r = this.#release;
    r.disabled = !this.engaged || !this.#connected || this.#releaseWhy !== '';
    if (r.textContent !== this.#releaseLabel) r.textContent = this.#releaseLabel;
    r.title = !this.engaged ? 'Release the emergency stop (not engaged)'
      : this.#releaseWhy ? `Release the emergency stop: ${this.#releaseWhy}` : 'Release the emergency stop (a deliberate click; no key)';
  }

  async #releaseStop() {
    try {
      await this.#conn.request('release');
      this.#log('info', 'emergency stop released by the operator');
    } catch (e) {
      this.#log('error', `release refused: ${e.message}`);
    }
  }

  /** From each state frame: banner, button states, page title. */
  show(engaged, reason, connected) {
    this.engaged = engaged;
    this.#reason = reason;
    this.#connected = connected;
    this.#renderRelease();
    document.body.classList.toggle('estop', engaged);
    const banner = document.getElementById('estop-banner');
    banner.hidden = !engaged;
    document.getElementById('estop-reason').textContent = reason ? `— ${reason}` : '';
    // How to get out of it, said on the banner itself: which button, and who may press it.
    const hint = document.getElementById('estop-hint');
    if (hint) {
      const how = !connected ? 'not connected: release needs the server (reconnecting)'
        : this.#releaseWhy ? `to release: the operator in control clicks “${this.#releaseLabel}” (top right) — ${this.#releaseWhy}`
          : `to release: check the robot's surroundings, then click “${this.#releaseLabel}” (top right); Space does not release`;
      const text = `the robot will not move until released · ${how}`;
      if (hint.textContent !== text) hint.textContent = text;
    }
    document.title = engaged ? '■ E-STOP · safenav' : 'safenav';
  }
}
