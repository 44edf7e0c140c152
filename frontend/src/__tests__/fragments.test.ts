import { describe, expect, it } from 'vitest';
import { findFragments, median } from '../fragments';

describe('friends-of-friends fragments', () => {
  it('finds two clusters, ordered by mass, with debris labelled -1', () => {
    // cluster A: 3 particles at x = 0, 0.5, 1; cluster B: 2 particles at x = 10, 10.5; one debris particle in A's chain
    const xs = [0, 0.5, 1, 10, 10.5, 1.5];
    const pos = new Float32Array(xs.flatMap((x) => [x, 0, 0]));
    const mass = new Float32Array([1, 1, 1, 5, 5, 1]);
    const vel = new Float32Array([1, 0, 1, 0, 1, 0, -2, 0, -2, 0, 0, 0]);
    const dmg = new Float32Array([0, 0.5, 0.9, 0, 0, 1]);
    const r = findFragments(pos, mass, vel, 2, dmg, 0.6);
    expect(r.fragments.map((f) => f.particles)).toEqual([2, 3]);
    expect(r.fragments[0].mass).toBe(10);
    expect(r.fragments[0].speed).toBeCloseTo(2);
    expect(r.fragments[1].speed).toBeCloseTo(1);
    expect(Array.from(r.labels)).toEqual([1, 1, 1, 0, 0, -1]);
    expect(r.totalMass).toBe(14);
  });

  it('links strictly shorter than the linking length, across cell borders', () => {
    const pos = new Float32Array([0.99, 0, 0, 1.01, 0, 0, 2.0, 0, 0]);
    const r = findFragments(pos, null, null, 3, null, 0.5);
    expect(r.fragments.length).toBe(2);
    expect(r.labels[0]).toBe(r.labels[1]);
    expect(median(new Float32Array([3, NaN, 1, 2]))).toBe(2);
  });
});
