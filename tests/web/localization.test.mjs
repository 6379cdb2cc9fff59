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
    // The next frames show the restart: converging, or the spread of the tool's 0.5 m estimate
    // (σ² 0.25 m²) before the scans narrow it.
    const restarted = await page.waitForFunction(() => {
      const l = window.safenav.model.state?.localization;
      return l && (l.state === 'converging' || l.covariance.xx > 0.01) ? l : null;
    }, null, { timeout: 10000 });
    const l1 = await restarted.jsonValue();
    assert.ok(['converging', 'ok'].includes(l1.state), `state after the estimate: ${l1.state}`);
    const drawn = await page.evaluate(drawnCentroid, { layer: 'localization', key: 'covariance' });
    await screenshot(page, 'localization-estimate');
    assert.ok(drawn && drawn.pixels > 20, 'covariance ellipse not drawn');
    const st = await page.evaluate(() => window.safenav.model.state);
    const scale = await page.evaluate(() => window.safenav.view.scale);
    // An ellipse centred on the robot: its pixels' centroid is the robot's position.
    assert.ok(Math.hypot(drawn.x - st.pose.x, drawn.y - st.pose.y) < 0.25 + 3 / scale,
      `ellipse centred at (${drawn.x}, ${drawn.y}), robot at (${st.pose.x}, ${st.pose.y})`);
    assert.match(await row(), /^(converging|ok)/);

    // At rest the filter keeps weighing scans (no-motion updates): trusted again, near the truth.
    await page.waitForFunction(() => window.safenav.model.state?.localization?.state === 'ok', null, { timeout: waits.driveMs });
    const after = await page.evaluate(() => window.safenav.model.state);
    assert.ok(Math.hypot(after.pose.x - before.pose.x, after.pose.y - before.pose.y) < 0.15,
      `localized at (${after.pose.x}, ${after.pose.y}), robot at (${before.pose.x}, ${before.pose.y})`);
    assert.match(await row(), /^ok · confidence/);

    // Global localization: accepted, the state leaves ok.
    await page.locator('#global-loc-btn').click();
    await page.waitForFunction(() => window.safenav.model.state?.localization?.particles > 2000 ||
      window.safenav.model.state?.localization?.state !== 'ok', null, { timeout: 10000 });
    assert.deepEqual(errors, [], 'console errors');
  } finally {
    await browser.close();
  }
});
