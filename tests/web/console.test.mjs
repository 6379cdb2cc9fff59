// Issue 19, the operator's console in the real UI against a real server: navigation feedback
// (remaining distance falling, elapsed, leg, recoveries) and the event log's filter and download;
// missions as files (save -> the CLI's YAML, load back, reorder by drag and by keys, edit a
// waypoint, a goal typed with the keyboard only); plots (pause, zoom, window, charts shown,
// history kept beyond 30 s); parameters (groups, search, a preset in one request, keyboard
// steps on a slider sent once); a phone (pinch zoom, two-finger pan, STOP reachable).
// Screenshots of the panels go to docs/ui/ when SAFENAV_DOC_SHOTS is set.
import { test, after, before } from 'node:test';
import assert from 'node:assert/strict';
import { mkdirSync } from 'node:fs';
import { join, dirname } from 'node:path';
import { fileURLToPath } from 'node:url';
import { startServer, launchBrowser, newPage, screenshot, waitConnectedWithMap, testSeed, waits, serverParams, afterFrame } from './harness.mjs';
import { findOpenGoal } from './oracles.mjs';
import { parseMission } from '../../web/js/mission_yaml.js';

const docShots = process.env.SAFENAV_DOC_SHOTS ? join(dirname(fileURLToPath(import.meta.url)), '../../docs/ui') : null;
let server;
let browser;
const pages = [];
before(async () => {
  server = await startServer();
  browser = await launchBrowser();
});
after(async () => {
  await browser?.close();
  await server?.stop();
  assert.deepEqual(pages.flatMap((p) => p.errors), [], 'console errors');
});

async function open(t, viewport, contextOptions) {
  const p = await newPage(browser, server.url, viewport, contextOptions);
  pages.push(p);
  t.after(() => p.context.close().catch(() => {}));
  await waitConnectedWithMap(p.page);
  // Every request the page sends, for counting (set_params once per release).
  await p.page.evaluate(() => {
    window.__sent = [];
    const conn = window.safenav.conn;
    const orig = conn.request.bind(conn);
    conn.request = (op, fields) => { window.__sent.push({ op, fields }); return orig(op, fields); };
  });
  return p.page;
}

async function panelShot(page, selector, name) {
  if (!docShots) return;
  mkdirSync(docShots, { recursive: true });
  await page.locator(selector).screenshot({ path: join(docShots, `${name}.png`) });
}

