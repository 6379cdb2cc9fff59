// The Foxglove WebSocket endpoint of a real `safenav --port 0`, driven by the independent
// client @foxglove/ws-protocol (FoxgloveClient, over the `ws` package): each subprotocol name
// (and both offered at once, as Lichtblick does) gets serverInfo and an advertise of every
// topic; a subscription to every channel yields messages that decode and match, field by
// field, the Foxglove SDK schemas' field lists (tests/recording/foxglove_fields.mjs); the map
// grid's cells agree with the map; parameters get / set / refuse like set_params; with a token
// file the token comes in the URL query, a token-less client is refused and roles apply.
import { test, before, after } from 'node:test';
import assert from 'node:assert/strict';
import { createHash, randomBytes } from 'node:crypto';
import { mkdtempSync, writeFileSync, rmSync } from 'node:fs';
import { tmpdir } from 'node:os';
import { join } from 'node:path';
import { createRequire } from 'node:module';
import { startServer } from './harness.mjs';
import { shapeOf, validate } from '../recording/foxglove_fields.mjs';

const webRequire = createRequire(join(process.env.SAFENAV_WEB_ROOT ?? 'web', 'package.json'));
const { default: WebSocket } = await import(webRequire.resolve('ws'));
const wsProtocol = await import(webRequire.resolve('@foxglove/ws-protocol'));
const FoxgloveClient = wsProtocol.FoxgloveClient ?? wsProtocol.default.FoxgloveClient;  // CommonJS build

const TOPICS = {
  '/map': 'foxglove.Grid', '/scan': 'foxglove.LaserScan', '/tf': 'foxglove.FrameTransforms',
  '/robot_pose': 'foxglove.PoseInFrame', '/goal': 'foxglove.PoseInFrame',
  '/scene': 'foxglove.SceneUpdate', '/controller': 'safenav.Controller', '/events': 'foxglove.Log',
  '/clearance': 'foxglove.Grid',
};
const decoder = new TextDecoder();

/** A FoxgloveClient on a fresh socket; resolves once serverInfo and advertise have arrived. */
function connect(port, protocols, { token, path = '/' } = {}) {
  const url = `ws://127.0.0.1:${port}${path}${token ? `?token=${encodeURIComponent(token)}` : ''}`;
  const ws = new WebSocket(url, protocols);
  const client = new FoxgloveClient({ ws });
  const session = { ws, client, statuses: [], channels: [], messages: [], parameterValues: [] };
  client.on('status', (s) => session.statuses.push(s));
  client.on('parameterValues', (p) => session.parameterValues.push(p));
  client.on('message', (m) => session.messages.push(m));
  session.closed = new Promise((res) => client.on('close', res));
  session.ready = new Promise((res, rej) => {
    const timer = setTimeout(() => rej(new Error('no serverInfo + advertise within 10 s')), 10000);
    client.on('error', (e) => { clearTimeout(timer); rej(e); });
    client.on('serverInfo', (info) => { session.info = info; });
    client.on('advertise', (channels) => { session.channels.push(...channels); clearTimeout(timer); res(session); });
    session.closed.then(() => { clearTimeout(timer); rej(new Error(`closed: ${JSON.stringify(session.statuses)}`)); });
  });
  return session;
}

async function until(predicate, what, ms = 15000) {
  const end = Date.now() + ms;
  while (Date.now() < end) {
    if (predicate()) return;
    await new Promise((r) => setTimeout(r, 50));
  }
  throw new Error(`timed out waiting for ${what}`);
}

function decode(session, m) {
  const topic = session.topicOfSub.get(m.subscriptionId);
  const body = JSON.parse(decoder.decode(m.data));
  return { topic, body };
}

let server;
before(async () => { server = await startServer({ args: ['--log-level', 'warn'] }); });
after(async () => { await server?.stop(); });

