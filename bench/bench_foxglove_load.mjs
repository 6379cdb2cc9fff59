#!/usr/bin/env node
// Control-loop period with N Foxglove clients (+ N safenav.v1 clients) and, optionally, an MCAP
// recording; the Foxglove counterpart of bench_server_load.py (same figures from
// /api/v1/health: start-to-start period percentiles over the last 400 cycles).
//
// Usage: node bench/bench_foxglove_load.mjs build/release/server/safenav
//             [--clients 50] [--safenav-clients 50] [--seconds 10] [--record DIR] [--realtime]
//
// Phases: idle (no client) for `seconds`, then loaded: the clients connect (Foxglove clients
// subscribe to every channel, safenav.v1 clients subscribe at 20 Hz), 1 s warm-up, `seconds`
// measured. With --record the server records throughout; at the end it is stopped with SIGTERM
// and its own log line gives messages, chunks, bytes and drops. Loopback only, bounded.
import { spawn } from 'node:child_process';
import { createRequire } from 'node:module';
import { dirname, join } from 'node:path';
import { fileURLToPath } from 'node:url';
import { readFileSync, readdirSync, statSync } from 'node:fs';
import { loadavg } from 'node:os';

const here = dirname(fileURLToPath(import.meta.url));
const webRequire = createRequire(join(here, '..', 'web', 'package.json'));
const { default: WebSocket } = await import(webRequire.resolve('ws'));

const argv = process.argv.slice(2);
const opt = (name, dflt) => {
  const i = argv.indexOf(`--${name}`);
  return i >= 0 ? argv[i + 1] : dflt;
};
const bin = argv[0];
const foxClients = Number(opt('clients', 50));
const v1Clients = Number(opt('safenav-clients', 50));
const seconds = Number(opt('seconds', 10));
const recordDir = opt('record', '');
const realtime = argv.includes('--realtime');  // SCHED_FIFO control thread, as bench_server_load.py
const sleep = (ms) => new Promise((r) => setTimeout(r, ms));
const TICKS = 100;  // SC_CLK_TCK on Linux
const cpuS = (pid) => {
  const f = readFileSync(`/proc/${pid}/stat`, 'utf8').split(')').pop().trim().split(/\s+/);
  return (Number(f[11]) + Number(f[12])) / TICKS;
};

const args = ['--port', '0', '--log-level', 'info', ...(recordDir ? ['--record', recordDir] : []), ...(realtime ? ['--realtime'] : [])];
const proc = spawn(bin, args, { stdio: ['ignore', 'pipe', 'pipe'] });
let log = '';
proc.stderr.on('data', (d) => { log += d; });
proc.stdout.on('data', (d) => { log += d; });
const port = await new Promise((res, rej) => {
  const t = setTimeout(() => rej(new Error(`no URL:\n${log}`)), 30000);
  const scan = () => { const m = log.match(/http:\/\/127\.0\.0\.1:(\d+)\//); if (m) { clearTimeout(t); res(Number(m[1])); } };
  proc.stdout.on('data', scan);
});
const base = `http://127.0.0.1:${port}`;
const health = async () => (await (await fetch(`${base}/api/v1/health`)).json()).loop;
const figures = (l) => ({ period_ms_p50: l.period_ms_p50, period_ms_p99: l.period_ms_p99, period_ms_max: l.period_ms_max, overruns: l.overruns, max_cycle_ms: l.max_cycle_ms });
for (;;) {
  const h = await (await fetch(`${base}/api/v1/health`)).json();
  if (h.roadmap_ready) break;
  await sleep(200);
}

let t0 = Date.now(), c0 = cpuS(proc.pid);
await sleep(seconds * 1000);
const idle = { ...figures(await health()), server_cpu_percent: (100 * (cpuS(proc.pid) - c0)) / ((Date.now() - t0) / 1000) };

// Loaded phase.
const counting = { on: false };
const fox = [];
for (let i = 0; i < foxClients; i++) {
  const ws = new WebSocket(`ws://127.0.0.1:${port}/`, ['foxglove.sdk.v1']);
  const c = { ws, messages: 0, bytes: 0 };
  ws.binaryType = 'arraybuffer';
  ws.on('message', (data, isBinary) => {
    if (!isBinary) {
      const m = JSON.parse(data.toString());
      if (m.op === 'advertise') {
        ws.send(JSON.stringify({ op: 'subscribe', subscriptions: m.channels.map((ch) => ({ id: ch.id, channelId: ch.id })) }));
      }
      return;
    }
    if (counting.on) { c.messages++; c.bytes += data.byteLength; }
  });
  fox.push(c);
}
const v1 = [];
for (let i = 0; i < v1Clients; i++) {
  const ws = new WebSocket(`ws://127.0.0.1:${port}/ws`, ['safenav.v1']);
  const c = { ws, states: 0 };
  ws.on('open', () => ws.send(JSON.stringify({ op: 'subscribe', rate_hz: 20 })));
  ws.on('message', (data) => { if (counting.on && JSON.parse(data.toString()).type === 'state') c.states++; });
  v1.push(c);
}
await sleep(1000);
counting.on = true;
t0 = Date.now(); c0 = cpuS(proc.pid);
const g0 = process.cpuUsage();
await sleep(seconds * 1000);
counting.on = false;
const wall = (Date.now() - t0) / 1000;
const g = process.cpuUsage(g0);
const loaded = {
  ...figures(await health()),
  server_cpu_percent: (100 * (cpuS(proc.pid) - c0)) / wall,
  generator_cpu_percent: (100 * (g.user + g.system) / 1e6) / wall,
};
const sorted = (xs) => xs.slice().sort((a, b) => a - b);
const fm = sorted(fox.map((c) => c.messages / wall));
const fb = fox.reduce((a, c) => a + c.bytes, 0) / wall;
const vm = sorted(v1.map((c) => c.states / wall));
loaded.foxglove_messages_per_client_hz = fm.length ? { min: fm[0], median: fm[fm.length >> 1], max: fm[fm.length - 1] } : null;
loaded.foxglove_bytes_per_s_total = fb;
loaded.safenav_states_per_client_hz = vm.length ? { min: vm[0], median: vm[vm.length >> 1], max: vm[vm.length - 1] } : null;
for (const c of [...fox, ...v1]) c.ws.close();
await sleep(500);

proc.kill('SIGTERM');
await new Promise((r) => proc.on('exit', r));
let recording = null;
if (recordDir) {
  const m = log.match(/recorded (\d+) messages in (\d+) chunks \((\d+) bytes\) to (\S+); (\d+) dropped, (\d+) write errors/);
  const files = readdirSync(recordDir).filter((f) => f.endsWith('.mcap'));
  recording = m ? { messages: Number(m[1]), chunks: Number(m[2]), bytes: Number(m[3]), file: m[4], dropped: Number(m[5]), write_errors: Number(m[6]) } : { log_tail: log.slice(-500) };
  if (m) recording.size_bytes = statSync(m[4]).size;
  recording.files = files.length;
}
console.log(JSON.stringify({
  foxglove_clients: foxClients, safenav_clients: v1Clients, seconds, record: !!recordDir, realtime,
  loadavg_1_5_15: loadavg(), idle, loaded,
  p99_increase_ms: loaded.period_ms_p99 - idle.period_ms_p99, recording,
}, null, 2));
