// Browser test of the playback page, in Debian's Chromium driven by playwright-core:
//   node browser.mjs OUT_DIR FLIGHT.html FLIGHT.csv SCENE.yaml COMPARE.html CHECK.json LANDING.html LANDING-PAD.html
// FLIGHT.csv is the flight the page was made from, read here independently of the generator;
// CHECK.json is `coni check FLIGHT.csv --scene SCENE.yaml --json` (its ring passes).
// Asserts: no console error, no request, every scene object at its pose, the quadrotor at the
// log's true pose at three scrubbed times (1 mm, 1e-4 rad) in frame N and frame W, the
// controls (keys, speed, plots moving the timeline), the plots' point counts, compare mode,
// a screenshot that is not blank (saved in OUT_DIR); a landing without a scene; a landing on
// a scene's pad (LANDING-PAD.html) whose touchdown is not marked as a failure.
import { chromium } from 'playwright-core';
import { readFileSync, writeFileSync, mkdirSync } from 'node:fs';
import { resolve } from 'node:path';
import { pathToFileURL } from 'node:url';
import { inflateSync } from 'node:zlib';

const [outDir, pagePath, logPath, scenePath, comparePath, checkPath, landingPath, landingPadPath] = process.argv.slice(2);
mkdirSync(outDir, { recursive: true });
let failures = 0;
function check(condition, what) {
  if (condition) console.log('ok: ' + what);
  else {
    console.log('FAIL: ' + what);
    failures++;
  }
}

// The flight log, parsed here: '#' lines, the column row, rows.
function readLog(path) {
  const lines = readFileSync(path, 'utf8').split('\n').filter((l) => l && !l.startsWith('#'));
  const names = lines[0].split(',');
  return lines.slice(1).map((line) => {
    const f = line.split(',');
    return Object.fromEntries(names.map((n, i) => [n, n === 'solver_status' ? f[i] : Number(f[i])]));
  });
}
const rows = readLog(logPath);
// The scene's objects from the shipped flow-style YAML: {name: ..., centre_N_m: [x, y, z], ...}.
const sceneObjects = [...readFileSync(scenePath, 'utf8').matchAll(/\{name: ([^,]+), centre_N_m: \[([^\]]+)\]/g)]
  .map((m) => ({ name: m[1].trim(), centre: m[2].split(',').map(Number) }));
const passes = JSON.parse(readFileSync(checkPath, 'utf8')).scene.rings.reduce((n, ring) => n + ring.passes.length, 0);

function distance(a, b) {
  return Math.hypot(a[0] - b[0], a[1] - b[1], a[2] - b[2]);
}
function angle(q, r) {  // the rotation between two unit quaternions (w, x, y, z)
  const dot = Math.abs(q[0] * r[0] + q[1] * r[1] + q[2] * r[2] + q[3] * r[3]);
  return 2 * Math.acos(Math.min(1, dot));
}
const row3 = (r, p) => [r[p + 'x'], r[p + 'y'], r[p + 'z']];
const row4 = (r, p) => [r[p + 'w'], r[p + 'x'], r[p + 'y'], r[p + 'z']];

