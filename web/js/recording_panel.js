// The Recording panel: starts and stops the server's MCAP recording (record_start /
// record_stop, operator role) and shows, from each state message's "recording" object, whether
// it runs, the file's name, its size and how many items were dropped on the way.
const mb = (bytes) => (Number.isFinite(bytes) ? `${(bytes / 1e6).toFixed(bytes < 1e7 ? 2 : 1)} MB` : '–');

export class RecordingPanel {
  #els;
  #active = false;
  #busy = false;

  /** els: {button, status}; request(op) -> promise of the ack's result; log(level, text). */
  constructor(els, request, log) {
    this.#els = els;
    els.button.addEventListener('click', async () => {
      if (this.#busy) return;
      this.#busy = true;
      els.button.disabled = true;
      const op = this.#active ? 'record_stop' : 'record_start';
      try {
        const r = await request(op);
        if (op === 'record_start') log('info', `recording to ${r.file}`);
        else log('info', `recording ${r.file} stopped: ${mb(r.bytes)}, ${r.frames} frames, ${r.dropped} dropped`);
      } catch (e) {
        log('error', `${op} refused: ${e.message}`);
      } finally {
        this.#busy = false;
        els.button.disabled = false;
      }
    });
  }

  /** From a state message: its "recording" object (absent on old servers and in a replay). */
  update(rec) {
    const { button, status } = this.#els;
    this.#active = Boolean(rec?.active);
    button.textContent = this.#active ? 'Stop recording' : 'Record';
    button.setAttribute('aria-pressed', String(this.#active));
    status.dataset.level = this.#active ? (rec.dropped > 0 ? 'warn' : 'active') : '';
    if (!rec) status.textContent = '–';
    else if (this.#active) status.textContent = `recording ${rec.file} · ${mb(rec.bytes)} · ${rec.dropped} dropped`;
    else status.textContent = rec.file ? `not recording (last: ${rec.file}, ${mb(rec.bytes)}, ${rec.dropped} dropped)` : 'not recording';
  }

  /** Disables the button with the reason when this session may not record. */
  setLocked(why) {
    this.#els.button.disabled = Boolean(why) || this.#busy;
    this.#els.button.title = why || 'Start or stop the MCAP recording of this run (opens in Foxglove / Lichtblick)';
  }
}