test('missions: typed goal (keyboard only), YAML save/load round trip, reorder, edit; navigation feedback', async (t) => {
  const seed = testSeed();
  const page = await open(t);
  const st = await page.evaluate(() => window.safenav.model.state);
  const clearance = st.robot_radius + st.z_safe + 0.15;
  const goals = [];
  for (let i = 0; i < 3; i++) {
    const g = await page.evaluate(findOpenGoal, { seed: seed + i, minDist: 1.5, maxDist: 3.0, clearance });
    assert.ok(g, `no open goal (seed ${seed + i})`);
    goals.push(g);
  }
  // Keyboard only: type x, y, yaw and add them as waypoints (Tab between fields, Enter on buttons).
  for (const [i, g] of goals.entries()) {
    await page.locator('#goal-x').focus();
    await page.keyboard.type(g.x.toFixed(3));
    await page.keyboard.press('Tab');
    await page.keyboard.type(g.y.toFixed(3));
    await page.keyboard.press('Tab');
    await page.keyboard.type(String(30 * i));
    await page.locator('#goal-add').focus();
    await page.keyboard.press('Enter');
    for (const id of ['#goal-x', '#goal-y', '#goal-yaw']) await page.fill(id, '');
  }
  let draft = await page.evaluate(() => window.safenav.model.mission.draft);
  assert.equal(draft.length, 3);
  assert.ok(Math.abs(draft[2].yaw - (60 * Math.PI) / 180) < 1e-9, 'yaw typed in degrees');

  // Save: the downloaded file is the CLI's format (parsed here with the same rules) and has the goals.
  const [download] = await Promise.all([page.waitForEvent('download'), page.locator('#mission-save').click()]);
  const chunks = [];
  for await (const c of await download.createReadStream()) chunks.push(c);
  const yaml = Buffer.concat(chunks).toString('utf8');
  assert.match(yaml, /^steps:$/m);
  assert.match(yaml, /^ {2}- goal: \{x: -?[\d.]+, y: -?[\d.]+, yaw: -?[\d.]+\}/m);
  const saved = parseMission(yaml);
  assert.equal(saved.goals.length, 3);
  for (const [i, g] of saved.goals.entries()) assert.ok(Math.hypot(g.x - draft[i].x, g.y - draft[i].y) < 1e-3, `goal ${i} saved at ${g.x}, ${g.y}`);

  // Reorder: drag row 3 onto row 1; then ↓ on the new first row puts it back second.
  await page.locator('#mission-list li').nth(2).dragTo(page.locator('#mission-list li').nth(0));
  draft = await page.evaluate(() => window.safenav.model.mission.draft);
  assert.ok(Math.abs(draft[0].x - goals[2].x) < 1e-3, 'drag did not move waypoint 3 to the top');
  await page.locator('#mission-list li').nth(0).getByTitle('move waypoint 1 down').click();
  draft = await page.evaluate(() => window.safenav.model.mission.draft);
  assert.deepEqual(draft.map((p) => Math.round(p.x * 1000)), [goals[0], goals[2], goals[1]].map((g) => Math.round(Number(g.x.toFixed(3)) * 1000)));
  // Edit a waypoint's yaw in its row.
  const yawField = page.getByLabel('waypoint 2 yaw [°]');
  await yawField.fill('90');
  await yawField.press('Enter');
  await yawField.blur();
  draft = await page.evaluate(() => window.safenav.model.mission.draft);
  assert.ok(Math.abs(draft[1].yaw - Math.PI / 2) < 1e-9, `waypoint 2 yaw ${draft[1].yaw}`);

  // Load: the saved file replaces the draft; the CLI's own example (waits, params) loads its goals.
  await page.locator('#mission-clear').click();
  await page.setInputFiles('#mission-file', { name: 'mission.yaml', mimeType: 'application/yaml', buffer: Buffer.from(yaml) });
  await page.waitForFunction(() => window.safenav.model.mission.draft.length === 3);
  await page.setInputFiles('#mission-file', { name: 'bad.yaml', mimeType: 'application/yaml', buffer: Buffer.from('steps:\n  - dance: 1\n') });
  await page.locator('#mission-status', { hasText: 'must have one of goal, wait, params' }).waitFor();
  assert.equal(await page.evaluate(() => window.safenav.model.mission.draft.length), 3, 'a bad file must leave the draft');
  await panelShot(page, 'section[aria-label="mission"]', 'mission-panel');

  // A typed goal sent from the keyboard (Enter on Go): navigation feedback shows the distance falling and the leg.
  const g = goals[0];
  await page.fill('#goal-x', g.x.toFixed(3));
  await page.fill('#goal-y', g.y.toFixed(3));
  await page.locator('#goal-yaw').press('Enter'); // empty yaw = 0; coordinates off any step grid
  await page.waitForFunction(() => window.safenav.model.state?.nav === 'driving', null, { timeout: waits.driveMs }).catch(async (e) => {
    const why = await page.evaluate(() => ({ nav: window.safenav.model.state.nav, goal: window.safenav.model.state.goal, sent: window.__sent.map((x) => x.op),
      go: document.getElementById('goal-send').disabled, status: document.getElementById('mission-status').textContent, gx: document.getElementById('goal-x').value, gy: document.getElementById('goal-y').value, log: [...document.querySelectorAll('#log li .msg')].slice(0, 8).map((m) => m.textContent) }));
    assert.fail(`typed goal not driving (seed ${seed}): ${JSON.stringify(why)}; ${e.message}`);
  });
  const goal = await page.evaluate(() => window.safenav.model.state.goal);
  assert.ok(Math.hypot(goal.x - Number(g.x.toFixed(3)), goal.y - Number(g.y.toFixed(3))) < 1e-6, 'the typed goal was not the one sent');
  const first = await page.evaluate(() => window.safenav.model.state.progress);
  assert.ok(first && Number.isFinite(first.remaining), `no progress telemetry: ${JSON.stringify(first)}`);
  await page.waitForFunction((r0) => (window.safenav.model.state.progress?.remaining ?? Infinity) < r0 - 0.3, first.remaining, { timeout: waits.driveMs });
  const rows = await page.$$eval('#nav-feedback dd', (dds) => Object.fromEntries(dds.map((d) => [d.dataset.row, d.textContent])));
  assert.match(rows.remaining, /^\d+\.\d\d m$/);
  assert.match(rows.leg, /^\d+ of \d+/);
  assert.match(rows.elapsed, /s$/);
  assert.match(rows.recoveries, /^\d+$/);
  const shown = Number(rows.remaining.split(' ')[0]);
  const truth = await page.evaluate(() => window.safenav.model.state.progress.remaining);
  assert.ok(Math.abs(shown - truth) < 0.3, `panel shows ${shown} m, state says ${truth} m`);
  await panelShot(page, '#nav-panel', 'nav-panel');
  await page.waitForFunction(() => window.safenav.model.state.nav === 'reached', null, { timeout: waits.driveMs }).catch(async (e) => {
    const why = await page.evaluate(() => ({ nav: window.safenav.model.state.nav, pose: window.safenav.model.state.pose, goal: window.safenav.model.state.goal,
      progress: window.safenav.model.state.progress, log: [...document.querySelectorAll('#log li .msg')].slice(0, 12).map((m) => m.textContent) }));
    assert.fail(`goal not reached (seed ${seed}): ${JSON.stringify(why)}; ${e.message}`);
  });
  assert.equal(await page.textContent('#nav-feedback dd[data-row="goal"]'), 'reached');
});

