// The emergency stop, by button and by key (Space, pressed while typing in a parameter field),
// stops a driving robot within one control cycle: every state frame stamped a cycle or more after
// the first frame following the server's ack has the stop engaged and a zero command, and the
// measured velocity then settles to zero. The banner shows while engaged; Release clears it.
import { test, after, before } from 'node:test';
import assert from 'node:assert/strict';
import { startServer, openPage, screenshot, waitConnectedWithMap, testSeed, waits } from './harness.mjs';
import { findOpenGoal, recordFrames } from './oracles.mjs';
import { clickWorld } from './gestures.mjs';

let server;
before(async () => { server = await startServer(); });
after(async () => { await server?.stop(); });

async function driveAway(page, seed) {
  const st = await page.evaluate(() => window.safenav.model.state);
  const clearance = st.robot_radius + st.z_safe + 0.15;
  const target = await page.evaluate(findOpenGoal, { seed, minDist: 2.0, maxDist: 4.0, clearance });
  assert.ok(target, `no open goal 2-4 m from the robot (seed ${seed})`);
  await clickWorld(page, target.x, target.y);
  await page.waitForFunction(() => {
    const f = window.__frames.at(-1);
    return f && !f.engaged && Math.abs(f.velocity?.v ?? 0) > 0.05;
  }, null, { timeout: waits.driveMs });
}

async function checkStopped(page, label) {
  await page.waitForFunction(() => window.__acks.some((a) => a.op === 'estop'));
  // Enough frames after the ack to cover a few control cycles, then velocity settling to zero.
  await page.waitForFunction(() => {
    const ackAt = window.__acks.find((a) => a.op === 'estop').at;
    const after = window.__frames.filter((f) => f.at > ackAt);
    return after.length >= 5 && after.some((f) => f.engaged && Math.abs(f.velocity?.v ?? 1) < 0.01 && Math.abs(f.velocity?.omega ?? 1) < 0.01);
  }, null, { timeout: 10000 });
  const { frames, ackAt } = await page.evaluate(() => ({ frames: window.__frames, ackAt: window.__acks.find((a) => a.op === 'estop').at }));
  const first = frames.find((f) => f.at > ackAt);
  const period = (Number.isFinite(first.period_ms) ? first.period_ms : 25) / 1000;
  const due = frames.filter((f) => f.at > ackAt && f.t >= first.t + period - 1e-9);
  assert.ok(due.length > 0, `${label}: no frame a cycle after the ack`);
  for (const f of due) {
    assert.ok(f.engaged, `${label}: frame seq ${f.seq} (t ${f.t}) a cycle after the ack has no estop engaged`);
    assert.ok(Math.abs(f.command.v) < 1e-9 && Math.abs(f.command.omega) < 1e-9,
      `${label}: frame seq ${f.seq} commands v ${f.command.v} m/s, ω ${f.command.omega} rad/s after the stop`);
  }
  const engagedFirst = frames.find((f) => f.engaged);
  assert.ok(Math.abs(engagedFirst.command.v) < 1e-9 && Math.abs(engagedFirst.command.omega) < 1e-9,
    `${label}: the first frame with the stop engaged still commands motion`);
  assert.equal(engagedFirst.nav, 'estop', `${label}: nav state with the stop engaged`);
  await page.locator('#estop-banner').waitFor({ state: 'visible' });
  assert.match(await page.title(), /E-STOP/);
  assert.ok(await page.locator('#release-btn').isEnabled(), `${label}: release not offered`);
}

async function release(page) {
  await page.locator('#release-btn').click();
  await page.waitForFunction(() => window.safenav.model.state?.estop?.engaged === false);
  await page.locator('#estop-banner').waitFor({ state: 'hidden' });
  assert.ok(await page.locator('#release-btn').isDisabled());
}

test('emergency stop by button and by key stops the robot within a control cycle', async () => {
  const { browser, page, errors } = await openPage(server.url);
  try {
    await waitConnectedWithMap(page);
    await page.evaluate(recordFrames);
    const seed = testSeed();
    assert.match(await page.locator('#estop-btn').textContent(), /Space/, 'the button names its key');

    await driveAway(page, seed);
    await page.evaluate(() => { window.__frames.length = 0; window.__acks.length = 0; });
    await page.locator('#estop-btn').click();
    await checkStopped(page, `button (seed ${seed})`);
    // The controller does not run while stopped: no stale QP status that reads as a fault.
    await page.locator('#status dd[data-row="qp"]').filter({ hasText: 'not running (estop)' }).waitFor();
    await screenshot(page, 'estop-engaged');
    await release(page);

    // The key works even while the operator is typing in a field, and types nothing there.
    await driveAway(page, seed + 1);
    const field = page.locator('#params input[type="number"]').first();
    const before = await field.inputValue();
    await field.focus();
    await page.evaluate(() => { window.__frames.length = 0; window.__acks.length = 0; });
    await page.keyboard.press('Space');
    await checkStopped(page, `Space key (seed ${seed + 1})`);
    assert.equal(await field.inputValue(), before, 'Space changed the focused field');
    await release(page);
    await screenshot(page, 'estop-released');
    assert.deepEqual(errors, [], 'console errors');
  } finally {
    await browser.close();
  }
});
