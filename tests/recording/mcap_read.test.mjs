// MCAP files written by safenav's Recorder (through tests/recording/mcap_fixture) read back by
// the independent reference reader @mcap/core (web/node_modules): every schema, channel and
// message, the indexes (the indexed reader finds every message through the chunk and message
// indexes, CRCs validated) and the summary's counts; and a file cut by kill -9 is recoverable
// up to its last closed chunk with the streaming reader.
import { test } from "node:test";
import assert from "node:assert/strict";
import { spawn, spawnSync } from "node:child_process";
import { mkdtempSync, openSync, readFileSync, readSync, closeSync, fstatSync } from "node:fs";
import { tmpdir } from "node:os";
import { join } from "node:path";
import { createRequire } from "node:module";
import { shapeOf, validate } from "./foxglove_fields.mjs";

const webRequire = createRequire(join(process.env.SAFENAV_WEB_ROOT ?? "web", "package.json"));
const { McapIndexedReader, McapStreamReader } = await import(webRequire.resolve("@mcap/core"));
const fzstd = await import(webRequire.resolve("fzstd"));
const decompressHandlers = { zstd: (data, size) => fzstd.decompress(data, new Uint8Array(Number(size))) };

const FIXTURE = process.env.MCAP_FIXTURE;
const dir = mkdtempSync(join(tmpdir(), "safenav-mcap-"));

const EXPECTED_TOPICS = {
  "/map": "foxglove.Grid", "/scan": "foxglove.LaserScan", "/tf": "foxglove.FrameTransforms",
  "/robot_pose": "foxglove.PoseInFrame", "/goal": "foxglove.PoseInFrame",
  "/scene": "foxglove.SceneUpdate", "/controller": "safenav.Controller",
  "/events": "foxglove.Log", "/commands": "safenav.Command", "/params": "safenav.Params",
  "/clearance": "foxglove.Grid",
};

function fileReadable(path) {
  const fd = openSync(path, "r");
  return {
    size: async () => BigInt(fstatSync(fd).size),
    read: async (offset, size) => {
      const buf = new Uint8Array(Number(size));
      readSync(fd, buf, 0, buf.length, Number(offset));
      return buf;
    },
    close: () => closeSync(fd),
  };
}

function writeFixture(name, frames, compression) {
  const file = join(dir, name);
  const r = spawnSync(FIXTURE, [file, "--frames", String(frames), "--compression", compression], { encoding: "utf8" });
  assert.equal(r.status, 0, r.stderr);
  return { file, expected: JSON.parse(r.stdout.trim().split("\n").pop()) };
}

const decoder = new TextDecoder();

