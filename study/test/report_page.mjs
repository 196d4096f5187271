// The sweep report's script (study/web/report.js) run on a page coni wrote, in Node with a
// stand-in for the few DOM calls it makes (querySelectorAll, getElementById, a click listener):
//   node report_page.mjs INDEX.html RESULTS.csv STUDY_WEB_DIR
// RESULTS.csv is the sweep the page reports, read here independently of the writer; part of
// its grid is not run (one shard of two). Asserts: the page inlines study/web/report.css and
// report.js verbatim (one <style>, one <script>); every cell gets a click listener; a click on
// a run cell shows, for each of its runs, the replay command with every {column} filled from
// that run's row and HTML-escaped, and a table of the row (an empty field as null); a click on
// a cell not run says so.
import { readFileSync } from 'node:fs';
import { join } from 'node:path';
import vm from 'node:vm';

const [pagePath, resultsPath, webDir] = process.argv.slice(2);
let failures = 0;
function check(condition, what) {
  console.log((condition ? 'ok: ' : 'FAIL: ') + what);
  if (!condition) failures++;
}

const page = readFileSync(pagePath, 'utf8');
const style = [...page.matchAll(/<style>\n([\s\S]*?)<\/style>/g)];
const script = [...page.matchAll(/<script>\n([\s\S]*?)<\/script>/g)];
check(style.length === 1 && style[0][1] === readFileSync(join(webDir, 'report.css'), 'utf8'),
  'the page has one <style>, report.css verbatim');
const js = readFileSync(join(webDir, 'report.js'), 'utf8');
check(script.length === 1 && /^const SWEEPS=\[.*\];\n/.test(script[0][1]) && script[0][1].endsWith('];\n' + js),
  'the page has one <script>: the SWEEPS data line, then report.js verbatim');

// The results: '#' lines, the column row, one row a run (no field is quoted).
const lines = readFileSync(resultsPath, 'utf8').split('\n').filter((l) => l && !l.startsWith('#'));
const columns = lines[0].split(',');
const rows = new Map(lines.slice(1).map((l) => l.split(',')).map((f) => [f[0], f]));
check(rows.size > 0 && [...rows.values()].every((f) => f.length === columns.length), `the results: ${rows.size} rows of ${columns.length} fields`);

// The cells as written: <rect class="cell[ failed][ not-run]" ... data-table="T" data-runs="R R">.
const cells = [...page.matchAll(/<rect class="cell[^"]*"[^>]* data-table="(\d+)" data-runs="([^"]*)"/g)].map((m) => {
  const listeners = {};
  return { dataset: { table: m[1], runs: m[2] }, listeners, addEventListener: (type, f) => { listeners[type] = f; } };
});
const detail = { textContent: '', innerHTML: '' };
const document = {
  querySelectorAll: (selector) => (selector === '.cell' ? cells : []),
  getElementById: (id) => (id === 'detail' ? detail : null),
};
const context = vm.createContext({ document });
vm.runInContext(script[0][1], context);
const replay = vm.runInContext('SWEEPS[0].replay', context);

check(cells.length > 0 && cells.every((c) => typeof c.listeners.click === 'function'), `all ${cells.length} cells listen for a click`);
const run = cells.filter((c) => c.dataset.runs !== ''), notRun = cells.filter((c) => c.dataset.runs === '');
check(run.length > 0 && notRun.length > 0, `cells run (${run.length}) and not run (${notRun.length})`);

const escape = (s) => s.replace(/&/g, '&amp;').replace(/</g, '&lt;');
let shown = 0, wrong = [];
for (const cell of run) {
  detail.innerHTML = '';
  cell.listeners.click();
  let expected = '';
  for (const id of cell.dataset.runs.split(' ')) {
    const f = rows.get(id);
    let command = replay;
    columns.forEach((c, i) => { command = command.split('{' + c + '}').join(f[i]); });
    if (/\{[a-z_]+\}/.test(command)) wrong.push(`run ${id}: a placeholder left in '${command}'`);
    expected += '<b>run ' + id + '</b><code>' + escape(command) + '</code><table><tr>' +
      columns.map((c) => '<th>' + c + '</th>').join('') + '</tr><tr>' +
      f.map((v) => '<td>' + (v === '' ? 'null' : v) + '</td>').join('') + '</tr></table>';
    ++shown;
  }
  if (detail.innerHTML !== expected) wrong.push(`cell ${cell.dataset.runs}: ${detail.innerHTML.slice(0, 200)}`);
}
check(wrong.length === 0, `a click shows each run's filled replay command and its row (${shown} runs)` +
  (wrong.length ? ': ' + wrong[0] : ''));
check(replay.includes('{seed}') && replay.startsWith('coni fly --point {point_x_m},{point_y_m},{point_z_m} '),
  'the replay template names its columns: ' + replay.slice(0, 60));
notRun[0].listeners.click();
check(detail.textContent === 'This cell was not run.', 'a click on a cell not run says so');

console.log(`sweep report page: ${failures} failed`);
process.exit(failures ? 1 : 0);
