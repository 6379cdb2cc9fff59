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
    assert.deepEqual(info.capabilities, ["time", "rangedPlayback"]);
    const channels = await channelsP;
    assert.equal(channels.length, 11);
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
      "/commands": expected.commands, "/params": expected.params, "/clearance": 1,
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

// Time control (capability "rangedPlayback", the Foxglove SDK's playback messages): a client
// pauses (no more messages), seeks while paused (PlaybackState with did-seek and the target
// time, then the newest message of each channel before the target), plays at 4x from there
// (frames continue in order from the target) and is told when playback ends.
function playbackRequest({ play, speed = 1, seekNs = null, id }) {
  const idBytes = Buffer.from(id, "utf8");
  const b = Buffer.alloc(1 + 1 + 4 + 1 + 8 + 4 + idBytes.length);
  b.writeUInt8(0x03, 0);
  b.writeUInt8(play ? 0 : 1, 1);
  b.writeFloatLE(speed, 2);
  b.writeUInt8(seekNs === null ? 0 : 1, 6);
  b.writeBigUInt64LE(seekNs ?? 0n, 7);
  b.writeUInt32LE(idBytes.length, 15);
  idBytes.copy(b, 19);
  return b;
}

function parsePlaybackState(b) {
  const idLen = b.readUInt32LE(15);
  return {
    status: ["playing", "paused", "buffering", "ended"][b.readUInt8(1)],
    timeNs: b.readBigUInt64LE(2), speed: b.readFloatLE(10), didSeek: b.readUInt8(14) === 1,
    id: b.subarray(19, 19 + idLen).toString("utf8"),
  };
}

test("pause, seek and speed through the protocol's playback control", { skip: !process.env.SAFENAV_BIN, timeout: 60000 }, async () => {
  const dir = mkdtempSync(join(tmpdir(), "safenav-replay-ctl-"));
  const file = join(dir, "run.mcap");
  const frames = 200;  // 5 s at 40 Hz: frame i at 1700000000 s + 25 ms * i, seq i + 1
  const w = spawnSync(process.env.MCAP_FIXTURE, [file, "--frames", String(frames)], { encoding: "utf8" });
  assert.equal(w.status, 0, w.stderr);
  const start = 1700000000000000000n;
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
    const ws = new WebSocket(`ws://127.0.0.1:${port}/`, ["foxglove.sdk.v1"]);
    const client = new FoxgloveClient({ ws });
    client.on("error", () => {});  // PlaybackState (0x05) is newer than this client
    const states = [];
    // FoxgloveClient sets binaryType "arraybuffer": wrap before reading.
    ws.on("message", (data, isBinary) => {
      const b = Buffer.from(data);
      if (isBinary && b[0] === 0x05) states.push(parsePlaybackState(b));
    });
    const infoP = new Promise((res) => client.on("serverInfo", res));
    const channelsP = new Promise((res) => client.on("advertise", res));
    const info = await infoP;
    assert.ok(info.capabilities.includes("rangedPlayback"));
    assert.equal(BigInt(info.dataStartTime.sec) * 1000000000n + BigInt(info.dataStartTime.nsec), start);
    const endNs = BigInt(info.dataEndTime.sec) * 1000000000n + BigInt(info.dataEndTime.nsec);
    assert.equal(endNs, start + BigInt(frames - 1) * 25000000n);
    const channels = await channelsP;
    const controller = channels.find((c) => c.topic === "/controller");
    const sub = client.subscribe(controller.id);
    const seqs = [];
    client.on("message", (m) => { if (m.subscriptionId === sub) seqs.push(JSON.parse(decoder.decode(m.data)).seq); });
    const until = async (what, pred, ms = 15000) => {
      const end = Date.now() + ms;
      while (!pred()) {
        if (Date.now() > end) throw new Error(`timed out: ${what}; states ${JSON.stringify(states, (k, v) => (typeof v === "bigint" ? String(v) : v))}`);
        await new Promise((r) => setTimeout(r, 20));
      }
    };
    await until("playback starts", () => seqs.length >= 5);

    ws.send(playbackRequest({ play: false, id: "pause-1" }));
    await until("the pause is answered", () => states.some((s) => s.id === "pause-1"));
    assert.equal(states.find((s) => s.id === "pause-1").status, "paused");
    await new Promise((r) => setTimeout(r, 200));  // what was in flight
    const paused = seqs.length;
    await new Promise((r) => setTimeout(r, 600));  // 24 frames at 40 Hz if it were playing
    assert.equal(seqs.length, paused, "nothing arrives while paused");

    // Seek (still paused) to 3.0 s: the newest frame before it is frame 119 (seq 120).
    const target = start + 3000000000n;
    ws.send(playbackRequest({ play: false, seekNs: target, id: "seek-1" }));
    await until("the seek is answered", () => states.some((s) => s.id === "seek-1"));
    const sought = states.find((s) => s.id === "seek-1");
    assert.equal(sought.didSeek, true);
    assert.equal(sought.status, "paused");
    assert.equal(sought.timeNs, target);
    await until("the frame at the target", () => seqs.at(-1) === 120);

    // Play at 4x from there: frames 121.. in order, then the end is reported.
    const before = seqs.length;
    ws.send(playbackRequest({ play: true, speed: 4, id: "play-4x" }));
    await until("the play is answered", () => states.some((s) => s.id === "play-4x"));
    assert.equal(states.find((s) => s.id === "play-4x").speed, 4);
    await until("playback ends", () => states.some((s) => s.status === "ended"));
    const after = seqs.slice(before);
    assert.deepEqual(after, Array.from({ length: frames - 120 }, (_, i) => 121 + i), "every frame after the target, in order");
    assert.equal(states.find((s) => s.status === "ended").timeNs, endNs);

    // A refused request (speed 0) is answered with an error status, and nothing changes.
    const statuses = [];
    client.on("status", (s) => statuses.push(s));
    ws.send(playbackRequest({ play: true, speed: 0, id: "bad" }));
    await until("the refusal", () => statuses.some((s) => /speed/.test(s.message)));
    client.close();
  } finally {
    proc.kill("SIGTERM");
    await new Promise((r) => proc.on("exit", r));
  }
});
