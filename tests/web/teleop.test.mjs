// Teleop in the browser (issue 19 item 1): Drive arms it; holding W drives the robot through the
// server's safety filter, and letting go stops it; a link that stops carrying the page's
// messages stops it too, by the server's own 0.5 s validity. All bounds are in server time (the
// frames' own stamps), so a loaded machine changes when things happen, not whether they hold:
// 0.5 s after the server last heard a driving command nothing asks for motion any more (after a
// release the filter brakes at the base's limit; after a dead link every command is zero).
// The pad (pointer) and a gamepad (the Gamepad API, stubbed) give commands too, and driving at
// full speed toward a wall shows what limited the command, with the clearance kept >= z_safe.
import { test, after, before } from 'node:test';
import assert from 'node:assert/strict';
import { join, dirname } from 'node:path';
import { fileURLToPath } from 'node:url';
import { startServer, openPage, screenshot, waitConnectedWithMap, waits, http } from './harness.mjs';

// With SAFENAV_DOC_SHOTS set, the map panel's screenshots also go to docs/ui/ (docs/ui.md).
const docShots = process.env.SAFENAV_DOC_SHOTS ? join(dirname(fileURLToPath(import.meta.url)), '../../docs/ui') : null;
async function shot(page, name, panel) {
  await screenshot(page, name);
  if (docShots) await page.locator(panel).screenshot({ path: join(docShots, `${name}.png`) });
}

let server;
before(async () => { server = await startServer(); });
after(async () => { await server?.stop(); });

const VALID_S = 0.5;

function recordTeleop() {
  window.__frames = [];
  window.safenav.conn.addEventListener('state', (e) => {
    const s = e.detail;
    window.__frames.push({ seq: s.seq, t: s.t, nav: s.nav, command: s.command, velocity: s.velocity, teleop: s.teleop,
      min_clearance: s.min_clearance, z_safe: s.z_safe });
  });
}

const driving = (f) => f.teleop && (f.teleop.request.v !== 0 || f.teleop.request.omega !== 0);

/** Server time at which the last driving command was received: (t + expires_in) - 0.5 of the
 *  last frame that still carried it. */
function lastDrivingReceipt(frames) {
  const last = frames.filter(driving).at(-1);
  assert.ok(last, 'no frame ever showed a driving teleop command');
  assert.ok(last.teleop.expires_in <= VALID_S + 1e-9, `expires_in ${last.teleop.expires_in} s exceeds the 0.5 s validity`);
  return last.t + last.teleop.expires_in - VALID_S;
}

async function armAndHold(page, key) {
  if ((await page.getAttribute('#teleop-btn', 'aria-pressed')) !== 'true') await page.locator('#teleop-btn').click();
  await page.keyboard.down(key);
  await page.waitForFunction(() => {
    const f = window.__frames.at(-1);
    return f?.teleop && f.velocity.v > 0.05;
  }, null, { timeout: waits.driveMs });
}

test('teleop: holding W drives, letting go stops; a dead link stops the robot 0.5 s after the last command', async () => {
  const { browser, page, errors } = await openPage(server.url);
  try {
    await waitConnectedWithMap(page);
    await page.evaluate(recordTeleop);
    await page.selectOption('#teleop-speed', 'slow');

    // 1. Key held, then released: the page sends a zero command at once.
    await armAndHold(page, 'w');
    assert.ok(await page.evaluate(() => window.__frames.some((f) => f.nav === 'teleop')), 'nav says teleop while driving by hand');
    await page.locator('#teleop-status').filter({ hasText: 'sent v' }).waitFor();
    await page.keyboard.up('w');
    await page.waitForFunction((v) => {
      const fs = window.__frames;
      const last = fs.filter((f) => f.teleop && (f.teleop.request.v !== 0 || f.teleop.request.omega !== 0)).at(-1);
      return last && fs.some((f) => f.t >= last.t + last.teleop.expires_in + 0.6 && Math.abs(f.velocity.v) < 0.005);
    }, VALID_S, { timeout: 20000 });
    let frames = await page.evaluate(() => window.__frames);
    let heard = lastDrivingReceipt(frames);
    const released = frames.filter((f) => f.t >= heard + VALID_S);
    assert.ok(released.length > 3, 'no frames after the release');
    // From then on nothing asks for motion: the filter brakes at the base's limit (the command
    // only falls) down to zero, and the robot comes to rest.
    let previous = Infinity;
    for (const f of released) {
      assert.ok(!driving(f), `frame t=${f.t} still drives by hand ${JSON.stringify(f.teleop)}`);
      assert.ok(f.command.v <= previous + 1e-9, `frame t=${f.t}: command rose to ${f.command.v} m/s after the release`);
      previous = f.command.v;
    }
    assert.ok(Math.abs(released.at(-1).command.v) < 1e-9, 'the command ends at zero');
    assert.ok(released.some((f) => f.teleop && f.teleop.request.v === 0), 'the release reached the server as a zero command');

    // 2. The link stops carrying the page's messages while W is held (half-open connection): the
    //    page keeps "sending", the server hears nothing and stops the robot by itself.
    await page.evaluate(() => { window.__frames.length = 0; });
    await armAndHold(page, 'w');
    await page.evaluate(() => { window.__realSend = WebSocket.prototype.send; WebSocket.prototype.send = function () {}; });
    const sentBefore = await page.evaluate(() => window.safenav.teleop.sent);
    await page.waitForFunction((v) => {
      const fs = window.__frames;
      const last = fs.filter((f) => f.teleop && (f.teleop.request.v !== 0 || f.teleop.request.omega !== 0)).at(-1);
      return last && fs.some((f) => f.t >= last.t + last.teleop.expires_in + 0.6 && Math.abs(f.velocity.v) < 0.005);
    }, VALID_S, { timeout: 20000 });
    assert.ok(await page.evaluate(() => window.safenav.teleop.sent) > sentBefore, 'the page kept sending (into the dead link)');
    frames = await page.evaluate(() => window.__frames);
    heard = lastDrivingReceipt(frames);
    const lost = frames.filter((f) => f.t >= heard + VALID_S);
    assert.ok(lost.length > 3, 'no frames after the link died');
    for (const f of lost) {
      assert.equal(f.teleop, null, `frame t=${f.t}: teleop still active ${(f.t - heard).toFixed(3)} s after the last command`);
      assert.ok(Math.abs(f.command.v) < 1e-9 && Math.abs(f.command.omega) < 1e-9, `frame t=${f.t} commands motion`);
      assert.notEqual(f.nav, 'teleop');
    }
    await page.keyboard.up('w');
    await page.evaluate(() => { WebSocket.prototype.send = window.__realSend; });
    assert.deepEqual(errors, []);
  } finally {
    await browser.close();
  }
});

