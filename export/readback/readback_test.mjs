// coni export read back by an independent reader, @mcap/core (Foxglove's own MCAP library):
// a short landing flown through a scene, exported, and its file checked against the log (the
// schemas by name with their fields, the channels, the message counts, the values, the log
// times), then the same log without its truth group (a real flight's) and the refusals.
// Usage: node readback_test.mjs CONI SPECS_DIR
import { execFileSync, spawnSync } from 'node:child_process';
import fs from 'node:fs';
import os from 'node:os';
import path from 'node:path';
import zlib from 'node:zlib';
import { McapIndexedReader, McapStreamReader } from '@mcap/core';

const [coni, specs] = process.argv.slice(2);
const work = fs.mkdtempSync(path.join(os.tmpdir(), 'coni-mcap-'));
let failures = 0;
const fail = (what) => { console.log('FAIL: ' + what); ++failures; };
const check = (ok, what) => { if (!ok) fail(what); };

function run(args, expected = 0) {
  const r = spawnSync(coni, args, { encoding: 'utf8' });
  if (r.status !== expected) fail(`coni ${args.join(' ')}: exit ${r.status}, expected ${expected}: ${r.stderr.trim()}`);
  return r;
}

// --- The flight: the shipped landing from 1.5 m out, over a slowly circling target, with a
// scene of the vehicle, its pad, a post and a ring beside the path (not required).
const reference = path.join(work, 'landing.csv');
run(['author', path.join(specs, 'landing.yaml'), '--set', 'start.position=[-1.5,0,1.5]', '-o', reference]);
const scene = path.join(work, 'scene.yaml');
fs.writeFileSync(scene, `name: export-test
rings:
  - {name: front, centre_N_m: [1.3, 0.0, 1.0], normal_N: [1, 0, 0], required: false}
boxes:
  - {name: vehicle, centre_N_m: [0.0, 0.0, -0.2], size_m: [1.0, 0.7, 0.4]}
  - {name: pad, centre_N_m: [0.0, 0.0, 0.005], size_m: [0.5, 0.5, 0.01], landing_target: true}
  - {name: front post, centre_N_m: [1.3, 0.0, 0.185], size_m: [0.03, 0.03, 1.17]}
`);
const log = path.join(work, 'flight.csv');
run(['fly', '--ref', reference, '--motion', 'circle', '--v', '0.5', '--omega', '0.2', '--scene', scene, '-o', log]);

function readCsv(file) {
  const lines = fs.readFileSync(file, 'utf8').split('\n').filter((l) => l && !l.startsWith('#'));
  const columns = lines[0].split(',');
  const rows = lines.slice(1).map((l) => l.split(','));
  const col = (name) => {
    const i = columns.indexOf(name);
    if (i < 0) throw new Error(`${file}: no column ${name}`);
    return rows.map((r) => r[i]);
  };
  const num = (name) => col(name).map(Number);
  return { columns, rows, col, num };
}

async function readMcap(file) {
  const bytes = fs.readFileSync(file);
  const readable = {
    size: async () => BigInt(bytes.length),
    read: async (offset, length) => bytes.subarray(Number(offset), Number(offset + length)),
  };
  const reader = await McapIndexedReader.Initialize({ readable });
  const byTopic = new Map();
  for (const channel of reader.channelsById.values()) byTopic.set(channel.topic, []);
  for await (const message of reader.readMessages()) {
    const channel = reader.channelsById.get(message.channelId);
    byTopic.get(channel.topic).push({
      logTime: message.logTime, publishTime: message.publishTime, sequence: message.sequence,
      json: JSON.parse(new TextDecoder().decode(message.data)),
    });
  }
  const metadata = [];
  for await (const m of reader.readMetadata()) metadata.push(m);
  // The stream reader checks every chunk's CRC on the way; it must see the same messages.
  const stream = new McapStreamReader({ validateCrcs: true });
  stream.append(bytes);
  const streamed = new Map();
  let record;
  while ((record = stream.nextRecord())) if (record.type === 'Message') streamed.set(record.channelId, (streamed.get(record.channelId) ?? 0) + 1);
  check(stream.done(), `${file}: the stream reader did not reach the end`);
  return { bytes, reader, byTopic, metadata, streamed };
}

