// The plots (uPlot), one timeline with the 3D view: a vertical line marks the current time,
// the legends show the values there, a click on a plot moves the timeline, a drag along x
// zooms every plot to that time range (a double-click goes back to the whole flight). A
// chooser adds and removes plots from a catalogue of what the log holds: a plot whose columns
// a log lacks (a real flight has no truth columns) is not offered, never drawn empty.
import uPlot from 'uplot';

const kFailureLine_m = 0.30;  // the paper's e-bar above which a run counts as failed
const kClearanceTop_m = 0.5;  // the clearance plot's top: passes of centimetres stay readable
const kPlotHeight_px = 150;
const kDragMin_px = 4;        // a shorter drag is a click (a seek), not a zoom
// Colour says the signal, dash says the flight (compare mode): both stay apart.
const kSignalColours = ['#1f6fd1', '#d6402b', '#2a9d3f', '#8e4fc9', '#e08a00', '#0f9ba8', '#c2407f', '#7a5a3a'];
const kReferenceColour = '#39414b';
export const kFlightDashes = [null, [8, 4], [2, 3], [10, 3, 2, 3], [4, 4], [14, 4], [1, 3], [6, 2, 2, 2]];
const kFaultFill = 'rgba(224, 138, 0, 0.18)';
const kFaultText = '#a86200';
const kStorageKey = 'coni-playback-plots';  // the user's additions and removals, for every page

function finiteCount(values) {
  let n = 0;
  for (const v of values) if (v != null && Number.isFinite(v)) ++n;
  return n;
}

// Plain arrays for uPlot; a non-finite value (an estimate under a NaN fault) is a gap.
function plain(values) {
  const out = new Array(values.length);
  for (let i = 0; i < values.length; ++i) out[i] = Number.isFinite(values[i]) ? values[i] : null;
  return out;
}

function scaled(values, factor) {
  const out = new Float64Array(values.length);
  for (let i = 0; i < values.length; ++i) out[i] = values[i] * factor;
  return out;
}

// What the controller modelled: the vehicle's limits are its input bounds; coni fly's and coni
// onboard's run lines both hold it in inputs.controller_model (null: no run line, or an older one).
function controllerOf(log) {
  return (log.run && log.run.inputs && log.run.inputs.controller_model) || null;
}

function unique(values) {
  return [...new Set(values.filter((v) => v != null && Number.isFinite(v)))];
}

function fixed(digits, unit) {
  return (u, v) => (v == null || !Number.isFinite(v) ? '-' : v.toFixed(digits) + (unit ? ' ' + unit : ''));
}

// Roll, pitch, yaw in degrees of a quaternion column set (R = Rz(yaw) Ry(pitch) Rx(roll),
// the conventions' order); q and -q give the same angles.
function eulerDegrees(log, prefix, axis) {
  const c = log.c, w = c[prefix + 'w'], x = c[prefix + 'x'], y = c[prefix + 'y'], z = c[prefix + 'z'];
  const out = new Float64Array(log.rows);
  const deg = 180 / Math.PI;
  for (let i = 0; i < log.rows; ++i) {
    if (axis === 0) out[i] = Math.atan2(2 * (w[i] * x[i] + y[i] * z[i]), 1 - 2 * (x[i] * x[i] + y[i] * y[i])) * deg;
    else if (axis === 1) out[i] = Math.asin(Math.min(1, Math.max(-1, 2 * (w[i] * y[i] - z[i] * x[i])))) * deg;
    else out[i] = Math.atan2(2 * (w[i] * z[i] + x[i] * y[i]), 1 - 2 * (y[i] * y[i] + z[i] * z[i])) * deg;
  }
  return out;
}

// Yaw made continuous (a turn past 180 degrees goes on to 181, not back to -179: no line drawn
// across the plot), its first value within 180 degrees of `near`, so that the truth, the
// estimate and the reference that start together stay together.
function unwrapped(yaw, near) {
  const out = new Float64Array(yaw.length);
  let offset = 0, last = NaN;
  for (let i = 0; i < yaw.length; ++i) {
    const v = yaw[i];
    if (!Number.isFinite(v)) {
      out[i] = NaN;
      continue;
    }
    if (Number.isFinite(last)) offset += v - last > 180 ? -360 : v - last < -180 ? 360 : 0;
    else if (Number.isFinite(near)) offset = 360 * Math.round((near - v) / 360);
    last = v;
    out[i] = v + offset;
  }
  return out;
}

function firstFinite(values) {
  for (const v of values) if (Number.isFinite(v)) return v;
  return NaN;
}

// One signal: a column as it is unless `values` derives it; `cols` must all be in a log for
// the signal to be drawn for it; `shared` (the reference, one for every compared flight) is
// drawn once, from the first log.
const column = (name, label, more = {}) => ({ key: name, label, cols: [name], ...more });