for (const compression of ["zstd", "none"]) {
  test(`a ${compression} recording reads back completely through the index`, async () => {
    const frames = 400;
    const { file, expected } = writeFixture(`full-${compression}.mcap`, frames, compression);
    const readable = fileReadable(file);
    const reader = await McapIndexedReader.Initialize({ readable, decompressHandlers });

    // Header, schemas and channels: one channel per topic, each with its jsonschema schema.
    assert.equal(reader.header.library, "safenav-mcap 1");
    const topics = {};
    for (const ch of reader.channelsById.values()) {
      const schema = reader.schemasById.get(ch.schemaId);
      assert.ok(schema, `channel ${ch.topic} has its schema`);
      assert.equal(ch.messageEncoding, "json");
      assert.equal(schema.encoding, "jsonschema");
      const parsed = JSON.parse(decoder.decode(schema.data));
      assert.equal(parsed.title, schema.name);
      topics[ch.topic] = schema.name;
    }
    assert.deepEqual(topics, EXPECTED_TOPICS);
    assert.equal(reader.schemasById.size, 9);  // PoseInFrame is shared by /robot_pose and /goal

    // Every chunk indexed, compressed as asked.
    assert.ok(reader.chunkIndexes.length >= 1);
    for (const ci of reader.chunkIndexes) {
      assert.equal(ci.compression, compression === "zstd" ? "zstd" : "");
      assert.ok(ci.messageIndexOffsets.size >= 1 || ci.messageStartTime === 0n);
    }
    assert.ok(reader.dataSectionCrc !== undefined && reader.dataSectionCrc !== 0);

    // Every message via the indexes, CRCs validated, in log-time order, each valid JSON that
    // matches the foxglove schema's field list.
    const counts = {};
    let last = 0n;
    let n = 0;
    for await (const m of reader.readMessages({ validateCrcs: true })) {
      const ch = reader.channelsById.get(m.channelId);
      counts[ch.topic] = (counts[ch.topic] ?? 0) + 1;
      assert.ok(m.logTime >= last, "log-time order");
      last = m.logTime;
      const body = JSON.parse(decoder.decode(m.data));
      const shape = shapeOf(topics[ch.topic]);
      if (shape) assert.deepEqual(validate(body, shape), [], `${ch.topic} message ${m.sequence}`);
      n++;
    }
    assert.deepEqual(counts, {
      "/map": 1, "/scan": frames, "/tf": frames, "/robot_pose": frames, "/goal": frames,
      "/scene": frames, "/controller": frames, "/events": expected.events,
      "/commands": expected.commands, "/params": expected.params, "/clearance": 1,
    });
    assert.equal(n, expected.messages);

    // The summary's statistics agree with what was read.
    const st = reader.statistics;
    assert.equal(st.messageCount, BigInt(n));
    assert.equal(st.channelCount, 11);
    assert.equal(st.schemaCount, 9);
    assert.equal(st.chunkCount, reader.chunkIndexes.length);
    assert.equal(st.chunkCount, expected.chunks);
    for (const [id, count] of st.channelMessageCounts) {
      assert.equal(count, BigInt(counts[reader.channelsById.get(id).topic]));
    }
    assert.equal(st.messageStartTime, 1700000000000000000n);
    assert.equal(st.messageEndTime, 1700000000000000000n + BigInt(Math.round((frames - 1) * 0.025 * 1e9)));
    // Summary offsets locate each group the summary holds.
    for (const op of [0x03, 0x04, 0x08, 0x0b]) assert.ok(reader.summaryOffsetsByOpcode.has(op), `group ${op}`);

    // A time-range query uses the chunk indexes: [1 s, 2 s] holds frames 40..80 of each topic.
    let inRange = 0;
    for await (const m of reader.readMessages({
      topics: ["/controller"], startTime: 1700000001000000000n, endTime: 1700000002000000000n,
    })) {
      inRange += m.channelId > 0 ? 1 : 0;
    }
    assert.equal(inRange, 41);
    readable.close();
  });
}

function streamRecords(bytes) {
  const reader = new McapStreamReader({ decompressHandlers, validateCrcs: true });
  reader.append(bytes);
  const records = [];
  for (;;) {
    let rec;
    try {
      rec = reader.nextRecord();
    } catch (e) {
      records.error = e;
      break;
    }
    if (!rec) break;
    records.push(rec);
  }
  return records;
}

test("a recording cut at any offset yields exactly the messages of its complete chunks", async () => {
  const { file } = writeFixture("cut-source.mcap", 200, "zstd");
  const bytes = readFileSync(file);
  // Where each chunk ends (from the index) and how many messages it holds (stream order).
  const readable = fileReadable(file);
  const indexed = await McapIndexedReader.Initialize({ readable, decompressHandlers });
  readable.close();
  const ends = indexed.chunkIndexes.map((ci) => Number(ci.chunkStartOffset + ci.chunkLength));
  const perChunk = [];
  const reader = new McapStreamReader({ decompressHandlers, validateCrcs: true, includeChunks: true });
  reader.append(bytes);
  for (let rec; (rec = reader.nextRecord());) {
    if (rec.type === "Chunk") perChunk.push(0);
    else if (rec.type === "Message") perChunk[perChunk.length - 1]++;
  }
  assert.equal(perChunk.length, ends.length);
  assert.ok(ends.length >= 3, `${ends.length} chunks`);
  let cuts = 0;
  for (let k = 1; k < 16; k++) {
    const cut = Math.floor((bytes.length * k) / 16) + 7;  // arbitrary offsets, mostly mid-record
    const records = streamRecords(bytes.subarray(0, cut));
    assert.equal(records.error, undefined, `cut at ${cut}: ${records.error}`);
    const expected = perChunk.filter((_, i) => ends[i] <= cut).reduce((a, b) => a + b, 0);
    assert.equal(records.filter((r) => r.type === "Message").length, expected, `cut at ${cut}`);
    cuts++;
  }
  assert.equal(cuts, 15);
});

