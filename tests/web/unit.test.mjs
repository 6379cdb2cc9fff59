// Browser-free checks of the UI's pure modules under node: the view transform (REP-103 y up,
// round trips, zoom about a point, fit), the plots' sample buffer (against a plain array) and the
// access mirror (against the access table of docs/security.md, restated in the test).
import { test } from 'node:test';
import assert from 'node:assert/strict';
import { readFileSync } from 'node:fs';
import { View } from '../../web/js/view.js';
import { SeriesBuffer } from '../../web/js/series_buffer.js';
import { rng, testSeed } from './harness.mjs';

const seed = testSeed();
const close = (a, b, tol, what) => assert.ok(Math.abs(a - b) <= tol, `${what}: ${a} vs ${b} (seed ${seed})`);

function randomView(rand) {
  const v = new View();
  v.setSize(200 + rand() * 1200, 200 + rand() * 800, 1 + Math.floor(rand() * 3));
  v.zoomAt(rand() * v.width, rand() * v.height, 0.2 + rand() * 20);
  v.panBy((rand() - 0.5) * 2000, (rand() - 0.5) * 2000);
  return v;
}

test('view: map y points up on screen, x right, and the transform round-trips', () => {
  const rand = rng(seed);
  for (let i = 0; i < 200; i++) {
    const v = randomView(rand);
    const x = (rand() - 0.5) * 200, y = (rand() - 0.5) * 200;
    const s = v.worldToScreen(x, y);
    const up = v.worldToScreen(x, y + 1), right = v.worldToScreen(x + 1, y);
    close(up.y, s.y - v.scale, 1e-6, 'one metre of +y is scale pixels UP');
    close(up.x, s.x, 1e-6, '+y does not move x');
    close(right.x, s.x + v.scale, 1e-6, 'one metre of +x is scale pixels right');
    const back = v.screenToWorld(s.x, s.y);
    close(back.x, x, 1e-9 * Math.max(1, Math.abs(x)), 'round trip x');
    close(back.y, y, 1e-9 * Math.max(1, Math.abs(y)), 'round trip y');
    // Screen vector (dx, dy) with y down -> map yaw: (1, 0) is 0, (0, -1) (up) is +90°.
    const yaw = rand() * 2 * Math.PI - Math.PI;
    close(v.screenVectorToYaw(Math.cos(yaw), -Math.sin(yaw)), yaw, 1e-12, 'screen vector to yaw');
  }
});

test('view: zoom keeps the point under the cursor, fit shows the whole rectangle centred', () => {
  const rand = rng(seed + 1);
  for (let i = 0; i < 200; i++) {
    const v = randomView(rand);
    const sx = rand() * v.width, sy = rand() * v.height;
    const before = v.screenToWorld(sx, sy);
    v.zoomAt(sx, sy, 0.5 + rand() * 2);
    const after = v.worldToScreen(before.x, before.y);
    close(after.x, sx, 1e-6, 'zoom fixed point x');
    close(after.y, sy, 1e-6, 'zoom fixed point y');

    const minX = (rand() - 0.5) * 100, minY = (rand() - 0.5) * 100;
    const maxX = minX + 1 + rand() * 50, maxY = minY + 1 + rand() * 50;
    v.fit(minX, minY, maxX, maxY, 10);
    for (const [x, y] of [[minX, minY], [maxX, maxY], [minX, maxY], [maxX, minY]]) {
      const s = v.worldToScreen(x, y);
      assert.ok(s.x >= 10 - 1e-6 && s.x <= v.width - 10 + 1e-6 && s.y >= 10 - 1e-6 && s.y <= v.height - 10 + 1e-6,
        `corner (${x}, ${y}) at (${s.x}, ${s.y}) outside ${v.width}x${v.height} (seed ${seed})`);
    }
    const c = v.worldToScreen((minX + maxX) / 2, (minY + maxY) / 2);
    close(c.x, v.width / 2, 1e-6, 'fit centre x');
    close(c.y, v.height / 2, 1e-6, 'fit centre y');
  }
});

