// safenav --replay: a recording written by the real Recorder (mcap_fixture) played back through
// the Foxglove WebSocket protocol, read by the independent FoxgloveClient: every recorded
// channel advertised with its schema, every message delivered once, in order, at real time,
// and the client's clock driven by `time` messages.
import { test } from "node:test";
import assert from "node:assert/strict";
import { spawn, spawnSync } from "node:child_process";
import { mkdtempSync } from "node:fs";
import { tmpdir } from "node:os";
import { join } from "node:path";
import { createRequire } from "node:module";
import { shapeOf, validate } from "./foxglove_fields.mjs";

const webRequire = createRequire(join(process.env.SAFENAV_WEB_ROOT ?? "web", "package.json"));
const { default: WebSocket } = await import(webRequire.resolve("ws"));
const wsProtocol = await import(webRequire.resolve("@foxglove/ws-protocol"));
const FoxgloveClient = wsProtocol.FoxgloveClient ?? wsProtocol.default.FoxgloveClient;  // CommonJS build
const decoder = new TextDecoder();

test("a recording replays at real time through the Foxglove endpoint", { skip: !process.env.SAFENAV_BIN, timeout: 60000 }, async () => {
  const dir = mkdtempSync(join(tmpdir(), "safenav-replay-"));
  const file = join(dir, "run.mcap");
  const frames = 120;  // 3 s at 40 Hz
  const w = spawnSync(process.env.MCAP_FIXTURE, [file, "--frames", String(frames)], { encoding: "utf8" });
  assert.equal(w.status, 0, w.stderr);
  const expected = JSON.parse(w.stdout.trim());

  const proc = spawn(process.env.SAFENAV_BIN, ["--replay", file, "--port", "0"], { stdio: ["ignore", "pipe", "inherit"] });
  try {
    const port = await new Promise((res, rej) => {
      let out = "";
      const t = setTimeout(() => rej(new Error(`no URL: ${out}`)), 20000);
      proc.stdout.on("data", (d) => {
        out += d;
        const m = out.match(/open http:\/\/127\.0\.0\.1:(\d+)\//);
        if (m) { clearTimeout(t); res(Number(m[1])); }
      });
    });
    const ws = new WebSocket(`ws://127.0.0.1:${port}/`, ["foxglove.websocket.v1"]);
    const client = new FoxgloveClient({ ws });
    // Both handlers before the first await: the two arrive together.
    const infoP = new Promise((res) => client.on("serverInfo", res));
    const channelsP = new Promise((res) => client.on("advertise", res));
    const info = await infoP;
    assert.deepEqual(info.capabilities, ["time"]);
    const channels = await channelsP;
    assert.equal(channels.length, 10);
    const topicOf = new Map();
    for (const c of channels) {
      assert.equal(JSON.parse(c.schema).title, c.schemaName);
      topicOf.set(client.subscribe(c.id), c);
    }
    const got = [];
    const times = [];
    client.on("message", (m) => got.push({ m, at: Date.now() }));
    client.on("time", (t) => times.push(t.timestamp));
    const t0 = Date.now();
    let last = -1;
    while (Date.now() - t0 < 15000) {
      await new Promise((r) => setTimeout(r, 500));
      if (got.length === last && got.length > 0) break;  // playback over
      last = got.length;
    }
    const counts = {};
    for (const { m } of got) {
      const c = topicOf.get(m.subscriptionId);
      counts[c.topic] = (counts[c.topic] ?? 0) + 1;
      const shape = shapeOf(c.schemaName);
      if (shape) assert.deepEqual(validate(JSON.parse(decoder.decode(m.data)), shape), [], c.topic);
    }
    assert.deepEqual(counts, {
      "/map": 1, "/scan": frames, "/tf": frames, "/robot_pose": frames, "/goal": frames,
      "/scene": frames, "/controller": frames, "/events": expected.events,
      "/commands": expected.commands, "/params": expected.params,
    });
    // In order, and at real time: 119 frame periods of 25 ms between the first and last frame.
    const ctl = got.filter(({ m }) => topicOf.get(m.subscriptionId).topic === "/controller");
    ctl.forEach(({ m }, i) => assert.equal(JSON.parse(decoder.decode(m.data)).seq, i + 1));
    const span = (ctl.at(-1).at - ctl[0].at) / 1000;
    assert.ok(span > 2.5 && span < 4.0, `played over ${span} s (recorded 2.975 s)`);
    assert.ok(times.length > 0 && times.at(-1) >= ctl.at(-1).m.timestamp - 100000000n, "time follows the recording");
    client.close();
  } finally {
    proc.kill("SIGTERM");
    await new Promise((r) => proc.on("exit", r));
  }
});
