// Zones in the UI (issue #19 item 2): with the Zone tool a rectangle is dragged and a polygon
// clicked on the map, edited in the list, sent to the server (which then serves the mask it
// loaded and reports it in a "zones" message, drawn as an overlay) and downloaded as zones.tar.
// The mask the server loaded must hold, cell for cell, the values the UI drew; the byte-level
// round trip against Nav2's rules is maps.zones_roundtrip.
import { test, after, before } from 'node:test';
import assert from 'node:assert/strict';
import { readFileSync, mkdirSync } from 'node:fs';
import { join, dirname } from 'node:path';
import { fileURLToPath } from 'node:url';
import { startServer, openPage, screenshot, waitConnectedWithMap, afterFrame, http } from './harness.mjs';
import { worldToPage, clickWorld } from './gestures.mjs';

// Screenshots for docs/ui.md go to docs/ui/ when SAFENAV_DOC_SHOTS is set.
const docShots = process.env.SAFENAV_DOC_SHOTS ? join(dirname(fileURLToPath(import.meta.url)), '../../docs/ui') : null;
async function docShot(page, selector, name) {
  if (!docShots) return;
  mkdirSync(docShots, { recursive: true });
  await page.locator(selector).screenshot({ path: join(docShots, `${name}.png`) });
}

let server;
before(async () => { server = await startServer(); });
after(async () => { await server?.stop(); });

/** Press at map point a, drag to b, release. */
async function dragBetween(page, a, b) {
  const p = await worldToPage(page, a.x, a.y);
  const q = await worldToPage(page, b.x, b.y);
  await page.mouse.move(p.x, p.y);
  await page.mouse.down();
  for (let i = 1; i <= 6; i++) await page.mouse.move(p.x + ((q.x - p.x) * i) / 6, p.y + ((q.y - p.y) * i) / 6);
  await page.mouse.up();
}

/** Entries of a tar archive {name: bytes} (read here by its own rules: 512-byte headers). */
function untar(bytes) {
  const out = {};
  for (let at = 0; at + 512 <= bytes.length;) {
    const name = new TextDecoder().decode(bytes.subarray(at, at + 100)).replace(/\0.*$/s, '');
    if (!name) break;
    const size = parseInt(new TextDecoder().decode(bytes.subarray(at + 124, at + 136)).replace(/\0.*$/s, ''), 8);
    out[name] = bytes.subarray(at + 512, at + 512 + size);
    at += 512 + Math.ceil(size / 512) * 512;
  }
  return out;
}

