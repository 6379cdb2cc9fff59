// Zones drawn in the UI -> Nav2 costmap-filter masks: rasterised on the map's grid, written as
// 8-bit grey PNGs with map_server YAMLs that nav2_map_server reads back exactly (mode: scale,
// occupied_thresh 1, free_thresh 0: value = rint(100 (1 - grey/255)), lossless for 0..100),
// plus the zones file listing them with their filter info (docs/maps.md "Zones"). Pure
// functions (no DOM): the browser and the round-trip test (tests/web) run the same code.

/** Filter info of the masks the UI writes (nav2_msgs/CostmapFilterInfo). */
export const KEEPOUT = { type: 0, base: 0, multiplier: 1 }; // value 100 = lethal, 1..99 weighted
export const SPEED = { type: 2, base: 0, multiplier: 0.01 }; // m/s = 0.01 x value (0.01..1 m/s)

/** Mask value of a zone: keepout its cost 1..100, speed its limit in 0.01 m/s steps (1..100). */
export function zoneValue(zone) {
  const v = zone.kind === 'speed' ? Math.round(zone.value / SPEED.multiplier) : Math.round(zone.value);
  return Math.min(100, Math.max(1, v));
}

/** The corners of a zone [[x, y], ...] (a rectangle is its two opposite corners). */
export function zonePolygon(zone) {
  if (zone.shape !== 'rect') return zone.points;
  const [[x0, y0], [x1, y1]] = zone.points;
  return [[x0, y0], [x1, y0], [x1, y1], [x0, y1]];
}

/** Even-odd point-in-polygon test. */
export function insidePolygon(x, y, poly) {
  let inside = false;
  for (let i = 0, j = poly.length - 1; i < poly.length; j = i++) {
    const [xi, yi] = poly[i];
    const [xj, yj] = poly[j];
    if (yi > y !== yj > y && x < ((xj - xi) * (y - yi)) / (yj - yi) + xi) inside = !inside;
  }
  return inside;
}

/**
 * Mask values (row 0 = bottom, as nav_msgs/OccupancyGrid) of the zones of one kind on `grid`
 * ({width, height, resolution, origin: [x, y]}): a cell takes a zone's value when its centre is
 * inside the zone (Nav2's filters read the mask at cell centres). Overlaps: keepout the highest
 * cost, speed the lowest limit.
 */
export function rasterize(zones, kind, grid) {
  const { width, height, resolution: r, origin: [ox, oy] } = grid;
  const values = new Uint8Array(width * height);
  for (const zone of zones.filter((z) => z.kind === kind)) {
    const poly = zonePolygon(zone);
    const v = zoneValue(zone);
    const xs = poly.map((p) => p[0]), ys = poly.map((p) => p[1]);
    const c0 = Math.max(0, Math.floor((Math.min(...xs) - ox) / r)), c1 = Math.min(width - 1, Math.ceil((Math.max(...xs) - ox) / r));
    const r0 = Math.max(0, Math.floor((Math.min(...ys) - oy) / r)), r1 = Math.min(height - 1, Math.ceil((Math.max(...ys) - oy) / r));
    for (let row = r0; row <= r1; ++row) {
      for (let col = c0; col <= c1; ++col) {
        if (!insidePolygon(ox + (col + 0.5) * r, oy + (row + 0.5) * r, poly)) continue;
        const i = row * width + col;
        const old = values[i];
        values[i] = old === 0 ? v : kind === 'keepout' ? Math.max(old, v) : Math.min(old, v);
      }
    }
  }
  return values;
}

// ---- PNG (8-bit grey, no filter) ----------------------------------------------------------
const CRC_TABLE = (() => {
  const t = new Uint32Array(256);
  for (let n = 0; n < 256; ++n) {
    let c = n;
    for (let k = 0; k < 8; ++k) c = c & 1 ? 0xedb88320 ^ (c >>> 1) : c >>> 1;
    t[n] = c >>> 0;
  }
  return t;
})();

function crc32(bytes) {
  let c = 0xffffffff;
  for (const b of bytes) c = CRC_TABLE[(c ^ b) & 0xff] ^ (c >>> 8);
  return (c ^ 0xffffffff) >>> 0;
}

function chunk(type, data) {
  const out = new Uint8Array(12 + data.length);
  const dv = new DataView(out.buffer);
  dv.setUint32(0, data.length);
  for (let i = 0; i < 4; ++i) out[4 + i] = type.charCodeAt(i);
  out.set(data, 8);
  dv.setUint32(8 + data.length, crc32(out.subarray(4, 8 + data.length)));
  return out;
}

async function zlib(bytes) {
  const stream = new Blob([bytes]).stream().pipeThrough(new CompressionStream('deflate'));
  return new Uint8Array(await new Response(stream).arrayBuffer());
}

function concat(parts) {
  const out = new Uint8Array(parts.reduce((n, p) => n + p.length, 0));
  let at = 0;
  for (const p of parts) {
    out.set(p, at);
    at += p.length;
  }
  return out;
}

