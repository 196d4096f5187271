// Size and time-to-interactive of a playback page in headless Chromium (not a test: timing
// belongs in a measurement, not an assert).
//   node measure.mjs PAGE.html [RUNS]
// Prints the page's size and, per run (a fresh browser page each), the time from navigation
// start until the page is interactive (its code ran, the 3D view and the plots are built and
// on screen: window.coniPlayback.firstFrame_ms), and how long one arrow-key step takes to reach the screen.
import { chromium } from 'playwright-core';
import { mkdtempSync, readFileSync, readdirSync, rmSync, statSync } from 'node:fs';
import { tmpdir } from 'node:os';
import { join } from 'node:path';
import { resolve } from 'node:path';
import { pathToFileURL } from 'node:url';

const [pagePath, runsText] = process.argv.slice(2);
const runs = Number(runsText || 5);
// CPU time of the browser's processes (Linux /proc): the work a page costs, which a loaded
// machine stretches in wall time but does not change.
const profile = mkdtempSync(join(tmpdir(), 'coni-measure-'));
function cpuSeconds() {
  const stats = new Map();
  for (const pid of readdirSync('/proc').filter((d) => /^\d+$/.test(d))) {
    try {
      const stat = readFileSync(`/proc/${pid}/stat`, 'utf8');
      const fields = stat.slice(stat.lastIndexOf(')') + 2).split(' ');
      stats.set(pid, { ppid: fields[1], cpu: (Number(fields[11]) + Number(fields[12])) / 100,
        root: readFileSync(`/proc/${pid}/cmdline`, 'utf8').includes(profile) && !readFileSync(`/proc/${pid}/cmdline`, 'utf8').includes('--type=') });
    } catch (e) { /* gone */ }
  }
  const roots = [...stats.entries()].filter(([, s]) => s.root).map(([pid]) => pid);
  let total = 0;
  const within = (pid) => { for (let p = pid; p && stats.has(p); p = stats.get(p).ppid) if (roots.includes(p)) return true; return false; };
  for (const [pid, s] of stats) if (within(pid)) total += s.cpu;
  return total;
}
const context = await chromium.launchPersistentContext(profile, {
  executablePath: process.env.CONI_CHROMIUM || '/usr/bin/chromium',
  viewport: { width: 1400, height: 900 },
  args: ['--no-sandbox', '--disable-gpu', '--disable-quic', '--no-first-run', '--disable-background-networking',
    '--disable-component-update', '--disable-sync', '--enable-unsafe-swiftshader'],
});
const results = [];
for (let run = 0; run < runs; ++run) {
  const page = await context.newPage();
  await page.goto('about:blank');
  const cpu0 = cpuSeconds();
  await page.goto(pathToFileURL(resolve(pagePath)).href);
  await page.waitForFunction(() => window.coniPlayback && window.coniPlayback.firstFrame_ms);
  const r = await page.evaluate(async () => {
    const nav = performance.getEntriesByType('navigation')[0];
    const marks = Object.fromEntries(performance.getEntriesByType('mark').map((m) => [m.name.replace('coni:', ''), m.startTime]));
    const t0 = performance.now();
    document.dispatchEvent(new KeyboardEvent('keydown', { key: 'ArrowRight', bubbles: true }));
    await new Promise((done) => requestAnimationFrame(() => requestAnimationFrame(done)));
    return { ready_ms: window.coniPlayback.firstFrame_ms, marks, response_end_ms: nav.responseEnd, step_ms: performance.now() - t0 };
  });
  r.cpu_s = cpuSeconds() - cpu0;
  results.push(r);
  const m = r.marks;
  console.log(`run ${run + 1}: interactive ${r.ready_ms.toFixed(0)} ms after navigation start (file read ${r.response_end_ms.toFixed(0)}, ` +
    `code starts ${m.start.toFixed(0)}, data decoded +${(m.data - m.start).toFixed(0)}, header +${(m.header - m.data).toFixed(0)}, ` +
    `3D view +${(m.view - m.header).toFixed(0)}, plots +${(m.plots - m.view).toFixed(0)}, first frame +${(m['first-frame'] - m.plots).toFixed(0)} ms); ` +
    `one step on screen in ${r.step_ms.toFixed(1)} ms; browser CPU ${r.cpu_s.toFixed(2)} s`);
  await page.close();
}
await context.close();
rmSync(profile, { recursive: true, force: true });
const cpu = results.map((r) => r.cpu_s).sort((a, b) => a - b);
const ready = results.map((r) => r.ready_ms).sort((a, b) => a - b);
console.log(`${pagePath}: ${(statSync(pagePath).size / 1e6).toFixed(2)} MB; interactive after ${ready[ready.length >> 1].toFixed(0)} ms (median of ${runs}), ${ready[ready.length - 1].toFixed(0)} ms at worst; ` +
  `browser CPU time to interactive ${cpu[cpu.length >> 1].toFixed(2)} s (median; all its processes, the time an idle machine would need at most)`);