// The catalogue: every plot the page can draw, in the order they stand.
function catalogue(data) {
  const logs = data.logs;
  const defs = [];
  const thrustBounds = [], rateBounds = [];
  for (const log of logs) {
    const c = controllerOf(log);
    if (!c) continue;
    thrustBounds.push(c.thrust_min_mps2, c.thrust_max_mps2);
    rateBounds.push(c.rate_max_xy_radps, c.rate_max_z_radps);
  }
  // Said as it is: no run line at all, or one (an older coni's) without the controller's model.
  const boundsNote = (list) => (list.length ? '' : logs.some((log) => log.run)
    ? 'bounds unknown: the # run: line gives no controller_model (the controller\u2019s limits)'
    : 'bounds unknown: the log has no # run: line');
  defs.push({
    id: 'error', group: 'tracking', name: 'e, e_true', title: 'tracking error e (the newest measurement) and e_true (truth)',
    y: 'e (m)', digits: 3, unit: 'm', byDefault: true, floor: 0,
    signals: [column('e', 'e'), column('e_true', 'e_true')],
    hlines: [{ value: kFailureLine_m, label: '0.30 m: the paper\u2019s failure line', colour: '#c0392b' }],
  });
  defs.push({
    id: 'x0-error', group: 'tracking', name: 'e_x0', title: 'the controller\u2019s belief e_x0: its x0 against its window\u2019s first node',
    y: 'e_x0 (m)', digits: 3, unit: 'm', floor: 0, signals: [column('e_x0', 'e_x0')],
  });
  const axes = ['x', 'y', 'z'];
  for (const a of axes)
    defs.push({
      id: 'p' + a, group: 'position in N', name: 'p' + a, title: `position ${a} in N: truth, estimate (x0), measurement, reference`,
      y: `p${a} (m)`, digits: 3, unit: 'm',
      signals: [column('rel_true_p' + a, 'true'), column('rel_est_p' + a, 'estimate'), column('meas_p' + a, 'measured'),
        column('ref_p' + a, 'reference', { shared: true, colour: kReferenceColour })],
    });
  for (const a of axes)
    defs.push({
      id: 'v' + a, group: 'velocity in N', name: 'v' + a, title: `velocity ${a} in N (dp/dt in N): truth, estimate, reference`,
      y: `v${a} (m/s)`, digits: 3, unit: 'm/s',
      signals: [column('rel_true_v' + a, 'true'), column('rel_est_v' + a, 'estimate'),
        column('ref_v' + a, 'reference', { shared: true, colour: kReferenceColour })],
    });
  ['roll', 'pitch', 'yaw'].forEach((angle, k) => {
    // Yaw unwrapped near the reference's first yaw (every log has the reference).
    const angles = (log, prefix) => {
      const raw = eulerDegrees(log, prefix, k);
      return k === 2 ? unwrapped(raw, firstFinite(eulerDegrees(log, 'ref_q', 2))) : raw;
    };
    defs.push({
      id: angle, group: 'attitude q_NB', name: angle,
      title: `attitude ${angle} of q_NB (R = Rz(yaw) Ry(pitch) Rx(roll)${k === 2 ? '; continuous over turns' : ''}): truth, estimate, reference`,
      y: `${angle} (\u00b0)`, digits: 2, unit: '\u00b0',
      signals: [
        { key: 'rel_true_q', label: 'true', cols: ['rel_true_qw', 'rel_true_qx', 'rel_true_qy', 'rel_true_qz'], values: (log) => angles(log, 'rel_true_q') },
        { key: 'rel_est_q', label: 'estimate', cols: ['rel_est_qw', 'rel_est_qx', 'rel_est_qy', 'rel_est_qz'], values: (log) => angles(log, 'rel_est_q') },
        { key: 'ref_q', label: 'reference', cols: ['ref_qw', 'ref_qx', 'ref_qy', 'ref_qz'], values: (log) => angles(log, 'ref_q'), shared: true, colour: kReferenceColour },
      ],
    });
  });
  defs.push({
    id: 'thrust', group: 'commands', name: 'thrust', title: 'thrust, mass-normalised: commanded and actual (the rotors\u2019 true force over the true mass)',
    y: 'T (m/s\u00b2)', digits: 2, unit: 'm/s\u00b2', byDefault: true,
    signals: [column('cmd_thrust_mps2', 'T cmd'), column('quad_thrust_mps2', 'T actual')],
    hlines: unique(thrustBounds).map((v) => ({ value: v, label: `bound ${v} m/s\u00b2`, colour: '#7f8c8d' })),
    note: boundsNote(thrustBounds),
  });
  const rateHlines = unique(rateBounds).flatMap((v) => [
    { value: v, label: `\u00b1${v} rad/s`, colour: '#7f8c8d' }, { value: -v, label: '', colour: '#7f8c8d' }]);
  defs.push({
    id: 'rates', group: 'commands', name: 'body rates, commanded', title: 'body-rate commands wx, wy, wz in B',
    y: 'w cmd (rad/s)', digits: 3, unit: 'rad/s', byDefault: true,
    signals: axes.map((a) => column('cmd_w' + a, 'w' + a)), hlines: rateHlines, note: boundsNote(rateBounds),
  });
  defs.push({
    id: 'rates-actual', group: 'commands', name: 'body rates, actual', title: 'actual body rates wx, wy, wz in B (the rate loop\u2019s response)',
    y: 'w (rad/s)', digits: 3, unit: 'rad/s', signals: axes.map((a) => column('quad_b_w' + a, 'w' + a)), hlines: rateHlines,
  });
  defs.push({
    id: 'solver', group: 'onboard', name: 'onboard time',
    title: 'onboard time per period: inputs + step (the estimator\u2019s input handling and the controller\u2019s step), the MPC\u2019s solve within it (red: fallback, orange: not converged)',
    y: 'time (\u00b5s)', digits: 0, unit: '\u00b5s', byDefault: true, log: true,  // spikes of a loaded machine next to tens of microseconds
    signals: [
      { key: 'period', label: 'period', cols: ['input_time_us', 'step_time_us'], values: (log) => {
        const out = new Float64Array(log.rows);
        for (let i = 0; i < log.rows; ++i) out[i] = log.c.input_time_us[i] + log.c.step_time_us[i];
        return out;
      } },
      column('solver_time_us', 'solve', { colour: kSignalColours[5] }),  // red is the fallbacks'
      { key: 'fallback', label: 'fallback', cols: ['solver_fallback', 'solver_time_us'], colour: '#c0392b', marker: true,
        values: (log) => log.c.solver_time_us.map((v, i) => (log.c.solver_fallback[i] > 0 ? v : NaN)) },
      { key: 'unconverged', label: data.status_names[1], cols: ['solver_fallback', 'solver_status', 'solver_time_us'], colour: '#e08a00', marker: true,
        values: (log) => log.c.solver_time_us.map((v, i) => (!(log.c.solver_fallback[i] > 0) && log.c.solver_status[i] !== 0 ? v : NaN)) },
    ],
  });
  defs.push({
    id: 'iterations', group: 'onboard', name: 'solver iterations', title: 'the solve\u2019s SQP and QP iterations per period',
    y: 'iterations (count)', digits: 0, unit: '', floor: 0, signals: [column('sqp_iterations', 'sqp'), column('qp_iterations', 'qp')],
  });
  defs.push({
    id: 'latency', group: 'onboard', name: 'latency', title: 'latency: the estimate\u2019s age (t - est_stamp) and the command\u2019s delay',
    y: 'latency (ms)', digits: 1, unit: 'ms', floor: 0,
    signals: [{ key: 'est_latency_s', label: 'estimate age', cols: ['est_latency_s'], values: (log) => scaled(log.c.est_latency_s, 1e3) },
      { key: 'cmd_delay_s', label: 'command delay', cols: ['cmd_delay_s'], values: (log) => scaled(log.c.cmd_delay_s, 1e3) }],
  });
  defs.push({
    id: 'imu-f', group: 'target IMU', name: 'specific force f', title: 'the target\u2019s specific force f in N as the controller held it (filtered, the estimator\u2019s bias removed)',
    y: 'f (m/s\u00b2)', digits: 3, unit: 'm/s\u00b2', signals: axes.map((a) => column('imu_n_f' + a, 'f' + a)),
  });
  // The estimator's biases per step (NaN, a gap, where the MPC flew without it; a log of the
  // baseline, all NaN, is not offered the plot). Whole bias solid, its W-fixed part dashed.
  const estimated = (name) => (log) => finiteCount(log.c[name]) > 0;
  defs.push({
    id: 'estimator-bias', group: 'estimator', name: 'estimator bias',
    title: 'the estimator\u2019s specific-force bias in N: b + b_W, what it removes from f (solid), and b_W, its part fixed in W (dashed)',
    y: 'bias (m/s\u00b2)', digits: 3, unit: 'm/s\u00b2',
    signals: [
      ...axes.map((a, k) => column(`est_n_bias_${a}_mps2`, `b+b_W ${a}`, { colour: kSignalColours[k], when: estimated(`est_n_bias_${a}_mps2`) })),
      ...axes.map((a, k) => column(`est_n_world_bias_${a}_mps2`, `b_W ${a}`,
        { colour: kSignalColours[k + 3], dash: [5, 3], when: estimated(`est_n_world_bias_${a}_mps2`) })),
    ],
  });
  defs.push({
    id: 'imu-omega', group: 'target IMU', name: 'body rate \u03a9', title: 'the target\u2019s body rate \u03a9 in N as the controller held it',
    y: '\u03a9 (rad/s)', digits: 3, unit: 'rad/s', signals: axes.map((a) => column('imu_n_w' + a, '\u03a9' + a)),
  });
  defs.push({
    id: 'wind', group: 'world', name: 'wind', title: 'the wind in W (the simulator\u2019s truth)', y: 'wind (m/s)', digits: 2, unit: 'm/s',
    signals: axes.map((a) => column('wind_w_v' + a, 'v' + a)),
  });
  defs.push({
    id: 'contact', group: 'world', name: 'contact force', title: 'the skids\u2019 total normal force on the deck (the simulator\u2019s truth)',
    y: 'force (N)', digits: 2, unit: 'N', floor: 0, signals: [column('contact_force_n', 'contact')],
  });
  if (data.scene && data.scene.rings.length) {
    const passes = [], vlines = [];
    for (const log of logs) {
      if (!log.clearance) continue;
      const who = logs.length > 1 ? ` (${log.name})` : '';
      for (const ring of log.clearance.rings)
        for (const pass of ring.passes) {
          passes.push({ time: pass.time_s, value: pass.clearance_m, label: `${ring.name} ${(100 * pass.clearance_m).toFixed(1)} cm${who}`, colour: kSignalColours[0] });
          vlines.push({ time: pass.time_s, label: '', passLabel: `${ring.name} ${pass.clearance_m.toFixed(3)} m`, colour: '#7f8c8d' });
        }
      for (const contact of log.clearance.contacts)
        vlines.push({ time: contact.time_s, label: `contact: ${contact.object}${who}`, colour: '#c0392b' });
      if (log.clearance.touchdown)  // a landing's end, not a contact
        vlines.push({ time: log.clearance.touchdown.time_s, label: `touchdown: ${log.clearance.touchdown.object}`, colour: '#7f8c8d' });
    }
    defs.push({
      id: 'clearance', group: 'scene', name: 'ring clearance', byDefault: true, height: 170,
      title: `clearance to the nearest ring (clipped at ${kClearanceTop_m} m, so that passes of centimetres show; each pass labelled)`,
      y: 'clearance (m)', digits: 3, unit: 'm',
      signals: [{ key: 'ring_clearance', label: 'ring clearance', cols: [], values: (log) => log.ringClearance, when: (log) => !!log.ringClearance }],
      hlines: [{ value: data.scene.margin_m, label: `margin ${data.scene.margin_m} m`, colour: '#e08a00' },
        { value: 0, label: 'contact', colour: '#c0392b' }],
      vlines, passes,
      range: (u, min) => [Math.min(0, min ?? 0) - 0.02, kClearanceTop_m],
    });
  }
  const landings = logs.filter((log) => log.run && log.run.touchdown);
  if (landings.length) {
    defs.push({
      id: 'landing', group: 'scene', name: 'height above the pad', byDefault: true, floor: 0,
      title: 'height above the pad (truth; a real flight: the estimate), touchdown marked', y: 'height (m)', digits: 3, unit: 'm',
      signals: [column('rel_true_pz', 'height'),
        { key: 'rel_est_pz', label: 'height (estimate)', cols: ['rel_est_pz'], when: (log) => !log.c.rel_true_pz }],
      vlines: landings.map((log) => {
        const td = log.run.touchdown;
        return {
          time: td.time_s, colour: '#7f8c8d',
          label: td.reached ? `touchdown ${td.position_error_m.toFixed(3)} m off centre, ${td.relative_speed_mps.toFixed(2)} m/s`
            : 'touchdown NOT reached',
        };
      }),
    });
  }
  return defs;
}

