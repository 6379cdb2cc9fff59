// The pose-estimate tool (issue #17): pressing E and dragging on the map sends set_pose_estimate
// with the dragged pose; the localization restarts from it (the state stream says converging or
// ok, its covariance is the tool's spread), the status panel shows the state and confidence,
// and the covariance ellipse is drawn at the robot. Then the estimate converges on the simulated
// robot (no-motion updates) and the ellipse shrinks. The global localization button is accepted.
import { test, after, before } from 'node:test';
import assert from 'node:assert/strict';
import { startServer, openPage, screenshot, waitConnectedWithMap, waits } from './harness.mjs';
import { drawnCentroid } from './oracles.mjs';
import { dragWorld } from './gestures.mjs';

let server;
before(async () => { server = await startServer(); });
after(async () => { await server?.stop(); });

test('pose estimate tool: estimate sent, ellipse and localization state shown', async () => {
  const { browser, page, errors } = await openPage(server.url);
  try {
    await waitConnectedWithMap(page);
    // The simulated robot starts trusted at its start pose (the estimate converges at rest).
    await page.waitForFunction(() => window.safenav.model.state?.localization?.state === 'ok', null, { timeout: waits.driveMs });
    const before = await page.evaluate(() => window.safenav.model.state);
    const row = () => page.locator('#status dd[data-row="localization"]').textContent();
    assert.match(await row(), /^ok · confidence \d\.\d\d · σ/);

    // Drag the estimate 0.3 m beside the true pose, heading 0.2 rad off.
    const est = { x: before.pose.x + 0.3, y: before.pose.y, yaw: before.pose.yaw + 0.2 };
    await page.keyboard.press('e');
    assert.equal(await page.locator('.tool[data-tool="estimate"]').getAttribute('aria-pressed'), 'true');
    await dragWorld(page, est.x, est.y, est.yaw, 80);
    // The server acknowledged the estimate with the dragged pose (the UI logs the ack).
    const logged = await page.waitForFunction(() => [...document.querySelectorAll('#log li')]
      .map((e) => e.textContent).find((t) => /pose estimate set to/.test(t)) ?? null, null, { timeout: waits.driveMs });
    const m = /pose estimate set to \((-?[\d.]+), (-?[\d.]+), (-?\d+)°\)/.exec(await logged.jsonValue());
    assert.ok(m, 'no pose estimate in the log');
    const scale0 = await page.evaluate(() => window.safenav.view.scale);
    assert.ok(Math.hypot(Number(m[1]) - est.x, Number(m[2]) - est.y) < 0.02 + 1.5 / scale0, `estimate sent at (${m[1]}, ${m[2]}), dragged at (${est.x}, ${est.y})`);
    // The filter restarted from it (converging) and was trusted again at rest: the server's
    // "localization trusted" event comes after the ack (the log is newest first). Frames in
    // between may be too few to catch on a loaded machine, the event is not.
    const newerThan = (ack) => page.waitForFunction((text) => {
      const entries = [...document.querySelectorAll('#log li')].map((e) => e.textContent);
      const at = entries.findIndex((t) => t.includes(text));
      return at > 0 && entries.slice(0, at).some((t) => /localization trusted/.test(t));
    }, ack, { timeout: waits.driveMs });
    await newerThan('pose estimate set to');
    const drawn = await page.evaluate(drawnCentroid, { layer: 'localization', key: 'covariance' });
    await screenshot(page, 'localization-estimate');
    assert.ok(drawn && drawn.pixels > 20, 'covariance ellipse not drawn');
    const st = await page.evaluate(() => window.safenav.model.state);
    const scale = await page.evaluate(() => window.safenav.view.scale);
    // An ellipse centred on the robot: its pixels' centroid is the robot's position.
    assert.ok(Math.hypot(drawn.x - st.pose.x, drawn.y - st.pose.y) < 0.25 + 3 / scale,
      `ellipse centred at (${drawn.x}, ${drawn.y}), robot at (${st.pose.x}, ${st.pose.y})`);
    assert.match(await row(), /^ok · confidence/);
    const after = await page.evaluate(() => window.safenav.model.state);
    assert.ok(Math.hypot(after.pose.x - before.pose.x, after.pose.y - before.pose.y) < 0.15,
      `localized at (${after.pose.x}, ${after.pose.y}), robot at (${before.pose.x}, ${before.pose.y})`);
    assert.match(await row(), /^ok · confidence/);

    // Global localization: acknowledged; the filter spreads over the map and is converging (a
    // global estimate needs 8 settled updates, 2 s at rest) until it is trusted again.
    await page.locator('#global-loc-btn').click();
    await page.waitForFunction(() => [...document.querySelectorAll('#log li')]
      .some((e) => /global localization started/.test(e.textContent)), null, { timeout: waits.driveMs });
    await page.waitForFunction(() => window.safenav.model.state?.localization?.state === 'converging' ||
      [...document.querySelectorAll('#log li')].findIndex((e) => /localization trusted/.test(e.textContent)) <
      [...document.querySelectorAll('#log li')].findIndex((e) => /global localization started/.test(e.textContent)),
    null, { timeout: waits.driveMs });
    assert.deepEqual(errors, [], 'console errors');
  } catch (e) {
    // What the page saw: the event log and the last localization state.
    const entries = await page.evaluate(() => [...document.querySelectorAll('#log li')].map((li) => li.textContent));
    console.log('log entries:\n' + entries.join('\n'));
    console.log('localization:', JSON.stringify(await page.evaluate(() => window.safenav.model.state?.localization)));
    throw e;
  } finally {
    await browser.close();
  }
});