const nsOf = (t) => BigInt(Math.round(t * 1e9));
const schemaOf = (reader, topic) => {
  const channel = [...reader.channelsById.values()].find((c) => c.topic === topic);
  return { channel, schema: reader.schemasById.get(channel.schemaId) };
};

// What Foxglove Studio asks of a JSON Schema to derive a channel's fields: an object with
// properties; each field one type name of boolean, string, number, integer, object (with
// properties) or array (of items so typed), or a oneOf of numeric constants (an enum). A type
// list such as ["number", "null"] it refuses, and so the channel.
function checkReadableSchema(schema, where) {
  if (schema.type !== 'object' || typeof schema.properties !== 'object') return fail(`${where}: not an object with properties`);
  for (const [name, field] of Object.entries(schema.properties)) {
    const at = `${where}.${name}`;
    if (Array.isArray(field.oneOf)) {
      check(field.oneOf.every((a) => typeof a.const === 'number'), `${at}: a oneOf of other than numbers`);
    } else if (field.type === 'object') {
      checkReadableSchema(field, at);
    } else if (field.type === 'array') {
      if (field.items?.type === 'object') checkReadableSchema(field.items, at + '[]');
      else check(['boolean', 'string', 'number', 'integer'].includes(field.items?.type), `${at}: array items of type ${JSON.stringify(field.items?.type)}`);
    } else {
      check(['boolean', 'string', 'number', 'integer'].includes(field.type), `${at}: type ${JSON.stringify(field.type)}`);
    }
  }
}

// The fields each Foxglove schema must have (docs.foxglove.dev, message schemas).
function checkFoxgloveSchemas(reader) {
  for (const schema of reader.schemasById.values()) {
    check(schema.encoding === 'jsonschema', `schema ${schema.name}: encoding ${schema.encoding}`);
    const json = JSON.parse(new TextDecoder().decode(schema.data));
    checkReadableSchema(json, schema.name);
    check(json.title === schema.name, `schema ${schema.name}: title ${json.title}`);
    const has = (object, names, where) => {
      for (const name of names) check(object?.properties?.[name] !== undefined, `schema ${schema.name}: ${where} lacks ${name}`);
    };
    if (schema.name === 'foxglove.FrameTransform') {
      has(json, ['timestamp', 'parent_frame_id', 'child_frame_id', 'translation', 'rotation'], 'FrameTransform');
      has(json.properties.timestamp, ['sec', 'nsec'], 'timestamp');
      has(json.properties.translation, ['x', 'y', 'z'], 'translation');
      has(json.properties.rotation, ['x', 'y', 'z', 'w'], 'rotation');
    } else if (schema.name === 'foxglove.SceneUpdate') {
      has(json, ['deletions', 'entities'], 'SceneUpdate');
      const entity = json.properties.entities.items;
      has(entity, ['timestamp', 'frame_id', 'id', 'lifetime', 'frame_locked', 'metadata', 'arrows', 'cubes', 'spheres',
        'cylinders', 'lines', 'triangles', 'texts', 'models'], 'SceneEntity');
      has(entity.properties.cubes.items, ['pose', 'size', 'color'], 'CubePrimitive');
      has(entity.properties.lines.items, ['type', 'pose', 'thickness', 'scale_invariant', 'points', 'color', 'colors', 'indices'], 'LinePrimitive');
      has(entity.properties.lines.items.properties.pose, ['position', 'orientation'], 'Pose');
      has(entity.properties.cubes.items.properties.color, ['r', 'g', 'b', 'a'], 'Color');
    } else {
      check(schema.name.startsWith('coni.'), `schema ${schema.name}: neither Foxglove's nor coni's`);
    }
  }
}

