// The event log: server events, refused commands and connection changes, newest first, bounded.
// The server keeps its newest events and sends them on connect ("events"), so a reload still
// shows why the robot paused; entries can be filtered (level, text) and downloaded.

const MAX_ENTRIES = 500;
const LEVELS = new Set(['info', 'warn', 'error']);
const RANK = { info: 0, warn: 1, error: 2 };

const clock = (ms) => new Date(ms).toLocaleTimeString([], { hour12: false });

export class EventLog {
  #list;
  #entries = []; // {at: wall ms or null, t: server s or null, level, message, source}, oldest first
  #offset = null; // wall s - server s, once a state frame told it
  #minLevel = 'info';
  #text = '';

  /** controls: {clear, level (select), filter (input), download (button)}, all optional. */
  constructor(list, clearButton, controls = {}) {
    this.#list = list;
    clearButton?.addEventListener('click', () => {
      this.#entries = [];
      this.#render();
    });
    controls.level?.addEventListener('change', () => {
      this.#minLevel = controls.level.value;
      this.#render();
    });
    controls.filter?.addEventListener('input', () => {
      this.#text = controls.filter.value.trim().toLowerCase();
      this.#render();
    });
    controls.download?.addEventListener('click', () => this.download());
  }

  /** Adds an entry; message is shown as text (never parsed as HTML). t = server time [s] if known. */
  add(level, message, { t = null, source = 'ui' } = {}) {
    this.#push({ at: Date.now(), t: Number.isFinite(t) ? t : null, level: LEVELS.has(level) ? level : 'info', message: String(message), source });
    this.#render();
  }

  /** The server's kept events (oldest first): they replace the server entries seen before. */
  setHistory(events) {
    if (!Array.isArray(events)) return;
    const local = this.#entries.filter((e) => e.source !== 'server');
    const server = events.filter((e) => e && typeof e.message === 'string').map((e) => ({
      at: Number.isFinite(e.t) && this.#offset !== null ? (e.t + this.#offset) * 1000 : null,
      t: Number.isFinite(e.t) ? e.t : null,
      level: LEVELS.has(e.level) ? e.level : 'info',
      message: e.message,
      source: 'server',
      history: true,
    }));
    // Replayed entries without a known wall time sort before everything seen live.
    this.#entries = [...server, ...local].sort((a, b) => (a.at ?? -Infinity) - (b.at ?? -Infinity));
    while (this.#entries.length > MAX_ENTRIES) this.#entries.shift();
    this.#render();
  }

  /** Server time of the newest state frame: gives replayed events their wall-clock time. */
  setClock(serverT) {
    if (!Number.isFinite(serverT)) return;
    const first = this.#offset === null;
    this.#offset = Date.now() / 1000 - serverT;
    if (!first) return;
    let changed = false;
    for (const e of this.#entries) {
      if (e.at === null && e.t !== null) {
        e.at = (e.t + this.#offset) * 1000;
        changed = true;
      }
    }
    if (changed) this.#render();
  }

  /** Entries passing the filter, newest first. */
  visible() {
    return this.#entries.filter((e) => RANK[e.level] >= RANK[this.#minLevel]
      && (this.#text === '' || e.message.toLowerCase().includes(this.#text))).reverse();
  }

  /** All entries as text lines (oldest first), as downloaded. */
  text() {
    return this.#entries.map((e) => `${e.at === null ? '?' : new Date(e.at).toISOString()}\t${e.t === null ? '' : e.t.toFixed(3)}\t${e.level}\t${e.source}\t${e.message}`).join('\n') + '\n';
  }

  download() {
    const blob = new Blob([`# safenav events: wall time, server t [s], level, source, message\n${this.text()}`], { type: 'text/plain' });
    const a = document.createElement('a');
    a.href = URL.createObjectURL(blob);
    a.download = `safenav-events-${new Date().toISOString().replace(/[:.]/g, '-')}.txt`;
    document.body.append(a);
    a.click();
    a.remove();
    setTimeout(() => URL.revokeObjectURL(a.href), 1000);
  }

  #push(entry) {
    this.#entries.push(entry);
    while (this.#entries.length > MAX_ENTRIES) this.#entries.shift();
  }

  #render() {
    this.#list.replaceChildren(...this.visible().map((e) => {
      const li = document.createElement('li');
      li.dataset.level = e.level;
      li.dataset.source = e.source;
      if (e.history) li.dataset.history = 'true';
      const t = document.createElement('span');
      t.className = 't';
      t.textContent = e.at === null ? (e.t === null ? '–' : `t ${e.t.toFixed(0)} s`) : clock(e.at);
      if (e.t !== null) t.title = `server time ${e.t.toFixed(3)} s${e.history ? ' (kept by the server, sent on connect)' : ''}`;
      const lvl = document.createElement('span');
      lvl.className = 'lvl';
      lvl.textContent = e.level;
      const msg = document.createElement('span');
      msg.className = 'msg';
      msg.textContent = e.message;
      li.append(t, lvl, msg);
      return li;
    }));
  }
}
