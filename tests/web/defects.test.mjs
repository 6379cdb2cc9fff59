// Issue 19, item 9: the defects a new operator found, each checked in the real UI against a real
// server. D1 clearance axis fixed by NaN; D2 reason for "paused" lost on reload; D3 an e-stop
// refusal staying over the map after release; D4 the reset button's tooltip overwritten;
// D6 one Resume click logging "resumed" twice, and an e-stop banner that does not say how to
// release. (D5 is server-side: tests/server/recovery_test.cpp, TheSlowFinalApproachIsNotAStall.)
import { test, after, before } from 'node:test';
import assert from 'node:assert/strict';
import { startServer, launchBrowser, newPage, screenshot, waitConnectedWithMap, testSeed, waits } from './harness.mjs';
import { findOpenGoal } from './oracles.mjs';
import { clickWorld } from './gestures.mjs';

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

async function open(t) {
  const p = await newPage(browser, server.url);
  pages.push(p);
  t.after(() => p.context.close().catch(() => {}));
  await waitConnectedWithMap(p.page);
  return p.page;
}

/** Sends a goal 2-4 m away by clicking the map; resolves once the robot drives. */
async function driveAway(page, seed) {
  const st = await page.evaluate(() => window.safenav.model.state);
  const clearance = st.robot_radius + st.z_safe + 0.15;
  const target = await page.evaluate(findOpenGoal, { seed, minDist: 2.0, maxDist: 4.0, clearance });
  assert.ok(target, `no open goal 2-4 m from the robot (seed ${seed})`);
  await clickWorld(page, target.x, target.y);
  await page.waitForFunction(() => window.safenav.model.state?.nav === 'driving', null, { timeout: waits.driveMs });
  return target;
}

const logMessages = (page) => page.$$eval('#log li .msg', (els) => els.map((e) => e.textContent));

async function stopAndRelease(page) {
  if (await page.evaluate(() => window.safenav.model.state?.estop?.engaged)) {
    await page.locator('#release-btn').click();
    await page.waitForFunction(() => !window.safenav.model.state.estop.engaged);
  }
}

test('D1: a null clearance (no obstacle) does not pin the clearance axis to 0..0.5 m', async (t) => {
  const page = await open(t);
  const range = await page.evaluate(async () => {
    const { Plots } = await import('/js/plots.js');
    const box = document.createElement('div');
    box.style.cssText = 'position:fixed;left:0;top:0;width:400px;height:600px;display:flex;flex-direction:column';
    document.body.append(box);
    const plots = new Plots(box);
    // First frames with no obstacle in range (min_clearance null), then a 1.33 m clearance.
    for (let i = 0; i < 40; i++) {
      plots.push({ t: 1000 + i * 0.05, min_clearance: i < 10 ? null : 1.33, z_safe: 0.3, velocity: { v: 0, omega: 0 }, command: { v: 0, omega: 0 }, V1: 0, qp: { solve_us: 5 } });
    }
    await new Promise((r) => setTimeout(r, 400));
    const r = plots.scaleRange(1, 'm');
    box.remove();
    return r;
  });
  assert.ok(range.max >= 1.33, `clearance axis ${JSON.stringify(range)} does not reach the 1.33 m clearance`);
  assert.ok(range.min <= 0.3, `clearance axis ${JSON.stringify(range)} does not show z_safe 0.3 m`);
});

test('D4: the reset button keeps its own tooltip (not the parameter description)', async (t) => {
  const page = await open(t);
  const titles = await page.$$eval('#params button', (bs) => bs.map((b) => b.title));
  assert.ok(titles.length > 0, 'no reset buttons');
  for (const title of titles) assert.match(title, /^reset \S+ to its default/, `reset button tooltip: ${JSON.stringify(title)}`);
  const slider = await page.getAttribute('#params input[type="range"][name="z_safe"]', 'title');
  assert.match(slider, /range .* default/, 'the slider lost the description tooltip');
});

test('D3 and D6: an e-stop refusal goes with the release; the banner says how to release', async (t) => {
  const page = await open(t);
  await page.locator('#estop-btn').click();
  await page.waitForFunction(() => window.safenav.model.state?.estop?.engaged === true);
  await page.locator('#estop-banner').waitFor({ state: 'visible' });
  const hint = await page.textContent('#estop-banner');
  assert.match(hint, /to release: .*click “Release[^”]*”/, `banner does not say how to release: ${hint}`);
  await screenshot(page, 'defects-estop-banner');
  // A goal while stopped: refused, and the refusal shows over the map.
  const pose = await page.evaluate(() => window.safenav.model.state.pose);
  await clickWorld(page, pose.x + 1.0, pose.y);
  await page.locator('#map-notice', { hasText: 'emergency stop' }).waitFor({ state: 'visible' });
  await page.locator('#release-btn').click();
  await page.waitForFunction(() => !window.safenav.model.state.estop.engaged);
  // Well before the notice's own 6 s timeout: its cause has gone.
  await page.waitForFunction(() => document.getElementById('map-notice').hidden, null, { timeout: 1500 })
    .catch(() => assert.fail('"goal refused: emergency stop engaged" still shown after the release'));
});

test('D6: one Resume click logs "resumed" once; D2: the reason for "paused" survives a reload', async (t) => {
  const seed = testSeed();
  const page = await open(t);
  await stopAndRelease(page);
  await driveAway(page, seed);
  await page.locator('#pause-btn').click();
  await page.waitForFunction(() => window.safenav.model.state.nav === 'paused');
  assert.match(await page.textContent('#nav-feedback dd[data-row="reason"]'), /Pause/, 'an operator pause is not explained');
  await page.locator('#resume-btn').click();
  await page.waitForFunction(() => window.safenav.model.state.nav !== 'paused');
  await page.waitForTimeout(1000); // the ack and the server's event have both arrived by now
  const resumed = (await logMessages(page)).filter((m) => m === 'resumed');
  assert.equal(resumed.length, 1, `"resumed" logged ${resumed.length} times for one click (seed ${seed})`);

  // The tab that drives goes away (reload): its control lease ends and the robot pauses.
  await page.reload();
  await waitConnectedWithMap(page);
  await page.waitForFunction(() => window.safenav.model.state.nav === 'paused', null, { timeout: 15000 });
  const reason = page.locator('#nav-feedback dd[data-row="reason"]');
  await page.waitForFunction(() => /control lease/.test(document.querySelector('#nav-feedback dd[data-row="reason"]').textContent));
  assert.match(await reason.textContent(), /control lease .*robot paused/);
  const messages = await logMessages(page);
  assert.ok(messages.some((m) => /control lease .* ended .*robot paused/.test(m)), `the lease event is not in the log after the reload: ${messages.join(' | ')}`);
  assert.ok(messages.includes('resumed'), 'events from before the reload are not shown');
  await screenshot(page, 'defects-paused-after-reload');
  await page.locator('#cancel-btn').click();
});