// A PNG screenshot's pixels (8-bit RGB or RGBA, not interlaced), to tell it is not blank.
function decodePng(buffer) {
  let offset = 8, width = 0, height = 0, channels = 0;
  const idat = [];
  while (offset < buffer.length) {
    const length = buffer.readUInt32BE(offset);
    const type = buffer.toString('ascii', offset + 4, offset + 8);
    const body = buffer.subarray(offset + 8, offset + 8 + length);
    if (type === 'IHDR') {
      width = body.readUInt32BE(0);
      height = body.readUInt32BE(4);
      channels = { 2: 3, 6: 4 }[body[9]];
      if (body[8] !== 8 || !channels || body[12] !== 0) throw new Error('unexpected PNG format');
    } else if (type === 'IDAT') idat.push(body);
    offset += 12 + length;
  }
  const raw = inflateSync(Buffer.concat(idat));
  const stride = width * channels, pixels = Buffer.alloc(stride * height);
  for (let y = 0; y < height; ++y) {
    const filter = raw[y * (stride + 1)];
    for (let x = 0; x < stride; ++x) {
      const v = raw[y * (stride + 1) + 1 + x];
      const a = x >= channels ? pixels[y * stride + x - channels] : 0;
      const b = y > 0 ? pixels[(y - 1) * stride + x] : 0;
      const c = x >= channels && y > 0 ? pixels[(y - 1) * stride + x - channels] : 0;
      const p = a + b - c, pa = Math.abs(p - a), pb = Math.abs(p - b), pc = Math.abs(p - c);
      const predictor = [0, a, b, (a + b) >> 1, pa <= pb && pa <= pc ? a : pb <= pc ? b : c][filter];
      pixels[y * stride + x] = (v + predictor) & 255;
    }
  }
  return { width, height, channels, pixels };
}

function notBlank(png) {
  const counts = new Map();
  for (let i = 0; i < png.pixels.length; i += png.channels) {
    const key = (png.pixels[i] << 16) | (png.pixels[i + 1] << 8) | png.pixels[i + 2];
    counts.set(key, (counts.get(key) || 0) + 1);
  }
  const total = png.width * png.height, background = Math.max(...counts.values());
  return { colours: counts.size, foreground: 1 - background / total };
}