test('view: every change is announced', () => {
  const v = new View();
  let changes = 0;
  v.addEventListener('change', () => changes++);
  v.setSize(640, 480);
  v.panBy(3, 4);
  v.zoomAt(10, 10, 2);
  v.fit(0, 0, 10, 10);
  v.centerOn(1, 2);
  assert.equal(changes, 5);
});

test('series buffer keeps the newest samples in order and finds a time window', () => {
  const rand = rng(seed + 2);
  const capacity = 50;
  const buf = new SeriesBuffer(2, capacity);
  const all = [];
  let t = 0;
  for (let i = 0; i < 1000; i++) {
    t += 0.01 + rand() * 0.1;
    buf.push([t, i]);
    all.push([t, i]);
    const tMin = t - rand() * 3;
    const [ts, vs] = buf.since(tMin);
    // Oracle: the plain-array filter, limited to what the buffer promises to keep (>= capacity newest).
    const expected = all.filter(([tt]) => tt >= tMin).slice(-ts.length);
    assert.ok(ts.length >= Math.min(capacity, all.filter(([tt]) => tt >= tMin).length),
      `kept ${ts.length} of the window at step ${i} (seed ${seed})`);
    assert.deepEqual([...ts], expected.map(([tt]) => tt), `times at step ${i} (seed ${seed})`);
    assert.deepEqual([...vs], expected.map(([, v]) => v), `values at step ${i} (seed ${seed})`);
  }
  buf.clear();
  assert.equal(buf.since(-Infinity)[0].length, 0);
});

// ---- access.js against the access table of docs/security.md --------------------------------
// The table, restated here: who may do what, and what the control lease must look like.
// lease: 'holder' = must hold it (a free lease is taken by the command itself), 'mine-or-free' =
// nobody else may hold it, 'none' = does not matter.
const TABLE = {
  goal: ['operator', 'holder'], mission: ['operator', 'holder'], resume: ['operator', 'holder'],
  set_initial_pose: ['operator', 'holder'], release: ['operator', 'holder'],
  set_pose_estimate: ['operator', 'holder'], global_localization: ['operator', 'holder'],
  teleop: ['operator', 'holder'],
  cancel: ['operator', 'none'], pause: ['operator', 'none'],
  set_params: ['tuner', 'mine-or-free'], load_map: ['tuner', 'mine-or-free'],
  lease_release: ['operator', 'must-hold'], lease_handover: ['operator', 'must-hold'],
};

test('access: every op allowed exactly as the access table says, with a reason naming the rule', async () => {
  const { AccessState, parseRoles } = await import('../../web/js/access.js');
  assert.deepEqual([...parseRoles('operator,tuner')], ['operator', 'tuner']);
  assert.deepEqual([...parseRoles('unauthenticated')], []);
  const roleSets = [[], ['viewer'], ['operator'], ['tuner'], ['operator', 'tuner'], ['viewer', 'operator', 'tuner']];
  const leases = { free: null, mine: 's1', other: 's9' };
  for (const roles of roleSets) {
    for (const [lease, holderSession] of Object.entries(leases)) {
      const a = new AccessState();
      a.onHello({ type: 'hello', session: 's1', auth_required: true, control: null });
      assert.equal(a.why('estop'), '', 'a stranger may always stop');
      assert.match(a.why('goal'), /sign in/);
      a.onAuth({ name: 'pat', roles: roles.join(',') });
      a.onControl(holderSession ? { holder: holderSession === 's1' ? 'pat' : 'kim', session: holderSession } : { holder: null, session: null });
      const what = `roles [${roles}] lease ${lease}`;
      assert.equal(a.why('estop'), '', `${what}: estop`);
      for (const [op, [role, rule]] of Object.entries(TABLE)) {
        const roleOk = roles.includes(role);
        const leaseOk = rule === 'none' || (rule === 'must-hold' ? lease === 'mine' : lease !== 'other');
        const why = a.why(op);
        assert.equal(why === '', roleOk && leaseOk, `${what}: ${op} -> "${why}"`);
        if (!roleOk) assert.match(why, new RegExp(`${role} role`), `${what}: ${op} reason names the role`);
        else if (!leaseOk && lease === 'other') assert.match(why, /kim/, `${what}: ${op} reason names the holder`);
      }
      // Taking is for a free lease, asking for someone else's.
      const op = roles.includes('operator');
      assert.equal(a.why('lease_acquire') === '', op && lease === 'free', `${what}: lease_acquire`);
      assert.equal(a.why('lease_request') === '', op && lease === 'other', `${what}: lease_request`);
      assert.equal(a.inControl, lease === 'mine');
      assert.equal(a.otherInControl, lease === 'other');
    }
  }
});

