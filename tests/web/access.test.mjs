// Access control in the UI against a real server started with a token file (viewer, two
// operators, a tuner): sign-in, who-am-I, the lease holder shown to everyone, controls disabled
// with the reason as tooltip, stop for everyone, release only for the holder, take control,
// hand-over on request and by offer, taking over a lease whose holder vanished, and a tuner
// changing z_safe. Token digests are computed here with node's own SHA-256, independently of the
// server's token_hash.cpp; the expected rules come from docs/security.md's access table.
import { test, after, before } from 'node:test';
import assert from 'node:assert/strict';
import { createHash, randomBytes } from 'node:crypto';
import { mkdtempSync, writeFileSync, rmSync } from 'node:fs';
import { tmpdir } from 'node:os';
import { join } from 'node:path';
import { startServer, launchBrowser, newPage, screenshot, waitConnectedWithMap, testSeed, waits, http, serverParams } from './harness.mjs';
import { findOpenGoal } from './oracles.mjs';
import { clickWorld } from './gestures.mjs';

const PEOPLE = { wall: ['viewer'], alice: ['operator'], bob: ['operator'], tina: ['tuner'] };
const tokens = Object.fromEntries(Object.keys(PEOPLE).map((name) => [name, randomBytes(32).toString('base64url')]));
let dir;
let server;
let browser;
const pages = []; // every page opened, for the console-error check

before(async () => {
  dir = mkdtempSync(join(tmpdir(), 'safenav-access-'));
  const lines = ['tokens:', ...Object.entries(PEOPLE).map(([name, roles]) =>
    `  - {name: ${name}, roles: [${roles.join(', ')}], token_sha256: ${createHash('sha256').update(tokens[name]).digest('hex')}}`)];
  writeFileSync(join(dir, 'tokens.yaml'), `${lines.join('\n')}\n`);
  server = await startServer({ args: ['--tokens', join(dir, 'tokens.yaml'), '--log-dir', join(dir, 'log')] });
  browser = await launchBrowser();
});
after(async () => {
  await browser?.close();
  await server?.stop();
  if (dir) rmSync(dir, { recursive: true, force: true });
  const errors = pages.flatMap((p) => p.errors.map((e) => `${p.who}: ${e}`));
  assert.deepEqual(errors, [], 'console errors');
});

async function open(t, who) {
  const p = await newPage(browser, server.url);
  p.who = who;
  pages.push(p);
  // A failed test must not leave its pages (and their lease) behind for the next one.
  t.after(() => p.context.close().catch(() => {}));
  await p.page.waitForFunction(() => window.safenav?.access.connected === true);
  return p.page;
}

async function signIn(page, name) {
  await page.locator('#signin-form').waitFor({ state: 'visible' });
  await page.locator('#token-input').fill(tokens[name]);
  await page.locator('#signin-btn').click();
  await page.waitForFunction((n) => window.safenav.access.name === n, name);
  await waitConnectedWithMap(page);
  assert.ok(!(await page.locator('#map-notice').filter({ hasText: 'requires a token' }).isVisible()),
    'the "sign in" notice stays over the map after signing in');
}

const state = (name) => http(server.url, '/api/v1/state', { token: tokens[name] });
const control = (page) => page.evaluate(() => window.safenav.access.control);
const title = (page, sel) => page.locator(sel).getAttribute('title');
const untilControl = (page, pred, arg) => page.waitForFunction(pred, arg);

