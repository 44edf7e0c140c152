import { describe, expect, it } from 'vitest';
import { getAt, locToPath, pathFromMessage, setAt, singular, splitUnit } from '../schemaform';

describe('schema form helpers (pure)', () => {
  it('splits units out of the schema descriptions', () => {
    expect(splitUnit('lattice spacing [m]; default resolution.dx')).toEqual({ text: 'lattice spacing; default resolution.dx', unit: 'm' });
    expect(splitUnit('initial velocity [m/s], one entry per dimension')).toEqual({ text: 'initial velocity, one entry per dimension', unit: 'm/s' });
    expect(splitUnit('adiabatic index [-]')).toEqual({ text: 'adiabatic index', unit: '' });
    // a list in brackets is not a unit
    expect(splitUnit("library material: one of ['basalt', 'ice']").unit).toBe('');
  });
  it('finds the field a model-validator message names', () => {
    expect(pathFromMessage('Value error, bodies[0].dx: spacing 0.8 m is too coarse')).toEqual(['bodies', 0, 'dx']);
    expect(pathFromMessage('output.snapshot_interval: larger than time.t_end')).toEqual(['output', 'snapshot_interval']);
    expect(pathFromMessage('Input should be greater than 0')).toBeNull();
  });
  it('maps pydantic locations onto the model, skipping union tags', () => {
    const model = { materials: { rock: { eos: { kind: 'tillotson', A: -1 } } }, bodies: [{ dx: 1 }] };
    expect(locToPath(model, ['materials', 'rock', 'eos', 'tillotson', 'A'])).toEqual(['materials', 'rock', 'eos', 'A']);
    expect(locToPath(model, ['bodies', 0, 'dx'])).toEqual(['bodies', 0, 'dx']);
    expect(locToPath(model, ['bodies', '0', 'dx'])).toEqual(['bodies', 0, 'dx']);
  });
  it('sets, creates and deletes nested values', () => {
    const m: Record<string, unknown> = {};
    setAt(m, ['physics', 'xsph', 'epsilon'], 0.5);
    expect(getAt(m, ['physics', 'xsph', 'epsilon'])).toBe(0.5);
    setAt(m, ['bodies', 0, 'name'], 'a');
    expect(Array.isArray(m.bodies)).toBe(true);
    setAt(m, ['physics', 'xsph'], undefined);
    expect(getAt(m, ['physics', 'xsph'])).toBeUndefined();
  });
  it('names one item of a list', () => {
    expect(singular('Bodies')).toBe('body');
    expect(singular('Materials')).toBe('material');
    expect(singular('Walls')).toBe('wall');
  });
});
