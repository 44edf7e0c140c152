import { describe, expect, it } from 'vitest';
import {
  CameraState, clipped, formatLength, normalFromAngles, pickPoint, planeInBounds, projectPoints, robustBounds, scaleBarLength, worldPerPixel,
} from '../geometry';

const cam: CameraState = { position: [0, 0, 10], focalPoint: [0, 0, 0], viewUp: [0, 1, 0], viewAngle: 30, parallel: false, parallelScale: 1 };

describe('projection and picking', () => {
  it('puts the focal point at the centre and +x to the right, +y up', () => {
    const p = projectPoints(cam, new Float32Array([0, 0, 0, 1, 0, 0, 0, 1, 0]), 800, 600);
    expect(p[0]).toBeCloseTo(400);
    expect(p[1]).toBeCloseTo(300);
    expect(p[2]).toBeCloseTo(10);
    expect(p[3]).toBeGreaterThan(400);
    expect(p[7]).toBeLessThan(300);
    // perspective: 1 unit at distance 10 with a 30° vertical angle is 300 / (10 tan 15°) px
    expect(p[3] - 400).toBeCloseTo(300 / (10 * Math.tan(Math.PI / 12)), 3);
  });

  it('picks the nearest of two overlapping particles, none off the particles, and skips clipped ones', () => {
    const pts = new Float32Array([0, 0, 0, 0, 0, 2, 3, 0, 0]); // the second is in front of the first
    expect(pickPoint(cam, pts, 800, 600, 400, 300, 0.1)).toBe(1);
    expect(pickPoint(cam, pts, 800, 600, 10, 10, 0.1)).toBe(-1);
    const clip = { origin: [0, 0, 1] as [number, number, number], normal: [0, 0, 1] as [number, number, number], thickness: 0 };
    expect(clipped(clip, 0, 0, 2)).toBe(true);
    expect(pickPoint(cam, pts, 800, 600, 400, 300, 0.1, 5, clip)).toBe(0);
  });

  it('world per pixel follows the view height', () => {
    expect(worldPerPixel({ ...cam, parallel: true, parallelScale: 3 }, 600)).toBeCloseTo(0.01);
    expect(worldPerPixel(cam, 600)).toBeCloseTo((2 * 10 * Math.tan(Math.PI / 12)) / 600);
  });
});

describe('framing, planes, scale bars', () => {
  it('robust bounds frame the body and ignore a few far ejecta', () => {
    const n = 10000;
    const pts = new Float32Array(3 * n);
    for (let i = 0; i < n; i++) {
      pts[3 * i] = (i % 100) / 100; pts[3 * i + 1] = Math.floor(i / 100) / 100; pts[3 * i + 2] = 0;
    }
    for (let i = 0; i < 20; i++) pts[3 * i] = 1000 + i; // 0.2 % far away
    const b = robustBounds(pts);
    expect(b[1]).toBeLessThan(1.2);
    expect(b[0]).toBeGreaterThan(-0.2);
    expect(b[3]).toBeGreaterThan(0.98);
  });

  it('slabs keep a layer behind the plane', () => {
    const p = { origin: [0, 0, 0] as [number, number, number], normal: [1, 0, 0] as [number, number, number], thickness: 0.5 };
    expect(clipped(p, -0.2, 0, 0)).toBe(false);
    expect(clipped(p, -0.7, 0, 0)).toBe(true);
    expect(clipped(p, 0.1, 0, 0)).toBe(true);
  });

  it('normals, planes and lengths', () => {
    const n = normalFromAngles(90, 0);
    expect(n[1]).toBeCloseTo(1);
    expect(normalFromAngles(0, 90)[2]).toBeCloseTo(1);
    expect(planeInBounds([0, 2, 0, 2, 0, 2], [1, 0, 0], 0.25)).toEqual([0.5, 1, 1]);
    expect(scaleBarLength(0.001, 120)).toBeCloseTo(0.1);
    expect(scaleBarLength(0.0003, 120)).toBeCloseTo(0.02);
    expect(formatLength(0.0254)).toBe('25.4 mm');
    expect(formatLength(2e-6)).toBe('2 µm');
    expect(formatLength(5)).toBe('5 m');
  });
});
