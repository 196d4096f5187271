// The sweep report in a real browser (Debian's Chromium driven by playwright-core, the
// playback room's npm pins), on two reports coni wrote:
//   node report_browser.mjs OUT_DIR CONI SMALL.html SMALL.csv DENSE.html DENSE.csv
// SMALL is a 3 r x 2 v x 4 omega grid of uneven spacing, DENSE one with 21 values on r and
// omega (the paper's axes); each CSV is read here independently of the writer. Asserts: no
// console error and no request; six panels with the paper's letters a to f in order; every
// heatmap at least 300 px wide, its tick labels' boxes apart from each other's on both axes;
// on the small grid each cell printing its cells' mean e (the CSV's, to the printed digits);
// the colour scale's ends the smallest and largest e of the cells that succeeded; a cell's
// replay command, run as the page shows it, flying the same flight (the CSV's e, exactly: same
// inputs, same seed) and writing its playback page. Screenshots stay in OUT_DIR.
import { readFileSync, existsSync, mkdirSync, mkdtempSync, symlinkSync, statSync } from 'node:fs';
import { join, resolve, dirname } from 'node:path';
import { pathToFileURL, fileURLToPath } from 'node:url';
import { execFileSync } from 'node:child_process';

const here = dirname(fileURLToPath(import.meta.url));
const { chromium } = await import(pathToFileURL(join(here, '../../playback/node_modules/playwright-core/index.mjs')).href);
const [outDir, coni, smallPage, smallCsv, densePage, denseCsv] = process.argv.slice(2);
mkdirSync(outDir, { recursive: true });
let failures = 0;
function check(condition, what) {
  console.log((condition ? 'ok: ' : 'FAIL: ') + what);
  if (!condition) failures++;
}

// The results: '#' lines (the spec among them), the column row, one row a run.
function readResults(path) {
  const text = readFileSync(path, 'utf8').split('\n');
  const spec = JSON.parse(text.find((l) => l.startsWith('# spec: ')).slice('# spec: '.length));
  const lines = text.filter((l) => l && !l.startsWith('#'));
  const columns = lines[0].split(',');
  const rows = new Map(lines.slice(1).map((l) => l.split(',')).map((f) => [f[0], f]));
  const col = (name) => columns.indexOf(name);
  return { spec, columns, rows, col };
}

function overlaps(a, b) {
  return a.x < b.x + b.width && b.x < a.x + a.width && a.y < b.y + b.height && b.y < a.y + a.height;
}

