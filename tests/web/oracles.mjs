// Checks that run inside the page (passed to page.evaluate, so each is self-contained). They read
// the drawn canvases' pixels and compare them with what the server's map and state say, using
// their own copy of the map_server and REP-103 formulas rather than the UI's view.js.
// Screen formula used throughout: sx = w/2 + (x - cx)·s, sy = h/2 - (y - cy)·s (y up).

/**
 * Samples random device pixels of the map canvas. Each must show the grey of the map cell under
 * its centre (any cell within half a pixel of it, for pixels on a cell edge), or the background
 * outside the map.
 */
export async function checkMapPixels({ seed, samples }) {
  let a = seed >>> 0;
  const rand = () => {
    a = (a + 0x6d2b79f5) >>> 0;
    let t = Math.imul(a ^ (a >>> 15), a | 1);
    t ^= t + Math.imul(t ^ (t >>> 7), t | 61);
    return ((t ^ (t >>> 14)) >>> 0) / 4294967296;
  };
  const meta = await (await fetch('/api/v1/map')).json();
  const bmp = await createImageBitmap(await (await fetch(meta.image)).blob());
  const W = bmp.width, H = bmp.height;
  const refCtx = new OffscreenCanvas(W, H).getContext('2d');
  refCtx.drawImage(bmp, 0, 0);
  const ref = refCtx.getImageData(0, 0, W, H).data;
  const canvas = document.querySelector('canvas[data-layer="map"]');
  const shown = canvas.getContext('2d').getImageData(0, 0, canvas.width, canvas.height).data;
  const v = window.safenav.view;
  const dpr = canvas.width / v.width;
  const [ox, oy, yaw = 0] = meta.origin;
  const res = meta.resolution;
  const cellPx = res * v.scale * dpr; // device pixels per cell
  const half = 0.5 / cellPx; // half a device pixel, in cells
  const background = parseInt(window.safenav.colors.background.slice(1, 3), 16);
  const counts = { free: 0, occupied: 0, unknown: 0, other: 0, background: 0, edge: 0 };
  const mismatches = [];
  let checked = 0;
  for (let i = 0; i < samples; i++) {
    const px = Math.floor(rand() * canvas.width), py = Math.floor(rand() * canvas.height);
    const sx = (px + 0.5) / dpr, sy = (py + 0.5) / dpr;
    const x = v.cx + (sx - v.width / 2) / v.scale, y = v.cy - (sy - v.height / 2) / v.scale;
    // Map-local coordinates (undo the origin pose), then continuous cell coordinates.
    const dx = x - ox, dy = y - oy;
    const cu = (Math.cos(yaw) * dx + Math.sin(yaw) * dy) / res;
    const cw = (-Math.sin(yaw) * dx + Math.cos(yaw) * dy) / res;
    const greys = new Set();
    let inside = 0, outside = 0;
    for (let c = Math.floor(cu - half); c <= Math.floor(cu + half); c++) {
      for (let w = Math.floor(cw - half); w <= Math.floor(cw + half); w++) {
        const r = H - 1 - w; // image row 0 is the top (largest y)
        if (c < 0 || r < 0 || c >= W || r >= H) { outside++; continue; }
        inside++;
        greys.add(ref[(r * W + c) * 4]);
      }
    }
    if (inside && outside) { counts.edge++; continue; } // on the map's border: either is right
    const got = shown[(py * canvas.width + px) * 4];
    checked++;
    let ok;
    if (!inside) {
      counts.background++;
      ok = Math.abs(got - background) <= 2;
    } else {
      const g = ref[((H - 1 - Math.floor(cw)) * W + Math.floor(cu)) * 4];
      counts[g === 254 ? 'free' : g === 0 ? 'occupied' : g === 205 ? 'unknown' : 'other']++;
      ok = [...greys].some((e) => Math.abs(got - e) <= 2);
    }
    if (!ok) mismatches.push({ pixel: [px, py], world: [x, y], expected: inside ? [...greys] : 'background', got });
  }
  return { checked, counts, mismatches: mismatches.slice(0, 5), mismatchCount: mismatches.length, cellPx };
}

/** Radius [CSS px] of the drawn z_safe ring around the robot, measured along 8 rays. */
export async function measureRing() {
  await new Promise((r) => window.safenav.scene.afterNextFrame(r));
  const { view: v, model, colors } = window.safenav;
  const s = model.state;
  const canvas = document.querySelector('canvas[data-layer="robot"]');
  const dpr = canvas.width / v.width;
  const data = canvas.getContext('2d').getImageData(0, 0, canvas.width, canvas.height).data;
  const ring = [1, 3, 5].map((i) => parseInt(colors.ring.slice(i, i + 2), 16));
  const isRing = (px, py) => {
    if (px < 0 || py < 0 || px >= canvas.width || py >= canvas.height) return false;
    const i = (py * canvas.width + px) * 4;
    return data[i + 3] > 100 && Math.abs(data[i] - ring[0]) + Math.abs(data[i + 1] - ring[1]) + Math.abs(data[i + 2] - ring[2]) < 90;
  };
  const cx = (v.width / 2 + (s.pose.x - v.cx) * v.scale) * dpr;
  const cy = (v.height / 2 - (s.pose.y - v.cy) * v.scale) * dpr;
  const radii = [];
  for (let k = 0; k < 8; k++) {
    const a = (k * Math.PI) / 4 + 0.1;
    let first = -1, last = -1;
    for (let r = 1; r < Math.max(canvas.width, canvas.height); r += 0.5) {
      const hit = isRing(Math.round(cx + r * Math.cos(a)), Math.round(cy + r * Math.sin(a)));
      if (hit && first < 0) first = r;
      if (hit) last = r;
      else if (first >= 0) break;
    }
    if (first >= 0) radii.push((first + last) / 2 / dpr);
  }
  return {
    radii,
    mean: radii.length ? radii.reduce((p, q) => p + q, 0) / radii.length : NaN,
    expected: (s.robot_radius + s.z_safe) * v.scale,
    scale: v.scale, robot_radius: s.robot_radius, z_safe: s.z_safe,
  };
}

