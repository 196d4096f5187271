// The plots (uPlot), one timeline with the 3D view: a vertical line marks the current time,
// the legends show the values there, and a click or a drag on a plot moves the timeline.
import uPlot from 'uplot';

const kFailureLine_m = 0.30;  // the paper's e-bar above which a run counts as failed

function finiteCount(values) {
  let n = 0;
  for (const v of values) if (v != null && Number.isFinite(v)) ++n;
  return n;
}

// What the controller modelled: the vehicle's limits are its input bounds (null: no # run: line).
function controllerOf(log) {
  return (log.run && log.run.inputs && log.run.inputs.controller_model) || null;
}

function unique(values) {
  return [...new Set(values.filter((v) => v != null && Number.isFinite(v)))];
}

function fixed(digits, unit) {
  return (u, v) => (v == null || !Number.isFinite(v) ? '-' : v.toFixed(digits) + (unit ? ' ' + unit : ''));
}

// Series of one log: values as plain arrays (uPlot.join aligns several logs on one time axis).
function seriesSpecs(spec, logs) {
  const many = logs.length > 1;
  const out = [];
  for (const log of logs)
    for (const s of spec.series(log)) if (s.values) out.push({ ...s, log, label: many ? `${s.label} · ${log.name}` : s.label });  // a column the log lacks (truth): no series
  return out;
}

function buildPlotSpecs(data) {
  const logs = data.logs;
  const specs = [];
  specs.push({
    id: 'error', title: 'tracking error e (the newest measurement) and e_true (truth), m', digits: 3, unit: 'm',
    series: (log) => [
      { label: 'e', values: log.c.e, stroke: log.colour, width: 1.5 },
      { label: 'e_true', values: log.c.e_true, stroke: log.colour, width: 1, dash: [5, 3] },
    ],
    hlines: [{ value: kFailureLine_m, label: '0.30 m: the paper\u2019s failure line', colour: '#c0392b' }],
    floor: 0,
  });
  const thrustBounds = [];
  const rateBounds = [];
  for (const log of logs) {
    const c = controllerOf(log);
    if (!c) continue;
    thrustBounds.push(c.thrust_min_mps2, c.thrust_max_mps2);
    rateBounds.push(c.rate_max_xy_radps, c.rate_max_z_radps);
  }
  specs.push({
    id: 'thrust', title: 'thrust command, m/s\u00b2 (mass-normalised)', digits: 2, unit: 'm/s\u00b2',
    series: (log) => [{ label: 'T cmd', values: log.c.cmd_thrust_mps2, stroke: log.colour, width: 1.5 }],
    hlines: unique(thrustBounds).map((v) => ({ value: v, label: `bound ${v} m/s\u00b2`, colour: '#7f8c8d' })),
    note: thrustBounds.length ? '' : 'bounds unknown: the log has no # run: line',
  });
  const axisColours = ['#d6402b', '#2a9d3f', '#1f6fd1'];
  const dashes = [null, [6, 3], [2, 3]];
  specs.push({
    id: 'rates', title: 'body-rate commands wx, wy, wz, rad/s', digits: 3, unit: 'rad/s',
    series: (log) => ['wx', 'wy', 'wz'].map((name, k) => ({
      label: name, values: log.c['cmd_' + name],
      stroke: logs.length > 1 ? log.colour : axisColours[k], dash: logs.length > 1 ? dashes[k] : null, width: 1.2,
    })),
    hlines: unique(rateBounds).flatMap((v) => [
      { value: v, label: `\u00b1${v} rad/s`, colour: '#7f8c8d' }, { value: -v, label: '', colour: '#7f8c8d' }]),
    note: rateBounds.length ? '' : 'bounds unknown: the log has no # run: line',
  });
  specs.push({
    id: 'solver',
    title: 'onboard time per period, \u00b5s: inputs + step (the estimator\u2019s input handling and the controller\u2019s step), the MPC\u2019s solve within it (red: fallback, orange: not converged)',
    digits: 0, unit: '\u00b5s',
    series: (log) => {
      const c = log.c;
      const fallback = new Array(log.rows), unconverged = new Array(log.rows), period = new Array(log.rows);
      for (let i = 0; i < log.rows; ++i) {
        fallback[i] = c.solver_fallback[i] > 0 ? c.solver_time_us[i] : null;
        unconverged[i] = !(c.solver_fallback[i] > 0) && c.solver_status[i] !== 0 ? c.solver_time_us[i] : null;
        period[i] = c.input_time_us[i] + c.step_time_us[i];
      }
      return [
        { label: 'period', values: period, stroke: log.colour, width: 1.5 },
        { label: 'solve', values: c.solver_time_us, stroke: log.colour, width: 1, dash: [4, 3] },
        { label: 'fallback', values: fallback, stroke: '#c0392b', marker: true },
        { label: data.status_names[1], values: unconverged, stroke: '#e08a00', marker: true },
      ];
    },
    hlines: [],
    log: true,  // spikes of a loaded machine next to the usual tens of microseconds
  });
  if (data.scene && data.scene.rings.length) {
    const vlines = [];
    for (const log of logs) {
      if (!log.clearance) continue;
      for (const ring of log.clearance.rings)
        for (const pass of ring.passes)
          vlines.push({ time: pass.time_s, label: `${ring.name} ${pass.clearance_m.toFixed(3)} m`, colour: log.colour });
      for (const contact of log.clearance.contacts)
        vlines.push({ time: contact.time_s, label: `contact: ${contact.object}`, colour: '#c0392b' });
      if (log.clearance.touchdown)  // a landing's end, not a contact
        vlines.push({ time: log.clearance.touchdown.time_s, label: `touchdown: ${log.clearance.touchdown.object}`, colour: log.colour });
    }
    specs.push({
      id: 'clearance', title: 'clearance to the nearest ring, m (each pass marked with its clearance)', digits: 3, unit: 'm',
      series: (log) => [{ label: 'ring clearance', values: log.ringClearance, stroke: log.colour, width: 1.5 }],
      hlines: [{ value: data.scene.margin_m, label: `margin ${data.scene.margin_m} m`, colour: '#e08a00' },
        { value: 0, label: 'contact', colour: '#c0392b' }],
      vlines,
    });
  }
  const landings = logs.filter((log) => log.run && log.run.touchdown);
  if (landings.length) {
    specs.push({
      id: 'landing', title: 'height above the pad, m (touchdown marked)', digits: 3, unit: 'm',
      series: (log) => [{ label: 'height', values: log.c.rel_true_pz, stroke: log.colour, width: 1.5 }],
      hlines: [],
      vlines: landings.map((log) => {
        const td = log.run.touchdown;
        return {
          time: td.time_s, colour: log.colour,
          label: td.reached ? `touchdown ${td.position_error_m.toFixed(3)} m off centre, ${td.relative_speed_mps.toFixed(2)} m/s`
            : 'touchdown NOT reached',
        };
      }),
      floor: 0,
    });
  }
  return specs;
}