// Whether a log holds a signal's columns.
function holds(signal, log) {
  return signal.cols.every((name) => log.c[name]) && (!signal.when || signal.when(log));
}

// The series one plot draws: a signal for every log that has its columns.
function seriesOf(def, logs) {
  const many = logs.length > 1;
  const out = [];
  def.signals.forEach((signal, k) => {
    for (const log of logs) {
      if (!holds(signal, log)) continue;
      out.push({
        key: signal.key, log, marker: !!signal.marker,
        label: many && !signal.shared ? `${signal.label} \u00b7 ${log.name}` : signal.label,
        values: signal.values ? signal.values(log) : log.c[signal.cols[0]],
        stroke: signal.colour || kSignalColours[k % kSignalColours.length],
        dash: many && !signal.shared ? kFlightDashes[log.index % kFlightDashes.length] : signal.dash || null,
        width: signal.shared ? 1 : 1.5,
      });
      if (signal.shared) break;
    }
  });
  // Flight by flight: the order of the columns uPlot.join gives (each log's series in turn).
  return out.sort((a, b) => a.log.index - b.log.index);
}

// Each log's fault windows from its faults column (bits: data.fault_names), a window running
// from its first row on to the next row (or the log's end).
function faultWindows(data) {
  const out = [];
  for (const log of data.logs) {
    const f = log.c.faults;
    if (!f) continue;
    const t = log.t;
    data.fault_names.forEach((name, b) => {
      const bit = 1 << b;
      for (let i = 0; i < log.rows; ++i) {
        if (!(f[i] & bit)) continue;
        let j = i;
        while (j + 1 < log.rows && f[j + 1] & bit) ++j;
        out.push({ log: log.index, name, from: t[i], to: j + 1 < log.rows ? t[j + 1] : t[j] });
        i = j;
      }
    });
  }
  return out;
}

