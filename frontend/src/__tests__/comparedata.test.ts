import { describe, expect, it } from 'vitest';
import { flatten, nearestSnapshot, normalisedTime, scenarioDiff } from '../comparedata';

describe('comparing runs', () => {
  it('flattens to leaf paths, vectors kept whole', () => {
    const f = flatten({ a: { b: 1, v: [0, 0, -190] }, list: [{ x: 1 }] });
    expect(f.get('a.b')).toBe('1');
    expect(f.get('a.v')).toBe('[0,0,-190]');
    expect(f.get('list.0.x')).toBe('1');
  });

  it('lists only the differing paths, absent ones included', () => {
    const d = scenarioDiff([
      { name: 'a', resolution: { dx: 0.001 }, time: { t_end: 1 } },
      { name: 'b', resolution: { dx: 0.002 }, time: { t_end: 1 }, seed: 3 },
    ]);
    expect(d.map((r) => r.path)).toEqual(['resolution.dx', 'seed']);
    expect(d[1].values).toEqual([null, '3']);
  });

  it('matches snapshots by time and scales time by t_end', () => {
    expect(nearestSnapshot([0, 1e-5, 2e-5], 1.4e-5)).toBe(1);
    expect(nearestSnapshot([], 1)).toBe(-1);
    expect(normalisedTime([0, 5, 10], 10)).toEqual([0, 0.5, 1]);
    expect(normalisedTime([0, 5], null)).toEqual([0, 5]);
  });
});
