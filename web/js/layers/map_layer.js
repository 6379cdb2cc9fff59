// The occupancy map: the server's PNG (ROS greys: free 254, occupied 0, unknown 205) decoded once
// off the main thread (createImageBitmap) into an offscreen canvas, then blitted each redraw with
// the view transform. Nearest-neighbour scaling: a cell is data, not a photo.
import { colors } from '../colors.js';

export class MapLayer {
  name = 'map';
  meta = null; // the map message of the drawn image
  loads = 0; // images decoded so far (a reconnect reloads: the server may have restarted with another map)
  #image = null; // OffscreenCanvas holding the decoded map
  #loading = 0; // token of the newest load, so a slow old load cannot overwrite a newer one
  requestHeaders = () => ({}); // extra headers for the image request (the bearer token when signed in)

  /** onChange(status) is called with '' when drawn-ready or with a message for the operator. */
  constructor(onChange) {
    this.onChange = onChange;
  }

  /** Loads meta.image (API v1 map message), or meta.blob when given (a replay's map, made in the
   *  page: the CSP lets fetch() reach only this server); resolves when ready to draw. */
  async setMap(meta) {
    const token = ++this.#loading;
    if (!meta || typeof meta.image !== 'string' || !(meta.resolution > 0) || !Array.isArray(meta.origin)) {
      this.onChange('the server sent no usable map');
      return;
    }
    this.onChange('loading map…');
    try {
      let blob = meta.blob;
      if (!(blob instanceof Blob)) {
        const response = await fetch(meta.image, { cache: 'no-cache', headers: this.requestHeaders() });
        if (!response.ok) throw new Error(`HTTP ${response.status} for ${meta.image}`);
        blob = await response.blob();
      }
      const bitmap = await createImageBitmap(blob);
      if (token !== this.#loading) return;
      const off = new OffscreenCanvas(bitmap.width, bitmap.height);
      off.getContext('2d').drawImage(bitmap, 0, 0);
      bitmap.close();
      this.#image = off;
      this.meta = { ...meta, width: off.width, height: off.height };
      this.loads++;
      this.onChange('');
    } catch (e) {
      if (token === this.#loading) this.onChange(`map image failed to load: ${e.message}`);
    }
  }

  /** Map extent [m] as {minX, minY, maxX, maxY} (axis-aligned box of the possibly rotated image). */
  bounds() {
    if (!this.meta) return null;
    const { width, height, resolution: r, origin: [ox, oy, yaw = 0] } = this.meta;
    const c = Math.cos(yaw), s = Math.sin(yaw);
    const xs = [], ys = [];
    for (const [u, v] of [[0, 0], [width * r, 0], [0, height * r], [width * r, height * r]]) {
      xs.push(ox + c * u - s * v);
      ys.push(oy + s * u + c * v);
    }
    return { minX: Math.min(...xs), minY: Math.min(...ys), maxX: Math.max(...xs), maxY: Math.max(...ys) };
  }

  draw(ctx, view) {
    ctx.fillStyle = colors.background;
    ctx.fillRect(0, 0, ctx.canvas.width, ctx.canvas.height);
    if (!this.#image) return;
    const { height, resolution: r, origin: [ox, oy, yaw = 0] } = this.meta;
    view.applyTo(ctx);
    // map_server: origin is the lower-left pixel's corner; image row 0 is the top (largest y).
    ctx.translate(ox, oy);
    ctx.rotate(yaw);
    ctx.translate(0, height * r);
    ctx.scale(r, -r);
    ctx.imageSmoothingEnabled = false;
    ctx.drawImage(this.#image, 0, 0);
  }
}