// The labels' font, box height and padding (style.css: .guide-label, with a pixel to spare).
const kLabelFont = '11px system-ui, sans-serif';
const kLabelHeight_px = 13;
const kLabelPadding_px = 6;
let measureContext = null;
function textWidth(text) {
  measureContext ??= document.createElement('canvas').getContext('2d');
  measureContext.font = kLabelFont;
  return measureContext.measureText(text).width;
}

// The plotting area in CSS pixels, from uPlot's own box (no layout read).
function plotArea(u) {
  const ratio = uPlot.pxRatio || 1;
  return { W: u.bbox.width / ratio, H: u.bbox.height / ratio };
}

function overlaps(a, b) {
  return a.left < b.left + b.width + 1 && b.left < a.left + a.width + 1 && a.top < b.top + b.height + 1 && b.top < a.top + a.height + 1;
}

// Where a label may stand, in the order tried: by its line's right end (horizontal), beside its
// line in rows from the top (vertical), or around its point (a ring pass), then in rows.
function candidates(kind, x, y, w, h, W) {
  const out = [];
  if (kind === 'h') {
    for (let k = 0; k < 4; ++k) {
      const left = W - 4 - w - k * (w + 12);
      out.push([left, y - h - 1], [left, y + 1]);
    }
    return out;
  }
  if (kind === 'point') out.push([x + 4, y - h - 3], [x - 4 - w, y - h - 3], [x + 4, y + 3], [x - 4 - w, y + 3]);
  for (let row = 0; row < 8; ++row) out.push([x + 3, 1 + row * (h + 1)], [x - 3 - w, 1 + row * (h + 1)]);
  return out;
}