const browser = await chromium.launch({
  executablePath: process.env.CONI_CHROMIUM || '/usr/bin/chromium',
  args: ['--no-sandbox', '--disable-gpu', '--no-first-run', '--disable-background-networking', '--disable-component-update',
    '--disable-sync'],
});
try {
  const context = await browser.newContext({ viewport: { width: 1400, height: 900 } });
  for (const [name, pagePath, csvPath] of [['small', smallPage, smallCsv], ['dense', densePage, denseCsv]]) {
    const page = await context.newPage();
    const url = pathToFileURL(resolve(pagePath)).href;
    const errors = [], requests = [];
    page.on('console', (m) => m.type() === 'error' && errors.push(m.text()));
    page.on('pageerror', (e) => errors.push(String(e)));
    page.on('request', (r) => r.url() !== url && requests.push(r.url()));
    await page.goto(url);
    const results = readResults(csvPath);

    const captions = await page.$$eval('figcaption', (f) => f.map((c) => c.textContent));
    check(captions.length === 6 && captions.every((c, k) => c.startsWith('(' + 'abcdef'[k] + ') ')),
      `${name}: six panels lettered (a) to (f) in order: ${captions.map((c) => c.slice(0, 3)).join(' ')}`);

    // Geometry of every heatmap: its width, its ticks' boxes, its cells and printed values.
    const maps = await page.$$eval('svg.heatmap', (svgs) => svgs.map((svg) => {
      const box = (e) => { const b = e.getBoundingClientRect(); return { x: b.x, y: b.y, width: b.width, height: b.height }; };
      return {
        box: box(svg),
        x: [...svg.querySelectorAll('text.tick.x')].map(box),
        y: [...svg.querySelectorAll('text.tick.y')].map(box),
        cells: [...svg.querySelectorAll('rect.cell')].map((r) => ({ ...box(r), runs: r.dataset.runs, fill: r.getAttribute('fill'),
          failed: r.classList.contains('failed') })),
        values: [...svg.querySelectorAll('text.value')].map((t) => ({ ...box(t), text: t.textContent })),
      };
    }));
    check(maps.length === 6, `${name}: six heatmaps drawn (${maps.length})`);
    const narrow = maps.filter((m) => m.box.width < 300);
    check(narrow.length === 0, `${name}: every heatmap at least 300 px wide (narrowest ${Math.min(...maps.map((m) => m.box.width)).toFixed(0)} px)`);
    let clashes = 0, ticks = 0;
    for (const m of maps)
      for (const axis of [m.x, m.y]) {
        ticks += axis.length;
        for (let i = 0; i + 1 < axis.length; ++i) if (overlaps(axis[i], axis[i + 1])) ++clashes;
        if (axis.length < 2) ++clashes;  // an axis needs two labels to be read
      }
    check(clashes === 0, `${name}: ${ticks} tick labels, no two neighbours' boxes overlap and every axis has two or more`);

    // The cells' mean e from the CSV, by the runs each cell names.
    const e = (runs) => { const ids = runs.split(' ').filter((x) => x);
      return ids.reduce((s, id) => s + Number(results.rows.get(id)[results.col('mean_error_m')]), 0) / ids.length; };
    const runCells = maps.flatMap((m) => m.cells).filter((c) => c.runs !== '');
    if (name === 'small') {
      const wrong = [];
      for (const m of maps)
        for (const c of m.cells) {
          const inside = m.values.filter((v) => Math.abs(v.x + v.width / 2 - (c.x + c.width / 2)) < c.width / 2 &&
            Math.abs(v.y + v.height / 2 - (c.y + c.height / 2)) < c.height / 2);
          const value = e(c.runs), digits = Math.abs(value) < 0.1 ? 4 : 3;
          // The printed value is the CSV's rounded to its digits: half a unit of the last one.
          if (inside.length !== 1 || Math.abs(Number(inside[0].text) - value) > 0.5 * 10 ** -digits + 1e-12)
            wrong.push(`${c.runs}: ${inside.map((v) => v.text)} vs ${value}`);
        }
      check(wrong.length === 0, `small: each of ${maps.flatMap((m) => m.cells).length} cells prints its mean e inside it` +
        (wrong.length ? ': ' + wrong[0] : ''));
    } else {
      check(maps.every((m) => m.values.length === 0), 'dense: 21-value panels print no values (over 8 x 8)');
    }

    // The scale: its ends are the smallest and largest e of the cells that succeeded.
    const ok = runCells.filter((c) => !c.failed).map((c) => e(c.runs));
    const ends = await page.$$eval('svg.scale text.scale-tick', (t) => t.map((x) => x.textContent));
    const digits = ends[0].split('.')[1].length, unit = 10 ** -digits;
    check(Math.abs(Number(ends[0]) - Math.min(...ok)) <= 0.5 * unit + 1e-12 && Math.abs(Number(ends[ends.length - 1]) - Math.max(...ok)) <= 0.5 * unit + 1e-12,
      `${name}: the scale runs from the smallest to the largest e of the cells that succeeded (${ends[0]} to ${ends[ends.length - 1]} m; data ${Math.min(...ok)} to ${Math.max(...ok)})`);
    const lowest = runCells.filter((c) => !c.failed).sort((a, b) => e(a.runs) - e(b.runs));
    check(lowest[0].fill === '#440154' && lowest[lowest.length - 1].fill === '#fde725',
      `${name}: the best cell is the scale's dark end, the worst its bright end (${lowest[0].fill}, ${lowest[lowest.length - 1].fill})`);

    if (name === 'small') {
      // One cell's replay, as a user copies it from the page: the same flight, its playback page.
      await page.locator('rect.cell').nth(3).click();
      const command = await page.locator('#detail code').first().textContent();
      const run = (await page.locator('#detail b').first().textContent()).replace('run ', '');
      const bin = mkdtempSync(join(outDir, 'bin-'));
      symlinkSync(resolve(coni), join(bin, 'coni'));
      let stdout = '';
      try {
        stdout = execFileSync('bash', ['-c', command + ' --json'], { env: { ...process.env, PATH: bin + ':' + process.env.PATH }, encoding: 'utf8' });
      } catch (error) {
        stdout = error.stdout || '';  // a failed flight exits 1 and still prints its JSON
      }
      const flown = JSON.parse(stdout.trim().split('\n').pop());
      const want = Number(results.rows.get(run)[results.col('mean_error_m')]);
      check(flown.mean_error_m === want, `the replay of run ${run} flies its e again: ${flown.mean_error_m} m, the report's ${want} m`);
      const playback = command.match(/--playback (\S+)/);
      check(playback && existsSync(playback[1]) && statSync(playback[1]).size > 10000 &&
        readFileSync(playback[1], 'utf8').startsWith('<!DOCTYPE html>'), `the replay wrote its playback page ${playback && playback[1]}`);
    }
    await page.screenshot({ path: join(outDir, name + '.png'), fullPage: true });
    check(errors.length === 0, `${name}: no console error` + (errors.length ? ': ' + errors[0] : ''));
    check(requests.length === 0, `${name}: no request` + (requests.length ? ': ' + requests[0] : ''));
    await page.close();
  }
} finally {
  await browser.close();
}
console.log(`sweep report in the browser: ${failures} failed`);
process.exit(failures ? 1 : 0);
