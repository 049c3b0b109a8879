// Quick manual check: node test/shot.mjs OUT.png — serves dist, opens the page, waits for the first result.
import { chromium } from 'playwright-core';
import fs from 'node:fs';
import os from 'node:os';
import path from 'node:path';
import { serve } from '../serve.mjs';
const server = await serve(path.resolve('dist'), 0);
const url = `http://127.0.0.1:${server.address().port}/`;
const userDataDir = fs.mkdtempSync(path.join(os.tmpdir(), 'aq-chrome-'));
const ctx = await chromium.launchPersistentContext(userDataDir, {
  executablePath: '/usr/bin/chromium', headless: true,
  args: ['--no-sandbox', '--disable-gpu', '--use-angle=swiftshader', '--enable-unsafe-swiftshader', '--disable-background-networking', '--disable-component-update', '--disable-sync', '--no-first-run'],
  viewport: { width: 1280, height: 800 },
});
const page = await ctx.newPage();
page.on('console', (m) => console.log('console', m.type(), m.text()));
page.on('pageerror', (e) => console.log('pageerror', e.message));
await page.goto(url);
await page.waitForFunction(() => window.__aq && (window.__aq.results > 0 || window.__aq.errors > 0), null, { timeout: 120000 });
console.log(await page.evaluate(() => JSON.stringify({ s: window.__aq.status, e: window.__aq.lastError, t: window.__aq.timings, out: window.__aq.stats?.output })));
await page.waitForTimeout(500);
await page.screenshot({ path: process.argv[2] || '/tmp/aq.png' });
await ctx.close();
server.close();
fs.rmSync(userDataDir, { recursive: true, force: true });
