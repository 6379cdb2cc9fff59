// The clearance overlay: what the planner sees, for the robot_radius, z_safe and route_margin
// of the roadmap in use. The server classes every cell (GET /api/v1/clearance: version, bands,
// grid; the PNG holds class × 85 per cell, drawn on the planner thread once per roadmap); this
// layer colours the classes. While shown it asks for the version every POLL_MS and reloads the
// image when it changed: a z_safe change rebuilds the roadmap, and with it the overlay.

export const POLL_MS = 1000;
/** Colour per grey value of the PNG: blocked (the obstacle itself), too close, margin, free. */
export const CLASS_RGBA = {
  0: [0, 0, 0, 0],
  85: [239, 68, 68, 115], // < robot_radius + z_safe: the barriers keep the robot out
  170: [245, 158, 11, 90], // < ... + margin: no goal, no route (the robot may stand here)
  255: [34, 197, 94, 40], // goals and routes fit
};

const CLASS_NAMES = { 0: 'blocked', 85: 'too_close', 170: 'margin', 255: 'free' };

export class ClearanceOverlay {
  name = 'clearance';
  meta = null; // the /api/v1/clearance answer of the drawn image
  loads = 0; // images decoded so far (tests)
  requestHeaders = () => ({});
  #image = null;
  #classes = null; // grey value per pixel, row 0 = top (as the PNG)
  #timer = 0;
  #busy = false;

  /** onChange(meta) after a new image is ready; onError(text) when the server has none. */
  constructor(onChange, onError = () => {}) {
    this.onChange = onChange;
    this.onError = onError;
  }

  /** Polls while shown; hidden, it costs nothing. */
  setShown(shown) {
    clearInterval(this.#timer);
    this.#timer = 0;
    if (!shown) return;
    this.refresh();
    this.#timer = setInterval(() => this.refresh(), POLL_MS);
  }

  async refresh() {
    if (this.#busy) return;
    this.#busy = true;
    try {
      const r = await fetch('/api/v1/clearance', { cache: 'no-store', headers: this.requestHeaders() });
      const meta = await r.json();
      if (!r.ok) throw new Error(meta.message ?? `HTTP ${r.status}`);
      if (this.meta && meta.version === this.meta.version && meta.image === this.meta.image) return;
      const png = await fetch(meta.image, { headers: this.requestHeaders() });
      if (!png.ok) throw new Error(`HTTP ${png.status} for ${meta.image}`);
      const bitmap = await createImageBitmap(await png.blob());
      const off = new OffscreenCanvas(bitmap.width, bitmap.height);
      const g = off.getContext('2d');
      g.drawImage(bitmap, 0, 0);
      bitmap.close();
      const img = g.getImageData(0, 0, off.width, off.height);
      const px = img.data;
      const classes = new Uint8Array(off.width * off.height);
      for (let i = 0; i < px.length; i += 4) {
        classes[i / 4] = px[i];
        const c = CLASS_RGBA[px[i]] ?? CLASS_RGBA[0];
        px[i] = c[0];
        px[i + 1] = c[1];
        px[i + 2] = c[2];
        px[i + 3] = c[3];
      }
      g.putImageData(img, 0, 0);
      this.#image = off;
      this.#classes = classes;
      this.meta = meta;
      this.loads++;
      this.onChange(meta);
    } catch (e) {
      this.onError(`clearance overlay unavailable: ${e.message}`);
    } finally {
      this.#busy = false;
    }
  }

  /** The overlay's class at map point (x, y): 'blocked' | 'too_close' | 'margin' | 'free' | null. */
  classAt(x, y) {
    if (!this.#classes || !this.meta) return null;
    const { resolution: r, origin: [ox, oy, yaw = 0], height } = this.meta;
    const c = Math.cos(-yaw), s = Math.sin(-yaw);
    const u = c * (x - ox) - s * (y - oy), v = s * (x - ox) + c * (y - oy);
    const col = Math.floor(u / r), row = height - 1 - Math.floor(v / r);
    if (col < 0 || row < 0 || col >= this.#image.width || row >= this.#image.height) return null;
    return CLASS_NAMES[this.#classes[row * this.#image.width + col]] ?? null;
  }

  draw(ctx, view) {
    if (!this.#image || !this.meta) return;
    const { height, resolution: r, origin: [ox, oy, yaw = 0] } = this.meta;
    view.applyTo(ctx);
    ctx.translate(ox, oy);
    ctx.rotate(yaw);
    ctx.translate(0, height * r);
    ctx.scale(r, -r);
    ctx.imageSmoothingEnabled = false;
    ctx.drawImage(this.#image, 0, 0);
  }
}
