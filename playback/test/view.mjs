// Browser test of what the playback page's 3D view shows, in Debian's Chromium driven by
// playwright-core:
//   node view.mjs OUT_DIR LONG.html LONG.csv LANDING.html LANDING.csv REAL.html REAL.csv MIXED.html NAN.html NAN.csv
// LONG is a flight long enough for the vehicle to turn a full circle (the views at 0, 4, 10,
// 20 s and the end); LANDING the shipped landing (its start framed at load); REAL a real
// flight's log, without the truth group; MIXED compares LANDING with REAL; NAN a flight whose
// estimate an estimate_nan fault made NaN for a window (sought into it and out of it). Each
// log is read here, independently of the page.
// What the camera shows is checked through the page's own camera (window.coniPlayback.projected:
// the vehicle's and each quadrotor's position in normalised device coordinates) and the drawn
// frame's pixels (readPixels, read right after drawing): both bodies inside the viewport, and
// the picture more than the background and the grid.
import { chromium } from 'playwright-core';
import { readFileSync, mkdirSync } from 'node:fs';
import { resolve } from 'node:path';
import { pathToFileURL } from 'node:url';

const [outDir, longPath, longLog, landingPath, landingLog, realPath, realLog, mixedPath, nanPath, nanLog] = process.argv.slice(2);
mkdirSync(outDir, { recursive: true });
let failures = 0;
function check(condition, what) {
  if (condition) console.log('ok: ' + what);
  else {
    console.log('FAIL: ' + what);
    failures++;
  }
}

function readLog(path) {
  const lines = readFileSync(path, 'utf8').split('\n').filter((l) => l && !l.startsWith('#'));
  const names = lines[0].split(',');
  return lines.slice(1).map((line) => {
    const f = line.split(',');
    return Object.fromEntries(names.map((n, i) => [n, n === 'solver_status' ? f[i] : Number(f[i])]));
  });
}

// Inside the viewport: x and y in [-1, 1] (the edge exactly is still drawn), in front of the
// camera and before its far plane (z in [-1, 1]).
const inside = (p) => p && Math.abs(p[0]) <= 1 && Math.abs(p[1]) <= 1 && p[2] > -1 && p[2] < 1;
const distance = (a, b) => Math.hypot(a[0] - b[0], a[1] - b[1], a[2] - b[2]);
const fmt = (p) => `(${p.map((v) => v.toFixed(2)).join(', ')})`;

// The drawn frame, measured in the page: the share of pixels off the line from the background
// (#f3f5f8) to the grid (#d0d6dd), on which every pixel of an empty scene with its grid lies
// (antialiasing blends the two); more than 40 of 255 off it is something else drawn.
async function picture(page) {
  return page.evaluate(() => {
    const { width, height, pixels } = window.coniPlayback.readPixels();
    const bg = [243, 245, 248], grid = [208, 214, 221];
    const d = grid.map((g, k) => g - bg[k]), dd = d.reduce((a, v) => a + v * v, 0);
    let off = 0;
    const colours = new Set();
    for (let i = 0; i < pixels.length; i += 4) {
      const c = [pixels[i], pixels[i + 1], pixels[i + 2]];
      colours.add((c[0] << 16) | (c[1] << 8) | c[2]);
      const s = Math.min(1, Math.max(0, c.reduce((a, v, k) => a + (v - bg[k]) * d[k], 0) / dd));
      if (Math.hypot(...c.map((v, k) => v - bg[k] - s * d[k])) > 40) ++off;
    }
    return { width, height, colours: colours.size, off: off / (width * height) };
  });
}

// The two bodies in view and a picture of more than the grid, with the state named in `what`.
async function shows(page, what, { bodies = true } = {}) {
  await page.evaluate(() => new Promise((r) => requestAnimationFrame(() => r())));  // after the frame's update
  const p = await page.evaluate(() => window.coniPlayback.projected());
  if (bodies) {
    check(inside(p.vehicle), `${what}: the vehicle is in view at ${fmt(p.vehicle)}`);
    p.quadrotors.forEach((q, k) => check(inside(q), `${what}: quadrotor ${k} is in view at ${fmt(q)}`));
  }
  const pic = await picture(page);
  check(pic.colours > 20 && pic.off > 0.002, `${what}: the view shows more than the grid (${pic.colours} colours, ` +
    `${(100 * pic.off).toFixed(2)} % of ${pic.width} x ${pic.height} pixels off background and grid)`);
  return p;
}

