import { describe, expect, it } from 'vitest';
import { chroma, DEFAULT_DIVERGING, PRESET_INFO, PRESETS, presetName, presetTable, turboRGB } from '../colormaps';

describe('colour-map presets', () => {
  it('builds every listed preset from a map that exists (no silent grey fallback)', () => {
    const grey = presetTable('Grayscale');
    for (const p of PRESET_INFO) {
      const t = presetTable(p.name);
      expect(t.length).toBe(1024);
      if (p.grey) {
        expect(chroma(t), p.name).toBeLessThan(3);
      } else {
        expect(chroma(t), p.name).toBeGreaterThan(100);
        expect(Array.from(t), p.name).not.toEqual(Array.from(grey));
      }
    }
  });

  it('throws for an unknown name', () => {
    expect(() => presetTable('No Such Map')).toThrow(/unknown colour map/);
  });

  it('Turbo runs dark blue → green → red, Jet blue → red', () => {
    const [r0, , b0] = turboRGB(0.15);
    const [r1, g1] = turboRGB(1);
    expect(b0).toBeGreaterThan(r0);
    expect(r1).toBeGreaterThan(g1);
    expect(turboRGB(0.5)[1]).toBeGreaterThan(0.8);
    const jet = presetTable('Jet');
    expect(jet[2]).toBeGreaterThan(jet[0] + 50); // first entry blue
    expect(jet[1020]).toBeGreaterThan(jet[1022] + 50); // last entry red
  });

  it('the diverging default is white-ish in the middle and differs at the ends', () => {
    const t = presetTable(DEFAULT_DIVERGING);
    const mid = 4 * 128;
    expect(Math.min(t[mid], t[mid + 1], t[mid + 2])).toBeGreaterThan(180);
    expect(t[2]).toBeGreaterThan(t[0]); // low end blue
    expect(t[1020]).toBeGreaterThan(t[1022]); // high end red
  });

  it('accepts the vtk.js names of older links', () => {
    expect(presetName('Viridis (matplotlib)')).toBe('Viridis');
    expect(presetName('Turbo')).toBe('Turbo');
    expect(presetName('nope')).toBeNull();
    expect(PRESETS).toContain('Jet');
  });
});
