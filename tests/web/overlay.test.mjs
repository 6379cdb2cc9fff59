// The clearance overlay (issue 19 item 3) and the server-kept plot history (item 6) in the
// browser. Toggling "clearance" draws the server's classes over the map; raising z_safe
// rebuilds the roadmap and the overlay follows (fewer cells where goals fit, more kept out, the
// drawn pixels change). After a reload the plots hold more history than the new page could have
// recorded itself: the server's.
import { test, after, before } from 'node:test';
import assert from 'node:assert/strict';
import { join, dirname } from 'node:path';
import { fileURLToPath } from 'node:url';
import { startServer, openPage, screenshot, waitConnectedWithMap, http, serverParams, afterFrame } from './harness.mjs';

// With SAFENAV_DOC_SHOTS set, the map panel's screenshots also go to docs/ui/ (docs/ui.md).
const docShots = process.env.SAFENAV_DOC_SHOTS ? join(dirname(fileURLToPath(import.meta.url)), '../../docs/ui') : null;
async function shot(page, name, panel) {
  await screenshot(page, name);
  if (docShots) await page.locator(panel).screenshot({ path: join(docShots, `${name}.png`) });
}

let server;
before(async () => { server = await startServer(); });
after(async () => { await server?.stop(); });

/** Counts the overlay canvas's pixels by colour family (red: kept out, amber: margin, green: fits). */
function overlayPixels() {
  const c = document.querySelector('canvas[data-layer="clearance"]');
  if (!c || c.hidden) return null;
  const d = c.getContext('2d').getImageData(0, 0, c.width, c.height).data;
  const n = { red: 0, amber: 0, green: 0, total: 0 };
  for (let i = 0; i < d.length; i += 4) {
    if (d[i + 3] === 0) continue;
    n.total++;
    if (d[i] > 150 && d[i + 1] < 120) n.red++;
    else if (d[i] > 150 && d[i + 1] >= 120) n.amber++;
    else if (d[i + 1] > d[i]) n.green++;
  }
  return n;
}

test('clearance overlay: toggling shows it; raising z_safe changes it', async () => {
  const { browser, page, errors } = await openPage(server.url);
  try {
    await waitConnectedWithMap(page);
    assert.equal(await page.evaluate(overlayPixels), null, 'hidden until toggled');
    await page.locator('#clearance-toggle').check();
    await page.waitForFunction(() => window.safenav.clearanceLayer.loads >= 1, null, { timeout: 60000 });
    await afterFrame(page);
    const before = await page.evaluate(overlayPixels);
    assert.ok(before.red > 0 && before.green > 0, `overlay drawn: ${JSON.stringify(before)}`);
    const meta0 = await page.evaluate(() => window.safenav.clearanceLayer.meta);
    const params0 = await serverParams(server.url);
    assert.equal(meta0.bands.z_safe, params0.z_safe, 'overlay for the server z_safe');
    assert.equal(meta0.bands.robot_radius, params0.robot_radius);
    assert.match(await page.locator('#clearance-legend').textContent(), new RegExp(`z_safe ${params0.z_safe.toFixed(2)}`));
    // The robot stands where the planner lets it (the most open point): a goal fits there.
    assert.equal(await page.evaluate(() => {
      const p = window.safenav.model.state.pose;
      return window.safenav.clearanceLayer.classAt(p.x, p.y);
    }), 'free');
    await shot(page, 'clearance-overlay', '.map-panel');

    const raised = Math.min(params0.z_safe + 0.2, 0.6);
    await http(server.url, '/api/v1/params', { method: 'POST', body: { z_safe: raised } });
    await page.waitForFunction((z) => window.safenav.clearanceLayer.meta?.bands.z_safe === z, raised, { timeout: 90000 });
    await afterFrame(page);
    const after = await page.evaluate(overlayPixels);
    assert.ok(after.green < before.green, `fewer pixels where goals fit: ${before.green} -> ${after.green}`);
    assert.ok(after.red > before.red, `more pixels kept out: ${before.red} -> ${after.red}`);
    assert.match(await page.locator('#clearance-legend').textContent(), new RegExp(`z_safe ${raised.toFixed(2)}`));

    await page.locator('#clearance-toggle').uncheck();
    await afterFrame(page);
    assert.equal(await page.evaluate(overlayPixels), null, 'hidden again');
    await http(server.url, '/api/v1/params', { method: 'POST', body: { z_safe: params0.z_safe } });
    assert.deepEqual(errors, []);
  } finally {
    await browser.close();
  }
});

test('plots: after a reload the history kept by the server is back', async () => {
  const { browser, page, errors } = await openPage(server.url);
  try {
    await waitConnectedWithMap(page);
    await page.waitForFunction(() => window.safenav.plots !== null);
    // Some history first (server time, from the frames).
    const t0 = await page.evaluate(() => window.safenav.model.state.t);
    await page.waitForFunction((t) => window.safenav.model.state.t >= t + 8, t0, { timeout: 60000 });
    const server0 = await http(server.url, '/api/v1/plots');
    assert.ok(server0.t.length > 50, `server kept ${server0.t.length} samples`);
    const oldest = server0.t[0];

    await page.reload();
    await waitConnectedWithMap(page);
    await page.waitForFunction(() => window.safenav.plots !== null && window.safenav.plotHistoryLoads >= 1);
    const reloadedAt = await page.evaluate(() => window.safenav.model.state.t);
    const v = await page.evaluate(() => window.safenav.plots.view());
    assert.ok(v.oldest <= oldest + 0.2, `oldest sample after the reload ${v.oldest} s, the server's ${oldest} s`);
    assert.ok(reloadedAt - v.oldest >= 8, `plots span ${reloadedAt - v.oldest} s right after the reload: more than this page could have recorded`);
    assert.ok(v.samples >= server0.t.length * 0.9, `${v.samples} samples shown, the server kept ${server0.t.length}`);
    // The 10 min window shows it too.
    await page.selectOption('#plots-window', '600');
    const w = await page.evaluate(() => window.safenav.plots.view());
    assert.ok(w.t0 <= v.oldest, 'the 10 min window reaches the oldest sample');
    await shot(page, 'plots-after-reload', '.plots-panel');
    assert.deepEqual(errors, []);
  } finally {
    await browser.close();
  }
});