test('a stranger and a viewer: drive and tune controls disabled with the reason; both can stop', async (t) => {
  const page = await open(t, 'stranger/wall');
  // A stranger is told why, and may stop.
  await page.locator('#signin-form').waitFor({ state: 'visible' });
  assert.match(await page.locator('#who-chip').textContent(), /not signed in/);
  assert.match(await page.locator('#control-chip').textContent(), /control: –/, 'a stranger is told who operates');
  assert.ok(await page.locator('#estop-btn').isEnabled(), 'stop not offered to a stranger');
  assert.match(await title(page, '#take-btn'), /sign in first/);
  await page.locator('#token-input').fill('not-a-token');
  await page.locator('#signin-btn').click();
  await page.locator('#signin-msg').filter({ hasText: 'refused' }).waitFor();
  assert.equal(await page.evaluate(() => sessionStorage.getItem('safenav.token')), null, 'a refused token was kept');

  await signIn(page, 'wall');
  assert.match(await page.locator('#who-chip').textContent(), /wall · viewer/);
  assert.equal(await page.evaluate(() => sessionStorage.getItem('safenav.token')), tokens.wall, 'token kept for this tab');
  assert.equal(await page.evaluate(() => localStorage.length), 0, 'something was kept beyond the browser session');
  // A reload of the tab signs in again by itself (new session, same token).
  await page.reload();
  await page.waitForFunction(() => window.safenav?.access.name === 'wall');
  await waitConnectedWithMap(page);
  assert.ok(await page.locator('#signin-form').isHidden(), 'sign-in asked again after a reload');
  assert.match(await page.locator('#control-chip').textContent(), /control: free/);
  // Disabled, not hidden, with the reason in the tooltip.
  for (const [sel, why] of [['.tool[data-tool="goal"]', /operator role/], ['.tool[data-tool="pose"]', /operator role/],
    ['#take-btn', /operator role/], ['#resume-btn', /operator role/], ['#params input[type="number"]', /tuner role/]]) {
    const el = page.locator(sel).first();
    assert.ok(await el.isVisible(), `${sel} hidden`);
    assert.ok(await el.isDisabled(), `${sel} enabled for a viewer`);
    assert.match(await el.getAttribute('title'), why, `${sel} tooltip`);
  }
  // A click on the map is refused where the operator looks, and nothing reaches the server.
  const st = await page.evaluate(() => window.safenav.model.state);
  await clickWorld(page, st.pose.x + 1, st.pose.y);
  await page.locator('#map-notice').filter({ hasText: 'operator role' }).waitFor();
  assert.equal((await state('wall')).goal, null, 'a viewer click set a goal');

  await page.locator('#estop-btn').click();
  await page.waitForFunction(() => window.safenav.model.state?.estop?.engaged === true);
  assert.ok((await state('wall')).estop.engaged, 'server has no stop engaged');
  assert.ok(await page.locator('#release-btn').isDisabled(), 'a viewer may release the stop');
  assert.match(await page.locator('#release-btn').textContent(), /operator in control only/);
  assert.match(await title(page, '#release-btn'), /operator role/);
  await screenshot(page, 'access-viewer-estop');
  // The refusal is the server's too, not only a disabled button.
  const refusal = await page.evaluate(() => window.safenav.conn.request('release').then(() => 'accepted', (e) => `${e.code}: ${e.message}`));
  assert.match(refusal, /not_allowed/);
  // An operator over HTTP (lease free) releases it, for the next test.
  await http(server.url, '/api/v1/release', { method: 'POST', token: tokens.alice });
  await page.waitForFunction(() => window.safenav.model.state?.estop?.engaged === false);
  // Signing out forgets the token and reconnects as a stranger (a new session).
  const session = await page.evaluate(() => window.safenav.access.session);
  await page.locator('#signout-btn').click();
  await page.locator('#signin-form').waitFor({ state: 'visible' });
  await page.waitForFunction((old) => window.safenav.access.session !== null && window.safenav.access.session !== old, session);
  assert.match(await page.locator('#who-chip').textContent(), /not signed in/);
  assert.equal(await page.evaluate(() => sessionStorage.getItem('safenav.token')), null, 'token kept after signing out');
  await page.context().close();
});

test('an operator takes control and drives; a tuner changes z_safe once control is free', async (t) => {
  const alice = await open(t, 'alice');
  await signIn(alice, 'alice');
  const tina = await open(t, 'tina');
  await signIn(tina, 'tina');
  await alice.locator('#take-btn').click();
  await untilControl(alice, () => window.safenav.access.inControl);
  assert.match(await alice.locator('#control-chip').textContent(), /control: alice \(you\)/);
  await tina.locator('#control-chip').filter({ hasText: 'control: alice' }).waitFor();
  assert.ok(await alice.locator('.tool[data-tool="goal"]').isEnabled());

  const seed = testSeed();
  const st = await alice.evaluate(() => window.safenav.model.state);
  const target = await alice.evaluate(findOpenGoal, { seed, minDist: 1.0, maxDist: 2.0, clearance: st.robot_radius + st.z_safe + 0.15, token: tokens.alice });
  assert.ok(target, `no open goal near the robot (seed ${seed})`);
  await clickWorld(alice, target.x, target.y);
  await alice.waitForFunction(() => window.safenav.model.state?.goal != null);
  await alice.waitForFunction((p) => Math.hypot(window.safenav.model.state.pose.x - p.x, window.safenav.model.state.pose.y - p.y) > 0.2,
    st.pose, { timeout: waits.driveMs });
  await screenshot(alice, 'access-operator-driving');

  // While alice drives the tuner reads, but may not change, the parameters.
  const z = tina.locator('#param-z_safe');
  assert.ok(await z.isDisabled(), 'tuner may change parameters while someone else drives');
  assert.match(await z.getAttribute('title'), /alice is driving/);
  await alice.locator('#release-control-btn').click();
  await tina.locator('#control-chip').filter({ hasText: 'control: free' }).waitFor();
  await alice.waitForFunction(() => window.safenav.model.state?.nav === 'paused' || window.safenav.model.state?.nav === 'reached');
  await z.waitFor({ state: 'attached' });
  await tina.waitForFunction(() => !document.getElementById('param-z_safe').disabled);
  const before = (await serverParams(server.url, tokens.tina)).z_safe;
  const wanted = Math.round((before + 0.05) * 100) / 100;
  await z.fill(String(wanted));
  await z.press('Enter');
  await tina.waitForFunction((v) => Math.abs(window.safenav.model.state?.z_safe - v) < 1e-9, wanted);
  assert.equal((await serverParams(server.url, tokens.tina)).z_safe, wanted, 'server z_safe');
  // Everyone sees the new value (the params broadcast).
  await alice.waitForFunction((v) => Number(document.getElementById('param-z_safe').value) === v, wanted);
  await screenshot(tina, 'access-tuner');
  await alice.context().close();
  await tina.context().close();
});