/** Centre [m] of the pixels drawn in colour `key` (of window.safenav.colors) on a layer canvas. */
export async function drawnCentroid({ layer, key }) {
  await new Promise((r) => window.safenav.scene.afterNextFrame(r));
  const { view: v, colors } = window.safenav;
  const canvas = document.querySelector(`canvas[data-layer="${layer}"]`);
  const dpr = canvas.width / v.width;
  const data = canvas.getContext('2d').getImageData(0, 0, canvas.width, canvas.height).data;
  const want = [1, 3, 5].map((i) => parseInt(colors[key].slice(i, i + 2), 16));
  let n = 0, sx = 0, sy = 0;
  for (let py = 0; py < canvas.height; py++) for (let px = 0; px < canvas.width; px++) {
    const i = (py * canvas.width + px) * 4;
    if (data[i + 3] > 200 && Math.abs(data[i] - want[0]) + Math.abs(data[i + 1] - want[1]) + Math.abs(data[i + 2] - want[2]) < 40) {
      n++; sx += px; sy += py;
    }
  }
  if (!n) return null;
  const x = (sx / n + 0.5) / dpr, y = (sy / n + 0.5) / dpr;
  return { pixels: n, x: v.cx + (x - v.width / 2) / v.scale, y: v.cy - (y - v.height / 2) / v.scale };
}

/**
 * A goal in open space: free cells within `clearance` [m] all round, between minDist and maxDist
 * [m] from the robot, with a straight free corridor to it. Returns {x, y} or null. `token`: the
 * bearer token when the server requires one.
 */
export async function findOpenGoal({ seed, minDist, maxDist, clearance, token }) {
  let a = seed >>> 0;
  const rand = () => {
    a = (a + 0x6d2b79f5) >>> 0;
    let t = Math.imul(a ^ (a >>> 15), a | 1);
    t ^= t + Math.imul(t ^ (t >>> 7), t | 61);
    return ((t ^ (t >>> 14)) >>> 0) / 4294967296;
  };
  const headers = token ? { authorization: `Bearer ${token}` } : {}; // a server with --tokens
  const meta = await (await fetch('/api/v1/map', { headers })).json();
  const state = await (await fetch('/api/v1/state', { headers })).json();
  const bmp = await createImageBitmap(await (await fetch(meta.image, { headers })).blob());
  const W = bmp.width, H = bmp.height;
  const ctx = new OffscreenCanvas(W, H).getContext('2d');
  ctx.drawImage(bmp, 0, 0);
  const img = ctx.getImageData(0, 0, W, H).data;
  const [ox, oy] = meta.origin; // tests assume an unrotated map (yaw 0), as every bundled map is
  const res = meta.resolution;
  const free = (c, r) => c >= 0 && r >= 0 && c < W && r < H && img[(r * W + c) * 4] === 254;
  const cellOf = (x, y) => [Math.floor((x - ox) / res), H - 1 - Math.floor((y - oy) / res)];
  const k = Math.ceil(clearance / res);
  const memo = new Map();
  const open = (x, y) => {
    const [c, r] = cellOf(x, y);
    const key = r * W + c;
    if (memo.has(key)) return memo.get(key);
    let ok = true;
    for (let dr = -k; ok && dr <= k; dr++) for (let dc = -k; dc <= k; dc++) {
      if (dr * dr + dc * dc <= k * k && !free(c + dc, r + dr)) { ok = false; break; }
    }
    memo.set(key, ok);
    return ok;
  };
  const p = state.pose;
  for (let i = 0; i < 4000; i++) {
    const d = minDist + rand() * (maxDist - minDist), th = rand() * 2 * Math.PI;
    const x = p.x + d * Math.cos(th), y = p.y + d * Math.sin(th);
    if (!open(x, y)) continue;
    let corridor = true;
    for (let t = 0.5; t < d && corridor; t += res) corridor = open(p.x + t * Math.cos(th), p.y + t * Math.sin(th));
    if (corridor) return { x, y, from: p };
  }
  return null;
}

/** Starts recording every state frame (and when each request's ack arrived) into window.__frames. */
export function recordFrames() {
  window.__frames = [];
  window.safenav.conn.addEventListener('state', (e) => {
    const s = e.detail;
    window.__frames.push({ seq: s.seq, t: s.t, at: performance.now(), engaged: Boolean(s.estop?.engaged), nav: s.nav,
      command: s.command, velocity: s.velocity, period_ms: s.loop?.period_ms });
  });
  window.__acks = [];
  window.safenav.conn.addEventListener('ack', (e) => window.__acks.push({ op: e.detail.op, at: performance.now() }));
}