test('teleop: the pad (pointer) and a gamepad stick give commands; full speed at a wall is limited and keeps z_safe', async () => {
  const { browser, page, errors } = await openPage(server.url);
  try {
    await waitConnectedWithMap(page);
    await page.evaluate(recordTeleop);
    await page.keyboard.press('t');
    assert.equal(await page.getAttribute('#teleop-btn', 'aria-pressed'), 'true', 'T arms teleop');
    const pad = await page.locator('#teleop-pad').boundingBox();
    const cx = pad.x + pad.width / 2, cy = pad.y + pad.height / 2;

    // Pad: drag the knob up and to the right: forward, turning right (omega < 0).
    await page.mouse.move(cx, cy);
    await page.mouse.down();
    await page.mouse.move(cx + pad.width * 0.2, cy - pad.height * 0.45, { steps: 4 });
    const asked = await page.evaluate(() => window.safenav.teleop.command());
    assert.ok(asked.v > 0 && asked.omega < 0, `pad up-right asks ${JSON.stringify(asked)}`);
    await page.waitForFunction(() => window.__frames.at(-1)?.teleop?.request.v > 0);
    await page.mouse.up();
    assert.deepEqual(await page.evaluate(() => window.safenav.teleop.command()), { v: 0, omega: 0 }, 'released pad asks nothing');

    // Gamepad (stubbed Gamepad API): left stick pushed forward.
    await page.evaluate(() => { navigator.getGamepads = () => [{ connected: true, axes: [0, -1, 0, 0], buttons: [] }]; });
    const stick = await page.evaluate(() => window.safenav.teleop.command());
    assert.ok(stick.v > 0 && stick.omega === 0, `stick forward asks ${JSON.stringify(stick)}`);
    await page.evaluate(() => { navigator.getGamepads = () => []; });

    // Full speed straight ahead from the most open point until something limits the command.
    // The commands come from this test over HTTP (POST /api/v1/teleop, 10 Hz) while the armed
    // page shows what the server did: a browser starved of CPU on a loaded machine fires its
    // 100 ms timer late, and the server then rightly stops between its commands (part 2).
    // A pad or stick command the starved page sends late re-takes the lease after the click (a
    // teleop command takes a free lease, like a goal): release again until it stays released.
    for (let i = 0; i < 20; i++) {
      try {
        await page.locator('#release-control-btn').click({ timeout: 2000 });
        await page.waitForFunction(() => window.safenav.access.holder === null, null, { timeout: 2000 });
        await page.waitForTimeout(500);
        if (await page.evaluate(() => window.safenav.access.holder === null)) break;
      } catch { /* not released yet (or the button not enabled yet): try again */ }
    }
    await page.waitForFunction(() => window.safenav.access.holder === null);
    let driving = true;
    const driver = (async () => {
      while (driving) {
        await http(server.url, '/api/v1/teleop', { method: 'POST', body: { v: 0.8, omega: 0 } }).catch(() => {});
        await new Promise((r) => setTimeout(r, 100));
      }
    })();
    try {
      await page.waitForFunction(() => window.__frames.filter((f) => ['braking_bound', 'barrier', 'infeasible'].includes(f.teleop?.limit)).length > 40,
        null, { timeout: waits.driveMs });
      await page.locator('#teleop-status[data-level="warn"]').filter({ hasText: 'limited by' }).waitFor();
      await shot(page, 'teleop-limited', '.map-panel');
    } finally {
      driving = false;
      await driver;
    }
    const frames = await page.evaluate(() => window.__frames);
    const limited = frames.filter((f) => f.teleop && f.teleop.limit !== 'none' && f.teleop.limit !== 'acceleration');
    assert.ok(limited.some((f) => Array.isArray(f.teleop.obstacle)), 'the limiting obstacle is named with its position');
    for (const f of frames) {
      if (f.teleop && Number.isFinite(f.min_clearance)) {
        assert.ok(f.min_clearance >= f.z_safe - 0.01, `perceived clearance ${f.min_clearance} m < z_safe ${f.z_safe} m at t=${f.t}`);
      }
    }
    assert.deepEqual(errors, []);
  } finally {
    await browser.close();
  }
});
