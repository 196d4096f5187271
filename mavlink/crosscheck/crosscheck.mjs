// The MAVLink codec's cross-check against node-mavlink, an independent implementation (its own
// serializer, parser and CRC; message definitions generated from common.xml by
// mavlink-mappings). Run by the ctest mavlink_crosscheck:
//   node crosscheck.mjs TOOL      TOOL: build/tests/coni_mavlink_crosscheck_tool
// (a) node-mavlink encodes every message with seeded random fields (a third with their trailing
//     fields zero, so truncated), with random garbage between the frames; coni parses the stream
//     and decodes; every field and header value must match, and the garbage be counted exactly.
// (b) coni encodes random messages; node-mavlink's splitter must accept every frame (its
//     checksum), its decoded fields must match coni's, and node-mavlink, serializing what it
//     decoded again, must give the very bytes coni sent.
// Floats are compared by their IEEE bits, so exactly. Exits 1 naming the first mismatches.
import { spawnSync } from 'node:child_process';
import { createRequire } from 'node:module';

const require = createRequire(import.meta.url);
const { MavLinkProtocolV2, MavLinkPacketSplitter, MavLinkPacketParser, minimal, common } = require('node-mavlink');

const tool = process.argv[2];
if (!tool) {
  console.error('usage: node crosscheck.mjs CONI_MAVLINK_CROSSCHECK_TOOL');
  process.exit(2);
}
const REGISTRY = { ...minimal.REGISTRY, ...common.REGISTRY };
const IDS = [0, 82, 31, 105, 331, 111, 76, 77, 253];
const PER_MESSAGE = 300;
const SEED = 2021;

// A small seeded generator (xorshift32), so that a failure is reproducible.
let state = SEED;
function nextU32() {
  state ^= state << 13;
  state >>>= 0;
  state ^= state >>> 17;
  state ^= state << 5;
  state >>>= 0;
  return state;
}
const below = (n) => nextU32() % n;

const view = new DataView(new ArrayBuffer(4));
const floatOfBits = (bits) => (view.setUint32(0, bits, true), view.getFloat32(0, true));
const bitsOfFloat = (value) => (view.setFloat32(0, value, true), view.getUint32(0, true));
function finiteFloat() {
  for (;;) {
    const bits = nextU32();
    if (((bits >>> 23) & 0xff) !== 0xff) return floatOfBits(bits);
  }
}

function randomValue(field) {
  const type = field.type.replace('[]', '');
  const one = () => {
    switch (type) {
      case 'uint8_t': case 'uint8_t_mavlink_version': return below(256);
      case 'int8_t': return below(256) - 128;
      case 'uint16_t': return below(65536);
      case 'int16_t': return below(65536) - 32768;
      case 'uint32_t': return nextU32();
      case 'int32_t': return nextU32() | 0;
      case 'uint64_t': return (BigInt(nextU32()) << 32n) | BigInt(nextU32());
      case 'int64_t': return BigInt.asIntN(64, (BigInt(nextU32()) << 32n) | BigInt(nextU32()));
      case 'float': return finiteFloat();
      default: throw new Error(`no generator for ${field.type} (${field.source})`);
    }
  };
  if (field.type === 'char[]') {
    let text = '';
    for (let n = below(field.length + 1); n > 0; n--) text += String.fromCharCode(32 + below(95));
    return text;
  }
  if (field.length > 0) return Array.from({ length: field.length }, one);
  return one();
}

function zeroOf(field) {
  if (field.type === 'char[]') return '';
  const zero = field.type.includes('64') ? 0n : 0;
  return field.length > 0 ? new Array(field.length).fill(zero) : zero;
}

// A field's value as coni's tool prints it.
function printed(field, value) {
  if (field.type === 'char[]') return Buffer.from(value, 'latin1').toString('hex');
  const one = (v) => (typeof v === 'bigint' ? v.toString() : field.type.startsWith('float') ? bitsOfFloat(v) : v);
  return field.length > 0 ? Array.from(value, one) : one(value);
}

const failures = [];
function fail(what) {
  failures.push(what);
}

function compareFields(where, clazz, message, coniFields) {
  const names = clazz.FIELDS.map((field) => field.source).sort();
  const coniNames = Object.keys(coniFields).sort();
  if (JSON.stringify(names) !== JSON.stringify(coniNames)) {
    fail(`${where}: fields ${coniNames} from coni, ${names} in node-mavlink`);
    return;
  }
  for (const field of clazz.FIELDS) {
    const expected = JSON.stringify(printed(field, message[field.name]));
    const got = JSON.stringify(coniFields[field.source]);
    if (expected !== got) fail(`${where}: ${field.source} is ${got} in coni, ${expected} in node-mavlink`);
  }
}