test('access: without a token file the hello role is final; offers, requests and hand-over targets', async () => {
  const { AccessState } = await import('../../web/js/access.js');
  const a = new AccessState();
  a.onHello({ session: 's2', auth_required: false, role: 'operator,tuner,viewer', control: null });
  assert.ok(a.signedIn);
  assert.equal(a.name, 'local');
  assert.equal(a.why('set_params'), '');
  a.onControl({ holder: 'local', session: 's3', offer_to: 's2', request_from: null,
    operators: [{ session: 's2', name: 'local' }, { session: 's3', name: 'local' }] });
  assert.ok(a.offeredToMe);
  assert.match(a.holderText(), /another tab \(session s3\)/);
  assert.match(a.why('goal'), /another tab/);
  a.onControl({ holder: 'local', session: 's2', request_from: 's3', request_name: 'local', request_expires_in: 12.5,
    operators: [{ session: 's2', name: 'local' }, { session: 's3', name: 'local' }] });
  assert.deepEqual(a.requestToMe, { session: 's3', name: 'local', expiresIn: 12.5 });
  assert.deepEqual(a.handoverTargets, [{ session: 's3', name: 'local' }], 'the holder is not its own target');
  a.onDisconnect();
  assert.match(a.why('estop'), /not connected/);
});

// Issue #18: the replay's conversion of recorded Foxglove messages back into the UI's state.
// The messages are built here as the encoder documents them (docs/api.md), independently of
// the C++ code; the browser test web_recording checks a real recording end to end.
import { FrameAssembler, yawOf, obstaclesOf, peopleOf } from '../../web/js/replay/foxglove_frames.js';
import { greyOf } from '../../web/js/replay/grid_image.js';

const quat = (yaw) => ({ x: 0, y: 0, z: Math.sin(yaw / 2), w: Math.cos(yaw / 2) });
const fpose = (x, y, yaw, z = 0) => ({ position: { x, y, z }, orientation: quat(yaw) });

test('replay: quaternion yaw, obstacle rows and people from a recorded scene', () => {
  const rand = rng(seed);
  for (let i = 0; i < 100; i++) {
    const yaw = (rand() - 0.5) * 2 * Math.PI * 0.999;
    close(yawOf(quat(yaw)), yaw, 1e-9, 'yaw round trip');
  }
  const obstacles = {
    id: 'obstacles',
    cylinders: [{ pose: fpose(1, 2, 0, 0.15), size: { x: 0.2, y: 0.2, z: 0.3 } }, { pose: fpose(3, 4, 0, 0.15), size: { x: 0.5, y: 0.5, z: 0.3 } }],
    arrows: [{ pose: fpose(3, 4, Math.PI / 2, 0.3), shaft_length: 0.7 }],
  };
  const rows = obstaclesOf(obstacles);
  assert.equal(rows.length, 2);
  assert.deepEqual(rows[0], [1, 2, 0.1, 0, 0]);
  close(rows[1][2], 0.25, 1e-12, 'radius');
  close(rows[1][3], 0, 1e-9, 'vx');
  close(rows[1][4], 0.7, 1e-9, 'vy');
  const people = peopleOf([obstacles, { id: 'person/7', cylinders: [{ pose: fpose(5, 6, 0, 0.9) }], arrows: [{ pose: fpose(5, 6, Math.PI, 1), shaft_length: 1.2 }] }]);
  assert.equal(people.length, 1);
  assert.equal(people[0].id, '7');
  close(people[0].vx, -1.2, 1e-9, 'person vx');
});