function checkCounts(file, mcap, expected, summary) {
  const { reader, byTopic, streamed } = mcap;
  const topics = [...reader.channelsById.values()].map((c) => c.topic);
  check(JSON.stringify(topics) === JSON.stringify(Object.keys(expected)), `${file}: topics ${topics}, expected ${Object.keys(expected)}`);
  let total = 0n;
  for (const channel of reader.channelsById.values()) {
    const want = expected[channel.topic];
    const got = byTopic.get(channel.topic).length;
    check(channel.messageEncoding === 'json', `${channel.topic}: message encoding ${channel.messageEncoding}`);
    check(got === want, `${channel.topic}: ${got} messages, expected ${want}`);
    check(reader.statistics.channelMessageCounts.get(channel.id) === BigInt(want), `${channel.topic}: the statistics count ${reader.statistics.channelMessageCounts.get(channel.id)}`);
    check(streamed.get(channel.id) === want, `${channel.topic}: the stream reader saw ${streamed.get(channel.id)}`);
    const reported = summary.channels.find((c) => c.topic === channel.topic);
    check(reported?.messages === want, `${channel.topic}: export --json says ${reported?.messages}`);
    total += BigInt(want);
    const messages = byTopic.get(channel.topic);
    for (let i = 0; i < messages.length; ++i) {
      check(messages[i].publishTime === messages[i].logTime, `${channel.topic}: publish time differs from log time`);
      check(messages[i].sequence === i, `${channel.topic}: sequence ${messages[i].sequence} at ${i}`);
      if (i > 0 && !(messages[i].logTime > messages[i - 1].logTime)) { fail(`${channel.topic}: log time does not increase at ${i}`); break; }
    }
  }
  check(reader.statistics.messageCount === total, `${file}: statistics message count ${reader.statistics.messageCount}, expected ${total}`);
  // The data section's CRC (Data End), by Node's zlib, a third implementation.
  const dataEnd = Number(reader.dataEndOffset);
  check(reader.dataSectionCrc === zlib.crc32(mcap.bytes.subarray(0, dataEnd)), `${file}: the data section CRC`);
}

// Values equal the log's: both are the shortest round-trip text of the same double, so exactly.
function checkTransform(topic, messages, csv, rows, p, q, parent, child) {
  const t = csv.num('t');
  for (const row of rows) {
    const m = messages[row].json;
    check(messages[row].logTime === nsOf(t[row]), `${topic}[${row}]: log time ${messages[row].logTime}, t ${t[row]}`);
    check(BigInt(m.timestamp.sec) * 1000000000n + BigInt(m.timestamp.nsec) === messages[row].logTime, `${topic}[${row}]: timestamp`);
    check(m.parent_frame_id === parent && m.child_frame_id === child, `${topic}: frames ${m.parent_frame_id} -> ${m.child_frame_id}`);
    for (const a of ['x', 'y', 'z']) check(m.translation[a] === csv.num(p + a)[row], `${topic}[${row}]: translation.${a} ${m.translation[a]} vs ${p + a} ${csv.num(p + a)[row]}`);
    for (const a of ['w', 'x', 'y', 'z']) check(m.rotation[a] === csv.num(q + a)[row], `${topic}[${row}]: rotation.${a} ${m.rotation[a]} vs ${q + a} ${csv.num(q + a)[row]}`);
  }
}

function exportJson(args, expected = 0) {
  const r = run(['export', ...args, '--json'], expected);
  return expected === 0 ? JSON.parse(r.stdout) : r;
}

// --- The simulated flight.
const csv = readCsv(log);
const rows = csv.rows.length;
check(rows > 100, `the landing has ${rows} rows`);
const out = path.join(work, 'flight.mcap');
const summary = exportJson([log, '--ref', reference, '--scene', scene, '-o', out]);
check(summary.inputs.log === log && summary.inputs.reference === reference && summary.inputs.scene === scene, 'export --json echoes its inputs');
check(summary.rows === rows && summary.truth === true, `export --json: rows ${summary.rows}, truth ${summary.truth}`);
const mcap = await readMcap(out);
check(mcap.reader.header.library === 'coni export', `header library ${mcap.reader.header.library}`);
checkFoxgloveSchemas(mcap.reader);
const series = ['/errors', '/command', '/frame_motion', '/solver', '/estimate', '/estimator_bias', '/reference', '/timing'];
const truthSeries = ['/truth/relative', '/truth/target', '/truth/quadrotor', '/truth/world'];
const expected = {
  '/tf/W_N': rows, '/tf/N_B': rows, '/tf/N_B_est': rows,
  '/scene': 1, '/quadrotor': 1, '/path/reference': 1, '/path/flown': 1, '/path/estimate': 1,
};
for (const topic of [...series, ...truthSeries]) expected[topic] = rows;
checkCounts(out, mcap, expected, summary);
const sample = [0, Math.floor(rows / 2), rows - 1];
checkTransform('/tf/W_N', mcap.byTopic.get('/tf/W_N'), csv, sample, 'target_w_p', 'target_w_q', 'W', 'N');
checkTransform('/tf/N_B', mcap.byTopic.get('/tf/N_B'), csv, sample, 'rel_true_p', 'rel_true_q', 'N', 'B');
checkTransform('/tf/N_B_est', mcap.byTopic.get('/tf/N_B_est'), csv, sample, 'rel_est_p', 'rel_est_q', 'N', 'B_est');
for (const topic of series) check(schemaOf(mcap.reader, topic).schema.name.startsWith('coni.'), `${topic}: schema`);

