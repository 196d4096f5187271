// The header: each flight's inputs and metrics from its log's '# run:' line (the object that
// `coni fly --json` prints), and in compare mode the inputs that differ between the flights,
// beside the flights so that the table is in view without scrolling.
import { kFlightDashes } from './plots.js';

function el(tag, className, text) {
  const e = document.createElement(tag);
  if (className) e.className = className;
  if (text != null) e.textContent = text;
  return e;
}

function show(v) {
  if (v === null || v === undefined) return 'none';  // JSON null: does not apply
  if (typeof v === 'number') return Number.isInteger(v) ? String(v) : String(+v.toPrecision(4));
  if (Array.isArray(v)) return '[' + v.map(show).join(', ') + ']';
  if (typeof v === 'object') return Object.entries(v).map(([k, x]) => `${k} ${x && typeof x === 'object' && !Array.isArray(x) ? '(' + show(x) + ')' : show(x)}`).join(', ');
  return String(v);
}

// A value and its unit; null (the motion does not use it) as 'none', without one.
function withUnit(v, unit) {
  return v === null || v === undefined ? show(v) : show(v) + ' ' + unit;
}

function flatten(object, prefix, out) {
  for (const [key, value] of Object.entries(object || {})) {
    const name = prefix ? prefix + '.' + key : key;
    if (value && typeof value === 'object' && !Array.isArray(value)) flatten(value, name, out);
    else out[name] = show(value);
  }
  return out;
}

// A key's value shown (by `format`), or undefined when the object has no such key: a fact the
// log does not describe (coni onboard's run line has no motion, coni fly's no links) is left
// out, never shown as 'none'; 'none' is a JSON null, a value that does not apply.
function given(object, key, format = show) {
  return object && key in object ? format(object[key]) : undefined;
}

// A distribution {count, median, p99, max} in microseconds.
function distribution(d) {
  return d && typeof d === 'object' ? `median ${show(d.median)} \u00b5s, p99 ${show(d.p99)} \u00b5s, max ${show(d.max)} \u00b5s` : show(d);
}

// Every top-level key of coni fly's run line (sim/src/run_report.cpp) and of coni onboard's
// (cli/onboard_command.cpp) that the header labels (or leaves to the details); any other is a
// newer coni's, shown raw and marked so.
const kKnownMetrics = new Set(['inputs', 'outcome', 'start_N_m', 'steps', 'estimate_steps', 'mean_error_m', 'max_error_m',
  'mean_true_error_m', 'max_true_error_m', 'mean_x0_error_m', 'max_x0_error_m', 'solver_time_us', 'onboard_time_us',
  'status_counts', 'fallbacks', 'mean_command_delay_s', 'touchdown', 'estimator', 'faults',
  // coni onboard's report (docs/onboard-runtime.md): shown below, or in the details only (the
  // frames, refusals and clocks of each link and sender).
  'exit_code', 'duration_s', 'transitions', 'statustexts', 'tracking_start_s', 'frames', 'refused', 'accepted', 'links', 'clocks',
  'overruns', 'setpoints_sent', 'heartbeats_sent', 'commands_sent', 'statustexts_sent', 'send_failures', 'latency_us',
  'cpu_per_period_us', 'step_time_us', 'records_dropped', 'tracking_steps', 'realtime']);

// What the controller modelled of the vehicle, and whether it is the one flown.
function modelSummary(inputs) {
  const model = inputs.controller_model;
  if (!model) return undefined;
  const drag = Array.isArray(model.rotor_drag_B_per_s) && model.rotor_drag_B_per_s.some((k) => k > 0)
    ? `${show(model.rotor_drag_B_per_s)} 1/s` : 'off';
  return (model.is_flown_vehicle ? 'the flown vehicle' : `'${show(model.vehicle)}' (a deliberate model error)`) + `; drag model ${drag}`;
}