export class Plots {
  // options.timeline: the scrub bar's box, where the zoomed window is marked.
  constructor(container, data, onSeek, options = {}) {
    this.container = container;
    this.data = data;
    this.onSeek = onSeek;
    this.start = Math.min(...data.logs.map((log) => log.t[0]));
    this.end = Math.max(...data.logs.map((log) => log.t[log.rows - 1]));
    this.range = null;  // null: the whole flight
    this.restored = false;  // the choice kept in the browser applied (restoreChoice)
    this.faults = faultWindows(data);
    this.defs = catalogue(data).filter((def) => def.signals.some((signal) => data.logs.some((log) => holds(signal, log))));
    this.plots = [];
    this.width = null;
    this.buildChooser();
    this.list = document.createElement('div');
    this.list.className = 'plot-list';
    container.appendChild(this.list);
    this.width = this.plotWidth();
    if (options.timeline) {
      const track = document.createElement('div');
      track.className = 'zoom-track';
      this.zoomMark = document.createElement('div');
      this.zoomMark.className = 'zoom-window';
      this.zoomMark.title = 'the plots\u2019 time range (double-click a plot: the whole flight)';
      track.appendChild(this.zoomMark);
      options.timeline.appendChild(track);
      this.markTimeline();
    }
    for (const def of this.defs) if (this.chosen.has(def.id)) this.add(def);
    new ResizeObserver(() => this.resize()).observe(container);
    document.addEventListener('keydown', (event) => event.key === 'Escape' && this.range && this.zoom(null));
    const later = window.requestIdleCallback || ((f) => setTimeout(f, 50));
    later(() => this.restored || this.restoreChoice(), { timeout: 1000 });
  }

  // The chooser: every plot the logs can fill, grouped; the defaults plus what the user added
  // and minus what they removed on any page (kept in the browser's storage).
  buildChooser() {
    this.stored = { added: [], removed: [] };
    this.chosen = new Set(this.defs.filter((d) => d.byDefault).map((d) => d.id));
    const box = document.createElement('details');
    box.className = 'chooser';
    const summary = document.createElement('summary');
    box.appendChild(summary);
    this.chooserSummary = summary;
    const groups = new Map();
    for (const def of this.defs) {
      if (!groups.has(def.group)) {
        const g = document.createElement('div');
        g.className = 'chooser-group';
        const name = document.createElement('b');
        name.textContent = def.group;
        g.appendChild(name);
        groups.set(def.group, g);
        box.appendChild(g);
      }
      const label = document.createElement('label');
      label.title = def.title;
      const input = document.createElement('input');
      input.type = 'checkbox';
      input.dataset.choose = def.id;
      input.checked = this.chosen.has(def.id);
      input.addEventListener('change', () => {
        this.choose(def.id, input.checked);
        input.blur();  // space is play/pause again
      });
      label.append(input, document.createTextNode(def.name));
      groups.get(def.group).appendChild(label);
    }
    const reset = document.createElement('button');
    reset.type = 'button';
    reset.className = 'chooser-reset';
    reset.textContent = 'defaults';
    reset.addEventListener('click', () => {
      for (const def of this.defs) this.choose(def.id, !!def.byDefault, false);
      this.store({ added: [], removed: [] });
      for (const input of box.querySelectorAll('input')) input.checked = this.chosen.has(input.dataset.choose);
    });
    box.appendChild(reset);
    this.container.appendChild(box);
    this.updateSummary();
  }

  // The user's choice from the browser's storage, once the page is on screen: its first read
  // on a page waits for the browser's storage process (3 to 50 ms measured here).
  restoreChoice() {
    let saved = {};
    try {
      saved = JSON.parse(localStorage.getItem(kStorageKey) || '{}') || {};
    } catch (e) { /* no storage (a sandboxed viewer) or not ours: the defaults */ }
    const stored = { added: [], removed: [] };
    for (const key of ['added', 'removed']) if (Array.isArray(saved[key])) stored[key] = saved[key].filter((id) => typeof id === 'string');
    this.stored = stored;
    for (const def of this.defs) {
      if (stored.added.includes(def.id)) this.choose(def.id, true, false);
      if (stored.removed.includes(def.id)) this.choose(def.id, false, false);
    }
    this.restored = true;
  }