for (const protocols of [['foxglove.sdk.v1'], ['foxglove.websocket.v1'], ['foxglove.sdk.v1', 'foxglove.websocket.v1']]) {
  test(`subprotocol ${protocols.join(' + ')}: serverInfo, advertise, every channel decodes to its schema`, async () => {
    const s = await connect(server.port, protocols).ready;
    assert.equal(s.ws.protocol, protocols[0], 'the server selected the asked-for protocol');
    assert.equal(s.info.name, 'safenav 0.1.0');
    assert.deepEqual([...s.info.capabilities].sort(), ['parameters', 'parametersSubscribe']);
    assert.deepEqual(s.info.supportedEncodings, ['json']);
    assert.deepEqual(Object.fromEntries(s.channels.map((c) => [c.topic, c.schemaName])), TOPICS);
    for (const c of s.channels) {
      assert.equal(c.encoding, 'json');
      assert.equal(c.schemaEncoding, 'jsonschema');
      assert.equal(JSON.parse(c.schema).title, c.schemaName);
    }
    s.topicOfSub = new Map();
    for (const c of s.channels) s.topicOfSub.set(s.client.subscribe(c.id), c.topic);

    // Everything but /goal and /events arrives without doing anything.
    const seen = () => new Set(s.messages.map((m) => s.topicOfSub.get(m.subscriptionId)));
    await until(() => ['/map', '/clearance', '/scan', '/tf', '/robot_pose', '/scene', '/controller'].every((t) => seen().has(t)), 'every frame topic');

    // The map grid: INT8 occupancy, row 0 at the origin; pick a free goal 1.5..4 m away from it.
    const map = decode(s, s.messages.find((m) => s.topicOfSub.get(m.subscriptionId) === '/map')).body;
    const meta = await (await fetch(new URL('/api/v1/map', server.url))).json();
    assert.equal(map.column_count, meta.width);
    assert.equal(map.cell_size.x, meta.resolution);
    assert.equal(map.pose.position.x, meta.origin[0]);
    const cells = Buffer.from(map.data, 'base64');
    assert.equal(cells.length, meta.width * meta.height);
    assert.ok(cells.some((v) => v === 100) && cells.some((v) => v === 0), 'occupied and free cells');

    // The clearance grid: the map's cells, one FLOAT32 "clearance" [m] each; 0 on blocking
    // cells, and on sampled free cells the distance from the cell's centre to the nearest
    // blocking cell's edge (beyond the map edge blocks too), found by brute force here, within
    // one cell (the field may be a discrete approximation).
    const cl = decode(s, s.messages.find((m) => s.topicOfSub.get(m.subscriptionId) === '/clearance')).body;
    assert.deepEqual(cl.fields, [{ name: 'clearance', offset: 0, type: 7 }]);
    assert.equal(cl.column_count, map.column_count);
    assert.equal(cl.cell_stride, 4);
    assert.deepEqual(cl.pose, map.pose);
    const clBytes = Buffer.from(cl.data, 'base64');
    assert.equal(clBytes.length, cells.length * 4);
    const clearanceAt = (i) => clBytes.readFloatLE(i * 4);
    const occ = (i) => (cells[i] << 24) >> 24;
    const blocking = [];
    for (let i = 0; i < cells.length; i++) if (occ(i) !== 0) blocking.push(i);
    for (const i of blocking.slice(0, 500)) assert.equal(clearanceAt(i), 0, `blocking cell ${i}`);
    const mw = map.column_count, mres = map.cell_size.x;
    for (let k = 0; k < 150; k++) {
      const i = Math.floor(((k * 7919) % 1000) / 1000 * cells.length);
      if (occ(i) !== 0) continue;
      const c = i % mw, r = Math.floor(i / mw), mh = cells.length / mw;
      let best = Math.min(c + 1, mw - c, r + 1, mh - r);
      for (const b of blocking) best = Math.min(best, Math.hypot((b % mw) - c, Math.floor(b / mw) - r));
      const expected = (best - 0.5) * mres;
      assert.ok(Math.abs(clearanceAt(i) - expected) <= 1.01 * mres, `cell ${i}: ${clearanceAt(i)} m, brute force ${expected} m`);
    }
    const pose = decode(s, s.messages.findLast((m) => s.topicOfSub.get(m.subscriptionId) === '/robot_pose')).body.pose.position;
    const res = map.cell_size.x, w = map.column_count, h = cells.length / w;
    const freeAround = (c, r, k) => {
      for (let dr = -k; dr <= k; dr++) for (let dc = -k; dc <= k; dc++) {
        const cc = c + dc, rr = r + dr;
        if (cc < 0 || rr < 0 || cc >= w || rr >= h || cells[rr * w + cc] !== 0) return false;
      }
      return true;
    };
    let goal;
    for (let r = 0; r < h && !goal; r += 3) for (let c = 0; c < w && !goal; c += 3) {
      const x = map.pose.position.x + (c + 0.5) * res, y = map.pose.position.y + (r + 0.5) * res;
      const d = Math.hypot(x - pose.x, y - pose.y);
      if (d > 1.5 && d < 4 && freeAround(c, r, Math.ceil(0.8 / res))) goal = { x, y, yaw: 0 };
    }
    assert.ok(goal, 'a free goal near the robot');
    const ack = await fetch(new URL('/api/v1/goal', server.url), {
      method: 'POST', headers: { 'Content-Type': 'application/json' }, body: JSON.stringify(goal),
    });
    assert.equal(ack.status, 200, await ack.text());
    await until(() => seen().has('/goal') && seen().has('/events'), '/goal and /events after a goal', 45000);
    const goalMsg = decode(s, s.messages.findLast((m) => s.topicOfSub.get(m.subscriptionId) === '/goal')).body;
    assert.ok(Math.abs(goalMsg.pose.position.x - goal.x) < 1e-6);

    // Every message, field by field, against the SDK field lists; frames in time order.
    let lastTf = 0n;
    for (const m of s.messages) {
      const { topic, body } = decode(s, m);
      assert.deepEqual(validate(body, shapeOf(TOPICS[topic])), [], `${topic}`);
      if (topic === '/tf') {
        assert.ok(m.timestamp >= lastTf);
        lastTf = m.timestamp;
        assert.deepEqual(body.transforms.map((t) => `${t.parent_frame_id}>${t.child_frame_id}`),
          ['map>odom', 'odom>base_link', 'base_link>laser']);
        const stamp = BigInt(body.transforms[0].timestamp.sec) * 1000000000n + BigInt(body.transforms[0].timestamp.nsec);
        assert.equal(stamp, m.timestamp, 'MessageData time = the message time stamp');
      }
      if (topic === '/scan') assert.equal(body.frame_id, 'laser');
    }
    // Unsubscribe stops a topic.
    const scanSub = [...s.topicOfSub].find(([, t]) => t === '/scan')[0];
    s.client.unsubscribe(scanSub);
    await new Promise((r) => setTimeout(r, 300));
    const before = s.messages.filter((m) => m.subscriptionId === scanSub).length;
    await new Promise((r) => setTimeout(r, 500));
    assert.equal(s.messages.filter((m) => m.subscriptionId === scanSub).length, before);
    await fetch(new URL('/api/v1/cancel', server.url), { method: 'POST', headers: { 'Content-Type': 'application/json' } });
    s.client.close();
  });
}

