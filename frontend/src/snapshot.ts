/**
 * Binary snapshot decoding (pure; no DOM, no vtk.js).
 *
 * Wire format of GET /api/v1/jobs/{id}/snapshots/{k}:
 *   bytes 0-3   little-endian uint32 header length L
 *   L bytes     UTF-8 JSON header {n, n_total, dim, time, step, stride, fields: [{name, shape, dtype, offset, nbytes, min, max}]}
 *   zero padding so that the data block starts at a multiple of 4
 *   data block  float32 little-endian arrays at `offset` (relative to the start of the data block)
 */

export interface FieldHeader {
  name: string;
  shape: number[];
  dtype: string;
  offset: number;
  nbytes: number;
  min?: number | null;
  max?: number | null;
}

export interface SnapshotHeader {
  n: number;
  n_total: number;
  dim: number;
  time: number;
  step: number;
  stride: number;
  fields: FieldHeader[];
  [extra: string]: unknown;
}

export interface DecodedField {
  name: string;
  shape: number[];
  /** components per particle (1 for scalars, dim for vectors, dim*dim for tensors) */
  components: number;
  values: Float32Array;
  min: number;
  max: number;
}

export interface Snapshot {
  header: SnapshotHeader;
  n: number;
  dim: number;
  fields: Record<string, DecodedField>;
}

export class SnapshotFormatError extends Error {}

const LITTLE_ENDIAN_HOST = new Uint8Array(new Uint32Array([1]).buffer)[0] === 1;

/** Offset of the data block: 4 + L rounded up to a multiple of 4. */
export function dataBlockStart(headerLength: number): number {
  return Math.ceil((4 + headerLength) / 4) * 4;
}

function float32View(buf: ArrayBuffer, byteOffset: number, count: number): Float32Array {
  if (byteOffset % 4 === 0 && LITTLE_ENDIAN_HOST) return new Float32Array(buf, byteOffset, count);
  // unaligned or big-endian host: copy through a DataView
  const out = new Float32Array(count);
  const dv = new DataView(buf, byteOffset, count * 4);
  for (let i = 0; i < count; i++) out[i] = dv.getFloat32(i * 4, true);
  return out;
}

/** min/max ignoring NaN; [0, 0] for an empty array. */
export function finiteRange(values: ArrayLike<number>): [number, number] {
  let lo = Infinity;
  let hi = -Infinity;
  for (let i = 0; i < values.length; i++) {
    const v = values[i];
    if (v < lo) lo = v;
    if (v > hi) hi = v;
  }
  if (lo === Infinity) return [0, 0];
  return [lo, hi];
}

export function decodeSnapshot(buf: ArrayBuffer): Snapshot {
  if (buf.byteLength < 4) throw new SnapshotFormatError(`snapshot too short (${buf.byteLength} bytes)`);
  const L = new DataView(buf).getUint32(0, true);
  if (4 + L > buf.byteLength) throw new SnapshotFormatError(`header length ${L} exceeds buffer (${buf.byteLength} bytes)`);
  const text = new TextDecoder('utf-8').decode(new Uint8Array(buf, 4, L));
  let header: SnapshotHeader;
  try {
    header = JSON.parse(text);
  } catch (e) {
    throw new SnapshotFormatError(`snapshot header is not JSON: ${(e as Error).message}`);
  }
  const start = dataBlockStart(L);
  const n = header.n;
  const fields: Record<string, DecodedField> = {};
  for (const f of header.fields || []) {
    if (f.dtype && f.dtype !== 'float32') throw new SnapshotFormatError(`field ${f.name}: dtype ${f.dtype} not supported`);
    const count = f.nbytes / 4;
    if (!Number.isInteger(count)) throw new SnapshotFormatError(`field ${f.name}: nbytes ${f.nbytes} not a multiple of 4`);
    if (start + f.offset + f.nbytes > buf.byteLength)
      throw new SnapshotFormatError(`field ${f.name}: data [${f.offset}, ${f.offset + f.nbytes}) beyond the buffer`);
    const components = f.shape.slice(1).reduce((a, b) => a * b, 1);
    if (count !== (f.shape[0] ?? n) * components)
      throw new SnapshotFormatError(`field ${f.name}: shape ${JSON.stringify(f.shape)} does not match ${count} values`);
    const values = float32View(buf, start + f.offset, count);
    let min = f.min;
    let max = f.max;
    if (min == null || max == null || !Number.isFinite(min) || !Number.isFinite(max)) [min, max] = finiteRange(values);
    fields[f.name] = { name: f.name, shape: f.shape, components, values, min, max };
  }
  return { header, n, dim: header.dim, fields };
}

/** Pad [n, dim] positions to [n, 3] for vtk.js (z = 0 in 2D, y = z = 0 in 1D). */
export function padTo3D(pos: Float32Array, n: number, dim: number): Float32Array {
  if (dim === 3) return pos;
  const out = new Float32Array(n * 3);
  for (let i = 0; i < n; i++) for (let c = 0; c < dim; c++) out[3 * i + c] = pos[dim * i + c];
  return out;
}

/** Euclidean norm per particle of a [n, k] array. */
export function magnitude(values: Float32Array, components: number): Float32Array {
  const n = values.length / components;
  const out = new Float32Array(n);
  for (let i = 0; i < n; i++) {
    let s = 0;
    for (let c = 0; c < components; c++) {
      const v = values[components * i + c];
      s += v * v;
    }
    out[i] = Math.sqrt(s);
  }
  return out;
}

/** One component per particle of a [n, k] array. */
export function component(values: Float32Array, components: number, c: number): Float32Array {
  const n = values.length / components;
  const out = new Float32Array(n);
  for (let i = 0; i < n; i++) out[i] = values[components * i + c];
  return out;
}

/** Axis-aligned bounds [xmin, xmax, ymin, ymax, zmin, zmax] of 3D points. */
export function bounds3(pos: Float32Array): number[] {
  const b = [Infinity, -Infinity, Infinity, -Infinity, Infinity, -Infinity];
  for (let i = 0; i < pos.length; i += 3) {
    for (let c = 0; c < 3; c++) {
      const v = pos[i + c];
      if (v < b[2 * c]) b[2 * c] = v;
      if (v > b[2 * c + 1]) b[2 * c + 1] = v;
    }
  }
  if (b[0] === Infinity) return [0, 0, 0, 0, 0, 0];
  return b;
}

/** Encode a snapshot in the wire format (for tests and the dev mock). */
export function encodeSnapshot(
  meta: Omit<SnapshotHeader, 'fields'>,
  arrays: { name: string; shape: number[]; values: Float32Array }[],
): ArrayBuffer {
  let offset = 0;
  const fields: FieldHeader[] = arrays.map((a) => {
    const [min, max] = finiteRange(a.values);
    const f = { name: a.name, shape: a.shape, dtype: 'float32', offset, nbytes: a.values.byteLength, min, max };
    offset += a.values.byteLength;
    return f;
  });
  const headerBytes = new TextEncoder().encode(JSON.stringify({ ...meta, fields }));
  const start = dataBlockStart(headerBytes.length);
  const buf = new ArrayBuffer(start + offset);
  new DataView(buf).setUint32(0, headerBytes.length, true);
  new Uint8Array(buf, 4, headerBytes.length).set(headerBytes);
  for (let i = 0; i < arrays.length; i++) {
    new Uint8Array(buf, start + fields[i].offset, fields[i].nbytes).set(new Uint8Array(arrays[i].values.buffer, arrays[i].values.byteOffset, arrays[i].values.byteLength));
  }
  return buf;
}
