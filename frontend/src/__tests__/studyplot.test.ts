import { describe, expect, it } from 'vitest';
import { logDomain, logScale, logTicks, paretoFront, tickLabel } from '../studyplot';

describe('Pareto front', () => {
  it('matches the hand-made table of tests/core/test_study.py', () => {
    const pts = [[1, 0.5], [2, 0.3], [3, 0.35], [4, 0.1], [0.5, 0.9], [2, 0.3], [5, null], [1.5, 0.6]].map(([x, y]) => ({ x, y }));
    expect(paretoFront(pts)).toEqual([4, 0, 1, 5, 3]);
  });
  it('skips points that cannot be drawn on log axes', () => {
    expect(paretoFront([{ x: 1, y: 0 }, { x: NaN, y: 1 }, { x: 2, y: 1 }])).toEqual([2]);
    expect(paretoFront([])).toEqual([]);
  });
});

describe('log axes', () => {
  it('rounds the domain out to decades', () => {
    expect(logDomain([0.003, 0.2, null, -1])).toEqual([0.001, 1]);
    expect(logDomain([5, 5])).toEqual([1, 10]);
    expect(logDomain([10])).toEqual([10, 100]);
    expect(logDomain([])).toEqual([1, 10]);
  });
  it('maps logarithmically', () => {
    expect(logScale(1, 1, 100, 0, 200)).toBeCloseTo(0);
    expect(logScale(10, 1, 100, 0, 200)).toBeCloseTo(100);
    expect(logScale(100, 1, 100, 300, 100)).toBeCloseTo(100);
  });
  it('ticks decades, with 2 and 5 over short ranges', () => {
    expect(logTicks(0.001, 1)).toEqual([0.001, 0.01, 0.1, 1]);
    expect(logTicks(1, 100)).toEqual([1, 2, 5, 10, 20, 50, 100]);
    expect(tickLabel(0.01)).toBe('0.01');
    expect(tickLabel(1e-5)).toBe('1e-5');
    expect(tickLabel(2e6)).toBe('2e6');
  });
});
