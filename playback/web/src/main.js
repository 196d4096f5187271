// coni playback: one flight (or several of one reference) in 3D, on a timeline and in plots.
// The generator (playback/src/page.cpp) embeds the data as JSON in #coni-data.
import 'uplot/dist/uPlot.min.css';
import './style.css';
import { indexAt, loadData } from './data.js';
import { buildHeader } from './header.js';
import { Plots } from './plots.js';
import { View3D, webglSupport } from './view3d.js';

const kSpeeds = [0.1, 0.25, 0.5, 1, 2, 4];

function el(tag, attributes = {}, text) {
  const e = document.createElement(tag);
  for (const [k, v] of Object.entries(attributes)) e.setAttribute(k, v);
  if (text != null) e.textContent = text;
  return e;
}

function main() {
  performance.mark('coni:start');
  const data = loadData(document.getElementById('coni-data').textContent);
  performance.mark('coni:data');
  const logs = data.logs;
  const primary = logs[0];
  const start = Math.min(...logs.map((log) => log.t[0]));
  const end = Math.max(...logs.map((log) => log.t[log.rows - 1]));

  const header = el('header', { id: 'header' });
  const mainArea = el('main', { id: 'main' });
  const viewBox = el('div', { id: 'view3d' });
  const viewLabel = el('div', { class: 'view-label' });
  const readout = el('div', { id: 'readout' });
  const plotsBox = el('div', { id: 'plots' });
  mainArea.append(viewBox, plotsBox);
  viewBox.append(viewLabel, readout);

  const bar = el('footer', { id: 'timeline' });
  const play = el('button', { id: 'play', title: 'play / pause (space)' }, '\u25b6');
  const speed = el('select', { id: 'speed', title: 'playback speed' });
  for (const s of kSpeeds) speed.appendChild(el('option', { value: String(s) }, `\u00d7${s}`));
  speed.value = '1';
  const scrubBox = el('div', { class: 'scrub' });
  const scrub = el('input', { id: 'scrub', type: 'range', min: String(start), max: String(end), step: 'any', value: String(start) });
  const ticks = el('div', { class: 'ticks' });
  scrubBox.append(scrub, ticks);
  const clock = el('span', { id: 'clock' });
  const viewN = el('button', { id: 'view-N', class: 'toggle', title: 'the target\u2019s frame N: the vehicle stands still, as the controller sees it' }, 'frame N');
  const viewW = el('button', { id: 'view-W', class: 'toggle', title: 'the world frame W: the vehicle drives, the quadrotor follows' }, 'frame W');
  const follow = el('select', { id: 'follow', title: 'follow camera' });
  for (const [value, text] of [['vehicle', 'follow the vehicle'], ['quadrotor', 'follow the quadrotor'], ['off', 'camera fixed']])
    follow.appendChild(el('option', { value }, text));
  const reset = el('button', { id: 'reset-camera', title: 'frame the vehicle and the quadrotor again' }, 'reset view');
  const marker = el('button', { id: 'marker', class: 'toggle active', title: 'a ring of constant size on screen around each quadrotor (its body is drawn to scale)' }, 'marker');
  bar.append(play, speed, scrubBox, clock, viewN, viewW, follow, reset, marker);
  document.body.append(header, mainArea, bar);
  buildHeader(header, data);

  // Ring passes and touchdowns on the scrub bar.
  for (const log of logs) {
    const marks = [];
    if (log.clearance) for (const ring of log.clearance.rings) for (const p of ring.passes) marks.push([p.time_s, `${ring.name}: ${p.clearance_m.toFixed(3)} m`]);
    if (log.run && log.run.touchdown && log.run.touchdown.reached) marks.push([log.run.touchdown.time_s, 'touchdown']);
    for (const [time, text] of marks) {
      const tick = el('span', { class: 'tick', title: `${log.name}: ${text} at ${time.toFixed(2)} s` });
      tick.style.left = `${((time - start) / Math.max(end - start, 1e-9)) * 100}%`;
      tick.style.background = log.colour;
      ticks.appendChild(tick);
    }
  }

  performance.mark('coni:header');
  let view3d = null;
  const support = webglSupport();
  if (support) {
    view3d = new View3D(viewBox, data, support);
    performance.mark('coni:view');
  } else {
    viewBox.appendChild(el('p', { class: 'no-webgl' }, 'This browser has no WebGL 2: the 3D view is off; the timeline and the plots work.'));
  }
  // A real flight's log has no world truth: frame W cannot be drawn, and says so.
  const worldAvailable = logs.every((log) => log.truth);
  const truthless = logs.filter((log) => !log.truth).map((log) => log.name);
  const kNoWorld = `no world truth in ${logs.length > 1 ? truthless.join(', ') : 'this log'}: frame W needs the simulator\u2019s ` +
    `target_w_* and quad_w_*; the quadrotor is drawn at its estimate`;
  if (!worldAvailable) {
    viewW.disabled = true;
    viewW.title = kNoWorld;
  }

  const state = { time: start, playing: false, speed: 1, view: 'N', indices: logs.map(() => 0) };
  const plots = new Plots(plotsBox, data, (time) => seek(time, true), { timeline: scrubBox });
  performance.mark('coni:plots');

  function formatReadout() {
    readout.textContent = '';
    for (const log of logs) {
      const i = state.indices[log.index], c = log.c;
      const line = el('div', { class: 'readout-line' });
      const swatch = el('span', { class: 'swatch' });
      swatch.style.background = log.colour;
      const status = data.status_names[c.solver_status[i]] || '?';
      const eTrue = c.e_true ? `, e_true ${c.e_true[i].toFixed(3)} m` : '';
      const ended = state.time > log.t[log.rows - 1] + 1e-9 ? ` (ended at ${log.t[log.rows - 1].toFixed(2)} s)` : '';
      // A NaN estimate or measurement is one the reader took only under the estimate_nan fault
      // the log records; a NaN e with both finite is coni onboard's row without a step.
      const noEstimate = !Number.isFinite(c.rel_est_px[i]);
      const noMeasurement = !!c.meas_px && !Number.isFinite(c.meas_px[i]);
      const e = Number.isFinite(c.e[i]) ? c.e[i].toFixed(3) + ' m'
        : noEstimate || noMeasurement ? '- (no measurement: the estimate_nan fault)' : '- (no step)';
      line.append(swatch, document.createTextNode(
        `${logs.length > 1 ? log.name + ': ' : ''}${noEstimate ? 'no estimate (x0 NaN under the estimate_nan fault), ' : ''}e ${e}${eTrue}, ` +
        `T ${c.cmd_thrust_mps2[i].toFixed(2)} m/s\u00b2, ${status} (sqp ${c.sqp_iterations[i]}, qp ${c.qp_iterations[i]}), ` +
        `${c.solver_time_us[i].toFixed(0)} \u00b5s${ended}`));
      if (c.solver_fallback[i] > 0) line.appendChild(el('b', { class: 'fallback' }, ' fallback'));
      readout.appendChild(line);
    }
  }

  function apply() {
    state.indices = logs.map((log) => indexAt(log, state.time));
    if (view3d) view3d.update(state.indices);
    plots.showTime(state.time);
    scrub.value = String(state.time);
    const step = state.indices[0];
    clock.textContent = `t ${state.time.toFixed(2)} s / ${end.toFixed(2)} s \u00b7 step ${step + 1} of ${primary.rows}`;
    formatReadout();
  }

  // A seek lands on a row of the first log (so the pose shown is a logged one).
  function seek(time, snap) {
    time = Math.min(Math.max(time, start), end);
    if (snap && time <= primary.t[primary.rows - 1]) time = primary.t[indexAt(primary, time)];
    state.time = time;
    apply();
  }

  function step(direction) {
    pause();
    const i = indexAt(primary, state.time);
    if (state.time > primary.t[primary.rows - 1] + 1e-9 || (direction > 0 && i === primary.rows - 1))
      seek(state.time + direction * primary.period, false);  // past the first log's end: by its control step
    else seek(primary.t[Math.min(Math.max(i + direction, 0), primary.rows - 1)], false);
  }

  let last = null;
  function frame(now) {
    if (!state.playing) return;
    if (last !== null) {
      state.time += ((now - last) / 1000) * state.speed;
      if (state.time >= end) {
        state.time = end;
        pause();
      }
      apply();
    }
    last = now;
    if (state.playing) requestAnimationFrame(frame);
  }
  function resume() {
    if (state.playing) return;
    if (state.time >= end) state.time = start;
    state.playing = true;
    play.textContent = '\u275a\u275a';
    last = null;
    requestAnimationFrame(frame);
  }
  function pause() {
    state.playing = false;
    play.textContent = '\u25b6';
  }
  function toggle() {
    if (state.playing) pause();
    else resume();
  }

  function setView(view) {
    if (view === 'W' && !worldAvailable) return;
    state.view = view;
    viewN.classList.toggle('active', view === 'N');
    viewW.classList.toggle('active', view === 'W');
    viewLabel.textContent = view === 'N' ? 'frame N: the vehicle stands still, as the controller sees it' +
      (worldAvailable ? '' : ' \u00b7 ' + kNoWorld)
      : 'frame W: the world; the vehicle drives, the quadrotor follows';
    if (view3d) view3d.setView(view);
    apply();
  }

  play.addEventListener('click', () => {
    toggle();
    play.blur();
  });
  speed.addEventListener('change', () => {
    state.speed = Number(speed.value);
    speed.blur();
  });
  scrub.addEventListener('input', () => seek(Number(scrub.value), true));
  viewN.addEventListener('click', () => setView('N'));
  viewW.addEventListener('click', () => setView('W'));
  follow.addEventListener('change', () => {
    if (view3d) view3d.setFollow(follow.value);
    follow.blur();
  });
  reset.addEventListener('click', () => {
    if (view3d) view3d.resetCamera();
  });
  marker.addEventListener('click', () => {
    marker.classList.toggle('active');
    if (view3d) view3d.setMarkers(marker.classList.contains('active'));
    marker.blur();
  });
  document.addEventListener('keydown', (event) => {
    if (event.target instanceof HTMLSelectElement) return;
    if (event.key === ' ') {
      event.preventDefault();
      if (!event.repeat) toggle();
    } else if (event.key === 'ArrowRight' || event.key === 'ArrowLeft') {
      event.preventDefault();
      step(event.key === 'ArrowRight' ? 1 : -1);
    }
  }, true);
  document.addEventListener('keyup', (event) => {
    if (event.key === ' ' && !(event.target instanceof HTMLSelectElement)) event.preventDefault();  // no button click
  }, true);

  setView('N');
  seek(start, true);

  // What is drawn, for the browser tests and for anyone scripting the page.
  window.coniPlayback = {
    ready: true,
    readyTime_ms: performance.now(),
    rows: logs.map((log) => log.rows),
    time: () => state.time,
    indices: () => state.indices.slice(),
    playing: () => state.playing,
    speed: () => state.speed,
    view: () => state.view,
    webgl: !!view3d,
    seek: (time) => seek(time, true),
    quadrotorPose: (k = 0) => view3d && view3d.poseOf(view3d.tracks[k].quad),
    quadrotorParts: (k = 0) => view3d && view3d.tracks[k].quad.children.map((c) => c.name || c.type),
    // The estimate's cross in the view: hidden (visible false) on a row whose estimate is NaN.
    estimateMarker: (k = 0) => view3d && { visible: view3d.tracks[k].estimateMarker.visible, ...view3d.poseOf(view3d.tracks[k].estimateMarker) },
    framePose: () => view3d && view3d.poseOf(view3d.frameN),
    sceneObjects: () => view3d ? view3d.sceneObjects.map((o) => ({ name: o.name, kind: o.userData.kind, ...view3d.poseOf(o) })) : [],
    pathPoints: (k = 0) => view3d && Object.fromEntries(Object.entries(view3d.tracks[k].lines[state.view]).map(([n, l]) => [n, l.geometry.drawRange.count])),
    plots: () => plots.info(),
    plotValues: (id, k) => plots.values(id, k),
    offeredPlots: () => plots.offered(),
    zoom: (min, max) => plots.zoom(min, max),
    framesRendered: () => (view3d ? view3d.frames : 0),
    worldAvailable,
    markers: () => !!view3d && view3d.markers,
    // Where the page's camera shows the vehicle (N's origin) and each quadrotor, in normalised
    // device coordinates: in the view when x, y and z are within [-1, 1].
    projected: () => view3d && {
      vehicle: view3d.project(view3d.poseOf(view3d.frameN).position),
      quadrotors: view3d.tracks.map((track) => view3d.project(view3d.poseOf(track.quad).position)),
    },
    project: (position) => view3d && view3d.project(position),  // a point of the current view's frame
    readPixels: () => view3d && view3d.readPixels(),
  };
  performance.mark('coni:ready');
  // The first frame on screen after the page's code ran: from then on it answers input.
  requestAnimationFrame(() => requestAnimationFrame(() => {
    window.coniPlayback.firstFrame_ms = performance.now();
    performance.mark('coni:first-frame');
  }));
  document.body.dataset.ready = 'true';
}

main();
