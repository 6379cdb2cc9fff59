// The replay timeline under the map: play / pause, a scrubber over the recording's time range
// (dragging seeks as it goes, at most every SCRUB_MS), the time and the speed. Drives a
// ReplayConnection and follows its 'playback' events.
const SCRUB_MS = 150; // seeks while dragging, at most this often
const fmt = (s) => `${Math.floor(s / 60)}:${(s % 60).toFixed(1).padStart(4, '0')}`;

export class Timeline {
  #conn;
  #els;
  #dragging = false;
  #lastSeek = 0;

  /** els: {bar, play, scrub, time, speed} */
  constructor(conn, els) {
    this.#conn = conn;
    this.#els = els;
    els.bar.hidden = false;
    els.play.addEventListener('click', () => (conn.playback.status === 'playing' ? conn.pause() : conn.play()));
    els.scrub.addEventListener('input', () => {
      this.#dragging = true;
      this.#showTime(this.#scrubNs());
      const now = performance.now();
      if (now - this.#lastSeek >= SCRUB_MS) {
        this.#lastSeek = now;
        conn.seek(this.#scrubNs());
      }
    });
    els.scrub.addEventListener('change', () => {
      this.#dragging = false;
      conn.seek(this.#scrubNs());
    });
    els.speed.addEventListener('change', () => conn.setSpeed(Number(els.speed.value)));
    conn.addEventListener('playback', (e) => this.#render(e.detail));
  }

  #scrubNs() {
    const { startNs, endNs } = this.#conn.playback;
    return startNs + (Number(this.#els.scrub.value) / Number(this.#els.scrub.max)) * (endNs - startNs);
  }

  #showTime(ns) {
    const { startNs, endNs } = this.#conn.playback;
    this.#els.time.textContent = `${fmt(Math.max(0, ns - startNs) / 1e9)} / ${fmt((endNs - startNs) / 1e9)}`;
  }

  #render(p) {
    const { bar, play, scrub, speed } = this.#els;
    bar.dataset.status = p.status;
    play.textContent = p.status === 'playing' ? 'Pause' : 'Play';
    play.setAttribute('aria-label', p.status === 'playing' ? 'pause the replay' : 'play the replay');
    if (!this.#dragging) {
      const span = p.endNs - p.startNs;
      scrub.value = String(span > 0 ? Math.round(((p.timeNs - p.startNs) / span) * Number(scrub.max)) : 0);
      this.#showTime(p.timeNs);
    }
    if (Number(speed.value) !== p.speed && [...speed.options].some((o) => Number(o.value) === p.speed)) speed.value = String(p.speed);
  }
}
