// Browser test of the playback page, in Debian's Chromium driven by playwright-core:
//   node browser.mjs OUT_DIR FLIGHT.html FLIGHT.csv SCENE.yaml COMPARE.html CHECK.json LANDING.html LANDING-PAD.html FAULT.html FAULT.csv
//     REAL.html REAL.csv
// FLIGHT.csv is the flight the page was made from, read here independently of the generator;
// CHECK.json is `coni check FLIGHT.csv --scene SCENE.yaml --json` (its ring passes).
// Asserts: no console error, no request, every scene object at its pose, the quadrotor at the
// log's true pose at three scrubbed times (1 mm, 1e-4 rad) in frame N and frame W, the
// controls (keys, speed, plots moving the timeline), the plots' point counts, compare mode,
// a screenshot that is not blank (saved in OUT_DIR); a landing without a scene; a landing on
// a scene's pad (LANDING-PAD.html) whose touchdown is not marked as a failure. The plots
// (their own block at the end): axis labels, zoom, the chooser, fault shading (FAULT.html of
// FAULT.csv, a flight with faults), a real flight's (REAL.html of REAL.csv, no truth group), labels that never overlap, compare's colours and dashes,
// the differing inputs in view at 1280x800.
import { chromium } from 'playwright-core';
import { readFileSync, writeFileSync, mkdirSync } from 'node:fs';
import { resolve } from 'node:path';
import { pathToFileURL } from 'node:url';
import { inflateSync } from 'node:zlib';

const [outDir, pagePath, logPath, scenePath, comparePath, checkPath, landingPath, landingPadPath, faultPagePath, faultLogPath, realPagePath, realLogPath] = process.argv.slice(2);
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
const runOf = (path) => JSON.parse(readFileSync(path, 'utf8').split('\n').find((l) => l.startsWith('# run: ')).slice(7));

// The header's facts: each a label and its value; a run-line key the page does not know is
// shown raw, marked unknown. Every key of coni fly's and coni onboard's run lines has its label.
const headerFacts = (p) => p.evaluate(() => [...document.querySelectorAll('.log-card .fact')].map((f) => ({
  label: f.querySelector('b') ? f.querySelector('b').textContent.trim() : '', text: f.textContent, unknown: f.classList.contains('unknown') })));
async function checkNoRawKeys(p, what) {
  const raw = (await headerFacts(p)).filter((f) => f.unknown);
  check(raw.length === 0, `${what}: the header shows no run-line key raw${raw.length ? ' (' + raw.map((f) => f.text).join(' | ') + ')' : ''}`);
}

// A drawn series against a log column: one value per row, null exactly where the column is NaN
// (a gap), else the column rounded to Float32 (the page stores it so) to 1e-9. Returns a
// message naming the first disagreement, or '' when they agree.
function sameAsColumn(values, logRows, name) {
  if (values.length !== logRows.length) return `${values.length} values for ${logRows.length} rows`;
  for (let i = 0; i < logRows.length; ++i) {
    const want = logRows[i][name], got = values[i];
    if (Number.isNaN(want) ? got !== null : !(got !== null && Math.abs(got - Math.fround(want)) <= 1e-9))
      return `row ${i}: ${got}, the log's ${name} ${want}`;
  }
  return '';
}
const kBiasColumns = ['x', 'y', 'z'].map((a) => `est_n_bias_${a}_mps2`).concat(['x', 'y', 'z'].map((a) => `est_n_world_bias_${a}_mps2`));