// Time series, by the message paths a Plot panel reads.
for (const row of sample) {
  const at = (topic) => mcap.byTopic.get(topic)[row].json;
  check(at('/errors').e_m === csv.num('e')[row], `/errors.e_m at ${row}`);
  check(at('/errors').e_true_m === csv.num('e_true')[row], `/errors.e_true_m at ${row}`);
  check(at('/errors').e_x0_m === csv.num('e_x0')[row], `/errors.e_x0_m at ${row}`);
  check(at('/command').thrust_mps2 === csv.num('cmd_thrust_mps2')[row], `/command.thrust_mps2 at ${row}`);
  check(at('/command').rate_B_radps.y === csv.num('cmd_wy')[row], `/command.rate_B_radps.y at ${row}`);
  check(at('/frame_motion').f_N_mps2.z === csv.num('imu_n_fz')[row], `/frame_motion.f_N_mps2.z at ${row}`);
  check(at('/solver').status_name === csv.col('solver_status')[row], `/solver.status_name at ${row}: ${at('/solver').status_name}`);
  check(at('/solver').qp_iterations === csv.num('qp_iterations')[row], `/solver.qp_iterations at ${row}`);
  check(at('/estimate').q_NB.w === csv.num('rel_est_qw')[row], `/estimate.q_NB.w at ${row}`);
  check(at('/timing').step_time_us === csv.num('step_time_us')[row], `/timing.step_time_us at ${row}`);
  check(at('/truth/world').contact_force_N === csv.num('contact_force_n')[row], `/truth/world.contact_force_N at ${row}`);
}
// The estimator's biases, every row: the log's values, null where it has NaN (no estimate yet).
{
  const messages = mcap.byTopic.get('/estimator_bias');
  let finite = 0, wrong = 0;
  for (const [group, prefix] of [['bias_N_mps2', 'est_n_bias_'], ['world_bias_N_mps2', 'est_n_world_bias_']])
    for (const a of ['x', 'y', 'z']) {
      const values = csv.num(prefix + a + '_mps2');
      for (let row = 0; row < rows; ++row) {
        const want = values[row], got = messages[row].json[group][a];
        if (Number.isNaN(want) ? got !== null : got !== want) {
          if (!wrong++) fail(`/estimator_bias.${group}.${a} at ${row}: ${got}, the log ${want}`);
        }
        finite += Number.isFinite(want);
      }
    }
  // The default preset runs the estimator with its world-bias state: most rows have both.
  check(finite > 6 * rows / 2, `/estimator_bias: ${finite} finite values of ${6 * rows}`);
}

