import { describe, expect, it } from 'vitest';
import { bounds3, component, dataBlockStart, decodeSnapshot, encodeSnapshot, magnitude, padTo3D, SnapshotFormatError } from '../snapshot';

const meta = { n: 3, n_total: 6, dim: 2, time: 1.5e-6, step: 42, stride: 2 };

describe('snapshot decoding', () => {
  it('round-trips positions and scalars through the wire format', () => {
    const pos = new Float32Array([0, 0, 1, 0, 0.5, 2]);
    const dmg = new Float32Array([0, 0.25, 1]);
    const buf = encodeSnapshot(meta, [
      { name: 'position', shape: [3, 2], values: pos },
      { name: 'damage', shape: [3], values: dmg },
    ]);
    const s = decodeSnapshot(buf);
    expect(s.n).toBe(3);
    expect(s.dim).toBe(2);
    expect(s.header.n_total).toBe(6);
    expect(s.header.stride).toBe(2);
    expect(s.header.time).toBe(1.5e-6);
    expect(Array.from(s.fields.position.values)).toEqual(Array.from(pos));
    expect(s.fields.position.components).toBe(2);
    expect(Array.from(s.fields.damage.values)).toEqual([0, 0.25, 1]);
    expect(s.fields.damage.min).toBe(0);
    expect(s.fields.damage.max).toBe(1);
  });

  it('places the data block at a multiple of 4 whatever the header length', () => {
    for (let L = 0; L < 9; L++) expect(dataBlockStart(L) % 4).toBe(0);
    expect(dataBlockStart(0)).toBe(4);
    expect(dataBlockStart(1)).toBe(8);
    expect(dataBlockStart(4)).toBe(8);
    expect(dataBlockStart(5)).toBe(12);
    // header lengths with every remainder mod 4 decode
    for (let pad = 0; pad < 4; pad++) {
      const buf = encodeSnapshot({ ...meta, n: 1, extra: 'x'.repeat(pad) } as never, [
        { name: 'density', shape: [1], values: new Float32Array([2700]) },
      ]);
      expect(decodeSnapshot(buf).fields.density.values[0]).toBe(2700);
    }
  });

  it('reads a hand-built little-endian buffer with server-side min/max', () => {
    const header = JSON.stringify({
      n: 2, n_total: 2, dim: 1, time: 0, step: 0, stride: 1,
      fields: [{ name: 'pressure', shape: [2], dtype: 'float32', offset: 0, nbytes: 8, min: -5, max: 7 }],
    });
    const hb = new TextEncoder().encode(header);
    const start = Math.ceil((4 + hb.length) / 4) * 4;
    const buf = new ArrayBuffer(start + 8);
    const dv = new DataView(buf);
    dv.setUint32(0, hb.length, true);
    new Uint8Array(buf, 4).set(hb);
    dv.setFloat32(start, -5, true);
    dv.setFloat32(start + 4, 7, true);
    const s = decodeSnapshot(buf);
    expect(Array.from(s.fields.pressure.values)).toEqual([-5, 7]);
    expect([s.fields.pressure.min, s.fields.pressure.max]).toEqual([-5, 7]);
  });

  it('computes min/max when the header has none, ignoring NaN', () => {
    // hand-built (encodeSnapshot always stores min/max): 'damage' has no min/max keys at all, 'pressure' has
    // them as null, 'density' has them (deliberately not the data's range: those are taken as they are)
    const header = JSON.stringify({
      n: 3, n_total: 3, dim: 1, time: 0, step: 0, stride: 1,
      fields: [
        { name: 'damage', shape: [3], dtype: 'float32', offset: 0, nbytes: 12 },
        { name: 'pressure', shape: [3], dtype: 'float32', offset: 12, nbytes: 12, min: null, max: null },
        { name: 'density', shape: [3], dtype: 'float32', offset: 24, nbytes: 12, min: 1000, max: 3000 },
      ],
    });
    const parsed = JSON.parse(header).fields;
    expect('min' in parsed[0] || 'max' in parsed[0]).toBe(false);
    expect([parsed[1].min, parsed[1].max]).toEqual([null, null]);
    const hb = new TextEncoder().encode(header);
    const start = dataBlockStart(hb.length);
    const buf = new ArrayBuffer(start + 36);
    const dv = new DataView(buf);
    dv.setUint32(0, hb.length, true);
    new Uint8Array(buf, 4).set(hb);
    [NaN, 0.5, 0.2, -3, NaN, 8, 2000, 2500, 2700].forEach((v, i) => dv.setFloat32(start + 4 * i, v, true));
    const s = decodeSnapshot(buf);
    // computed from the float32 values, NaN skipped (a Math.min over them would give NaN)
    expect([s.fields.damage.min, s.fields.damage.max]).toEqual([Math.fround(0.2), 0.5]);
    expect([s.fields.pressure.min, s.fields.pressure.max]).toEqual([-3, 8]);
    expect([s.fields.density.min, s.fields.density.max]).toEqual([1000, 3000]);
  });

  it('rejects truncated and inconsistent buffers', () => {
    expect(() => decodeSnapshot(new ArrayBuffer(2))).toThrow(SnapshotFormatError);
    const buf = encodeSnapshot(meta, [{ name: 'position', shape: [3, 2], values: new Float32Array(6) }]);
    expect(() => decodeSnapshot(buf.slice(0, buf.byteLength - 4))).toThrow(/beyond the buffer/);
    const bad = encodeSnapshot(meta, [{ name: 'position', shape: [4, 2], values: new Float32Array(6) }]);
    expect(() => decodeSnapshot(bad)).toThrow(/does not match/);
  });

  it('pads 1D and 2D positions to 3D', () => {
    expect(Array.from(padTo3D(new Float32Array([1, 2, 3, 4]), 2, 2))).toEqual([1, 2, 0, 3, 4, 0]);
    expect(Array.from(padTo3D(new Float32Array([1, 2]), 2, 1))).toEqual([1, 0, 0, 2, 0, 0]);
    const p3 = new Float32Array([1, 2, 3]);
    expect(padTo3D(p3, 1, 3)).toBe(p3);
  });

  it('derives magnitudes, components and bounds', () => {
    expect(Array.from(magnitude(new Float32Array([3, 4, 0, 0]), 2))).toEqual([5, 0]);
    expect(Array.from(component(new Float32Array([1, 2, 3, 4]), 2, 1))).toEqual([2, 4]);
    expect(bounds3(new Float32Array([0, 1, 2, -1, 5, 3]))).toEqual([-1, 0, 1, 5, 2, 3]);
  });
});
