// Shared plumbing of the browser tests: start a real `safenav --port 0`, launch headless Chromium
// through playwright-core, collect console errors, save screenshots as artefacts, and talk HTTP.
import { spawn } from 'node:child_process';
import { mkdirSync, existsSync } from 'node:fs';
import { dirname, join, resolve } from 'node:path';
import { fileURLToPath, pathToFileURL } from 'node:url';

const here = dirname(fileURLToPath(import.meta.url));
const sourceRoot = resolve(here, '../..');

export const config = {
  bin: process.env.SAFENAV_BIN ?? join(sourceRoot, 'build/server/safenav'),
  webRoot: process.env.SAFENAV_WEB_ROOT ?? join(sourceRoot, 'web'),
  artifacts: process.env.SAFENAV_WEB_ARTIFACTS ?? join(sourceRoot, 'build/tests/web/artifacts'),
  chromium: process.env.SAFENAV_CHROMIUM ?? '/usr/bin/chromium',
  // Extra server arguments for every test (e.g. a map), whitespace separated.
  serverArgs: (process.env.SAFENAV_WEB_SERVER_ARGS ?? '').split(/\s+/).filter(Boolean),
};

// Bounded waits (not assertions on speed): generous so a loaded 2-core CI machine still passes.
export const waits = { serverStartMs: 30000, pageMs: 45000, driveMs: 90000 };

/** Seeded PRNG (mulberry32); tests print the seed so a failure can be replayed. */
export function rng(seed) {
  let a = seed >>> 0;
  return () => {
    a = (a + 0x6d2b79f5) >>> 0;
    let t = a;
    t = Math.imul(t ^ (t >>> 15), t | 1);
    t ^= t + Math.imul(t ^ (t >>> 7), t | 61);
    return ((t ^ (t >>> 14)) >>> 0) / 4294967296;
  };
}
export const testSeed = () => Number(process.env.SAFENAV_TEST_SEED ?? (Date.now() % 1e9));

/** Starts safenav on 127.0.0.1; resolves once it printed its URL. port 0 = ephemeral. */
export async function startServer({ port = 0, args = [] } = {}) {
  if (!existsSync(config.bin)) throw new Error(`safenav binary not found at ${config.bin} (set SAFENAV_BIN)`);
  const argv = ['--listen', '127.0.0.1', '--port', String(port), '--web-root', config.webRoot, ...config.serverArgs, ...args];
  const proc = spawn(config.bin, argv, { stdio: ['ignore', 'pipe', 'pipe'] });
  let output = '';
  const exited = new Promise((res) => proc.once('exit', (code, signal) => res({ code, signal })));
  const found = await new Promise((res, rej) => {
    const timer = setTimeout(() => rej(new Error(`safenav printed no URL within ${waits.serverStartMs / 1000} s:\n${output}`)), waits.serverStartMs);
    const scan = (chunk) => {
      output += chunk;
      const m = output.match(/https?:\/\/(?:127\.0\.0\.1|localhost|\[::1\]):(\d+)\//);
      if (m) { clearTimeout(timer); res(Number(m[1])); }
    };
    proc.stdout.on('data', scan);
    proc.stderr.on('data', scan);
    exited.then(({ code, signal }) => { clearTimeout(timer); rej(new Error(`safenav exited (code ${code}, signal ${signal}) before listening:\n${output}`)); });
  });
  return {
    port: found,
    url: `http://127.0.0.1:${found}/`,
    proc,
    exited,
    output: () => output,
    /** Kills the server (SIGKILL = crash, SIGTERM = orderly) and waits for it to exit. */
    async stop(signal = 'SIGTERM') {
      if (proc.exitCode !== null || proc.signalCode !== null) return;
      proc.kill(signal);
      const timer = setTimeout(() => proc.kill('SIGKILL'), 5000);
      await exited;
      clearTimeout(timer);
    },
  };
}

/** Launches headless Chromium (playwright gives it a fresh temporary profile); extraArgs are
 *  added to its command line (e.g. --host-resolver-rules for the Origin tests). */
export async function launchBrowser(extraArgs = []) {
  const pw = join(config.webRoot, 'node_modules/playwright-core/index.mjs');
  if (!existsSync(pw)) throw new Error(`${pw} missing: run scripts/setup (npm ci in web/)`);
  const { chromium } = await import(pathToFileURL(pw).href);
  return chromium.launch({
    executablePath: config.chromium,
    headless: true,
    args: ['--no-sandbox', '--disable-gpu', '--disable-quic', '--no-first-run', '--disable-background-networking',
      '--disable-component-update', '--disable-sync', ...extraArgs],
  });
}

/** A page in a new browser context (fresh storage and cache) at url; errors collects console errors. */
export async function newPage(browser, url, { width = 1280, height = 800 } = {}, contextOptions = {}) {
  // contextOptions: e.g. {hasTouch: true, isMobile: true} for a phone.
  const context = await browser.newContext({ viewport: { width, height }, ...contextOptions });
  const page = await context.newPage();
  const errors = [];
  page.on('console', (m) => { if (m.type() === 'error') errors.push(`console: ${m.text()}`); });
  page.on('pageerror', (e) => errors.push(`page error: ${e.message}`));
  page.setDefaultTimeout(waits.pageMs);
  await page.goto(url);
  return { context, page, errors };
}

/** Browser + page in one go; returns {browser, context, page, errors}. */
export async function openPage(url, viewport) {
  const browser = await launchBrowser();
  return { browser, ...(await newPage(browser, url, viewport)) };
}

/** Saves a screenshot into the artefacts folder; returns its path. */
export async function screenshot(page, name) {
  mkdirSync(config.artifacts, { recursive: true });
  const path = join(config.artifacts, `${name}.png`);
  await page.screenshot({ path });
  return path;
}

/** HTTP JSON helper against the server; throws on non-2xx with the server's error body. */
export async function http(base, path, { method = 'GET', body, token } = {}) {
  // The server refuses any POST that is not declared JSON (cross-site request protection).
  const headers = method === 'POST' || body ? { 'content-type': 'application/json' } : {};
  if (token) headers.authorization = `Bearer ${token}`; // with --tokens every request needs one
  const r = await fetch(new URL(path, base), { method, headers, body: body ? JSON.stringify(body) : undefined });
  const text = await r.text();
  if (!r.ok) throw new Error(`${method} ${path}: HTTP ${r.status} ${text}`);
  return text ? JSON.parse(text) : {};
}

/** Parameter values from GET /api/v1/params, whether bare or wrapped in {"values": ...}. */
export async function serverParams(base, token) {
  const p = await http(base, '/api/v1/params', { token });
  return p.values && typeof p.values === 'object' ? p.values : p;
}

/** Waits until the page says connected and has drawn a map image. */
export async function waitConnectedWithMap(page, minLoads = 1) {
  await page.waitForFunction((n) => window.safenav?.conn.status === 'connected' && window.safenav.mapLayer.loads >= n
    && window.safenav.model.state !== null, minLoads);
  await afterFrame(page);
}

/** Resolves after the page's next drawn animation frame (layers are then up to date). */
export const afterFrame = (page) => page.evaluate(() => new Promise((r) => window.safenav.scene.afterNextFrame(r)));