// The scene, the quadrotor and the paths, once at the first row.
const first = mcap.byTopic.get('/scene')[0];
check(first.logTime === nsOf(csv.num('t')[0]), '/scene: at the first row');
const entities = Object.fromEntries(first.json.entities.map((e) => [e.id, e]));
check(JSON.stringify(Object.keys(entities).sort()) === JSON.stringify(['front', 'front post', 'pad', 'vehicle']), `/scene entities ${Object.keys(entities)}`);
for (const e of Object.values(entities)) check(e.frame_id === 'N' && e.frame_locked === true, `/scene ${e.id}: frame ${e.frame_id}, locked ${e.frame_locked}`);
check(entities.pad.cubes[0].size.x === 0.5 && entities.pad.cubes[0].pose.position.z === 0.005, '/scene pad: the scene\'s box');
const ring = entities.front.lines[0];
check(ring.type === 1 && ring.points.length === 72, `/scene front: a loop of ${ring.points.length} points`);
const radius = Math.hypot(ring.points[5].y - 0, ring.points[5].z - 1.0);  // the ring's plane is x = 1.3
check(Math.abs(radius - 0.22) < 1e-12 && Math.abs(ring.points[5].x - 1.3) < 1e-12, `/scene front: radius ${radius} (0.42 / 2 + 0.02 / 2)`);
const quads = mcap.byTopic.get('/quadrotor')[0].json.entities;
check(quads.length === 2 && quads[0].frame_id === 'B' && quads[1].frame_id === 'B_est', '/quadrotor: the body in B and the estimate in B_est');
check(quads[0].cubes[0].size.x === 0.2039 && quads[0].cubes[0].size.y === 0.1975, '/quadrotor: the scene\'s body size');
const referenceCsv = readCsv(reference);
const refPath = mcap.byTopic.get('/path/reference')[0].json.entities[0].lines[0];
check(refPath.points.length === referenceCsv.rows.length, `/path/reference: ${refPath.points.length} points, the reference has ${referenceCsv.rows.length}`);
check(refPath.points[0].x === referenceCsv.num('px')[0] && refPath.points.at(-1).z === referenceCsv.num('pz').at(-1), '/path/reference: its ends');
const flown = mcap.byTopic.get('/path/flown')[0].json.entities[0].lines[0];
check(flown.points.length === rows && flown.points[rows - 1].z === csv.num('rel_true_pz')[rows - 1], '/path/flown: the true relative positions');
const about = mcap.metadata.find((m) => m.name === 'coni.flight');
check(about?.metadata.get('truth')?.startsWith('yes') && about.metadata.get('log') === log, 'metadata coni.flight: truth, log');
check(JSON.parse(about.metadata.get('run')).inputs.scheme !== undefined, 'metadata coni.flight: the run line');
// Same inputs, same bytes.
const again = path.join(work, 'again.mcap');
run(['export', log, '--ref', reference, '--scene', scene, '-o', again]);
check(Buffer.compare(fs.readFileSync(again), mcap.bytes) === 0, 'the export is not deterministic');

// --- A real flight's log: the same without the truth group.
const isTruth = (name) => /^(target_w_|quad_w_|quad_b_|rel_true_|wind_w_)/.test(name) ||
  ['quad_thrust_mps2', 'e_true', 'faults', 'contact_force_n'].includes(name);
const real = path.join(work, 'real.csv');
{
  const lines = fs.readFileSync(log, 'utf8').split('\n');
  let keep = null;
  const outLines = [];
  for (const line of lines) {
    if (!line || line.startsWith('#')) { outLines.push(line); continue; }
    const fields = line.split(',');
    if (!keep) keep = fields.map((name, i) => (isTruth(name) ? -1 : i)).filter((i) => i >= 0);
    outLines.push(keep.map((i) => fields[i]).join(','));
  }
  fs.writeFileSync(real, outLines.join('\n'));
}
const realCsv = readCsv(real);
const realOut = path.join(work, 'real.mcap');
const realSummary = exportJson([real, '--ref', reference, '-o', realOut]);
check(realSummary.truth === false, 'a real flight\'s export says truth false');
const realMcap = await readMcap(realOut);
checkFoxgloveSchemas(realMcap.reader);
const realExpected = { '/tf/N_B': rows, '/scene': 1, '/quadrotor': 1, '/path/reference': 1, '/path/estimate': 1 };
for (const topic of series) realExpected[topic] = rows;
checkCounts(realOut, realMcap, realExpected, realSummary);
checkTransform('/tf/N_B', realMcap.byTopic.get('/tf/N_B'), realCsv, sample, 'rel_est_p', 'rel_est_q', 'N', 'B');
check(schemaOf(realMcap.reader, '/tf/N_B').channel.metadata.get('source').startsWith('rel_est_p'), 'a real flight\'s B: the estimate, said so');
const errorsSchema = JSON.parse(new TextDecoder().decode(schemaOf(realMcap.reader, '/errors').schema.data));
check(errorsSchema.properties.e_true_m === undefined && errorsSchema.properties.e_m !== undefined, 'a real flight\'s /errors: no e_true_m');
check(realMcap.byTopic.get('/errors')[0].json.e_true_m === undefined, 'a real flight\'s /errors message: no e_true_m');
const realAbout = realMcap.metadata.find((m) => m.name === 'coni.flight').metadata;
check(realAbout.get('truth').startsWith('no') && realAbout.get('frame_W').startsWith('absent'), 'a real flight: no truth, no W, said so');
const standIn = Object.fromEntries(realMcap.byTopic.get('/scene')[0].json.entities.map((e) => [e.id, e]));
check(standIn.vehicle && standIn.pad && standIn.pad.metadata[0].key === 'stand-in', 'no --scene: the stand-in vehicle and pad');