  updateSummary() {
    this.chooserSummary.textContent = `plots: ${this.chosen.size} of ${this.defs.length} shown (choose) \u00b7 drag along a plot to zoom, double-click or Esc for the whole flight`;
  }

  store(stored) {
    this.stored = stored;
    try {
      localStorage.setItem(kStorageKey, JSON.stringify(stored));
    } catch (e) { /* no storage: the choice lasts this page */ }
  }

  choose(id, on, remember = true) {
    if (remember && !this.restored) this.restoreChoice();  // a choice before the stored one arrived
    const def = this.defs.find((d) => d.id === id);
    if (!def || on === this.chosen.has(id)) return;
    if (on) {
      this.chosen.add(id);
      this.add(def);
    } else {
      this.chosen.delete(id);
      const k = this.plots.findIndex((p) => p.def.id === id);
      this.plots[k].u.destroy();
      this.plots[k].box.remove();
      this.plots.splice(k, 1);
    }
    if (remember) {
      const added = new Set(this.stored.added), removed = new Set(this.stored.removed);
      if (on === !!def.byDefault) added.delete(id), removed.delete(id);
      else if (on) added.add(id);
      else removed.add(id);
      this.store({ added: [...added], removed: [...removed] });
    }
    const input = this.container.querySelector(`.chooser input[data-choose="${id}"]`);
    if (input) input.checked = on;
    this.updateSummary();
  }

  // A plot, in its catalogue place, at the current time range.
  add(def) {
    const order = this.defs.indexOf(def);
    const plot = this.build(def);
    const next = this.plots.findIndex((p) => this.defs.indexOf(p.def) > order);
    if (next < 0) {
      this.list.appendChild(plot.box);
      this.plots.push(plot);
    } else {
      this.list.insertBefore(plot.box, this.plots[next].box);
      this.plots.splice(next, 0, plot);
    }
    plot.u = new uPlot(plot.options, plot.aligned, plot.box);
    delete plot.options;
    delete plot.aligned;
    this.decorate(plot);
    if (this.range) plot.u.setScale('x', this.range);
    this.placeLabels(plot);
    if (this.time != null) this.showTimeOn(plot, this.time);
  }

  build(def) {
    const logs = this.data.logs;
    const series = seriesOf(def, logs);
    // Every log's time on every plot, so that all plots share one x axis.
    const tables = logs.map((log) => [Array.from(log.t), ...series.filter((s) => s.log === log).map((s) => plain(s.values))]);
    const aligned = logs.length === 1 ? tables[0] : uPlot.join(tables);
    const box = document.createElement('section');
    box.className = 'plot';
    box.dataset.plot = def.id;
    const title = document.createElement('h3');
    title.textContent = def.title;
    box.appendChild(title);
    if (def.note) {
      const note = document.createElement('p');
      note.className = 'note';
      note.textContent = def.note;
      box.appendChild(note);
    }
    const guideValues = (def.hlines || []).map((g) => g.value);
    const plot = { def, series, box, aligned, x: aligned[0], labels: [] };
    const font = '11px system-ui, sans-serif', labelFont = '600 11px system-ui, sans-serif';
    plot.options = {
      width: this.width,
      height: def.height || kPlotHeight_px,
      // The legend's marker dashed like its line: which flight a compared series is.
      legend: { live: true, markers: { dash: (u, i) => (u.series[i].dash ? 'dashed' : 'solid') } },
      cursor: {
        drag: { x: true, y: false, setScale: false },  // the selection zooms every plot (setSelect below)
        bind: { dblclick: () => null },                // the double-click is the page's: every plot back
        points: { show: false },
      },
      scales: {
        x: { time: false },
        y: def.log ? { distr: 3 } : {
          range: def.range || ((u, min, max) => {
            let lo = Math.min(min ?? 0, ...guideValues), hi = Math.max(max ?? 1, ...guideValues);
            if (def.floor != null) lo = Math.min(lo, def.floor);
            const pad = (hi - lo) * 0.08 || 1;
            return [def.floor != null && lo >= def.floor ? def.floor : lo - pad, hi + pad];
          }),
        },
      },
      axes: [
        { label: 't (s)', labelSize: 16, labelFont, font, size: 26 },
        { label: def.y, labelSize: 16, labelFont, font, size: 50,
          values: (u, ticks) => ticks.map((v) => (v == null ? '' : Math.abs(v) >= 1e4 ? `${+(v / 1e3).toPrecision(4)}k` : String(+v.toPrecision(4)))) },
      ],
      series: [
        { label: 't', value: fixed(2, 's') },
        ...series.map((s) => ({
          label: s.label,
          stroke: s.stroke,
          width: s.width,
          dash: s.dash || undefined,
          value: fixed(def.digits, def.unit),
          spanGaps: false,
          ...(s.marker ? { paths: () => null, points: { show: true, size: 7, fill: s.stroke, stroke: s.stroke } } : { points: { show: false } }),
        })),
      ],
      hooks: {
        ready: [() => plot.now && this.time != null && this.showTimeOn(plot, this.time)],  // the legend at the current time from the start
        drawClear: [(u) => this.drawFaults(u)],
        draw: [(u) => {
          this.drawGuides(u, def);
          this.placeLabels(plot);
        }],
        setSelect: [(u) => {
          const { left, width } = u.select;
          u.setSelect({ left: 0, top: 0, width: 0, height: 0 }, false);  // the zoom shows it; a jitter leaves no box
          if (width >= kDragMin_px) this.zoom(u.posToVal(left, 'x'), u.posToVal(left + width, 'x'));
        }],
      },
    };
    return plot;
  }