const browser = await chromium.launch({
  executablePath: process.env.CONI_CHROMIUM || '/usr/bin/chromium',
  args: ['--no-sandbox', '--disable-gpu', '--disable-quic', '--no-first-run', '--disable-background-networking',
    '--disable-component-update', '--disable-sync', '--enable-unsafe-swiftshader'],
});
async function open(context, path) {
  const page = await context.newPage();
  const errors = [], requests = [];
  const url = pathToFileURL(resolve(path)).href;
  page.on('console', (m) => m.type() === 'error' && errors.push(m.text()));
  page.on('pageerror', (e) => errors.push(String(e)));
  page.on('request', (r) => r.url() !== url && requests.push(r.url()));
  await page.goto(url);
  await page.waitForFunction(() => window.coniPlayback && window.coniPlayback.ready, null, { timeout: 20000 });
  return { page, errors, requests };
}
try {
  const context = await browser.newContext({ viewport: { width: 1400, height: 900 } });

  // The landing: at load, in frame N, every point of its flown path in view, its start too.
  {
    const { page, errors } = await open(context, landingPath);
    const rows = readLog(landingLog);
    const path = rows.map((r) => [r.rel_true_px, r.rel_true_py, r.rel_true_pz]);
    const projected = await page.evaluate((path) => path.map((p) => window.coniPlayback.project(p)), path);
    const out = projected.filter((p) => !inside(p)).length;
    const reach = Math.max(...projected.map((p) => Math.max(Math.abs(p[0]), Math.abs(p[1]))));
    check(out === 0 && inside(projected[0]), `landing at load: all ${path.length} points of the flown path in view, the start at ` +
      `${fmt(projected[0])} (the farthest at ${reach.toFixed(2)} of the half-width 1)`);
    check(reach > 0.5, `landing at load: the path fills the view, not a speck (${reach.toFixed(2)})`);
    await shows(page, 'landing at load');
    check(await page.evaluate(() => window.coniPlayback.markers()), 'the quadrotor marker is on by default');
    await page.locator('#view3d').screenshot({ path: `${outDir}/view-landing-load.png` });
    // As the users met it: seek to 4 s, frame W.
    await page.evaluate(() => window.coniPlayback.seek(4));
    await page.click('#view-W');
    await shows(page, 'landing at 4 s, switched to frame W');
    await page.locator('#view3d').screenshot({ path: `${outDir}/view-landing-4s-W.png` });
    check(errors.length === 0, `landing: no console error${errors.length ? ': ' + errors.join(' | ') : ''}`);
  }

  // A long flight over a circling vehicle: the view switched at several times, reset, follow.
  {
    const { page, errors, requests } = await open(context, longPath);
    const rows = readLog(longLog);
    const end = rows[rows.length - 1].t;
    const seek = (t) => page.evaluate((t) => window.coniPlayback.seek(t), t);
    for (const t of [0, 4, 10, 20, end]) {
      await seek(t);
      await page.click('#view-W');
      await shows(page, `frame W after a switch at t = ${t.toFixed(2)} s`);
      await page.click('#view-N');
      await shows(page, `frame N after a switch at t = ${t.toFixed(2)} s`);
    }
    // The users' case: W at 4 s, 16 s on in W (the vehicle drove and turned), back to N.
    await seek(4);
    await page.click('#view-W');
    await seek(20);
    await shows(page, 'frame W at 20 s after switching at 4 s (following the vehicle)');
    await page.click('#view-N');
    await shows(page, 'frame N after 16 s in W');
    await page.click('#view-W');
    await page.click('#reset-camera');
    await shows(page, 'reset view in frame W at 20 s');
    await page.locator('#view3d').screenshot({ path: `${outDir}/view-long-reset-W.png` });
    await page.click('#view-N');
    await page.click('#reset-camera');
    await shows(page, 'reset view in frame N');
    // Follow: each mode in each frame, the time moved on after choosing it.
    for (const mode of ['quadrotor', 'vehicle'])
      for (const view of ['W', 'N']) {
        await seek(2);
        await page.click(`#view-${view}`);
        await page.selectOption('#follow', mode);
        for (const t of [6, 13, end]) {
          await seek(t);
          await shows(page, `follow the ${mode} in frame ${view}, t = ${t.toFixed(2)} s`);
        }
      }
    // Played, not only sought: the follow camera moves frame by frame.
    await seek(8);
    await page.click('#view-W');
    await page.selectOption('#speed', '4');
    await page.click('#play');
    await page.waitForTimeout(1500);
    await page.click('#play');
    await shows(page, `following the vehicle in W after playing to t = ${(await page.evaluate(() => window.coniPlayback.time())).toFixed(2)} s`);
    // The marker: a toggle, its ring drawn in the quadrotor's colour.
    await page.click('#marker');
    check(!(await page.evaluate(() => window.coniPlayback.markers())), 'the marker button hides the marker');
    await page.click('#marker');
    check(await page.evaluate(() => window.coniPlayback.markers()), 'and shows it again');
    check(errors.length === 0, `long flight: no console error${errors.length ? ': ' + errors.join(' | ') : ''}`);
    check(requests.length === 0, `long flight: no request${requests.length ? ': ' + requests.join(' ') : ''}`);
  }

  // A real flight: no truth. The quadrotor at its estimate in N; frame W refused, saying why.
  {
    const { page, errors, requests } = await open(context, realPath);
    const rows = readLog(realLog);
    check(!('rel_true_px' in rows[0]) && !('target_w_px' in rows[0]), 'the real flight\u2019s log has no truth columns');
    check(!(await page.evaluate(() => window.coniPlayback.worldAvailable)), 'real flight: the page knows it has no world truth');
    const parts = await page.evaluate(() => window.coniPlayback.quadrotorParts(0));
    check(parts.filter((p) => p === 'rotor').length === 4 && parts.includes('body'), 'real flight: the quadrotor is drawn');
    const i = Math.floor(rows.length / 2);
    await page.evaluate((t) => window.coniPlayback.seek(t), rows[i].t);
    const pose = await page.evaluate(() => window.coniPlayback.quadrotorPose(0));
    const r = rows[i];
    const dp = Math.hypot(pose.position[0] - r.rel_est_px, pose.position[1] - r.rel_est_py, pose.position[2] - r.rel_est_pz);
    const dot = Math.abs(pose.quaternion[0] * r.rel_est_qw + pose.quaternion[1] * r.rel_est_qx + pose.quaternion[2] * r.rel_est_qy +
      pose.quaternion[3] * r.rel_est_qz);
    check(dp < 1e-3 && 2 * Math.acos(Math.min(1, dot)) < 1e-4, `real flight, t = ${r.t} s: the quadrotor at the estimate rel_est ` +
      `(${(dp * 1e3).toFixed(4)} mm)`);
    await shows(page, 'real flight in frame N');
    check(await page.isDisabled('#view-W'), 'real flight: the frame W button is disabled');
    await page.click('#view-W', { force: true });
    check((await page.evaluate(() => window.coniPlayback.view())) === 'N', 'real flight: a click on frame W leaves frame N');
    const label = await page.textContent('.view-label');
    check(/no world truth in this log/.test(label) && await page.isVisible('.view-label'), `real flight: the view says why: '${label}'`);
    await page.click('#reset-camera');
    await shows(page, 'real flight after reset');
    const plots = await page.evaluate(() => window.coniPlayback.plots());
    const labels = plots.flatMap((p) => p.series.map((s) => s.label));
    check(!labels.includes('e_true') && labels.includes('e'), `real flight: no e_true series, e there (${labels.join(', ')})`);
    const readout = await page.textContent('#readout');
    check(/^e \d/.test(readout.trim()) && !/e_true/.test(readout), `real flight: the readout has e and no e_true: '${readout.trim()}'`);
    await page.screenshot({ path: `${outDir}/view-real.png` });
    check(errors.length === 0, `real flight: no console error${errors.length ? ': ' + errors.join(' | ') : ''}`);
    check(requests.length === 0, `real flight: no request${requests.length ? ': ' + requests.join(' ') : ''}`);
  }

  // A simulated and a real flight of one reference compared: frame W refused, naming the log
  // without truth; both quadrotors drawn and in view.
  {
    const { page, errors } = await open(context, mixedPath);
    check(!(await page.evaluate(() => window.coniPlayback.worldAvailable)) && await page.isDisabled('#view-W'),
      'compare with a real flight: frame W is disabled');
    const label = await page.textContent('.view-label');
    check(/no world truth in real\.csv/.test(label), `compare with a real flight: the note names the log without truth: '${label}'`);
    await page.evaluate(() => window.coniPlayback.seek(3));
    await shows(page, 'compare with a real flight at t = 3 s');
    check(errors.length === 0, `compare with a real flight: no console error${errors.length ? ': ' + errors.join(' | ') : ''}`);
  }
  // An estimate_nan fault: where the log's estimate is NaN the estimate's cross is hidden (in
  // frame N and in W), the e plot has a gap and the readout says there is no estimate; before
  // and after the window the cross stands at the log's estimate again (1 mm). The quadrotor
  // stays at its true pose throughout: the truth is never NaN.
  {
    const { page, errors, requests } = await open(context, nanPath);
    const rows = readLog(nanLog);
    const nanRows = rows.map((r, i) => (Number.isNaN(r.rel_est_px) ? i : -1)).filter((i) => i >= 0);
    check(nanRows.length > 0 && nanRows.every((i) => rows[i].faults & 2), `the fault's log: ${nanRows.length} rows of NaN estimates ` +
      `(${rows[nanRows[0]]?.t} to ${rows[nanRows[nanRows.length - 1]]?.t} s), each under the estimate_nan bit`);
    const state = async (i) => {
      await page.evaluate((t) => window.coniPlayback.seek(t), rows[i].t);
      return page.evaluate(() => ({ index: window.coniPlayback.indices()[0], marker: window.coniPlayback.estimateMarker(0),
        quad: window.coniPlayback.quadrotorPose(0), readout: document.getElementById('readout').textContent }));
    };
    const errorValues = await page.evaluate(() => window.coniPlayback.plotValues('error', 0));
    const before = nanRows[0] - 20, inside = nanRows[Math.floor(nanRows.length / 2)], after = nanRows[nanRows.length - 1] + 20;
    for (const [what, i] of [['before the window', before], ['inside the window', inside], ['after the window', after]]) {
      const s = await state(i), r = rows[i];
      const nan = Number.isNaN(r.rel_est_px);
      check(s.index === i && nan === (what === 'inside the window'), `${what}: row ${i} at t = ${r.t} s, its estimate ${nan ? 'NaN' : 'finite'}`);
      const dq = distance(s.quad.position, [r.rel_true_px, r.rel_true_py, r.rel_true_pz]);
      check(dq < 1e-3, `${what}: the quadrotor at its true pose (${(dq * 1e3).toFixed(4)} mm)`);
      if (nan) {
        check(!s.marker.visible, `${what}: the estimate's cross is hidden`);
        check(/no estimate/.test(s.readout) && /e - \(no measurement/.test(s.readout), `${what}: the readout says so: '${s.readout.trim()}'`);
        check(errorValues[i] === null, `${what}: the e plot has a gap (${errorValues[i]})`);
      } else {
        const de = distance(s.marker.position, [r.rel_est_px, r.rel_est_py, r.rel_est_pz]);
        check(s.marker.visible && de < 1e-3, `${what}: the estimate's cross shown at the log's estimate (${(de * 1e3).toFixed(4)} mm)`);
        check(!/no estimate/.test(s.readout) && /^e \d/.test(s.readout.trim()), `${what}: the readout has e: '${s.readout.trim()}'`);
        check(errorValues[i] !== null && Math.abs(errorValues[i] - Math.fround(r.e)) < 1e-9, `${what}: the e plot has the log's e`);
      }
    }
    await state(inside);
    await page.click('#view-W');
    const w = await page.evaluate(() => window.coniPlayback.estimateMarker(0));
    check(!w.visible, 'inside the window, frame W: the estimate\u2019s cross is hidden');
    await shows(page, 'inside the window, frame W');
    await state(after);
    check((await page.evaluate(() => window.coniPlayback.estimateMarker(0))).visible, 'after the window, frame W: the cross is shown again');
    await page.click('#view-N');
    await page.locator('#view3d').screenshot({ path: `${outDir}/view-nan.png` });
    check(errors.length === 0, `estimate_nan fault: no console error${errors.length ? ': ' + errors.join(' | ') : ''}`);
    check(requests.length === 0, `estimate_nan fault: no request${requests.length ? ': ' + requests.join(' ') : ''}`);
  }
} finally {
  await browser.close();
}
console.log(`${failures ? 'FAILED' : 'passed'}: ${failures} failure(s)`);
process.exit(failures ? 1 : 0);