function drawGuides(u, spec) {
  const ctx = u.ctx;
  const { left, top, width, height } = u.bbox;
  const ratio = uPlot.pxRatio || 1;
  ctx.save();
  ctx.font = `${11 * ratio}px sans-serif`;
  ctx.lineWidth = ratio;
  for (const g of spec.hlines || []) {
    const y = u.valToPos(g.value, 'y', true);
    if (y < top || y > top + height) continue;
    ctx.strokeStyle = g.colour;
    ctx.setLineDash([6 * ratio, 4 * ratio]);
    ctx.beginPath();
    ctx.moveTo(left, y);
    ctx.lineTo(left + width, y);
    ctx.stroke();
    if (g.label) {
      ctx.fillStyle = g.colour;
      ctx.textAlign = 'right';
      ctx.fillText(g.label, left + width - 4 * ratio, y - 3 * ratio);
    }
  }
  let row = 0;
  for (const g of spec.vlines || []) {
    const x = u.valToPos(g.time, 'x', true);
    if (x < left || x > left + width) continue;
    ctx.strokeStyle = g.colour;
    ctx.setLineDash([3 * ratio, 3 * ratio]);
    ctx.beginPath();
    ctx.moveTo(x, top);
    ctx.lineTo(x, top + height);
    ctx.stroke();
    ctx.fillStyle = g.colour;
    ctx.textAlign = x > left + width * 0.7 ? 'right' : 'left';
    ctx.fillText(g.label, x + (ctx.textAlign === 'left' ? 3 : -3) * ratio, top + (12 + 12 * (row++ % 4)) * ratio);
  }
  ctx.restore();
}

export class Plots {
  constructor(container, data, onSeek) {
    this.container = container;
    this.data = data;
    this.onSeek = onSeek;
    this.plots = [];
    this.width = this.plotWidth();
    for (const spec of buildPlotSpecs(data)) this.plots.push(this.build(spec));
    new ResizeObserver(() => this.resize()).observe(container);
  }

