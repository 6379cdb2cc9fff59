// The plots' history kept by the server (GET /api/v1/plots: 12 min of the plotted signals at
// 10 Hz, sampled on the server's network thread), so a reload, a second tab or a phone that
// slept shows the last minutes again instead of an empty plot.

/** The server's columns as the state messages the plots read ({t, velocity, command, ...}). */
export function historyStates(h) {
  if (!h || !Array.isArray(h.t)) return [];
  const col = (name) => (Array.isArray(h[name]) ? h[name] : []);
  const [v, vc, w, wc, mc, z, V1, us] = ['v', 'v_cmd', 'omega', 'omega_cmd', 'min_clearance', 'z_safe', 'V1', 'solve_us'].map(col);
  const out = [];
  for (let i = 0; i < h.t.length; i++) {
    if (!Number.isFinite(h.t[i])) continue;
    out.push({
      t: h.t[i],
      velocity: { v: v[i], omega: w[i] },
      command: { v: vc[i], omega: wc[i] },
      min_clearance: mc[i], // null: no obstacle in range (a gap in the plot)
      z_safe: z[i],
      V1: V1[i],
      qp: { solve_us: us[i] },
    });
  }
  return out;
}

/** Fetches the history; resolves with the states, or [] (and a reason for the log) on failure. */
export async function fetchPlotHistory(headers = {}) {
  const r = await fetch('/api/v1/plots', { cache: 'no-store', headers });
  if (!r.ok) throw new Error(`HTTP ${r.status} for /api/v1/plots`);
  return historyStates(await r.json());
}