  // The plot's overlay: the current-time line, the labels' layer, a click seeks, a double-click
  // shows the whole flight again.
  decorate(plot) {
    const u = plot.u;
    plot.now = document.createElement('div');
    plot.now.className = 'now-line';
    u.over.appendChild(plot.now);
    plot.layer = document.createElement('div');
    plot.layer.className = 'guide-labels';
    u.over.appendChild(plot.layer);
    const def = plot.def;
    const add = (kind, text, colour, anchor) => {
      if (!text) return;
      const el = document.createElement('span');
      el.className = 'guide-label';
      el.textContent = text;
      el.style.color = colour;
      // Its box from the text's width in the label's font: reading it from the DOM would lay
      // the page out once per plot while it is being built.
      const w = Math.ceil(textWidth(text)) + kLabelPadding_px, h = kLabelHeight_px;
      el.style.width = `${w}px`;
      el.style.height = `${h}px`;
      plot.layer.appendChild(el);
      plot.labels.push({ kind, text, el, anchor, w, h });
    };
    for (const g of def.hlines || []) add('h', g.label, g.colour, () => ({ y: u.valToPos(g.value, 'y') }));
    for (const p of def.passes || []) add('point', p.label, '#1d232a', () => ({ x: u.valToPos(p.time, 'x'), y: u.valToPos(Math.min(p.value, kClearanceTop_m), 'y') }));
    for (const g of def.vlines || []) add('v', g.label, g.colour, () => ({ x: u.valToPos(g.time, 'x') }));
    const many = this.data.logs.length > 1;
    for (const f of this.faults)
      add('v', `fault: ${f.name}${many ? ' (' + this.data.logs[f.log].name + ')' : ''}`, kFaultText, () => {
        const { min, max } = u.scales.x;  // at the window's start, or the plot's left edge inside it
        return { x: f.to < min || f.from > max ? -1 : u.valToPos(Math.max(f.from, min), 'x') };
      });
    let downX = null;
    u.over.addEventListener('mousedown', (event) => {
      downX = event.clientX;
      event.preventDefault();
    });
    u.over.addEventListener('mouseup', (event) => {
      if (downX !== null && Math.abs(event.clientX - downX) < kDragMin_px) {
        const rect = u.over.getBoundingClientRect();
        this.onSeek(u.posToVal(Math.min(Math.max(event.clientX - rect.left, 0), rect.width), 'x'));
      }
      downX = null;
    });
    u.over.addEventListener('dblclick', () => this.zoom(null));
    u.over.addEventListener('mouseleave', () => this.showTime(this.time ?? this.start));
  }

  drawFaults(u) {
    if (!this.faults.length) return;
    const ctx = u.ctx;
    const { left, top, width, height } = u.bbox;
    ctx.save();
    ctx.fillStyle = kFaultFill;
    for (const f of this.faults) {
      const a = Math.max(u.valToPos(f.from, 'x', true), left), b = Math.min(u.valToPos(f.to, 'x', true), left + width);
      if (b > a) ctx.fillRect(a, top, b - a, height);
    }
    ctx.restore();
  }

  drawGuides(u, def) {
    const ctx = u.ctx;
    const { left, top, width, height } = u.bbox;
    const ratio = uPlot.pxRatio || 1;
    ctx.save();
    ctx.lineWidth = ratio;
    for (const g of def.hlines || []) {
      const y = u.valToPos(g.value, 'y', true);
      if (y < top || y > top + height) continue;
      ctx.strokeStyle = g.colour;
      ctx.setLineDash([6 * ratio, 4 * ratio]);
      ctx.beginPath();
      ctx.moveTo(left, y);
      ctx.lineTo(left + width, y);
      ctx.stroke();
    }
    for (const g of def.vlines || []) {
      const x = u.valToPos(g.time, 'x', true);
      if (x < left || x > left + width) continue;
      ctx.strokeStyle = g.colour;
      ctx.setLineDash([3 * ratio, 3 * ratio]);
      ctx.beginPath();
      ctx.moveTo(x, top);
      ctx.lineTo(x, top + height);
      ctx.stroke();
    }
    ctx.setLineDash([]);
    for (const p of def.passes || []) {
      const x = u.valToPos(p.time, 'x', true), y = u.valToPos(Math.min(p.value, kClearanceTop_m), 'y', true);
      if (x < left || x > left + width) continue;
      ctx.fillStyle = p.colour;
      ctx.beginPath();
      ctx.arc(x, y, 3.5 * ratio, 0, 2 * Math.PI);
      ctx.fill();
    }
    ctx.restore();
  }

