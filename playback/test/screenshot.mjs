// A screenshot of a playback page in headless Chromium, for the documentation (docs/playback.png):
//   node screenshot.mjs PAGE.html OUT.png [TIME_S] [N|W] [PLOTS]
// The page at 1400 x 900, sought to TIME_S (default: mid-flight) in the frame given (default W),
// showing the plots PLOTS (their ids, comma-separated, in the chooser: error,estimator-bias,...;
// default: the page's defaults), each in the chooser's order.
import { chromium } from 'playwright-core';
import { resolve } from 'node:path';
import { pathToFileURL } from 'node:url';

const [pagePath, outPath, timeText, view = 'W', plotsText] = process.argv.slice(2);
const browser = await chromium.launch({
  executablePath: process.env.CONI_CHROMIUM || '/usr/bin/chromium',
  args: ['--no-sandbox', '--disable-gpu', '--disable-quic', '--no-first-run', '--disable-background-networking',
    '--disable-component-update', '--disable-sync', '--enable-unsafe-swiftshader'],
});
try {
  const page = await (await browser.newContext({ viewport: { width: 1400, height: 900 } })).newPage();
  const errors = [];
  page.on('pageerror', (e) => errors.push(String(e)));
  await page.goto(pathToFileURL(resolve(pagePath)).href);
  await page.waitForFunction(() => window.coniPlayback && window.coniPlayback.ready, null, { timeout: 20000 });
  if (plotsText) {
    const wanted = plotsText.split(',');
    const offered = (await page.evaluate(() => window.coniPlayback.offeredPlots())).map((o) => o.id);
    const unknown = wanted.filter((id) => !offered.includes(id));
    if (unknown.length) throw new Error(`the page offers no plot ${unknown.join(', ')} (it offers ${offered.join(', ')})`);
    await page.click('.chooser summary');
    for (const id of offered) await page.setChecked(`.chooser input[data-choose="${id}"]`, wanted.includes(id));
    await page.click('.chooser summary');
  }
  await page.click(`#view-${view}`);
  await page.evaluate((t) => {
    const scrub = document.getElementById('scrub');
    window.coniPlayback.seek(t === null ? (Number(scrub.min) + Number(scrub.max)) / 2 : t);
  }, timeText === undefined ? null : Number(timeText));
  await page.waitForTimeout(300);
  await page.screenshot({ path: outPath });
  if (errors.length) throw new Error('the page failed: ' + errors.join(' | '));
} finally {
  await browser.close();
}