test('events: kept by the server and sent on connect; filter and download', async (t) => {
  const page = await open(t);
  // The server's history arrives on connect: the first test's goal (which took control) is in it.
  await page.waitForFunction(() => [...document.querySelectorAll('#log li[data-history="true"] .msg')].some((e) => / took control$/.test(e.textContent)));
  await page.selectOption('#log-level', 'warn');
  const levels = await page.$$eval('#log li', (lis) => lis.map((l) => l.dataset.level));
  assert.ok(levels.every((l) => l === 'warn' || l === 'error'), `filter "warn+" shows ${levels}`);
  await page.selectOption('#log-level', 'info');
  await page.fill('#log-filter', 'took control');
  const msgs = await page.$$eval('#log li .msg', (els) => els.map((e) => e.textContent));
  assert.ok(msgs.length >= 1 && msgs.every((m) => m.includes('took control')), `text filter shows ${msgs}`);
  await page.fill('#log-filter', '');
  const [download] = await Promise.all([page.waitForEvent('download'), page.locator('#log-download').click()]);
  const chunks = [];
  for await (const c of await download.createReadStream()) chunks.push(c);
  const text = Buffer.concat(chunks).toString('utf8');
  assert.match(text, /\tinfo\tserver\t.* took control$/m);
  await panelShot(page, 'section[aria-label="event log"]', 'events-panel');
});