// --- A flight under an estimate_nan fault (the baseline preset flies on the measurement, so
// its x0 is NaN in the window too): no B_est transform on those rows, null in the series.
const nanLog = path.join(work, 'nan.csv');
run(['fly', '--point', '-1,0,1.5', '--motion', 'circle', '--v', '0.5', '--omega', '0.2', '--controller', 'baseline', '--duration', '3',
  '--set', 'faults.estimate_nan.start_s=1', '--set', 'faults.estimate_nan.duration_s=0.3', '-o', nanLog]);
const nanCsv = readCsv(nanLog);
const nanRows = nanCsv.col('rel_est_px').map((v, i) => (v === 'nan' ? i : -1)).filter((i) => i >= 0);
check(nanRows.length === 30 && nanCsv.num('t')[nanRows[0]] === 1, `the fault's NaN estimates: ${nanRows.length} rows from ${nanCsv.num('t')[nanRows[0]]} s, expected 30 from 1 s`);
const nanOut = path.join(work, 'nan.mcap');
exportJson([nanLog, '-o', nanOut]);
const nanMcap = await readMcap(nanOut);
const nanTotal = nanCsv.rows.length, at = nanRows[5];
check(nanMcap.byTopic.get('/tf/N_B_est').length === nanTotal - nanRows.length, `NaN estimates: ${nanMcap.byTopic.get('/tf/N_B_est').length} B_est transforms, expected ${nanTotal - nanRows.length}`);
check(nanMcap.byTopic.get('/estimate').length === nanTotal && nanMcap.byTopic.get('/estimate')[at].json.p_N_m.x === null &&
  nanMcap.byTopic.get('/estimate')[at].json.meas_p_N_m.x === null && nanMcap.byTopic.get('/estimate')[at - 6].json.p_N_m.x === nanCsv.num('rel_est_px')[at - 6],
  'NaN estimates: null in /estimate on the fault\'s rows, the value before them');
check(nanMcap.byTopic.get('/errors')[at].json.e_m === null && nanMcap.byTopic.get('/errors')[at].json.e_true_m === nanCsv.num('e_true')[at], 'NaN estimates: e null, e_true kept');
// The same NaN without the fault that explains it: refused (below), naming the row and why.
const unexplained = path.join(work, 'unexplained.csv');
fs.writeFileSync(unexplained, fs.readFileSync(nanLog, 'utf8').replace('"estimate_nan":{"start_s":1,"duration_s":0.3', '"estimate_nan":{"start_s":1,"duration_s":0'));

// --- Refusals: one line, exit 2, nothing written.
const refused = path.join(work, 'refused.mcap');
const refuse = (args, what) => {
  const r = run(['export', ...args, '-o', refused], 2);
  check(r.stderr.trim().split('\n').length === 1, `${what}: not one line: ${r.stderr}`);
  check(!fs.existsSync(refused), `${what}: a file was written`);
  return r.stderr;
};
check(refuse([path.join(work, 'missing.csv')], 'a missing log').includes('missing.csv'), 'a missing log: not named');
check(refuse([reference], 'a reference as the log').includes(reference), 'a reference given as the log: not named');
const other = path.join(work, 'other.csv');
run(['author', path.join(specs, 'landing.yaml'), '--set', 'start.position=[-2,0,1.5]', '-o', other]);
check(refuse([log, '--ref', other], 'another reference').includes('not the reference'), 'a reference not flown: not refused as such');
check(refuse([unexplained], 'a NaN estimate no fault explains').includes("rel_est_px: expected a finite number, got 'nan' (no estimate_nan fault in the log's run line explains"),
  'a NaN estimate no fault explains: not refused as such');
run(['export', log], 2);

if (!failures) fs.rmSync(work, { recursive: true, force: true });
if (failures) {
  console.log(`${failures} failure(s); the files are in ${work}`);
  process.exit(1);
}
console.log(`mcap_export: ${rows} rows, ${mcap.reader.channelsById.size} channels, ${mcap.reader.statistics.messageCount} messages, ${mcap.bytes.length} bytes; the real flight's ${realMcap.reader.channelsById.size} channels; all checks passed`);