test('replay: a frame\'s topics assemble into one state on /controller', () => {
  const start = 1700000000e9;
  const a = new FrameAssembler(start);
  const ts = (s) => ({ sec: 1700000000 + Math.floor(s), nsec: Math.round((s % 1) * 1e9) });
  assert.equal(a.push('/scan', { start_angle: -1, end_angle: 1, ranges: [2, 0, 3] }), null);
  assert.equal(a.push('/tf', { transforms: [{ parent_frame_id: 'base_link', child_frame_id: 'laser', translation: { x: 0.25, y: 0, z: 0 }, rotation: quat(0) }] }), null);
  assert.equal(a.push('/robot_pose', { pose: fpose(2, 3, Math.PI / 2) }), null);
  assert.equal(a.push('/scene', { entities: [{ id: 'route', lines: [{ points: [{ x: 2, y: 3 }, { x: 5, y: 3 }] }] }, { id: 'robot', lines: [{ points: [{ x: 0.35, y: 0 }] }] }] }), null);
  const s = a.push('/controller', { timestamp: ts(2.5), seq: 100, v: 0.4, omega: 0.1, cmd_v: 0.45, cmd_omega: 0.05, V1: 1, clearance: null, z_safe: 0.3, qp_solve_us: 2, qp_status: 'Optimal', control_status: 'Ok', mode: 'z1', nav: 'driving', estop: false, cycle_ms: 0.2, overruns: 0 });
  assert.ok(s);
  assert.equal(s.seq, 100);
  close(s.t, 2.5, 1e-6, 't from the recording start');
  close(s.pose.yaw, Math.PI / 2, 1e-9, 'yaw');
  assert.deepEqual(s.route, [[2, 3], [5, 3]]);
  close(s.robot_radius, 0.35, 1e-12, 'robot radius from the footprint ring');
  assert.deepEqual(s.scan.ranges, [2, null, 3], 'no return (0) becomes null');
  close(s.scan.angle_increment, 1, 1e-12, 'increment');
  close(s.scan.pose.x, 2, 1e-9, 'laser x: mounted 0.25 m ahead of a robot facing +y');
  close(s.scan.pose.y, 3.25, 1e-9, 'laser y');
  assert.equal(s.goal, null);
  // The next frame starts empty: no scan unless a new one was recorded.
  const s2 = a.push('/controller', { timestamp: ts(2.525), seq: 101, nav: 'driving' });
  assert.equal(s2.scan, undefined);
});

test('replay: occupancy to the map_server greys the live map uses', () => {
  assert.equal(greyOf(0), 254);
  assert.equal(greyOf(100), 0);
  assert.equal(greyOf(-1), 205);
});

// ---- teleop.js and plot_history.js ---------------------------------------------------------
test('teleop: every limit the server names (controller/teleop_filter.cpp) has a text for the operator', async () => {
  const { LIMIT_TEXT } = await import('../../web/js/teleop.js');
  const source = readFileSync(new URL('../../controller/teleop_filter.cpp', import.meta.url), 'utf8');
  const names = [...source.matchAll(/return "([a-z_]+)";/g)].map((m) => m[1]);
  assert.ok(names.length >= 10, `found ${names.length} limit names in teleop_filter.cpp`);
  for (const n of names) assert.ok(LIMIT_TEXT[n], `no text for limit "${n}"`);
});

test('plot history: server columns become state-shaped samples, nulls kept as gaps', async () => {
  const { historyStates } = await import('../../web/js/plot_history.js');
  const h = { t: [1, 1.1, null], v: [0.1, 0.2, 0.3], v_cmd: [0.15, 0.25, 0], omega: [0, 0.1, 0], omega_cmd: [0, 0.2, 0],
    min_clearance: [0.5, null, 1], z_safe: [0.3, 0.3, 0.3], V1: [2, 1.9, 0], solve_us: [3, 4, 0] };
  const s = historyStates(h);
  assert.equal(s.length, 2, 'a sample without a time is dropped');
  assert.deepEqual(s[1], { t: 1.1, velocity: { v: 0.2, omega: 0.1 }, command: { v: 0.25, omega: 0.2 }, min_clearance: null, z_safe: 0.3, V1: 1.9, qp: { solve_us: 4 } });
  assert.deepEqual(historyStates(null), []);
});