test('plots: pause freezes, drag zooms, window and charts chosen, history beyond 30 s kept', async (t) => {
  const page = await open(t);
  await page.waitForFunction(() => window.safenav.plots?.view().samples > 20);
  await page.locator('#plots-pause').click();
  const frozen = await page.evaluate(() => window.safenav.plots.view());
  await page.waitForTimeout(800);
  const later = await page.evaluate(() => window.safenav.plots.view());
  assert.equal(later.t1, frozen.t1, 'paused plots moved');
  assert.ok(later.lastT > frozen.lastT, 'samples are no longer recorded while paused');
  // Drag across the first plot's middle third: zooms every plot to that span.
  const box = await page.locator('.plot[data-chart="0"] .u-over').boundingBox();
  await page.mouse.move(box.x + box.width / 3, box.y + box.height / 2);
  await page.mouse.down();
  await page.mouse.move(box.x + (2 * box.width) / 3, box.y + box.height / 2, { steps: 5 });
  await page.mouse.up();
  const zoomed = await page.evaluate(() => window.safenav.plots.view());
  const span = zoomed.t1 - zoomed.t0;
  assert.ok(span > 0 && span < 0.5 * 30, `zoom span ${span} s`);
  await page.locator('#plots-pause').click(); // Live
  await page.selectOption('#plots-window', '600');
  const wide = await page.evaluate(() => window.safenav.plots.view());
  assert.ok(Math.abs(wide.t1 - wide.t0 - 600) < 1e-6, 'window 10 min');
  // The buffers keep far more than 30 s (10 min at the fastest rate): push 40 s of frames.
  const kept = await page.evaluate(async () => {
    const { Plots } = await import('/js/plots.js');
    const div = document.createElement('div');
    document.body.append(div);
    const p = new Plots(div);
    for (let i = 0; i < 50 * 700; i++) p.push({ t: i / 50, min_clearance: 1, z_safe: 0.3 });
    const v = p.view();
    div.remove();
    return v;
  });
  assert.ok(kept.lastT - kept.oldest >= 600, `only ${kept.lastT - kept.oldest} s kept`);
  await page.locator('#plots-signals input[value="3"]').uncheck();
  assert.ok(await page.locator('.plot[data-chart="3"]').isHidden(), 'unchecked chart still shown');
  await page.locator('#plots-signals input[value="3"]').check();
  await panelShot(page, 'section[aria-label="plots"]', 'plots-panel');
});

test('parameters: groups, search, preset in one request, a slider sent once per release', async (t) => {
  const page = await open(t);
  const groups = await page.$$eval('#params details.param-group', (ds) => ds.map((d) => d.dataset.group));
  for (const g of ['safety', 'controller', 'route']) assert.ok(groups.includes(g), `no ${g} group in ${groups}`);
  assert.equal(await page.locator('details[data-group="safety"] input[name="z_safe"]').count(), 2, 'z_safe not under safety');
  assert.equal(await page.locator('details[data-group="route"] input[name="stuck_timeout"]').count(), 2, 'stuck_timeout not under route');
  await page.fill('#params-search', 'stuck');
  const visible = await page.$$eval('#params input[type="number"]', (els) => els.filter((e) => e.offsetParent !== null).map((e) => e.name));
  // The search matches names and descriptions (equilibrium_timeout's says "stuck" too).
  assert.ok(visible.includes('stuck_timeout') && visible.includes('stuck_min_progress') && !visible.includes('z_safe'),
    `search "stuck" shows ${visible}`);
  await page.fill('#params-search', '');

  // Keyboard steps on the z_safe slider: one set_params, with the final value.
  const before = (await serverParams(server.url)).z_safe;
  await page.evaluate(() => { window.__sent = []; });
  const slider = page.locator('#params input[type="range"][name="z_safe"]');
  await slider.focus();
  for (let i = 0; i < 6; i++) await page.keyboard.press('ArrowRight');
  await page.waitForFunction(() => window.__sent.some((s) => s.op === 'set_params'));
  await page.waitForTimeout(800);
  const sent = await page.evaluate(() => window.__sent.filter((s) => s.op === 'set_params'));
  assert.equal(sent.length, 1, `6 key steps sent ${sent.length} set_params`);
  const after = (await serverParams(server.url)).z_safe;
  assert.ok(after > before, `z_safe ${before} -> ${after}`);
  assert.ok(Math.abs(sent[0].fields.values.z_safe - after) < 1e-9);

  // Preset "cautious": one request, z_safe up and max_speed down within their ranges.
  await page.evaluate(() => { window.__sent = []; });
  await page.selectOption('#params-preset', 'cautious');
  await page.locator('#params-preset-apply').click();
  await page.waitForFunction(() => window.__sent.length === 1);
  const schema = await page.evaluate(() => window.safenav.conn.hello.params_schema);
  const spec = (n) => schema.find((p) => p.name === n);
  await page.waitForFunction((v) => Number(document.querySelector('#params input[type="number"][name="max_speed"]').value) === v,
    Number(Math.min(spec('max_speed').max, Math.max(spec('max_speed').min, spec('max_speed').default * 0.5)).toPrecision(6)));
  const p = await serverParams(server.url);
  assert.ok(Math.abs(p.max_speed - spec('max_speed').default * 0.5) < 1e-6, `max_speed ${p.max_speed}`);
  assert.ok(Math.abs(p.z_safe - Math.min(spec('z_safe').max, spec('z_safe').default * 1.5)) < 1e-6, `z_safe ${p.z_safe}`);
  const width = (await slider.boundingBox()).width;
  assert.ok(width >= 180, `slider only ${width} px wide`);
  await panelShot(page, 'section[aria-label="parameters"]', 'params-panel');
  await page.selectOption('#params-preset', 'defaults');
  await page.locator('#params-preset-apply').click();
  await page.waitForFunction(() => window.__sent.length === 2);
});

