import { describe, expect, it } from 'vitest';
import { progressFraction } from '../dom';

describe('progress fraction', () => {
  it("uses the worker's fraction when the record has one", () => {
    expect(progressFraction({ fraction: 0.25, time: 0.9, t_end: 1 })).toBe(0.25);
  });
  it('falls back to time / t_end for records without it', () => {
    expect(progressFraction({ time: 0.5, t_end: 2 })).toBe(0.25);
  });
  it('stays in [0, 1] and is 0 when unknown', () => {
    expect(progressFraction({ fraction: 1.2 })).toBe(1);
    expect(progressFraction({ time: -1, t_end: 1 })).toBe(0);
    expect(progressFraction({ fraction: NaN, time: 3, t_end: 0 })).toBe(0);
    expect(progressFraction(null)).toBe(0);
  });
});