// The estimator's counts as a user reads them (null: the controller flew without it).
function estimatorSummary(e) {
  if (!e) return 'off';
  const parts = [`${show(e.estimator_steps)} steps on it`, `measurements ${show(e.measurements_accepted)} accepted, ${show(e.measurements_rejected)} rejected`];
  if (e.outliers_arrived) parts.push(`${show(e.outliers_arrived)} injected outliers arrived`);
  parts.push(`resets ${show(e.resets)}` + (e.resets ? ` (last: ${show(e.last_reset)})` : ''));
  if (e.specific_force_bias_N_mps2) parts.push(`bias at the end ${show(e.specific_force_bias_N_mps2)} m/s\u00b2`);
  return parts.join('; ');
}

function facts(list, pairs) {
  for (const [name, value, className] of pairs) {
    if (value === undefined) continue;
    const item = el('span', 'fact' + (className ? ' ' + className : ''));
    item.append(el('b', null, name + ' '), document.createTextNode(value));
    list.appendChild(item);
  }
}

// The flight's line in the plots (compare: dash by flight, colour by signal) as a small sample.
function dashSample(index) {
  const ns = 'http://www.w3.org/2000/svg';
  const svg = document.createElementNS(ns, 'svg');
  svg.setAttribute('width', '34');
  svg.setAttribute('height', '8');
  svg.setAttribute('class', 'dash-sample');
  const line = document.createElementNS(ns, 'line');
  for (const [k, v] of [['x1', 1], ['y1', 4], ['x2', 33], ['y2', 4], ['stroke', '#39414b'], ['stroke-width', 1.5]]) line.setAttribute(k, String(v));
  const dash = kFlightDashes[index % kFlightDashes.length];
  if (dash) line.setAttribute('stroke-dasharray', dash.join(' '));
  svg.appendChild(line);
  const title = document.createElementNS(ns, 'title');
  title.textContent = 'this flight\u2019s line in the plots';
  svg.appendChild(title);
  return svg;
}

function m(v, digits = 4) {
  return v == null ? 'null' : v.toFixed(digits) + ' m';
}