test('parameters: get, set, refusal with the server\'s message, updates to subscribers', async () => {
  const a = await connect(server.port, ['foxglove.sdk.v1']).ready;
  const b = await connect(server.port, ['foxglove.websocket.v1']).ready;
  b.client.subscribeParameterUpdates(['z_safe']);
  a.client.getParameters([], 'all');
  await until(() => a.parameterValues.some((p) => p.id === 'all'), 'parameterValues');
  const all = a.parameterValues.find((p) => p.id === 'all').parameters;
  const httpParams = await (await fetch(new URL('/api/v1/params', server.url))).json();
  const values = httpParams.values ?? httpParams;
  assert.equal(all.length, Object.keys(values).length);
  for (const p of all) assert.equal(p.value, values[p.name], p.name);

  a.client.setParameters([{ name: 'z_safe', value: 0.35 }], 'set1');
  await until(() => a.parameterValues.some((p) => p.id === 'set1'), 'the answer to setParameters');
  assert.deepEqual(a.parameterValues.find((p) => p.id === 'set1').parameters.map((p) => [p.name, p.value]), [['z_safe', 0.35]]);
  await until(() => b.parameterValues.some((p) => p.parameters.some((q) => q.name === 'z_safe' && q.value === 0.35)), 'the update to a subscriber');

  a.client.setParameters([{ name: 'z_safe', value: -3 }], 'bad');
  await until(() => a.parameterValues.some((p) => p.id === 'bad'), 'the answer to a refused set');
  assert.equal(a.parameterValues.find((p) => p.id === 'bad').parameters[0].value, 0.35, 'unchanged');
  const refusal = a.statuses.find((st) => st.level === 2 && /setParameters refused: z_safe/.test(st.message));
  assert.ok(refusal, JSON.stringify(a.statuses));
  a.client.setParameters([{ name: 'z_safe', value: 0.3 }], 'back');
  await until(() => a.parameterValues.some((p) => p.id === 'back'), 'reset');
  a.client.close();
  b.client.close();
});

