// Quick manual check: node test/shot.mjs OUT.png [MODEL_FILE] [layer,layer,...]
// serves dist, opens the page, waits for the first result (then loads MODEL_FILE
// and shows only the given layers), takes a screenshot.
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
if (process.argv[3]) {
  const n = await page.evaluate(() => window.__aq.results);
  await page.evaluate(() => { window.__aq.params.mode = 'uniform'; window.__aq.params.targetVertices = 500; });
  await page.setInputFiles("#file-input", process.argv[3]);
  await page.waitForFunction((k) => window.__aq.results > k || window.__aq.errors > 0, n, { timeout: 300000 });
  console.log(await page.evaluate(() => JSON.stringify({ e: window.__aq.lastError, t: window.__aq.timings, out: window.__aq.stats?.output, tm: window.__aq.stats?.timings_ms })));
}
if (process.argv[4]) {
  const only = process.argv[4].split(',');
  await page.evaluate((only) => { const v = window.__aq.viewer; for (const k of Object.keys(v.visible)) v.setVisible(k, only.includes(k)); }, only);
}
await page.waitForTimeout(500);
await page.screenshot({ path: process.argv[2] || '/tmp/aq.png' });
await ctx.close();
server.close();
fs.rmSync(userDataDir, { recursive: true, force: true });
