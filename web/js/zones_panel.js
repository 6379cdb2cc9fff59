// Keepout and speed zones: the server's zones drawn on the map (its masks, coloured), and zones
// drawn and edited here (Zone tool: drag a rectangle, or click a polygon's corners and click the
// first one again, double-click or press Enter to close it; drag a corner to move it), saved as
// Nav2 filter masks (zone_files.js) for download or sent to the server (set_zones).
import { buildZoneFiles, toBase64, zoneArchive, zonePolygon, insidePolygon } from './zone_files.js';

const HANDLE_PX = 8; // a press this close to a corner drags it
const KIND_COLOR = { keepout: [230, 60, 60], speed: [70, 130, 235] };
const DEFAULT_VALUE = { keepout: 100, speed: 0.3 };

const rgba = ([r, g, b], a) => `rgba(${r}, ${g}, ${b}, ${a})`;

export class ZonesPanel {
  zones = []; // drawn here: {shape: 'rect'|'polygon', kind: 'keepout'|'speed', value, points: [[x, y], ...]}
  selected = -1;
  overlays = []; // the server's masks: [{meta, image}] (image: a coloured canvas)
  #els;
  #o;
  #draft = null; // {shape, points, cursor}
  #drag = null; // {zone, vertex, pointerId}
  #loading = 0;