// The estimator-bias plot of a page (chosen in its chooser first): six series, b + b_W and
// b_W per axis, each the log's column; `what` names the page.
async function checkBiasPlot(p, info, logRows, what) {
  const offered = await p.evaluate(() => window.coniPlayback.offeredPlots());
  const entry = offered.find((o) => o.id === 'estimator-bias');
  check(entry && entry.name === 'estimator bias' && !entry.byDefault, `${what}: the chooser offers the estimator bias`);
  if (!entry) return;
  if (!entry.shown) await p.check('.chooser input[data-choose="estimator-bias"]');
  const plot = (await info()).find((q) => q.id === 'estimator-bias');
  const labels = ['b+b_W x', 'b+b_W y', 'b+b_W z', 'b_W x', 'b_W y', 'b_W z'];
  check(plot && plot.series.map((q) => q.label).join() === labels.join(), `${what}: the bias plot draws ${plot && plot.series.map((q) => q.label).join(', ')}`);
  if (!plot) return;
  let finite = 0;
  for (let k = 0; k < kBiasColumns.length; ++k) {
    const values = await p.evaluate(([k]) => window.coniPlayback.plotValues('estimator-bias', k), [k]);
    const wrong = sameAsColumn(values, logRows, kBiasColumns[k]);
    const count = logRows.filter((r) => Number.isFinite(r[kBiasColumns[k]])).length;
    finite += count;
    check(!wrong && plot.series[k].points === count, `${what}: bias series ${labels[k]} is the log's ${kBiasColumns[k]} (${plot.series[k].points} points${wrong ? '; ' + wrong : ''})`);
  }
  // The default preset flew on its estimator nearly throughout: the plot is not empty.
  check(finite > 6 * logRows.length * 0.9, `${what}: ${finite} finite bias values of ${6 * logRows.length}`);
}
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
  check(plots.find((p) => p.id === 'clearance').passes.length === passes, `each of the ${passes} ring passes is labelled with its clearance`);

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
  await checkNoRawKeys(page, 'a simulated flight');
  {
    const run = runOf(logPath);
    const facts = await headerFacts(page);
    const fact = (label) => (facts.find((f) => f.label === label) || { text: '' }).text;
    const start = `start [${run.start_N_m.map((v) => +v.toPrecision(4)).join(', ')}] m in N`;
    const delay = `mean command delay ${+(run.mean_command_delay_s * 1e3).toPrecision(4)} ms`;
    check(fact('start') === start && fact('steps with e') === `steps with e ${run.estimate_steps}` && fact('mean command delay') === delay,
      `the header labels start_N_m, estimate_steps, mean_command_delay_s: '${fact('start')}', '${fact('steps with e')}', '${fact('mean command delay')}'`);
    const labels = new Set(facts.map((f) => f.label));
    const rawKeys = Object.keys(run).filter((k) => labels.has(k) && !['outcome', 'steps', 'fallbacks', 'touchdown', 'estimator', 'faults'].includes(k));
    check(rawKeys.length === 0, `no run-line key is a fact's label but those the header names so (${rawKeys.join(', ') || 'none'})`);
  }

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
  await checkNoRawKeys(compare, 'compare');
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
  await checkNoRawKeys(landing, 'a landing');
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
  await checkNoRawKeys(onPad, 'a landing on the pad');
  check(onPadErrors.length === 0, `landing on the pad: no console error${onPadErrors.length ? ': ' + onPadErrors.join(' | ') : ''}`);

  // ---- The plots ----
  // In a context of their own: the chooser's choice is kept in the browser's storage, for
  // every page of that browser; the pages above stay with the defaults.
  const plotContext = await browser.newContext({ viewport: { width: 1400, height: 900 } });
  const openPage = async (path, viewport) => {
    const p = await plotContext.newPage();
    const pageErrors = [];
    p.on('console', (m) => m.type() === 'error' && pageErrors.push(m.text()));
    p.on('pageerror', (e) => pageErrors.push(String(e)));
    p.on('request', (r) => r.url() !== pathToFileURL(resolve(path)).href && pageErrors.push('request ' + r.url()));
    if (viewport) await p.setViewportSize(viewport);
    await p.goto(pathToFileURL(resolve(path)).href);
    await p.waitForFunction(() => window.coniPlayback && window.coniPlayback.ready, null, { timeout: 20000 });
    // The choice kept in the browser is applied once the page is on screen.
    await p.waitForFunction(() => window.coniPlayback.offeredPlots()[0].restored, null, { timeout: 20000 });
    return { p, pageErrors, info: () => p.evaluate(() => window.coniPlayback.plots()) };
  };
  const flightStart = rows[0].t, flightEnd = rows[rows.length - 1].t;
  // Every label each plot shows, as the browser lays it out, against its plot's area.
  const labelBoxes = (p) => p.evaluate(() => [...document.querySelectorAll('section.plot')].map((box) => {
    const over = box.querySelector('.u-over').getBoundingClientRect();
    const labels = [...box.querySelectorAll('.guide-label')].filter((l) => getComputedStyle(l).display !== 'none')
      .map((l) => ({ text: l.textContent, r: l.getBoundingClientRect().toJSON() }));
    return { id: box.dataset.plot, over: over.toJSON(), labels };
  }));
  const intersect = (a, b) => a.left < b.right && b.left < a.right && a.top < b.bottom && b.top < a.bottom;
  const checkLabels = async (p, what) => {
    for (const plot of await labelBoxes(p)) {
      const clash = [];
      for (let i = 0; i < plot.labels.length; ++i)
        for (let j = i + 1; j < plot.labels.length; ++j)
          if (intersect(plot.labels[i].r, plot.labels[j].r)) clash.push(`'${plot.labels[i].text}' x '${plot.labels[j].text}'`);
      const outside = plot.labels.filter(({ r }) => r.left < plot.over.left - 0.5 || r.right > plot.over.right + 0.5 ||
        r.top < plot.over.top - 0.5 || r.bottom > plot.over.bottom + 0.5);
      check(clash.length === 0 && outside.length === 0, `${what}: plot ${plot.id}: ${plot.labels.length} labels, no two overlap, all inside the plot` +
        (clash.length ? ` (overlap: ${clash.join(', ')})` : '') + (outside.length ? ` (outside: ${outside.map((l) => l.text).join(', ')})` : ''));
    }
  };
  // The share of a plot's pixel column at time t painted in the fault shade (on the canvas);
  // over [from, to], the most of 7 columns across it (a series crossing a column hides it).
  const shadeOver = async (p, id, from, to) => {
    let most = 0;
    for (let k = 1; k <= 7; ++k) most = Math.max(most, await shadeAt(p, id, from + ((to - from) * k) / 8));
    return most;
  };
  const shadeAt = (p, id, t) => p.evaluate(([id, t]) => {
    const plot = window.coniPlayback.plots().find((q) => q.id === id);
    const box = document.querySelector(`section.plot[data-plot="${id}"]`);
    const canvas = box.querySelector('canvas'), over = box.querySelector('.u-over').getBoundingClientRect();
    const cr = canvas.getBoundingClientRect(), ratio = canvas.width / cr.width;
    const [min, max] = plot.xRange;
    const x = Math.round((over.left - cr.left + ((t - min) / (max - min)) * over.width) * ratio);
    const top = Math.round((over.top - cr.top) * ratio) + 2, height = Math.round(over.height * ratio) - 4;
    const px = canvas.getContext('2d').getImageData(x, top, 1, height).data;
    let shaded = 0;  // rgba(224, 138, 0, 0.18) on the transparent canvas
    for (let i = 0; i < px.length; i += 4)
      if (Math.abs(px[i] - 224) <= 4 && Math.abs(px[i + 1] - 138) <= 4 && px[i + 2] <= 4 && Math.abs(px[i + 3] - 46) <= 3) ++shaded;
    return shaded / height;
  }, [id, t]);

  {
    const { p, pageErrors, info } = await openPage(pagePath);
    const full = await info();
    // Axis labels with units on every plot (uPlot's axes, which it draws on the canvas).
    for (const plot of full) {
      check(plot.axisLabels[0] === 't (s)' && /\(.+\)$/.test(plot.axisLabels[1]), `plot ${plot.id}: axes labelled '${plot.axisLabels.join("', '")}'`);
      check(Math.abs(plot.xRange[0] - flightStart) < 1e-9 && Math.abs(plot.xRange[1] - flightEnd) < 1e-9, `plot ${plot.id}: the whole flight at first`);
    }
    // The clearance plot shows centimetres: its top at 0.5 m, each pass labelled with its
    // clearance (coni check's, to 0.1 cm), the margin and contact labels shown, none overlapping.
    const clearance = full.find((q) => q.id === 'clearance');
    check(clearance.yRange[1] === 0.5 && clearance.yRange[0] < 0 && clearance.yRange[0] > -0.05, `clearance plot from ${clearance.yRange[0].toFixed(3)} to ${clearance.yRange[1]} m`);
    const checked = JSON.parse(readFileSync(checkPath, 'utf8')).scene.rings.flatMap((ring) => ring.passes.map((q) => ({ ring: ring.name, ...q })));
    for (const pass of checked) {
      const label = clearance.labels.find((l) => l.text.startsWith(`${pass.ring} `));
      const cm = label && Number(/([\d.]+) cm/.exec(label.text)[1]);
      check(label && label.visible && Math.abs(cm - 100 * pass.clearance_m) <= 0.051, `clearance plot: pass of ${pass.ring} labelled '${label && label.text}' (coni check: ${pass.clearance_m.toFixed(4)} m), shown`);
    }
    check(clearance.labels.filter((l) => /^(margin|contact)/.test(l.text)).every((l) => l.visible), 'clearance plot: the margin and contact labels shown');
    await checkLabels(p, 'whole flight');
    check((await shadeOver(p, 'error', 2, 4.3)) < 0.02 && full.every((q) => q.faults.length === 0), 'a flight without faults: no fault shading');

    // Zoom: a drag along x on one plot sets every plot's x range to the selection, and the
    // timeline marks it; a double-click gives the whole flight back.
    const over = await p.locator('[data-plot="error"] .u-over').boundingBox();
    const ax = Math.round(over.x + over.width * 0.25), bx = Math.round(over.x + over.width * 0.6), y = Math.round(over.y + over.height / 2);
    const tOf = (px) => flightStart + ((px - over.x) / over.width) * (flightEnd - flightStart);
    const timeBefore = await p.evaluate(() => window.coniPlayback.time());
    await p.mouse.move(ax, y);
    await p.mouse.down();
    await p.mouse.move(bx, y, { steps: 10 });
    await p.mouse.up();
    const zoomed = await info();
    const [zMin, zMax] = [tOf(ax), tOf(bx)];
    for (const plot of zoomed)
      check(Math.abs(plot.xRange[0] - zMin) < 1e-3 && Math.abs(plot.xRange[1] - zMax) < 1e-3,
        `zoom: plot ${plot.id} shows ${plot.xRange[0].toFixed(4)} to ${plot.xRange[1].toFixed(4)} s (the drag: ${zMin.toFixed(4)} to ${zMax.toFixed(4)} s)`);
    check((await p.evaluate(() => window.coniPlayback.time())) === timeBefore, 'zoom: a drag does not move the timeline');
    const track = await p.locator('.zoom-track').boundingBox(), mark = await p.locator('.zoom-window').boundingBox();
    const markLeft = track.x + (track.width * (zMin - flightStart)) / (flightEnd - flightStart);
    const markRight = track.x + (track.width * (zMax - flightStart)) / (flightEnd - flightStart);
    check(mark && Math.abs(mark.x - markLeft) < 1 && Math.abs(mark.x + mark.width - markRight) < 1,
      `zoom: the timeline marks the window (${mark && mark.x.toFixed(1)} to ${mark && (mark.x + mark.width).toFixed(1)} px, expected ${markLeft.toFixed(1)} to ${markRight.toFixed(1)})`);
    await checkLabels(p, 'zoomed');

    // The chooser: a signal the defaults leave out is offered; choosing it adds its plot, in
    // the zoomed range, one point per row, each value the log's column (stored as Float32:
    // equal to the column rounded to Float32 to 1e-9, and within its rounding, 2^-24 relative).
    const offered = await p.evaluate(() => window.coniPlayback.offeredPlots());
    check(['px', 'vx', 'roll', 'wind', 'contact', 'latency', 'rates-actual', 'imu-f'].every((id) => offered.some((o) => o.id === id && !o.shown)),
      `the chooser offers ${offered.length} plots (${offered.filter((o) => o.shown).map((o) => o.id).join(', ')} shown)`);
    check(!offered.some((o) => o.id === 'landing'), 'the chooser offers no landing plot for a flight that does not land');
    await p.click('.chooser summary');
    await p.check('.chooser input[data-choose="vx"]');
    const vx = (await info()).find((q) => q.id === 'vx');
    check(vx && Math.abs(vx.xRange[0] - zMin) < 1e-3 && Math.abs(vx.xRange[1] - zMax) < 1e-3, 'chooser: the new plot joins the zoomed range');
    const columns = { true: 'rel_true_vx', estimate: 'rel_est_vx', reference: 'ref_vx' };
    check(vx && vx.series.map((q) => q.label).join() === 'true,estimate,reference', `chooser: vx draws ${vx && vx.series.map((q) => q.label).join(', ')}`);
    for (const [k, series] of (vx ? vx.series : []).entries()) {
      const values = await p.evaluate(([k]) => window.coniPlayback.plotValues('vx', k), [k]);
      const name = columns[series.label];
      let worstF32 = 0, worstRelative = 0;
      rows.forEach((r, i) => {
        worstF32 = Math.max(worstF32, Math.abs(values[i] - Math.fround(r[name])));
        worstRelative = Math.max(worstRelative, Math.abs(values[i] - r[name]) / Math.max(Math.abs(r[name]), 1e-30));
      });
      check(values.length === rows.length && series.points === rows.length && worstF32 <= 1e-9 && worstRelative <= 2 ** -24,
        `chooser: vx ${series.label}: ${series.points} points, the log's ${name} (Float32 of it to ${worstF32.toExponential(1)}, ${worstRelative.toExponential(1)} relative)`);
    }
    await checkBiasPlot(p, info, rows, 'chooser');
    // A double-click: every plot and the timeline back to the whole flight; the choice stays.
    const overNow = await p.locator('[data-plot="error"] .u-over').boundingBox();  // the open chooser moved it
    await p.mouse.dblclick(Math.round(overNow.x + overNow.width / 2), Math.round(overNow.y + overNow.height / 2));
    const restored = await info();
    check(restored.every((q) => Math.abs(q.xRange[0] - flightStart) < 1e-9 && Math.abs(q.xRange[1] - flightEnd) < 1e-9),
      `double-click: every plot back to ${flightStart} to ${flightEnd} s`);
    check((await p.locator('.zoom-window').boundingBox()) === null, 'double-click: the timeline\u2019s zoom mark is gone');
    check(restored.some((q) => q.id === 'vx'), 'the choice is kept when the zoom is undone');
    await p.evaluate(([a, b]) => window.coniPlayback.zoom(a, b), [zMin, zMax]);
    await p.keyboard.press('Escape');
    check((await info()).every((q) => Math.abs(q.xRange[0] - flightStart) < 1e-9 && Math.abs(q.xRange[1] - flightEnd) < 1e-9), 'Esc: every plot back to the whole flight');
    await p.screenshot({ path: `${outDir}/plots.png` });
    check(pageErrors.length === 0, `plots: no console error, no request${pageErrors.length ? ': ' + pageErrors.join(' | ') : ''}`);
  }

  // Absent columns: the page of this flight with the columns only the plots use taken out
  // (as a log without them would give): their plots are not offered, a plot keeps the
  // signals it still has, nothing is drawn for what is missing.
  {
    const html = readFileSync(pagePath, 'utf8');
    const open = '<script type="application/json" id="coni-data">';
    const from = html.indexOf(open) + open.length, to = html.indexOf('</script>', from);
    const embedded = JSON.parse(html.slice(from, to));
    const dropped = ['wind_w_vx', 'wind_w_vy', 'wind_w_vz', 'contact_force_n', 'quad_b_wx', 'quad_b_wy', 'quad_b_wz', 'quad_thrust_mps2', 'faults', 'meas_px'];
    for (const name of dropped) delete embedded.logs[0].f32[name];
    const strippedPath = `${outDir}/stripped.html`;
    writeFileSync(strippedPath, html.slice(0, from) + JSON.stringify(embedded).replace(/</g, '\\u003c') + html.slice(to));
    const { p, pageErrors, info } = await openPage(strippedPath);
    const offered = (await p.evaluate(() => window.coniPlayback.offeredPlots())).map((o) => o.id);
    check(!['wind', 'contact', 'rates-actual'].some((id) => offered.includes(id)) && ['px', 'thrust'].every((id) => offered.includes(id)),
      `without wind, contact, actual rates: not offered (${offered.join(', ')})`);
    const thrust = (await info()).find((q) => q.id === 'thrust');
    check(thrust && thrust.series.map((q) => q.label).join() === 'T cmd', `without the actual thrust: the thrust plot draws ${thrust && thrust.series.map((q) => q.label).join(', ')}`);
    await p.click('.chooser summary');
    await p.check('.chooser input[data-choose="px"]');
    const px = (await info()).find((q) => q.id === 'px');
    check(px && px.series.map((q) => q.label).join() === 'true,estimate,reference' && px.faults.length === 0,
      `without meas_px: the px plot draws ${px && px.series.map((q) => q.label).join(', ')}; without faults, no fault window`);
    check(pageErrors.length === 0, `without those columns: no console error${pageErrors.length ? ': ' + pageErrors.join(' | ') : ''}`);
    await p.close();
  }

  // A real flight's log: no plot of the truth is offered; every plot offered, all chosen,
  // draws one point per row of what the log has, without a console error.
  {
    const { p, pageErrors, info } = await openPage(realPagePath);
    const realRows = readLog(realLogPath);
    const offered = (await p.evaluate(() => window.coniPlayback.offeredPlots())).map((o) => o.id);
    check(!['wind', 'contact', 'rates-actual', 'clearance'].some((id) => offered.includes(id)) && offered.includes('error') && offered.includes('px'),
      `real flight: the chooser offers ${offered.join(', ')}`);
    await p.click('.chooser summary');
    for (const input of await p.locator('.chooser input').all()) await input.check();
    const all = await info();
    // One point per row, but the estimator's bias: a gap before its first measurement (checked below).
    check(all.length === offered.length && all.every((q) => q.id === 'estimator-bias' || q.series.filter((s) => !s.marker).every((s) => s.points === realRows.length)) &&
      all.every((q) => q.faults.length === 0), `real flight: all ${all.length} plots drawn, one point per row of the ${realRows.length}, no fault window`);
    const labels = (id) => all.find((q) => q.id === id).series.map((s) => s.label).join();
    check(labels('error') === 'e' && labels('px') === 'estimate,measured,reference' && labels('thrust') === 'T cmd',
      `real flight: no truth series (error: ${labels('error')}; px: ${labels('px')}; thrust: ${labels('thrust')})`);
    await checkBiasPlot(p, info, realRows, 'real flight');
    // The landing's height from the estimate, labelled so, equal to rel_est_pz, the touchdown marked.
    const height = all.find((q) => q.id === 'landing');
    const heightValues = height ? await p.evaluate(() => window.coniPlayback.plotValues('landing', 0)) : [];
    const heightWrong = height ? sameAsColumn(heightValues, realRows, 'rel_est_pz') : 'no plot';
    check(height && labels('landing') === 'height (estimate)' && !heightWrong && height.vlines.length === 1 && /^touchdown \d/.test(height.vlines[0].label),
      `real flight: the height plot is the estimate's (${height && labels('landing')}; ${heightWrong || 'rel_est_pz'}; ${height && height.vlines.map((v) => v.label).join()})`);
    // The bounds from coni onboard's run line (inputs.controller_model): drawn, no note.
    const run = JSON.parse(readFileSync(realLogPath, 'utf8').split('\n').find((l) => l.startsWith('# run: ')).slice(7));
    const model = run.inputs.controller_model;
    const thrustPlot = all.find((q) => q.id === 'thrust'), ratePlot = all.find((q) => q.id === 'rates');
    check(thrustPlot.note === '' && thrustPlot.hlines.join() === [model.thrust_min_mps2, model.thrust_max_mps2].join() &&
      ratePlot.note === '' && ratePlot.hlines.length === (model.rate_max_xy_radps === model.rate_max_z_radps ? 2 : 4) &&
      ratePlot.hlines.includes(model.rate_max_xy_radps) && ratePlot.hlines.includes(-model.rate_max_z_radps),
      `real flight: thrust bounds ${thrustPlot.hlines.join(', ')} (${thrustPlot.note || 'no note'}), rate bounds ${ratePlot.hlines.join(', ')} (${ratePlot.note || 'no note'})`);
    // The header: what coni onboard's run line says, nothing it does not describe as 'none'.
    const facts = await p.evaluate(() => [...document.querySelectorAll('.log-card .fact')].map((f) => f.textContent));
    const fact = (name) => facts.find((f) => f.startsWith(name + ' ')) || '';
    const td = run.touchdown;
    check(/^outcome completed at \d/.test(fact('outcome')) && fact('controller') === 'controller default' &&
      fact('links') === 'links ' + run.inputs.links.join(', ') && fact('steps') === `steps ${realRows.length}` &&
      fact('overruns') === `overruns ${run.overruns}` && fact('latency').startsWith(`latency median ${+run.latency_us.median.toPrecision(4)} \u00b5s`) &&
      fact('touchdown') === `touchdown at ${td.time_s.toFixed(2)} s, ${td.position_error_m.toFixed(4)} m off centre, ${td.relative_speed_mps.toFixed(3)} m/s` &&
      fact('controller models').startsWith('controller models the flown vehicle') && fact('abort reason') === '',
      `real flight: the header says ${facts.join(' | ')}`);
    check(!facts.some((f) => /\bnone\b|\bnull\b|undefined|NaN/.test(f)), `real flight: no fact is none, null or undefined (${facts.filter((f) => /\bnone\b|\bnull\b|undefined|NaN/.test(f)).join(' | ')})`);
    await checkLabels(p, 'real flight');
    await checkNoRawKeys(p, 'a real flight (coni onboard\u2019s run line)');
    check(pageErrors.length === 0, `real flight: no console error, no request${pageErrors.length ? ': ' + pageErrors.join(' | ') : ''}`);
    await p.close();
  }

  // Faults: every plot, each chosen, shaded over each fault window of the log (its faults
  // column, read here), and not outside them.
  {
    const { p, pageErrors, info } = await openPage(faultPagePath);
    await p.click('.chooser summary');
    for (const input of await p.locator('.chooser input').all()) await input.check();
    const all = await info();
    const faultRows = readLog(faultLogPath);
    const expected = [];
    for (let b = 0; b < 7; ++b)
      for (let i = 0; i < faultRows.length; ++i) {
        if (!(faultRows[i].faults & (1 << b))) continue;
        let j = i;
        while (j + 1 < faultRows.length && faultRows[j + 1].faults & (1 << b)) ++j;
        expected.push({ bit: b, from: faultRows[i].t, to: faultRows[Math.min(j + 1, faultRows.length - 1)].t });
        i = j;
      }
    const windows = all[0].faults;
    check(expected.length === 2 && windows.length === expected.length && expected.every((e, k) => Math.abs(windows[k].from - e.from) < 1e-9 && Math.abs(windows[k].to - e.to) < 1e-9),
      `faults: the page's windows ${windows.map((w) => `${w.name} ${w.from}-${w.to} s`).join(', ')} are the log's`);
    const quiet = faultRows[Math.floor(faultRows.length / 6)].t;  // 1 s: before any fault
    check(expected.every((e) => quiet + 0.2 < e.from || quiet - 0.2 > e.to), `faults: ${quiet - 0.2} to ${quiet + 0.2} s is outside every window`);
    for (const plot of all) {
      // The estimator's bias has a gap before its first measurement: a point per finite value.
      const pointsOf = (q, k) => (plot.id === 'estimator-bias' ? faultRows.filter((r) => Number.isFinite(r[kBiasColumns[k]])).length : faultRows.length);
      check(plot.series.filter((q) => !q.marker).every((q, k) => q.points === pointsOf(q, k)), `faults page: plot ${plot.id}: one point per row (per finite value) in each of its ${plot.series.length} series`);
      const inside = [];
      for (const e of expected) inside.push(await shadeOver(p, plot.id, e.from, e.to));
      const outside = await shadeOver(p, plot.id, quiet - 0.2, quiet + 0.2);
      // At least a quarter of a column (series and grid lines cross the rest: a log scale's grid
      // and IMU spikes cover half), next to none outside (an orange marker's smoothed edge may match).
      check(inside.every((f) => f > 0.25) && outside < 0.02, `faults: plot ${plot.id} shaded inside the windows (${inside.map((f) => (100 * f).toFixed(0) + ' %').join(', ')} of its height) and not outside (${(100 * outside).toFixed(0)} %)`);
    }
    check(all.length === (await p.evaluate(() => window.coniPlayback.offeredPlots())).length, `faults page: all ${all.length} offered plots drawn`);
    // Attitude: roll, pitch, yaw of the log's q_NB (Rz Ry Rx, degrees; yaw to a whole turn,
    // never a step of half a turn or more), to 1e-3 degrees (the page's quaternions are Float32).
    const deg = 180 / Math.PI;
    const eulerOf = (r, p) => {
      const [w, x, y, z] = [r[p + 'w'], r[p + 'x'], r[p + 'y'], r[p + 'z']];
      return [Math.atan2(2 * (w * x + y * z), 1 - 2 * (x * x + y * y)) * deg, Math.asin(Math.max(-1, Math.min(1, 2 * (w * y - z * x)))) * deg,
        Math.atan2(2 * (w * z + x * y), 1 - 2 * (y * y + z * z)) * deg];
    };
    for (const [k, id] of ['roll', 'pitch', 'yaw'].entries()) {
      const plot = all.find((q) => q.id === id);
      for (const [s, prefix] of [[0, 'rel_true_q'], [2, 'ref_q']]) {
        const values = await p.evaluate(([id, s]) => window.coniPlayback.plotValues(id, s), [id, s]);
        let worst = 0, step = 0;
        faultRows.forEach((r, i) => {
          const d = values[i] - eulerOf(r, prefix)[k];
          worst = Math.max(worst, Math.abs(d - 360 * Math.round(d / 360)));
          if (i) step = Math.max(step, Math.abs(values[i] - values[i - 1]));
        });
        check(plot.series[s].label === (s ? 'reference' : 'true') && worst < 1e-3 && step < 180,
          `attitude: ${id} of ${prefix}: the log's to ${worst.toExponential(1)} degrees, largest step ${step.toFixed(2)} degrees`);
      }
    }
    await checkLabels(p, 'faults page, every plot');
    await checkNoRawKeys(p, 'faults page');
    await p.screenshot({ path: `${outDir}/faults.png`, fullPage: true });
    check(pageErrors.length === 0, `faults page: no console error, no request${pageErrors.length ? ': ' + pageErrors.join(' | ') : ''}`);
  }

  // Compare at 1280x800: colour says the signal, dash the flight; the inputs that differ in
  // view without scrolling; the choice made on another page kept (vx above).
  {
    const { p, pageErrors, info } = await openPage(comparePath, { width: 1280, height: 800 });
    const all = await info();
    check(all.some((q) => q.id === 'vx'), 'compare: the plot chosen on another page is shown');
    for (const plot of all) {
      const keys = [...new Set(plot.series.map((q) => q.key))];
      let apart = true;
      for (const key of keys) {
        const same = plot.series.filter((q) => q.key === key);
        if (same.length > 1) apart &&= new Set(same.map((q) => JSON.stringify(q.dash))).size === same.length && new Set(same.map((q) => q.log)).size === same.length;
      }
      for (const log of [0, 1]) {
        const one = plot.series.filter((q) => q.log === log);
        apart &&= new Set(one.map((q) => q.stroke)).size === one.length;
      }
      check(apart && plot.series.some((q) => q.log === 1), `compare: plot ${plot.id}: each signal its colour, each flight its dash (${plot.series.map((q) => `${q.label} ${q.stroke} ${q.dash ? q.dash.join('-') : 'solid'}`).join('; ')})`);
    }
    const markers = await p.locator('[data-plot="error"] .u-legend .u-series').evaluateAll((rowsOf) => rowsOf.slice(1).map((r) => ({
      text: r.textContent, style: getComputedStyle(r.querySelector('.u-marker')).borderTopStyle })));
    check(markers.length === 4 && markers.every((m) => (m.style === 'dashed') === m.text.includes('flight-seed2.csv')),
      `compare: the legend's markers dashed for the second flight (${markers.map((m) => m.style).join(', ')})`);
    const samples = await p.locator('.log-card .dash-sample line').evaluateAll((ls) => ls.map((l) => l.getAttribute('stroke-dasharray')));
    check(samples.length === 2 && samples[0] !== samples[1], `compare: the header shows each flight's dash (${samples.join(' | ')})`);
    const table = await p.locator('.differs-box').boundingBox();
    const header = await p.locator('#header').boundingBox();
    const seen = await p.evaluate(() => {
      const r = document.querySelector('.differs-box').getBoundingClientRect();
      const hit = document.elementFromPoint(r.left + r.width / 2, r.top + r.height / 2);
      return { onTop: !!hit && !!hit.closest('.differs-box'), scroll: document.scrollingElement.scrollTop + document.getElementById('header').scrollTop,
        text: document.querySelector('table.differs').textContent };
    });
    check(table && table.x >= 0 && table.y >= 0 && table.x + table.width <= 1280 && table.y + table.height <= 800 &&
      table.y >= header.y && table.y + table.height <= header.y + header.height && seen.onTop && seen.scroll === 0 && /seed/.test(seen.text),
      `compare at 1280x800: the differing inputs (${table && `${table.width.toFixed(0)}x${table.height.toFixed(0)} px at ${table.x.toFixed(0)}, ${table.y.toFixed(0)}`}) in view without scrolling`);
    await checkLabels(p, 'compare');
    await p.screenshot({ path: `${outDir}/compare-1280x800.png` });
    // "defaults" goes back to the default plots, here and on the next page.
    await p.click('.chooser summary');
    await p.click('.chooser-reset');
    const defaults = (await p.evaluate(() => window.coniPlayback.offeredPlots())).filter((o) => o.byDefault).map((o) => o.id).join();
    check((await info()).map((q) => q.id).join() === defaults, `compare: 'defaults' shows ${defaults} again`);
    const next = await openPage(comparePath);
    check((await next.info()).map((q) => q.id).join() === defaults, 'compare: the next page opens with the defaults');
    await next.p.close();
    check(pageErrors.length === 0, `compare 1280x800: no console error, no request${pageErrors.length ? ': ' + pageErrors.join(' | ') : ''}`);
  }
  await plotContext.close();
} finally {
  await browser.close();
}
console.log(`${failures ? 'FAILED' : 'passed'}: ${failures} failure(s)`);
process.exit(failures ? 1 : 0);