test('with --tokens: token in the URL, a token-less or wrong token is refused, roles apply', async () => {
  const dir = mkdtempSync(join(tmpdir(), 'safenav-foxglove-'));
  const people = { wall: ['viewer'], tina: ['tuner'] };
  const tokens = Object.fromEntries(Object.keys(people).map((n) => [n, randomBytes(24).toString('base64url')]));
  const lines = ['tokens:', ...Object.entries(people).map(([n, roles]) =>
    `  - {name: ${n}, roles: [${roles.join(', ')}], token_sha256: ${createHash('sha256').update(tokens[n]).digest('hex')}}`)];
  writeFileSync(join(dir, 'tokens.yaml'), `${lines.join('\n')}\n`);
  const secured = await startServer({ args: ['--tokens', join(dir, 'tokens.yaml'), '--log-level', 'warn'] });
  try {
    for (const token of [undefined, 'not-a-token']) {
      const s = connect(secured.port, ['foxglove.sdk.v1'], { token });
      await assert.rejects(s.ready, /closed/);
      assert.ok(s.statuses.some((st) => st.level === 2 && /token/.test(st.message)), JSON.stringify(s.statuses));
      assert.equal(s.channels.length, 0, 'nothing advertised to a stranger');
    }
    const viewer = await connect(secured.port, ['foxglove.websocket.v1'], { token: tokens.wall }).ready;
    assert.equal(viewer.info.metadata.role, 'viewer');
    viewer.client.setParameters([{ name: 'z_safe', value: 0.4 }], 'v');
    await until(() => viewer.parameterValues.some((p) => p.id === 'v'), 'viewer answer');
    assert.equal(viewer.parameterValues.find((p) => p.id === 'v').parameters[0].value, 0.3);
    assert.ok(viewer.statuses.some((st) => st.level === 2 && /refused/.test(st.message)));
    const tuner = await connect(secured.port, ['foxglove.sdk.v1'], { token: tokens.tina, path: '/ws' }).ready;
    tuner.client.setParameters([{ name: 'z_safe', value: 0.4 }], 't');
    await until(() => tuner.parameterValues.some((p) => p.id === 't'), 'tuner answer');
    assert.equal(tuner.parameterValues.find((p) => p.id === 't').parameters[0].value, 0.4);
    viewer.client.close();
    tuner.client.close();
  } finally {
    await secured.stop();
    rmSync(dir, { recursive: true, force: true });
  }
});