test('a second operator sees the holder, asks, gets control by hand-over; release is the holder\'s only', async (t) => {
  const alice = await open(t, 'alice');
  await signIn(alice, 'alice');
  await alice.locator('#take-btn').click();
  await untilControl(alice, () => window.safenav.access.inControl);
  const bob = await open(t, 'bob');
  await signIn(bob, 'bob');
  const bobSession = await bob.evaluate(() => window.safenav.access.session);
  await bob.locator('#control-chip').filter({ hasText: 'control: alice' }).waitFor();
  assert.match(await title(bob, '#take-btn'), /alice is in control/);
  assert.ok(await bob.locator('.tool[data-tool="goal"]').isDisabled(), 'bob may set goals while alice drives');

  // Anyone stops; only the holder releases, and the button says who may.
  await bob.locator('#estop-btn').click();
  await bob.waitForFunction(() => window.safenav.model.state?.estop?.engaged === true);
  assert.ok(await bob.locator('#release-btn').isDisabled());
  assert.match(await bob.locator('#release-btn').textContent(), /alice only/);
  const refusal = await bob.evaluate(() => window.safenav.conn.request('release').then(() => 'accepted', (e) => `${e.code}: ${e.message}`));
  assert.match(refusal, /busy: .*alice/, 'the server let a non-holder release the stop');
  assert.ok((await state('bob')).estop.engaged);

  // Bob asks; alice is asked where she looks and hands over in one click.
  await bob.locator('#request-btn').click();
  await alice.locator('#control-prompt').filter({ hasText: 'bob' }).waitFor();
  assert.match(await alice.locator('#prompt-text').textContent(), new RegExp(`bob \\(${bobSession}\\) asks for control`));
  await bob.locator('#control-prompt').filter({ hasText: 'waiting' }).waitFor();
  await screenshot(alice, 'access-handover-request');
  await alice.locator('#prompt-yes').click();
  await untilControl(bob, () => window.safenav.access.inControl);
  await alice.locator('#control-chip').filter({ hasText: 'control: bob' }).waitFor();
  // Said over the map and in the log (the log is asserted: a later notice may replace the first).
  await alice.locator('#log li').filter({ hasText: 'no longer in control: bob is in control now' }).first().waitFor();
  assert.equal((await control(alice)).session, bobSession);
  assert.match(await bob.locator('#release-btn').textContent(), /^Release$/);
  await bob.locator('#release-btn').click();
  await bob.waitForFunction(() => window.safenav.model.state?.estop?.engaged === false);

  // An offer without a request needs the receiver's accept.
  const aliceSession = await alice.evaluate(() => window.safenav.access.session);
  assert.match(await bob.locator(`#handover-target option[value="${aliceSession}"]`).textContent(), /^alice \(/);
  await bob.locator('#handover-target').selectOption(aliceSession);
  await bob.locator('#handover-btn').click();
  await alice.locator('#control-prompt').filter({ hasText: 'bob offers you control' }).waitFor();
  assert.equal((await control(bob)).session, bobSession, 'control passed before it was accepted');
  await alice.locator('#prompt-yes').click();
  await untilControl(alice, () => window.safenav.access.inControl);

  // The holder vanishes: the lease ends, everyone sees it free, and another operator takes over.
  await alice.context().close();
  await bob.locator('#control-chip').filter({ hasText: 'control: free' }).waitFor();
  assert.ok(await bob.locator('#take-btn').isEnabled(), 'take control not offered after the holder left');
  await bob.locator('#take-btn').click();
  await untilControl(bob, () => window.safenav.access.inControl);
  await screenshot(bob, 'access-taken-over');
  await bob.context().close();
});