const browser = await chromium.launch({
  executablePath: process.env.CONI_CHROMIUM || '/usr/bin/chromium',
  args: ['--no-sandbox', '--disable-gpu', '--disable-quic', '--no-first-run', '--disable-background-networking',
    '--disable-component-update', '--disable-sync', '--enable-unsafe-swiftshader'],
});
try {
  const context = await browser.newContext({ viewport: { width: 1400, height: 900 } });
  const page = await context.newPage();
  const url = pathToFileURL(resolve(pagePath)).href;
  const errors = [], requests = [];
  page.on('console', (m) => m.type() === 'error' && errors.push(m.text()));
  page.on('pageerror', (e) => errors.push(String(e)));
  page.on('request', (r) => r.url() !== url && requests.push(r.url()));
  await page.goto(url);
  await page.waitForFunction(() => window.coniPlayback && window.coniPlayback.ready, null, { timeout: 20000 });
  const api = (f, ...a) => page.evaluate(f, ...a);
  check(await api(() => window.coniPlayback.webgl), 'the 3D view has WebGL');
  check((await api(() => window.coniPlayback.rows))[0] === rows.length, `the page holds the log's ${rows.length} rows`);

  // Every scene object, at its pose in N (the view starts in frame N).
  const drawn = await api(() => window.coniPlayback.sceneObjects());
  for (const object of sceneObjects) {
    const d = drawn.find((o) => o.name === object.name);
    check(d && distance(d.position, object.centre) < 1e-6, `scene object '${object.name}' drawn at its centre ${object.centre}`);
  }
  check(drawn.length === sceneObjects.length, `${sceneObjects.length} scene objects drawn, no others (${drawn.length})`);
  const parts = await api(() => window.coniPlayback.quadrotorParts(0));
  check(parts.filter((p) => p === 'rotor').length === 4 && parts.includes('body'), 'the quadrotor is its body box with four rotor discs');

  // The quadrotor at the log's true pose at three scrubbed times, in N and in W.
  const scrubTo = (t) => page.evaluate((t) => {
    const scrub = document.getElementById('scrub');
    scrub.value = String(t);
    scrub.dispatchEvent(new Event('input', { bubbles: true }));
  }, t);
  const picks = [0.2, 0.55, 0.9].map((f) => Math.floor(f * (rows.length - 1)));
  for (const view of ['N', 'W']) {
    await page.click(`#view-${view}`);
    check((await api(() => window.coniPlayback.view())) === view, `the view switches to frame ${view}`);
    const label = await page.textContent('.view-label');
    check(label.startsWith(`frame ${view}`), `the view says frame ${view}: '${label}'`);
    for (const i of picks) {
      await scrubTo(rows[i].t);
      const state = await api(() => ({ pose: window.coniPlayback.quadrotorPose(0), frame: window.coniPlayback.framePose(), index: window.coniPlayback.indices()[0] }));
      const r = rows[i];
      const [p, q] = view === 'N' ? [row3(r, 'rel_true_p'), row4(r, 'rel_true_q')] : [row3(r, 'quad_w_p'), row4(r, 'quad_w_q')];
      check(state.index === i, `scrubbed to t = ${r.t} s: row ${i}`);
      const dp = distance(state.pose.position, p), dq = angle(state.pose.quaternion, q);
      check(dp < 1e-3 && dq < 1e-4, `frame ${view}, t = ${r.t} s: quadrotor at the log's true pose (${(dp * 1e3).toFixed(4)} mm, ${dq.toExponential(1)} rad)`);
      const [fp, fq] = view === 'N' ? [[0, 0, 0], [1, 0, 0, 0]] : [row3(r, 'target_w_p'), row4(r, 'target_w_q')];
      check(distance(state.frame.position, fp) < 1e-3 && angle(state.frame.quaternion, fq) < 1e-4, `frame ${view}: the vehicle at its pose`);
    }
  }

  // The controls: arrow keys step one control step, space plays and pauses, the speed.
  const index = () => api(() => window.coniPlayback.indices()[0]);
  const before = await index();
  await page.keyboard.press('ArrowRight');
  check((await index()) === before + 1, 'ArrowRight steps one control step');
  await page.keyboard.press('ArrowLeft');
  await page.keyboard.press('ArrowLeft');
  check((await index()) === before - 1, 'ArrowLeft steps back');
  await page.selectOption('#speed', '4');
  check((await api(() => window.coniPlayback.speed())) === 4, 'speed x4');
  await page.selectOption('#speed', '0.1');
  check((await api(() => window.coniPlayback.speed())) === 0.1, 'speed x0.1');
  await page.selectOption('#speed', '1');
  await page.locator('body').click({ position: { x: 5, y: 5 } });
  await scrubTo(rows[0].t);  // far from the end, where playing stops by itself
  const t0 = await api(() => window.coniPlayback.time());
  await page.keyboard.press(' ');
  check(await api(() => window.coniPlayback.playing()), 'space plays');
  await page.waitForTimeout(400);
  await page.keyboard.press(' ');
  const t1 = await api(() => window.coniPlayback.time());
  check(!(await api(() => window.coniPlayback.playing())) && t1 > t0, `space pauses; time went on (${t0.toFixed(2)} -> ${t1.toFixed(2)} s)`);
  await scrubTo(rows[0].t);
  await page.click('#play');
  check(await api(() => window.coniPlayback.playing()), 'the play button plays');
  await page.click('#play');
  check(!(await api(() => window.coniPlayback.playing())), 'the play button pauses');
  check(/^t \d+\.\d\d s \/ /.test(await page.textContent('#clock')), 'the current time is shown');

  // Plots: one point per row; the failure line and the bounds; each ring pass marked.
  const plots = await api(() => window.coniPlayback.plots());
  const ids = plots.map((p) => p.id);
  check(['error', 'thrust', 'rates', 'solver', 'clearance'].every((id) => ids.includes(id)), `plots: ${ids.join(', ')}`);
  for (const plot of plots)
    for (const s of plot.series.filter((s) => !s.marker))
      check(s.points === rows.length, `plot ${plot.id}, ${s.label}: ${s.points} points, one per row`);
  check(plots.find((p) => p.id === 'error').hlines.includes(0.3), 'the error plot has the 0.30 m failure line');
  check(plots.find((p) => p.id === 'thrust').hlines.length === 2, 'the thrust plot has its two bounds');
  check(plots.find((p) => p.id === 'clearance').vlines.length === passes && passes > 0, `each of the ${passes} ring passes is marked`);

  // A click on a plot moves the timeline there; the timeline moves the plots' line.
  const over = page.locator('[data-plot="error"] .u-over');
  const box = await over.boundingBox();
  await page.mouse.click(box.x + box.width * 0.5, box.y + box.height * 0.5);
  const tClick = await api(() => window.coniPlayback.time());
  const mid = (rows[0].t + rows[rows.length - 1].t) / 2;
  check(Math.abs(tClick - mid) < 0.02 * rows[rows.length - 1].t + 0.011, `a click mid-plot moves the timeline to ${tClick.toFixed(2)} s (${mid.toFixed(2)} s)`);
  await scrubTo(rows[picks[0]].t);
  const line = await page.locator('[data-plot="error"] .now-line').boundingBox();
  const expected = box.x + box.width * (rows[picks[0]].t - rows[0].t) / (rows[rows.length - 1].t - rows[0].t);
  check(Math.abs(line.x - expected) < 2, 'the timeline moves the plots\u2019 current-time line');

  // The header: the run's inputs and metrics.
  const header = await page.textContent('#header');
  check(/motion s-curve/.test(header) && /mean e \d/.test(header) && /solver rti/.test(header), 'the header shows the run\u2019s inputs and metrics');
  check(/drag model/.test(header), 'the header names the controller\u2019s drag model');
  check(/controller models/.test(header) && /vehicle/.test(header), 'the header names the vehicle and what the controller models');
  check(/onboard time/.test(header), 'the header gives the whole onboard time of a period');

  await page.click('#view-W');
  await scrubTo(rows[picks[1]].t);
  await page.waitForTimeout(200);
  const shot = await page.screenshot({ path: `${outDir}/flight.png` });
  const view = notBlank(decodePng(await page.locator('#view3d').screenshot({ path: `${outDir}/flight-3d.png` })));
  check(view.colours > 50 && view.foreground > 0.02, `the 3D view is not blank (${view.colours} colours, ${(100 * view.foreground).toFixed(1)} % off the background); ${outDir}/flight.png`);
  void shot;
  check(errors.length === 0, `no console error${errors.length ? ': ' + errors.join(' | ') : ''}`);
  check(requests.length === 0, `no request${requests.length ? ': ' + requests.join(' ') : ''}`);

  // Compare: two flights of one reference, each its colour and legend entry, one timeline.
  const compare = await context.newPage();
  const compareErrors = [];
  compare.on('console', (m) => m.type() === 'error' && compareErrors.push(m.text()));
  compare.on('pageerror', (e) => compareErrors.push(String(e)));
  await compare.goto(pathToFileURL(resolve(comparePath)).href);
  await compare.waitForFunction(() => window.coniPlayback && window.coniPlayback.ready, null, { timeout: 20000 });
  const cards = await compare.locator('.log-card .swatch').evaluateAll((s) => s.map((e) => getComputedStyle(e).backgroundColor));
  check(cards.length === 2 && cards[0] !== cards[1], `compare: two flights, two colours (${cards.join(', ')})`);
  const errorPlot = (await compare.evaluate(() => window.coniPlayback.plots())).find((p) => p.id === 'error');
  const logsInLegend = new Set(errorPlot.series.map((s) => s.log));
  check(logsInLegend.size === 2 && errorPlot.series.length === 4, 'compare: each flight its own legend entries');
  const legend = await compare.locator('[data-plot="error"] .u-legend').textContent();
  check(legend.includes('flight.csv') && legend.includes('flight-seed2.csv'), 'compare: the legend names both logs');
  // Both quadrotors, each at its own log's pose (another seed: another noise, another path).
  await compare.evaluate((t) => window.coniPlayback.seek(t), rows[picks[1]].t);
  const quads = await compare.evaluate(() => [window.coniPlayback.quadrotorPose(0), window.coniPlayback.quadrotorPose(1)]);
  const seed2 = readLog(logPath.replace('flight.csv', 'flight-seed2.csv'))[picks[1]];
  check(distance(quads[0].position, row3(rows[picks[1]], 'rel_true_p')) < 1e-3 && distance(quads[1].position, row3(seed2, 'rel_true_p')) < 1e-3 &&
    distance(quads[0].position, quads[1].position) > 1e-4, 'compare: both quadrotors drawn, each at its log\u2019s pose, on one timeline');
  await compare.screenshot({ path: `${outDir}/compare.png` });
  check(compareErrors.length === 0, `compare: no console error${compareErrors.length ? ': ' + compareErrors.join(' | ') : ''}`);

  // A landing without a scene: no scene objects, a stand-in vehicle, the touchdown marked.
  const landing = await context.newPage();
  const landingErrors = [];
  landing.on('console', (m) => m.type() === 'error' && landingErrors.push(m.text()));
  landing.on('pageerror', (e) => landingErrors.push(String(e)));
  await landing.goto(pathToFileURL(resolve(landingPath)).href);
  await landing.waitForFunction(() => window.coniPlayback && window.coniPlayback.ready, null, { timeout: 20000 });
  const landingPlots = await landing.evaluate(() => window.coniPlayback.plots());
  const height = landingPlots.find((p) => p.id === 'landing');
  check(height && height.vlines.length === 1 && /touchdown/.test(height.vlines[0].label), `landing: the height plot marks the touchdown (${height && height.vlines[0].label})`);
  check(!landingPlots.some((p) => p.id === 'clearance') && (await landing.evaluate(() => window.coniPlayback.sceneObjects())).length === 0, 'landing: no scene, no clearance plot');
  await landing.click('#view-W');
  await landing.screenshot({ path: `${outDir}/landing.png` });
  check(landingErrors.length === 0, `landing: no console error${landingErrors.length ? ': ' + landingErrors.join(' | ') : ''}`);

  // A landing on the scene's pad (its landing target): the touchdown is shown, and neither
  // the header nor the clearance plot marks it as a contact or a failure.
  const onPad = await context.newPage();
  const onPadErrors = [];
  onPad.on('console', (m) => m.type() === 'error' && onPadErrors.push(m.text()));
  onPad.on('pageerror', (e) => onPadErrors.push(String(e)));
  await onPad.goto(pathToFileURL(resolve(landingPadPath)).href);
  await onPad.waitForFunction(() => window.coniPlayback && window.coniPlayback.ready, null, { timeout: 20000 });
  const onPadHeader = await onPad.textContent('#header');
  check(/touchdown on pad at \d+\.\d\d s/.test(onPadHeader) && /contacts none/.test(onPadHeader) && /scene passed/.test(onPadHeader),
    'landing on the pad: the header shows the touchdown, no contact, the scene passed');
  const bad = await onPad.locator('#header .fact.bad').allTextContents();
  check(bad.length === 0, `landing on the pad: nothing in the header is marked as failed (${bad.join(' | ')})`);
  const clearancePlot = (await onPad.evaluate(() => window.coniPlayback.plots())).find((p) => p.id === 'clearance');
  check(clearancePlot && clearancePlot.vlines.some((v) => /^touchdown: pad$/.test(v.label)) &&
    !clearancePlot.vlines.some((v) => /contact/.test(v.label)), `landing on the pad: the clearance plot marks the touchdown, no contact (${clearancePlot && clearancePlot.vlines.map((v) => v.label).join(', ')})`);
  check(onPadErrors.length === 0, `landing on the pad: no console error${onPadErrors.length ? ': ' + onPadErrors.join(' | ') : ''}`);
} finally {
  await browser.close();
}
console.log(`${failures ? 'FAILED' : 'passed'}: ${failures} failure(s)`);
process.exit(failures ? 1 : 0);
