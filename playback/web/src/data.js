// The page's data: the generator embeds it as JSON with each column as base64 little-endian
// Float32 (time as Float64). Decoding here gives typed arrays per column.

const kLittleEndian = new Uint8Array(new Uint16Array([1]).buffer)[0] === 1;

function bytesOf(base64) {
  if (Uint8Array.fromBase64) return Uint8Array.fromBase64(base64);
  const text = atob(base64);
  const bytes = new Uint8Array(text.length);
  for (let i = 0; i < text.length; ++i) bytes[i] = text.charCodeAt(i);
  return bytes;
}

// The columns are little-endian: on a little-endian machine (every browser's, in practice) the
// bytes are the array; elsewhere each value is read in that order.
function decode(base64, Type, bytesPer, read) {
  const bytes = bytesOf(base64);
  if (bytes.byteLength % bytesPer) throw new Error(`a column of ${bytes.byteLength} bytes is not a whole number of values`);
  if (kLittleEndian) return new Type(bytes.buffer, bytes.byteOffset, bytes.byteLength / bytesPer);
  const view = new DataView(bytes.buffer, bytes.byteOffset, bytes.byteLength);
  const out = new Type(bytes.byteLength / bytesPer);
  for (let i = 0; i < out.length; ++i) out[i] = read(view, bytesPer * i);
  return out;
}

export function decodeFloat32(base64) {
  return decode(base64, Float32Array, 4, (view, at) => view.getFloat32(at, true));
}

export function decodeFloat64(base64) {
  return decode(base64, Float64Array, 8, (view, at) => view.getFloat64(at, true));
}

// One colour per log (at most eight compare on a page).
export const kLogColours = ['#1f6fd1', '#d6402b', '#2a9d3f', '#8e4fc9', '#e08a00', '#0f9ba8', '#c2407f', '#7a5a3a'];

// Rotates v by the unit quaternion (w, x, y, z).
export function rotate(w, x, y, z, vx, vy, vz) {
  const tx = 2 * (y * vz - z * vy), ty = 2 * (z * vx - x * vz), tz = 2 * (x * vy - y * vx);
  return [vx + w * tx + (y * tz - z * ty), vy + w * ty + (z * tx - x * tz), vz + w * tz + (x * ty - y * tx)];
}

export function loadData(json) {
  const data = JSON.parse(json);
  data.logs = data.logs.map((raw, k) => {
    const c = {};
    for (const [name, text] of Object.entries(raw.f32)) c[name] = decodeFloat32(text);
    const t = decodeFloat64(raw.f64.t);
    // A real flight's log has no truth group: its columns are absent from `c`, not zero, and
    // whatever draws one asks whether it is there.
    const log = { ...raw, truth: raw.truth !== false, index: k, colour: kLogColours[k % kLogColours.length], t, c };
    delete log.f32;
    delete log.f64;
    if (raw.clearance && raw.clearance.ring_clearance_m) log.ringClearance = decodeFloat32(raw.clearance.ring_clearance_m);
    // The control step: the median spacing of the rows.
    const steps = [];
    for (let i = 1; i < Math.min(t.length, 2001); ++i) steps.push(t[i] - t[i - 1]);
    steps.sort((a, b) => a - b);
    log.period = steps.length ? steps[steps.length >> 1] : 0.01;
    return log;
  });
  if (data.reference) data.reference.p = decodeFloat32(data.reference.p_N_m);
  return data;
}

// The last row at or before time t (the first row before the log starts).
export function indexAt(log, time) {
  const t = log.t;
  if (!(time >= t[0])) return 0;
  let lo = 0, hi = t.length - 1;
  if (time >= t[hi]) return hi;
  while (hi - lo > 1) {
    const mid = (lo + hi) >> 1;
    if (t[mid] <= time + 1e-9) lo = mid;
    else hi = mid;
  }
  return lo;
}

// Interleaved xyz of three columns.
export function interleave(log, prefix) {
  const x = log.c[prefix + 'x'], y = log.c[prefix + 'y'], z = log.c[prefix + 'z'];
  const out = new Float32Array(3 * x.length);
  for (let i = 0; i < x.length; ++i) {
    out[3 * i] = x[i];
    out[3 * i + 1] = y[i];
    out[3 * i + 2] = z[i];
  }
  return out;
}

// The estimate in W: the target's world pose applied to the estimated relative position (a
// log with truth only: a real flight's has no world pose of the target).
export function estimateInWorld(log) {
  const c = log.c;
  const out = new Float32Array(3 * log.rows);
  for (let i = 0; i < log.rows; ++i) {
    const r = rotate(c.target_w_qw[i], c.target_w_qx[i], c.target_w_qy[i], c.target_w_qz[i], c.rel_est_px[i], c.rel_est_py[i], c.rel_est_pz[i]);
    out[3 * i] = c.target_w_px[i] + r[0];
    out[3 * i + 1] = c.target_w_py[i] + r[1];
    out[3 * i + 2] = c.target_w_pz[i] + r[2];
  }
  return out;
}

export const kStatusNames = ['solved', 'max-iterations', 'qp-failed', 'non-finite', 'invalid-input', 'solver-failed'];