test("kill -9 mid-run loses at most the last second", async (t) => {
  const file = join(dir, "killed.mcap");
  const child = spawn(FIXTURE, [file, "--live", "--rate", "40"], { stdio: ["ignore", "pipe", "inherit"] });
  let pushed = 0;
  let buf = "";
  child.stdout.on("data", (d) => {
    buf += d;
    const lines = buf.split("\n");
    buf = lines.pop();
    for (const l of lines) if (l.startsWith("pushed ")) pushed = Number(l.slice(7));
  });
  await new Promise((resolve) => setTimeout(resolve, 3300));
  const pushedAtKill = pushed;
  child.kill("SIGKILL");
  await new Promise((resolve) => child.on("exit", resolve));
  assert.ok(pushedAtKill >= 80, `the fixture ran (${pushedAtKill} frames)`);

  const records = streamRecords(readFileSync(file));
  const controller = records.find((r) => r.type === "Channel" && r.topic === "/controller");
  assert.ok(controller, "channel records survived");
  const seqs = records
    .filter((r) => r.type === "Message" && r.channelId === controller.id)
    .map((r) => JSON.parse(decoder.decode(r.data)).seq);
  // Frames are numbered 1..pushed in order: the recovered ones are a prefix, and at most one
  // second (40 frames) of what was handed over before the kill is missing.
  seqs.forEach((s, i) => assert.equal(s, i + 1));
  assert.ok(seqs.length >= pushedAtKill - 40, `recovered ${seqs.length} of ${pushedAtKill}`);
  t.diagnostic(`kill -9 after ${pushedAtKill} frames: ${seqs.length} recovered (${((pushedAtKill - seqs.length) / 40).toFixed(2)} s lost)`);
  assert.ok(!records.some((r) => r.type === "Footer"), "no footer: the file really was cut");
});

test("an offline mission's recording holds every cycle, event, goal and parameter step", { skip: !process.env.SAFENAV_MISSION_BIN }, async () => {
  const out = mkdtempSync(join(dir, "mission-"));
  const mission = join(process.env.SAFENAV_SOURCE_DIR, "tests/server/missions/depot_tour.yaml");
  const r = spawnSync(process.env.SAFENAV_MISSION_BIN, ["--offline", mission, "--record", out], { encoding: "utf8" });
  assert.equal(r.status, 0, r.stderr);
  const report = JSON.parse(r.stdout);
  const rec = report.recording;
  assert.equal(rec.dropped, 0);
  assert.equal(rec.write_errors, 0);
  const readable = fileReadable(rec.file);
  const reader = await McapIndexedReader.Initialize({ readable, decompressHandlers });
  const counts = {};
  const commands = [];
  const params = [];
  for await (const m of reader.readMessages({ validateCrcs: true })) {
    const ch = reader.channelsById.get(m.channelId);
    counts[ch.topic] = (counts[ch.topic] ?? 0) + 1;
    const body = JSON.parse(decoder.decode(m.data));
    const shape = shapeOf(reader.schemasById.get(ch.schemaId).name);
    if (shape) assert.deepEqual(validate(body, shape), [], ch.topic);
    if (ch.topic === "/commands") commands.push(body);
    if (ch.topic === "/params") params.push(body);
  }
  // One frame per 25 ms control cycle of simulated time.
  const cycles = Math.round(report.sim_time_s / 0.025);
  assert.ok(Math.abs(counts["/controller"] - cycles) <= 1, `${counts["/controller"]} frames, ${cycles} cycles`);
  assert.equal(counts["/tf"], counts["/controller"]);
  assert.equal(counts["/map"], 1);
  assert.equal(counts["/events"], report.events.length);
  assert.deepEqual(commands.map((c) => c.command.op), ["goal", "set_params", "goal", "goal"]);
  assert.deepEqual(commands[1].command.values, { z_safe: 0.35 });
  assert.equal(params.length, 2);
  assert.equal(params[0].values.z_safe, 0.3);
  assert.equal(params[1].values.z_safe, 0.35);
  assert.equal(reader.statistics.messageCount, BigInt(rec.messages));
  assert.equal(reader.statistics.chunkCount, rec.chunks);
  // Simulated time: the recording spans the mission's simulated duration.
  const span = Number(reader.statistics.messageEndTime - reader.statistics.messageStartTime) / 1e9;
  assert.ok(Math.abs(span - report.sim_time_s) < 0.1, `${span} s vs ${report.sim_time_s} s`);
  readable.close();
});