test('zones are drawn, edited, sent, shown and downloaded', async () => {
  const { browser, page, errors } = await openPage(server.url);
  try {
    await waitConnectedWithMap(page);
    const robot = await page.evaluate(() => window.safenav.model.state.pose);
    await page.keyboard.press('z');
    assert.equal(await page.locator('.tool[data-tool="zone"]').getAttribute('aria-pressed'), 'true');

    // A keepout rectangle 1 m beside the robot, and a speed polygon elsewhere.
    await dragBetween(page, { x: robot.x + 0.8, y: robot.y - 0.5 }, { x: robot.x + 1.6, y: robot.y + 0.5 });
    await page.selectOption('#zone-shape', 'polygon');
    await page.selectOption('#zone-kind', 'speed');
    await page.fill('#zone-value', '0.25');
    await page.locator('#map-stack').scrollIntoViewIfNeeded(); // the panel's controls may scroll the page
    const poly = [[-1.8, -0.4], [-0.8, -0.6], [-1.0, 0.6]].map(([dx, dy]) => ({ x: robot.x + dx, y: robot.y + dy }));
    for (const p of poly) await clickWorld(page, p.x, p.y);
    await clickWorld(page, poly[0].x, poly[0].y); // the first corner again closes it
    let drawn = await page.evaluate(() => window.safenav.zones.zones);
    assert.equal(drawn.length, 2, JSON.stringify(drawn));
    assert.equal(drawn[0].shape, 'rect');
    assert.equal(drawn[0].kind, 'keepout');
    assert.equal(drawn[1].shape, 'polygon');
    assert.equal(drawn[1].points.length, 3);
    assert.equal(drawn[1].value, 0.25);
    // The rectangle's corners are where the mouse went (within a pixel).
    const scale = await page.evaluate(() => window.safenav.view.scale);
    assert.ok(Math.abs(drawn[0].points[0][0] - (robot.x + 0.8)) <= 1.5 / scale, JSON.stringify(drawn[0]));
    assert.ok(Math.abs(drawn[0].points[1][1] - (robot.y + 0.5)) <= 1.5 / scale, JSON.stringify(drawn[0]));

    // Edit: the rectangle's keepout cost in the list, then a corner dragged 0.4 m.
    await page.fill('#zone-list li:nth-child(1) input', '70');
    await page.locator('#zone-list li:nth-child(1) input').dispatchEvent('change');
    await page.locator('#zone-list li:nth-child(1) span').click();
    await page.locator('#map-stack').scrollIntoViewIfNeeded();
    const corner = drawn[0].points[1];
    await dragBetween(page, { x: corner[0], y: corner[1] }, { x: corner[0] + 0.4, y: corner[1] });
    drawn = await page.evaluate(() => window.safenav.zones.zones);
    assert.equal(drawn[0].value, 70);
    assert.ok(Math.abs(drawn[0].points[1][0] - (corner[0] + 0.4)) <= 2 / scale, JSON.stringify(drawn[0]));
    await afterFrame(page);
    await screenshot(page, 'zones-drawn');

    // Send: the server loads both masks and says so; the page draws them.
    await page.click('#zone-send');
    await page.waitForFunction(() => window.safenav.zones.overlays.length === 2);
    const zones = await http(server.url, '/api/v1/zones');
    assert.deepEqual(zones.filters.map((f) => f.type), [0, 2]);
    assert.equal(zones.filters[1].multiplier, 0.01);
    // The masks the server loaded hold exactly what the UI rasterised (server PNG: raw values).
    const check = await page.evaluate(async (filters) => {
      const { rasterize } = await import('/js/zone_files.js');
      const m = window.safenav.mapLayer.meta;
      const grid = { width: m.width, height: m.height, resolution: m.resolution, origin: m.origin };
      const out = [];
      for (const [i, kind] of ['keepout', 'speed'].entries()) {
        const f = filters[i];
        const bitmap = await createImageBitmap(await (await fetch(f.image)).blob());
        const c = new OffscreenCanvas(bitmap.width, bitmap.height);
        const ctx = c.getContext('2d');
        ctx.drawImage(bitmap, 0, 0);
        const px = ctx.getImageData(0, 0, c.width, c.height).data;
        const want = rasterize(window.safenav.zones.zones, kind, grid);
        let differ = 0, set = 0;
        for (let row = 0; row < grid.height; ++row) {
          for (let col = 0; col < grid.width; ++col) {
            const got = px[((grid.height - 1 - row) * grid.width + col) * 4];
            if (got !== want[row * grid.width + col]) differ++;
            if (got) set++;
          }
        }
        out.push({ kind, differ, set, size: [bitmap.width, bitmap.height], grid: [grid.width, grid.height] });
      }
      return out;
    }, zones.filters);
    for (const c of check) {
      assert.deepEqual(c.size, c.grid, JSON.stringify(c));
      assert.equal(c.differ, 0, JSON.stringify(c));
      assert.ok(c.set > 50, JSON.stringify(c));
    }
    await afterFrame(page);
    await screenshot(page, 'zones-sent');

    // Download: one tar with the zones file and both masks.
    const [download] = await Promise.all([page.waitForEvent('download'), page.click('#zone-download')]);
    assert.equal(download.suggestedFilename(), 'zones.tar');
    const files = untar(new Uint8Array(readFileSync(await download.path())));
    assert.deepEqual(Object.keys(files).sort(),
      ['zones/keepout_mask.png', 'zones/keepout_mask.yaml', 'zones/speed_mask.png', 'zones/speed_mask.yaml', 'zones/zones.yaml']);
    const listing = new TextDecoder().decode(files['zones/zones.yaml']);
    assert.match(listing, /type: 0, base: 0\.0, multiplier: 1\.0, yaml_filename: keepout_mask\.yaml/);
    assert.match(listing, /type: 2, base: 0\.0, multiplier: 0\.01, yaml_filename: speed_mask\.yaml/);
    assert.match(new TextDecoder().decode(files['zones/keepout_mask.yaml']), /mode: scale/);

    if (docShots) {
      // Zoomed in on the zones for docs/ui.md.
      await page.evaluate(({ x, y }) => {
        const v = window.safenav.view;
        v.centerOn(x, y);
        v.zoomAt(v.width / 2, v.height / 2, 3);
      }, { x: robot.x, y: robot.y });
      await afterFrame(page);
      await docShot(page, '#zones-panel', 'zones-panel');
      await docShot(page, '#map-stack', 'zones-map');
    }

    // Clearing: nothing drawn and sent clears the server's zones.
    await page.click('#zone-clear');
    await page.click('#zone-send');
    await page.waitForFunction(() => window.safenav.zones.server?.filters?.length === 0);
    assert.deepEqual((await http(server.url, '/api/v1/zones')).filters, []);
    assert.deepEqual(errors, [], 'console errors');
  } finally {
    await browser.close();
  }
});