// (a) node-mavlink encodes, coni decodes.
const sent = [];
const lines = [];
let garbageBytes = 0;
for (const id of IDS) {
  const clazz = REGISTRY[id];
  for (let n = 0; n < PER_MESSAGE; n++) {
    const message = new clazz();
    const zeroFrom = n % 3 === 0 ? below(clazz.FIELDS.length + 1) : clazz.FIELDS.length;
    clazz.FIELDS.forEach((field, i) => (message[field.name] = i < zeroFrom ? randomValue(field) : zeroOf(field)));
    const header = { seq: below(256), sysid: below(256), compid: below(256) };
    const frame = new MavLinkProtocolV2(header.sysid, header.compid).serialize(message, header.seq);
    const garbage = Buffer.from(Array.from({ length: below(24) }, () => below(256)));
    garbageBytes += garbage.length;
    if (garbage.length > 0) lines.push(garbage.toString('hex'));
    lines.push(frame.toString('hex'));
    sent.push({ clazz, message, header, len: frame[1] });
  }
}
const decoded = spawnSync(tool, ['decode'], { input: lines.join('\n') + '\n', encoding: 'utf8', maxBuffer: 1 << 28 });
if (decoded.status !== 0) fail(`coni decode exited ${decoded.status}: ${decoded.stderr}`);
const out = decoded.stdout.trim().split('\n').map((line) => JSON.parse(line));
const stats = out.pop().stats;
if (out.length !== sent.length) fail(`(a) coni decoded ${out.length} frames of ${sent.length}`);
out.forEach((got, i) => {
  const { clazz, message, header, len } = sent[i];
  const where = `(a) frame ${i} ${clazz.MSG_NAME}`;
  if (got.msgid !== clazz.MSG_ID || got.seq !== header.seq || got.sysid !== header.sysid ||
      got.compid !== header.compid || got.len !== len) {
    fail(`${where}: header ${JSON.stringify(got)} in coni, ${JSON.stringify({ ...header, len })} sent`);
    return;
  }
  compareFields(where, clazz, message, got.fields);
});
if (stats.frames !== sent.length || stats.garbage_bytes !== garbageBytes || stats.pending !== 0)
  fail(`(a) coni's counts ${JSON.stringify(stats)}: expected ${sent.length} frames, ${garbageBytes} garbage bytes, none pending`);
console.log(`(a) node-mavlink encoded ${sent.length} frames (${PER_MESSAGE} of each of ${IDS.length} messages) ` +
            `between ${garbageBytes} garbage bytes; coni decoded ${out.length}, counted ${stats.garbage_bytes} garbage bytes`);

// (b) coni encodes, node-mavlink decodes.
const encoded = spawnSync(tool, ['encode', String(SEED), String(PER_MESSAGE)], { encoding: 'utf8', maxBuffer: 1 << 28 });
if (encoded.status !== 0) fail(`coni encode exited ${encoded.status}: ${encoded.stderr}`);
const coniFrames = encoded.stdout.trim().split('\n').map((line) => JSON.parse(line));
const splitter = new MavLinkPacketSplitter();
const packets = [];
const parsed = splitter.pipe(new MavLinkPacketParser());
parsed.on('data', (packet) => packets.push(packet));
const ended = new Promise((resolve) => parsed.on('end', resolve));
splitter.end(Buffer.concat(coniFrames.map((line) => Buffer.from(line.frame, 'hex'))));
await ended;
if (packets.length !== coniFrames.length || splitter.invalidPackages !== 0 || splitter.unknownPackagesCount !== 0)
  fail(`(b) node-mavlink accepted ${packets.length} of ${coniFrames.length} frames ` +
       `(${splitter.invalidPackages} bad checksums, ${splitter.unknownPackagesCount} unknown)`);
let identical = 0;
packets.forEach((packet, i) => {
  const line = coniFrames[i];
  const where = `(b) frame ${i} ${line.msg}`;
  const clazz = REGISTRY[packet.header.msgid];
  if (!clazz || packet.header.msgid !== line.msgid || packet.header.seq !== line.seq ||
      packet.header.sysid !== line.sysid || packet.header.compid !== line.compid) {
    fail(`${where}: header ${JSON.stringify(packet.header)} in node-mavlink, ${JSON.stringify(line)} from coni`);
    return;
  }
  const message = packet.protocol.data(packet.payload, clazz);
  compareFields(where, clazz, message, line.fields);
  const again = new MavLinkProtocolV2(line.sysid, line.compid).serialize(message, line.seq).toString('hex');
  if (again === line.frame) identical++;
  else fail(`${where}: node-mavlink serializes it as ${again}, coni sent ${line.frame}`);
});
console.log(`(b) coni encoded ${coniFrames.length} frames; node-mavlink accepted ${packets.length} ` +
            `(${splitter.invalidPackages} bad checksums), serialized ${identical} again to the same bytes`);

if (failures.length > 0) {
  console.error(`${failures.length} mismatches; the first:`);
  for (const what of failures.slice(0, 20)) console.error(`  ${what}`);
  process.exit(1);
}
console.log('mavlink_crosscheck: every field of every frame matched');