export function buildHeader(header, data) {
  const root = el('div', 'flights');
  header.appendChild(root);
  const title = el('h1', null, 'coni playback');
  const reference = data.logs[0].run && data.logs[0].run.inputs ? data.logs[0].run.inputs.reference_name : null;
  title.appendChild(el('span', 'subtitle', ' ' + [reference || (data.reference && data.reference.name) || '',
    data.scene ? 'scene ' + data.scene.name : ''].filter(Boolean).join(' \u00b7 ')));
  root.appendChild(title);
  for (const log of data.logs) {
    const card = el('div', 'log-card');
    card.dataset.log = log.index;
    const name = el('div', 'log-name');
    const swatch = el('span', 'swatch');
    swatch.style.background = log.colour;
    name.append(swatch);
    if (data.logs.length > 1) name.append(dashSample(log.index));
    name.append(el('span', null, log.name));
    card.appendChild(name);
    const run = log.run;
    const inputs = el('div', 'facts');
    const metrics = el('div', 'facts');
    if (!run) {
      inputs.appendChild(el('span', 'fact', 'no # run: line in this log: inputs and metrics unknown'));
    } else {
      const i = run.inputs || {};
      const c = i.controller || {};
      facts(inputs, [
        ['scheme', given(i, 'scheme')],
        ...(i.scheme === 'fixed-point' ? [['point', given(i, 'point_N_m')]] : [['reference', given(i, 'reference')]]),
        ['motion', given(i, 'motion')], ['v', given(i, 'v_mps', (v) => withUnit(v, 'm/s'))],
        ['\u03c9', given(i, 'omega_radps', (v) => withUnit(v, 'rad/s'))],
        ['seed', given(i, 'seed')], ['profile', given(i, 'profile')], ['scene', given(i, 'scene')],
        ['duration', given(i, 'duration_s', (v) => withUnit(v, 's'))],
        ['links', given(i, 'links', (v) => (Array.isArray(v) ? v.join(', ') : show(v)))],
        ['arm', given(i, 'arm', (v) => (v ? 'by coni' : 'by a pilot'))],
        ['solver', given(c, 'solver')], ['horizon', 'horizon_s' in c ? show(c.horizon_s) + ' s / ' + show(c.step_s) + ' s' : undefined],
        ['controller', given(i, 'controller_preset')],
        ['estimator', c.estimator ? (c.estimator.enabled ? 'on' : 'off') : undefined],
        ['beta', c.beta ? show(c.beta.source) : undefined],
        ['feed-forward', given(c, 'feedforward')],
        ['|v_z| bound', c.vz_bound ? (c.vz_bound.enabled ? `${show(c.vz_bound.max_mps)} m/s` : 'off') : undefined],
        // coni fly's vehicle is the description in full, coni onboard's its name or file.
        ['vehicle', i.vehicle && typeof i.vehicle === 'object' ? show(i.vehicle.name) : given(i, 'vehicle')],
        ['hover throttle', given(i, 'hover_throttle')],
        ['controller models', modelSummary(i), i.controller_model && !i.controller_model.is_flown_vehicle ? 'warn' : ''],
      ]);
      const failed = run.mean_error_m > 0.30;
      const counts = Object.entries(run.status_counts || {}).filter(([, n]) => n > 0).map(([s, n]) => `${s} ${n}`).join(', ');
      const outcome = run.outcome;
      // coni fly's outcome says its reason (and the object hit), coni onboard's its abort reason.
      const abort = outcome && outcome.abort_reason;
      facts(metrics, [
        ['outcome', outcome ? `${show(outcome.status)}${outcome.succeeded ? '' : ' (failed)'}` +
          ('reason' in outcome ? `: ${show(outcome.reason)}` : abort ? `: ${abort}` : '') +
          (outcome.object ? ` (${show(outcome.object)})` : '') + ` at ${show(outcome.time_s)} s` : undefined,
        outcome && !outcome.succeeded ? 'bad' : ''],
        ['abort reason', abort ? show(abort) : undefined, 'bad'],
        ['phases', Array.isArray(run.transitions) && run.transitions.length
          ? run.transitions.map((t) => `${t.to} at ${show(t.t_s)} s`).join(', ') : undefined],
        ['start', given(run, 'start_N_m', (v) => withUnit(v, 'm in N'))],
        ['steps', given(run, 'steps')],
        // The steps e is averaged over: from the first measurement that arrived (null: none did).
        ['steps with e', given(run, 'estimate_steps', (v) => (v === null ? 'none: no measurement arrived' : show(v)))],
        ['overruns', given(run, 'overruns'), run.overruns > 0 ? 'warn' : ''],
        ['mean e', given(run, 'mean_error_m', (v) => m(v) + (failed ? ' (failed: above 0.30 m)' : '')), failed ? 'bad' : ''],
        ['max e', given(run, 'max_error_m', m)], ['mean e_true', given(run, 'mean_true_error_m', m)],
        ['max e_true', given(run, 'max_true_error_m', m)],
        ["controller's x0 error", given(run, 'mean_x0_error_m', m)],
        ['onboard time', run.onboard_time_us ? `period median ${show(run.onboard_time_us.period.median)} \u00b5s (inputs ` +
          `${show(run.onboard_time_us.input.median)}, step ${show(run.onboard_time_us.step.median)}), p99 ` +
          `${show(run.onboard_time_us.period.p99)} \u00b5s` : undefined],
        ['latency', given(run, 'latency_us', distribution)],
        ['controller step', given(run, 'step_time_us', distribution)],
        ['CPU per period', given(run, 'cpu_per_period_us', distribution)],
        ['solver', given(run, 'solver_time_us', distribution)],
        ['status', 'status_counts' in run ? counts : undefined], ['fallbacks', given(run, 'fallbacks'), run.fallbacks > 0 ? 'warn' : ''],
        ['mean command delay', given(run, 'mean_command_delay_s', (v) => (typeof v === 'number' ? `${show(v * 1e3)} ms` : show(v)))],
        ['touchdown', run.touchdown ? (run.touchdown.reached
          ? `at ${run.touchdown.time_s.toFixed(2)} s, ${m(run.touchdown.position_error_m)} off centre, ${run.touchdown.relative_speed_mps.toFixed(3)} m/s` +
            (run.touchdown.on_pad === false ? ', off the pad' : '')
          : 'NOT reached') : undefined, run.touchdown && !(run.touchdown.reached && run.touchdown.on_pad !== false) ? 'bad' : ''],
        ['estimator', 'estimator' in run ? estimatorSummary(run.estimator) : undefined],
        ['faults', 'faults' in run ? show(run.faults) : undefined, run.faults ? 'warn' : ''],
        ['link traffic', Array.isArray(run.links) && run.links.length
          ? run.links.map((l) => `${l.url}: ${show(l.bytes_in)} B in, ${show(l.bytes_out)} B out`).join('; ') : undefined],
        ['setpoints sent', given(run, 'setpoints_sent')],
        ['records dropped', given(run, 'records_dropped'), run.records_dropped > 0 ? 'warn' : ''],
      ]);
      // Keys this page does not know yet (a newer coni's) are shown as they are, marked unknown.
      facts(metrics, Object.entries(run).filter(([k]) => !kKnownMetrics.has(k)).map(([k, v]) => [k, show(v), 'unknown']));
    }
    if (log.clearance) {
      const cl = log.clearance;
      const crossed = cl.rings.map((r) => `${r.name} ${r.passes.length}\u00d7`).join(', ');
      // The verdict is coni check's (cl.failures): a landing comes closer to the pad, and to
      // what it stands on, than any margin, and its touchdown is no contact.
      facts(metrics, [
        ['least clearance', `${m(cl.min_clearance_m, 3)} (${cl.closest_object} at ${cl.closest_time_s.toFixed(2)} s)`],
        ['ring passes', crossed], ['contacts', cl.contacts.length ? cl.contacts.map((c) => c.object).join(', ') : 'none',
          cl.contacts.length ? 'bad' : ''],
        ['touchdown on', cl.touchdown ? `${cl.touchdown.object} at ${cl.touchdown.time_s.toFixed(2)} s` : undefined],
        ['scene', cl.failures.length ? 'FAILED: ' + cl.failures.join('; ') : 'passed', cl.failures.length ? 'bad' : ''],
      ]);
    }
    card.append(inputs, metrics);
    if (run) {
      const details = el('details');
      details.append(el('summary', null, 'every input (simulator and controller configs) and metric'), el('pre', null, JSON.stringify(run, null, 1)));
      card.appendChild(details);
    }
    root.appendChild(card);
  }
  // Compare: what differs between the flights.
  const runs = data.logs.filter((log) => log.run);
  if (runs.length > 1) {
    const flat = runs.map((log) => flatten(log.run.inputs, '', {}));
    const keys = [...new Set(flat.flatMap((f) => Object.keys(f)))].filter((k) => new Set(flat.map((f) => f[k])).size > 1);
    const table = el('table', 'differs');
    const head = el('tr');
    head.appendChild(el('th', null, keys.length ? 'inputs that differ' : 'the flights\u2019 inputs are the same'));
    for (const log of runs) {
      const th = el('th', null, log.name);
      th.style.color = log.colour;
      head.appendChild(th);
    }
    table.appendChild(head);
    for (const key of keys) {
      const row = el('tr');
      row.appendChild(el('td', null, key));
      for (const f of flat) row.appendChild(el('td', null, f[key] ?? '-'));
      table.appendChild(row);
    }
    const box = el('div', 'differs-box');
    box.appendChild(table);
    header.appendChild(box);
  }
}