  build(spec) {
    const logs = this.data.logs;
    const specs = seriesSpecs(spec, logs);
    const tables = logs.map((log) => [Array.from(log.t), ...specs.filter((s) => s.log === log).map((s) => Array.from(s.values))]);
    const aligned = logs.length === 1 ? tables[0] : uPlot.join(tables);
    const box = document.createElement('section');
    box.className = 'plot';
    box.dataset.plot = spec.id;
    const title = document.createElement('h3');
    title.textContent = spec.title;
    box.appendChild(title);
    if (spec.note) {
      const note = document.createElement('p');
      note.className = 'note';
      note.textContent = spec.note;
      box.appendChild(note);
    }
    this.container.appendChild(box);
    const guideValues = (spec.hlines || []).map((g) => g.value);
    const options = {
      width: this.width,
      height: 150,
      legend: { live: true },
      cursor: { drag: { x: false, y: false, setScale: false }, points: { show: false } },
      scales: {
        x: { time: false },
        y: spec.log ? { distr: 3 } : {
          range: (u, min, max) => {
            let lo = Math.min(min ?? 0, ...guideValues), hi = Math.max(max ?? 1, ...guideValues);
            if (spec.floor != null) lo = Math.min(lo, spec.floor);
            const pad = (hi - lo) * 0.08 || 1;
            return [spec.floor != null && lo >= spec.floor ? spec.floor : lo - pad, hi + pad];
          },
        },
      },
      axes: [{ size: 30 }, { size: 52, values: (u, ticks) => ticks.map((v) => (v == null ? '' : Math.abs(v) >= 1e4 ? `${+(v / 1e3).toPrecision(4)}k` : String(+v.toPrecision(4)))) }],
      series: [
        { label: 't', value: fixed(2, 's') },
        ...specs.map((s) => ({
          label: s.label,
          stroke: s.stroke,
          width: s.width || 1,
          dash: s.dash || undefined,
          value: fixed(spec.digits, spec.unit),
          spanGaps: false,
          ...(s.marker ? { paths: () => null, points: { show: true, size: 7, fill: s.stroke, stroke: s.stroke } } : { points: { show: false } }),
        })),
      ],
      hooks: { draw: [(u) => drawGuides(u, spec)] },
    };
    const u = new uPlot(options, aligned, box);
    const now = document.createElement('div');
    now.className = 'now-line';
    u.over.appendChild(now);
    // A click or a drag on the plot moves the timeline.
    let dragging = false;
    const seek = (event) => {
      const rect = u.over.getBoundingClientRect();
      const x = Math.min(Math.max(event.clientX - rect.left, 0), rect.width);
      this.onSeek(u.posToVal(x, 'x'));
    };
    u.over.addEventListener('mousedown', (event) => {
      dragging = true;
      seek(event);
      event.preventDefault();
    });
    window.addEventListener('mousemove', (event) => dragging && seek(event));
    window.addEventListener('mouseup', () => (dragging = false));
    u.over.addEventListener('mouseleave', () => this.showTime(this.time ?? 0));
    return { spec, specs, u, now, x: aligned[0], box };
  }

  plotWidth() {
    return Math.max(240, this.container.clientWidth - 24);
  }

  resize() {
    const width = this.plotWidth();
    if (width === this.width) return;  // the observer's first call: the plots were built at this width
    this.width = width;
    for (const plot of this.plots) plot.u.setSize({ width, height: 150 });
    this.showTime(this.time ?? 0);
  }

  // The current time on every plot: the vertical line, and the legend's values there.
  showTime(time) {
    this.time = time;
    for (const plot of this.plots) {
      const x = plot.x;
      let lo = 0, hi = x.length - 1;
      while (hi - lo > 1) {
        const mid = (lo + hi) >> 1;
        if (x[mid] <= time + 1e-9) lo = mid;
        else hi = mid;
      }
      const idx = x[hi] <= time + 1e-9 ? hi : lo;
      plot.now.style.left = `${plot.u.valToPos(time, 'x')}px`;
      plot.u.setLegend({ idx });
    }
  }

  info() {
    return this.plots.map((plot) => ({
      id: plot.spec.id,
      title: plot.spec.title,
      xLength: plot.x.length,
      hlines: (plot.spec.hlines || []).map((g) => g.value),
      vlines: (plot.spec.vlines || []).map((g) => ({ time: g.time, label: g.label })),
      series: plot.specs.map((s, k) => ({ label: s.label, log: s.log.index, points: finiteCount(plot.u.data[k + 1]), marker: !!s.marker })),
    }));
  }
}