  /**
   * @param els {shape, kind, value, list, send, download, clear, status}
   * @param o {canvas, view, map(): map message, request(op, fields): Promise, log(level, text),
   *           invalidate(), headers(): object, active(): bool (the Zone tool is on)}
   */
  constructor(els, o) {
    this.#els = els;
    this.#o = o;
    els.kind.addEventListener('change', () => {
      els.value.value = DEFAULT_VALUE[els.kind.value];
      this.#syncValueHint();
    });
    this.#syncValueHint();
    els.send.addEventListener('click', () => this.send());
    els.download.addEventListener('click', () => this.download());
    els.clear.addEventListener('click', () => {
      this.zones = [];
      this.selected = -1;
      this.#changed('drawn zones cleared (the server keeps its zones until you send)');
    });
    const c = o.canvas;
    c.addEventListener('pointerdown', (e) => this.#down(e));
    c.addEventListener('pointermove', (e) => this.#move(e));
    c.addEventListener('pointerup', (e) => this.#up(e));
    c.addEventListener('dblclick', (e) => {
      if (o.active()) this.#closePolygon(e);
    });
    window.addEventListener('keydown', (e) => {
      if (!o.active() || e.target instanceof HTMLInputElement || e.target instanceof HTMLSelectElement) return;
      if (e.key === 'Enter') this.#closePolygon(e);
      else if (e.key === 'Escape') this.cancel();
      else if ((e.key === 'Delete' || e.key === 'Backspace') && this.selected >= 0) this.remove(this.selected);
    });
    this.#render();
  }

  #syncValueHint() {
    const speed = this.#els.kind.value === 'speed';
    Object.assign(this.#els.value, speed ? { min: 0.01, max: 1, step: 0.01 } : { min: 1, max: 100, step: 1 });
    this.#els.value.title = speed ? 'speed limit [m/s] (0.01..1)' : 'keepout cost: 100 = never entered, 1..99 = costs more';
  }

  /** Drops the shape being drawn. */
  cancel() {
    this.#draft = null;
    this.#drag = null;
    this.#o.invalidate();
  }

  remove(i) {
    this.zones.splice(i, 1);
    this.selected = -1;
    this.#changed(`zone ${i + 1} removed`);
  }

  #world(e) {
    const r = this.#o.canvas.getBoundingClientRect();
    const w = this.#o.view.screenToWorld(e.clientX - r.left, e.clientY - r.top);
    return [w.x, w.y];
  }

  #screenDist(a, b) {
    const sa = this.#o.view.worldToScreen(a[0], a[1]);
    const sb = this.#o.view.worldToScreen(b[0], b[1]);
    return Math.hypot(sa.x - sb.x, sa.y - sb.y);
  }

  #newZone(shape, points) {
    const kind = this.#els.kind.value;
    const value = Number(this.#els.value.value);
    const ok = kind === 'speed' ? value >= 0.01 && value <= 1 : value >= 1 && value <= 100;
    const zone = { shape, kind, value: ok ? value : DEFAULT_VALUE[kind], points };
    this.zones.push(zone);
    this.selected = this.zones.length - 1;
    this.#changed(`zone ${this.zones.length} drawn (${kind} ${zone.value}); send it or download it`);
  }

  #down(e) {
    if (!this.#o.active() || e.button !== 0) return;
    e.preventDefault();
    const p = this.#world(e);
    // A corner of a drawn zone: drag it.
    for (const [zi, z] of this.zones.entries()) {
      const vi = z.points.findIndex((q) => this.#screenDist(q, p) <= HANDLE_PX);
      if (vi >= 0 && !this.#draft) {
        this.#drag = { zone: zi, vertex: vi, pointerId: e.pointerId };
        this.selected = zi;
        this.#o.canvas.setPointerCapture(e.pointerId);
        this.#render();
        return;
      }
    }
    const shape = this.#els.shape.value;
    if (shape === 'rect') {
      this.#draft = { shape, points: [p, p], pointerId: e.pointerId };
      this.#o.canvas.setPointerCapture(e.pointerId);
    } else if (!this.#draft) {
      this.#draft = { shape, points: [p], cursor: p };
    } else if (this.#draft.points.length >= 3 && this.#screenDist(this.#draft.points[0], p) <= HANDLE_PX) {
      this.#closePolygon(e);
      return;
    } else {
      this.#draft.points.push(p);
    }
    this.#o.invalidate();
  }

  #move(e) {
    if (!this.#o.active()) return;
    const p = this.#world(e);
    if (this.#drag && e.pointerId === this.#drag.pointerId) {
      this.zones[this.#drag.zone].points[this.#drag.vertex] = p;
      this.#o.invalidate();
    } else if (this.#draft?.shape === 'rect') {
      this.#draft.points[1] = p;
      this.#o.invalidate();
    } else if (this.#draft) {
      this.#draft.cursor = p;
      this.#o.invalidate();
    }
  }

  #up(e) {
    if (this.#drag && e.pointerId === this.#drag.pointerId) {
      this.#drag = null;
      this.#changed(`zone ${this.selected + 1} edited`);
      return;
    }
    const d = this.#draft;
    if (d?.shape !== 'rect' || e.pointerId !== d.pointerId) return;
    this.#draft = null;
    const [[x0, y0], [x1, y1]] = d.points;
    const cell = this.#o.map()?.resolution ?? 0.05;
    if (Math.abs(x1 - x0) < cell || Math.abs(y1 - y0) < cell) {
      this.#o.invalidate(); // a click, not a rectangle
      return;
    }
    this.#newZone('rect', [[Math.min(x0, x1), Math.min(y0, y1)], [Math.max(x0, x1), Math.max(y0, y1)]]);
  }

  #closePolygon(e) {
    const d = this.#draft;
    if (d?.shape !== 'polygon') return;
    e.preventDefault?.();
    this.#draft = null;
    // A double-click also added its position twice: drop repeated points.
    const pts = d.points.filter((p, i) => i === 0 || this.#screenDist(p, d.points[i - 1]) > 1);
    if (pts.length < 3) {
      this.#status('a polygon needs at least 3 corners');
      this.#o.invalidate();
      return;
    }
    this.#newZone('polygon', pts);
  }

  #grid() {
    const m = this.#o.map();
    if (!m) throw new Error('no map yet');
    return { width: m.width, height: m.height, resolution: m.resolution, origin: m.origin };
  }

  /** Sends the drawn zones to the server (they replace its zones; none drawn clears them). */
  async send() {
    try {
      const built = await buildZoneFiles(this.zones, this.#grid());
      const filters = built.masks.map((m) => ({ type: m.type, base: m.base, multiplier: m.multiplier, yaml: m.yaml, image: toBase64(m.png) }));
      await this.#o.request('set_zones', { filters });
      this.#status(filters.length ? `sent ${this.zones.length} zone(s) in ${filters.length} mask(s)` : 'sent: no zones (the server clears its zones)');
    } catch (err) {
      this.#status(`not sent: ${err.message}`, 'error');
    }
  }

  /** Downloads zones.tar: zones.yaml and the masks (PNG + map_server YAML) Nav2 reads. */
  async download() {
    try {
      const built = await buildZoneFiles(this.zones, this.#grid());
      const blob = new Blob([zoneArchive(built)], { type: 'application/x-tar' });
      const a = document.createElement('a');
      a.href = URL.createObjectURL(blob);
      a.download = 'zones.tar';
      document.body.appendChild(a);
      a.click();
      a.remove();
      setTimeout(() => URL.revokeObjectURL(a.href), 10000);
      this.#status(`zones.tar: zones.yaml + ${built.masks.length} mask(s)`);
    } catch (err) {
      this.#status(`not saved: ${err.message}`, 'error');
    }
  }

  /** The server's zones message: loads and colours each mask image. */
  async setServerZones(msg) {
    const token = ++this.#loading;
    const overlays = [];
    for (const f of msg?.filters ?? []) {
      try {
        const response = await fetch(f.image, { cache: 'no-cache', headers: this.#o.headers() });
        if (!response.ok) throw new Error(`HTTP ${response.status}`);
        const bitmap = await createImageBitmap(await response.blob());
        const canvas = document.createElement('canvas');
        canvas.width = bitmap.width;
        canvas.height = bitmap.height;
        const ctx = canvas.getContext('2d');
        ctx.drawImage(bitmap, 0, 0);
        const img = ctx.getImageData(0, 0, canvas.width, canvas.height);
        const color = KIND_COLOR[f.type === 0 ? 'keepout' : 'speed'];
        for (let i = 0; i < img.data.length; i += 4) {
          const v = img.data[i]; // raw mode: the mask value, 255 unknown
          const shown = v > 0 && v <= 100;
          img.data.set([...color, shown ? (f.type === 0 ? 60 + (130 * v) / 100 : 90) : 0], i);
        }
        ctx.putImageData(img, 0, 0);
        overlays.push({ meta: f, image: canvas });
      } catch (err) {
        this.#o.log('error', `zone mask ${f.image} failed to load: ${err.message}`);
      }
    }
    if (token !== this.#loading) return;
    this.server = msg;
    this.overlays = overlays;
    this.#render();
    this.#o.invalidate();
  }

  #changed(text) {
    this.#status(text);
    this.#render();
    this.#o.invalidate();
  }

  #status(text, level = 'info') {
    this.#els.status.textContent = text;
    this.#els.status.dataset.level = level;
  }

  /** The list of drawn zones: kind, value, delete. */
  #render() {
    const list = this.#els.list;
    list.replaceChildren();
    for (const [i, z] of this.zones.entries()) {
      const li = document.createElement('li');
      li.className = i === this.selected ? 'selected' : '';
      const label = document.createElement('span');
      label.textContent = `${i + 1} ${z.shape === 'rect' ? 'rectangle' : `polygon (${z.points.length})`}`;
      label.addEventListener('click', () => {
        this.selected = i;
        this.#render();
        this.#o.invalidate();
      });
      const kind = document.createElement('select');
      kind.setAttribute('aria-label', `zone ${i + 1} kind`);
      for (const k of ['keepout', 'speed']) kind.add(new Option(k, k, false, z.kind === k));
      const value = document.createElement('input');
      value.type = 'number';
      value.value = z.value;
      value.setAttribute('aria-label', `zone ${i + 1} value`);
      value.title = z.kind === 'speed' ? 'speed limit [m/s]' : 'keepout cost (100 = never entered)';
      kind.addEventListener('change', () => {
        z.kind = kind.value;
        z.value = DEFAULT_VALUE[z.kind];
        this.#changed(`zone ${i + 1} is now ${z.kind}`);
      });
      value.addEventListener('change', () => {
        const v = Number(value.value);
        const ok = z.kind === 'speed' ? v >= 0.01 && v <= 1 : v >= 1 && v <= 100;
        if (!ok) {
          value.value = z.value;
          this.#status(z.kind === 'speed' ? 'a speed limit is 0.01..1 m/s' : 'a keepout cost is 1..100', 'error');
          return;
        }
        z.value = v;
        this.#changed(`zone ${i + 1}: ${z.kind} ${v}`);
      });
      const del = document.createElement('button');
      del.type = 'button';
      del.className = 'small';
      del.textContent = '×';
      del.title = `remove zone ${i + 1}`;
      del.addEventListener('click', () => this.remove(i));
      li.append(label, kind, value, del);
      list.appendChild(li);
    }
    this.#els.download.disabled = this.zones.length === 0;
  }

  /** Hit test for tests and tooltips: the drawn zone containing (x, y), or -1. */
  zoneAt(x, y) {
    return this.zones.findIndex((z) => insidePolygon(x, y, zonePolygon(z)));
  }

  /** The scene layer: server masks below, drawn zones and the shape in progress on top. */
  layer() {
    return {
      name: 'zones',
      draw: (ctx, view) => {
        for (const { meta, image } of this.overlays) {
          view.applyTo(ctx);
          const r = meta.resolution;
          ctx.translate(meta.origin[0], meta.origin[1]);
          ctx.translate(0, meta.height * r);
          ctx.scale(r, -r);
          ctx.imageSmoothingEnabled = false;
          ctx.drawImage(image, 0, 0);
        }
        view.applyScreenTo(ctx);
        const path = (pts, close) => {
          ctx.beginPath();
          for (const [i, p] of pts.entries()) {
            const s = view.worldToScreen(p[0], p[1]);
            if (i === 0) ctx.moveTo(s.x, s.y);
            else ctx.lineTo(s.x, s.y);
          }
          if (close) ctx.closePath();
        };
        ctx.font = '11px system-ui, sans-serif';
        for (const [i, z] of this.zones.entries()) {
          const poly = zonePolygon(z);
          const color = KIND_COLOR[z.kind];
          path(poly, true);
          ctx.fillStyle = rgba(color, z.kind === 'keepout' ? 0.15 + (0.3 * z.value) / 100 : 0.25);
          ctx.fill();
          ctx.lineWidth = i === this.selected ? 2.5 : 1.5;
          ctx.strokeStyle = rgba(color, 0.95);
          ctx.stroke();
          const s = view.worldToScreen(poly[0][0], poly[0][1]);
          ctx.fillStyle = '#fff';
          ctx.fillText(`${i + 1} ${z.kind === 'speed' ? `${z.value} m/s` : z.value === 100 ? 'keepout' : `cost ${z.value}`}`, s.x + 4, s.y - 4);
          if (i === this.selected) {
            for (const p of z.points) {
              const q = view.worldToScreen(p[0], p[1]);
              ctx.fillStyle = '#fff';
              ctx.fillRect(q.x - 4, q.y - 4, 8, 8);
            }
          }
        }
        const d = this.#draft;
        if (d) {
          const pts = d.shape === 'rect' ? zonePolygon({ shape: 'rect', points: d.points }) : [...d.points, d.cursor];
          ctx.setLineDash([6, 4]);
          ctx.lineWidth = 1.5;
          ctx.strokeStyle = rgba(KIND_COLOR[this.#els.kind.value], 1);
          path(pts, d.shape === 'rect');
          ctx.stroke();
          ctx.setLineDash([]);
        }
      },
    };
  }
}
