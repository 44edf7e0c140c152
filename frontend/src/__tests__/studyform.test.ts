import { describe, expect, it } from 'vitest';
import { parseList, runCount, studySpec } from '../studyform';

describe('study form', () => {
  it('parses value lists and counts runs as the product of the axes', () => {
    expect(parseList('0.005, 0.0025 0.00125')).toEqual([0.005, 0.0025, 0.00125]);
    expect(parseList('1, x')).toBeNull();
    expect(runCount({ dx: [1, 2, 3], kernel: ['a', 'b'] })).toBe(6);
    expect(runCount({})).toBe(1);
  });
  it('writes the study JSON, metric only when given', () => {
    const s = studySpec({ name: 'n', base: { dim: 1 }, axes: { dx: [1] }, reference: 'analytic', metric: ' ' });
    expect(s).toEqual({ name: 'n', base: { dim: 1 }, axes: { dx: [1] }, reference: 'analytic' });
    expect(studySpec({ name: '', base: null, axes: {}, reference: 'finest', metric: 'l1' }).metric).toBe('l1');
  });
});