test('phone: pinch zooms about the fingers, two fingers pan, no goal sent; STOP reachable', async (t) => {
  const page = await open(t, { width: 390, height: 844 }, { hasTouch: true, isMobile: true });
  const canvas = page.locator('canvas.input');
  const box = await canvas.boundingBox();
  const cx = box.x + box.width / 2, cy = box.y + box.height / 2;
  const before = await page.evaluate(() => ({ ...window.safenav.view, scale: window.safenav.view.scale }));
  const world = await page.evaluate(([x, y]) => window.safenav.view.screenToWorld(x, y), [box.width / 2, box.height / 2]);
  // Two touches spreading from 40 px to 160 px apart about the centre: 4x zoom about that point.
  const cdp = await page.context().newCDPSession(page);
  const touch = (type, d, dy = 0) => cdp.send('Input.dispatchTouchEvent', {
    type, touchPoints: type === 'touchEnd' ? [] : [{ x: cx - d / 2, y: cy + dy, id: 1 }, { x: cx + d / 2, y: cy + dy, id: 2 }],
  });
  await touch('touchStart', 40);
  for (let d = 50; d <= 160; d += 10) await touch('touchMove', d);
  await afterFrame(page);
  const zoomed = await page.evaluate(() => window.safenav.view.scale);
  assert.ok(Math.abs(zoomed / before.scale - 4) < 0.2, `pinch zoom ${zoomed / before.scale}x, expected 4x`);
  const still = await page.evaluate(([x, y]) => window.safenav.view.worldToScreen(x, y), [world.x, world.y]);
  assert.ok(Math.hypot(still.x - box.width / 2, still.y - box.height / 2) < 3, 'the point between the fingers moved');
  // Both fingers move down 50 px: the map pans with them.
  for (let dy = 10; dy <= 50; dy += 10) await touch('touchMove', 160, dy);
  await touch('touchEnd', 0);
  await afterFrame(page);
  const panned = await page.evaluate(([x, y]) => window.safenav.view.worldToScreen(x, y), [world.x, world.y]);
  assert.ok(Math.abs(panned.y - (box.height / 2 + 50)) < 3, `two-finger pan moved the point to ${JSON.stringify(panned)}`);
  assert.equal(await page.evaluate(() => window.__sent.filter((s) => s.op === 'goal').length), 0, 'a pinch sent a goal');
  // STOP: on screen at the top, and still there after scrolling to the bottom of the page.
  for (const scroll of [0, 100000]) {
    await page.evaluate((y) => window.scrollTo(0, y), scroll);
    const b = await page.locator('#estop-btn').boundingBox();
    assert.ok(b && b.y >= 0 && b.y + b.height <= 844 && b.width >= 40 && b.height >= 28, `STOP not reachable after scrolling to ${scroll}: ${JSON.stringify(b)}`);
  }
  await page.locator('#estop-btn').tap();
  await page.waitForFunction(() => window.safenav.model.state?.estop?.engaged === true);
  await screenshot(page, 'console-phone-estop');
  if (docShots) await page.screenshot({ path: join(docShots, 'phone.png') });
  await page.locator('#release-btn').tap();
  await page.waitForFunction(() => !window.safenav.model.state.estop.engaged);
});