/** A grey PNG of `pixels` (top row first). */
export async function encodeGreyPng(pixels, width, height) {
  const raw = new Uint8Array((width + 1) * height);
  for (let y = 0; y < height; ++y) raw.set(pixels.subarray(y * width, (y + 1) * width), y * (width + 1) + 1);
  const ihdr = new Uint8Array(13);
  const dv = new DataView(ihdr.buffer);
  dv.setUint32(0, width);
  dv.setUint32(4, height);
  ihdr[8] = 8; // bit depth
  ihdr[9] = 0; // grey
  const signature = new Uint8Array([0x89, 0x50, 0x4e, 0x47, 0x0d, 0x0a, 0x1a, 0x0a]);
  return concat([signature, chunk('IHDR', ihdr), chunk('IDAT', await zlib(raw)), chunk('IEND', new Uint8Array())]);
}

/** Grey pixels (top row first) that scale mode with thresholds 1 / 0 reads back as `values`. */
export function valuesToGrey(values, width, height) {
  const px = new Uint8Array(width * height);
  for (let row = 0; row < height; ++row) {
    for (let col = 0; col < width; ++col) {
      px[(height - 1 - row) * width + col] = Math.round(255 * (1 - values[row * width + col] / 100));
    }
  }
  return px;
}

const num = (x) => (Number.isInteger(x) ? x.toFixed(1) : String(x));

/** The map_server YAML of a mask written by encodeGreyPng(valuesToGrey(...)). */
export function maskYaml(image, grid) {
  return [
    `image: ${image}`,
    'mode: scale',
    `resolution: ${num(grid.resolution)}`,
    `origin: [${num(grid.origin[0])}, ${num(grid.origin[1])}, 0.0]`,
    'negate: 0',
    'occupied_thresh: 1.0',
    'free_thresh: 0.0',
    '',
  ].join('\n');
}

/** The zones file: its filters with their Nav2 filter info and mask YAML. */
export function zonesYaml(filters) {
  const lines = ['# safenav zones: Nav2 costmap filter masks (docs/maps.md "Zones")', 'filters:'];
  for (const f of filters) {
    lines.push(`  - {type: ${f.type}, base: ${num(f.base)}, multiplier: ${num(f.multiplier)}, yaml_filename: ${f.yamlName}}`);
  }
  return `${lines.join('\n')}\n`;
}

/**
 * Everything for a set of zones on `grid` (the map's; origin yaw must be 0): the masks that have
 * zones, each {kind, type, base, multiplier, yamlName, yaml, imageName, png}, and the zones file.
 */
export async function buildZoneFiles(zones, grid) {
  if (grid.origin[2]) throw new Error('zone masks need a map whose origin yaw is 0 (Nav2 filters ignore it)');
  const masks = [];
  for (const [kind, info] of [['keepout', KEEPOUT], ['speed', SPEED]]) {
    if (!zones.some((z) => z.kind === kind)) continue;
    const values = rasterize(zones, kind, grid);
    const png = await encodeGreyPng(valuesToGrey(values, grid.width, grid.height), grid.width, grid.height);
    const imageName = `${kind}_mask.png`, yamlName = `${kind}_mask.yaml`;
    masks.push({ kind, ...info, yamlName, yaml: maskYaml(imageName, grid), imageName, png, values });
  }
  return { masks, zonesYaml: zonesYaml(masks) };
}

/** Base64 of bytes (for the set_zones op). */
export function toBase64(bytes) {
  let s = '';
  for (let i = 0; i < bytes.length; i += 0x8000) s += String.fromCharCode(...bytes.subarray(i, i + 0x8000));
  return btoa(s);
}

/** A POSIX tar archive of [{name, bytes}] (one download holding the zones file and its masks). */
export function tar(files) {
  const enc = new TextEncoder();
  const parts = [];
  for (const { name, bytes } of files) {
    const h = new Uint8Array(512);
    const put = (text, at, len) => h.set(enc.encode(text).subarray(0, len), at);
    const oct = (n, len) => `${n.toString(8).padStart(len - 1, '0')}\0`;
    put(name, 0, 100);
    put(oct(0o644, 8), 100, 8);
    put(oct(0, 8), 108, 8);
    put(oct(0, 8), 116, 8);
    put(oct(bytes.length, 12), 124, 12);
    put(oct(0, 12), 136, 12);
    put('        ', 148, 8); // checksum counts as spaces while summing
    put('0', 156, 1);
    put('ustar\0', 257, 6);
    put('00', 263, 2);
    const sum = h.reduce((a, b) => a + b, 0);
    put(`${sum.toString(8).padStart(6, '0')}\0 `, 148, 8);
    parts.push(h, bytes, new Uint8Array((512 - (bytes.length % 512)) % 512));
  }
  parts.push(new Uint8Array(1024));
  return concat(parts);
}

/** The files of buildZoneFiles() as tar entries under `folder/`. */
export function zoneArchive(built, folder = 'zones') {
  const enc = new TextEncoder();
  const files = [{ name: `${folder}/zones.yaml`, bytes: enc.encode(built.zonesYaml) }];
  for (const m of built.masks) {
    files.push({ name: `${folder}/${m.yamlName}`, bytes: enc.encode(m.yaml) });
    files.push({ name: `${folder}/${m.imageName}`, bytes: m.png });
  }
  return tar(files);
}
