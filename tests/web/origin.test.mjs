// Issue #16, in a real Chromium: a page whose origin is too long for the server's old 256-byte
// buffer (a 253-character host, as wildcard DNS gives an attacker) must not get a WebSocket to
// the robot, and a DNS-rebinding page (the attacker's name resolving to 127.0.0.1) must not be
// served. Chromium resolves every name to 127.0.0.1 here (--host-resolver-rules), so no DNS is
// involved; the attacker's page comes from a small node server on another port.
import { test, after, before } from 'node:test';
import assert from 'node:assert/strict';
import { createServer } from 'node:http';
import { startServer, launchBrowser, waits } from './harness.mjs';

// Four 60-character labels and ".evil.test": 253 characters, a valid DNS name.
const LONG_HOST = `${Array.from({ length: 4 }, (_, i) => String.fromCharCode(97 + i).repeat(60)).join('.')}.evil.test`;
let server;
let attacker;
let browser;

before(async () => {
  server = await startServer();
  // The attacker's page: opens a WebSocket to the robot and reports what happened.
  attacker = createServer((req, res) => {
    res.writeHead(200, { 'Content-Type': 'text/html' });
    res.end(`<!doctype html><script>
      const ws = new WebSocket('ws://127.0.0.1:${server.port}/ws', 'safenav.v1');
      window.outcome = new Promise((r) => {
        ws.onmessage = (m) => r('message: ' + String(m.data).slice(0, 40));
        ws.onerror = () => r('error');
        ws.onclose = () => r('closed');
      });
    </script>`);
  });
  await new Promise((r) => attacker.listen(0, '127.0.0.1', r));
  browser = await launchBrowser(['--host-resolver-rules=MAP * 127.0.0.1']);
});
after(async () => {
  await browser?.close();
  await new Promise((r) => (attacker ? attacker.close(r) : r()));
  await server?.stop();
});

async function outcomeFrom(url) {
  const context = await browser.newContext();
  try {
    const page = await context.newPage();
    page.setDefaultTimeout(waits.pageMs);
    await page.goto(url);
    return await page.evaluate(() => window.outcome);
  } finally {
    await context.close();
  }
}

test('the harness can open a WebSocket from the server\'s own origin', async () => {
  const context = await browser.newContext();
  const page = await context.newPage();
  await page.goto(server.url);
  const outcome = await page.evaluate((port) => new Promise((r) => {
    const ws = new WebSocket(`ws://127.0.0.1:${port}/ws`, 'safenav.v1');
    ws.onmessage = () => r('hello');
    ws.onerror = () => r('error');
  }), server.port);
  await context.close();
  assert.equal(outcome, 'hello');
});

test('a page on a 253-character host gets no WebSocket', async () => {
  assert.equal(LONG_HOST.length, 253);
  const outcome = await outcomeFrom(`http://${LONG_HOST}:${attacker.address().port}/`);
  assert.ok(!outcome.startsWith('message'), `the long origin was let in: ${outcome}`);
});

test('an ordinary foreign page gets no WebSocket either', async () => {
  const outcome = await outcomeFrom(`http://evil.test:${attacker.address().port}/`);
  assert.ok(!outcome.startsWith('message'), outcome);
});

test('a DNS-rebinding page is not served and cannot read the state', async () => {
  const context = await browser.newContext();
  const page = await context.newPage();
  let status = 0;
  try {
    const response = await page.goto(`http://rebind.test:${server.port}/api/v1/state`);
    status = response ? response.status() : 0;
  } catch {
    status = -1; // refused at the connection: also not served
  }
  assert.notEqual(status, 200, 'the state was served under the attacker\'s name');
  let uiStatus = 0;
  try {
    const response = await page.goto(`http://rebind.test:${server.port}/`);
    uiStatus = response ? response.status() : 0;
  } catch {
    uiStatus = -1;
  }
  await context.close();
  assert.notEqual(uiStatus, 200, 'the UI was served under the attacker\'s name');
});