  // Each label where it overlaps no other (greedy, in the order hlines, passes, vlines,
  // faults); one with no free place is hidden, its line or point still drawn.
  placeLabels(plot) {
    if (!plot.layer) return;
    const { W, H } = plotArea(plot.u);
    const placed = [];
    for (const label of plot.labels) {
      const el = label.el;
      const a = label.anchor();
      let spot = null;
      const inView = label.kind === 'h' ? a.y >= 0 && a.y <= H : a.x >= 0 && a.x <= W;
      if (inView)
        for (const [left, top] of candidates(label.kind, a.x, a.y, label.w, label.h, W)) {
          const r = { left, top, width: label.w, height: label.h };
          if (left < 0 || top < 0 || left + label.w > W || top + label.h > H) continue;
          if (placed.some((p) => overlaps(p, r))) continue;
          spot = r;
          break;
        }
      label.visible = !!spot;
      if (!spot) {
        el.style.display = 'none';
        continue;
      }
      placed.push(spot);
      el.style.display = '';
      el.style.left = `${spot.left}px`;
      el.style.top = `${spot.top}px`;
    }
  }

  // One time range on every plot and on the timeline; null: the whole flight.
  zoom(min, max) {
    if (min == null || !(max > min)) this.range = null;
    else this.range = { min: Math.max(min, this.start), max: Math.min(max, this.end) };
    const range = this.range || { min: this.start, max: this.end };
    for (const plot of this.plots) plot.u.setScale('x', range);
    this.markTimeline();
    this.showTime(this.time ?? this.start);
  }

  markTimeline() {
    if (!this.zoomMark) return;
    const span = Math.max(this.end - this.start, 1e-9);
    const r = this.range;
    this.zoomMark.style.display = r ? '' : 'none';
    if (r) {
      this.zoomMark.style.left = `${((r.min - this.start) / span) * 100}%`;
      this.zoomMark.style.width = `${((r.max - r.min) / span) * 100}%`;
    }
  }

  plotWidth() {
    return Math.max(240, this.container.clientWidth - 24);
  }

  resize() {
    const width = this.plotWidth();
    if (width === this.width) return;  // the observer's first call: the plots were built at this width
    this.width = width;
    for (const plot of this.plots) plot.u.setSize({ width, height: plot.def.height || kPlotHeight_px });
    this.showTime(this.time ?? this.start);
  }

  showTimeOn(plot, time) {
    const x = plot.x;
    let lo = 0, hi = x.length - 1;
    while (hi - lo > 1) {
      const mid = (lo + hi) >> 1;
      if (x[mid] <= time + 1e-9) lo = mid;
      else hi = mid;
    }
    const idx = x[hi] <= time + 1e-9 ? hi : lo;
    const left = plot.u.valToPos(time, 'x');
    plot.now.style.display = left >= 0 && left <= plotArea(plot.u).W ? '' : 'none';  // outside the zoomed range
    plot.now.style.left = `${left}px`;
    plot.u.setLegend({ idx });
  }

  // The current time on every plot: the vertical line, and the legend's values there.
  showTime(time) {
    this.time = time;
    for (const plot of this.plots) this.showTimeOn(plot, time);
  }

  // A drawn series' values (k: its index in info().series), for the tests.
  values(id, k) {
    const plot = this.plots.find((p) => p.def.id === id);
    return plot ? Array.from(plot.u.data[k + 1], (v) => (v == null ? null : v)) : null;
  }

  info() {
    return this.plots.map((plot) => ({
      id: plot.def.id,
      title: plot.def.title,
      xLength: plot.x.length,
      xRange: [plot.u.scales.x.min, plot.u.scales.x.max],
      yRange: [plot.u.scales.y.min, plot.u.scales.y.max],
      axisLabels: plot.u.axes.map((a) => a.label),
      note: plot.def.note || '',
      hlines: (plot.def.hlines || []).map((g) => g.value),
      vlines: (plot.def.vlines || []).map((g) => ({ time: g.time, label: g.label || g.passLabel })),
      passes: (plot.def.passes || []).map((p) => ({ time: p.time, value: p.value, label: p.label })),
      faults: this.faults.map((f) => ({ ...f })),
      labels: plot.labels.map((l) => ({ text: l.text, visible: !!l.visible })),
      series: plot.series.map((s, k) => ({
        key: s.key, label: s.label, log: s.log.index, points: finiteCount(plot.u.data[k + 1]), marker: s.marker,
        stroke: s.stroke, dash: plot.u.series[k + 1].dash || null,
      })),
    }));
  }

  // What the chooser offers.
  offered() {
    return this.defs.map((d) => ({ id: d.id, group: d.group, name: d.name, shown: this.chosen.has(d.id), byDefault: !!d.byDefault, restored: this.restored }));
  }
}
