import { describe, expect, it } from 'vitest';
import { referenceFor, riemannProfile, starState } from '../riemann';

const L = { rho: 1, u: 0, p: 1 };
const R = { rho: 0.125, u: 0, p: 0.1 };

describe('exact Riemann solution', () => {
  it('gives Toro\'s star state for Sod (test 1: p* = 0.30313, u* = 0.92745)', () => {
    const s = starState(L, R, 1.4);
    expect(s.p).toBeCloseTo(0.30313, 4);
    expect(s.u).toBeCloseTo(0.92745, 4);
  });

  it('has the Sod plateaus at t = 0.2 (post-shock density 0.26557, contact-left 0.42632)', () => {
    const p = riemannProfile(L, R, 1.4, 0.5, 0.2, 0, 1, 1001);
    const at = (x: number) => Math.round(x * 1000);
    expect(p.density[at(0.05)]).toBeCloseTo(1, 6); // undisturbed left
    expect(p.density[at(0.95)]).toBeCloseTo(0.125, 6); // undisturbed right
    expect(p.density[at(0.6)]).toBeCloseTo(0.42632, 4); // between rarefaction tail and contact (x ≈ 0.5 + 0.927 · 0.2 = 0.685)
    expect(p.density[at(0.75)]).toBeCloseTo(0.26557, 4); // between contact and shock (shock at ≈ 0.850)
    expect(p.pressure[at(0.75)]).toBeCloseTo(0.30313, 4);
    expect(p.density[at(0.86)]).toBeCloseTo(0.125, 6);
  });

  it('recognises the shipped Sod scenario and nothing else', () => {
    const sc = {
      dim: 1, reference: 'sod_shock_tube',
      materials: { gas: { preset: 'ideal_gas', density: 1, eos: { kind: 'ideal_gas', gamma: 1.4 } }, gas_right: { preset: 'ideal_gas', density: 0.125, eos: { kind: 'ideal_gas', gamma: 1.4 } } },
      bodies: [
        { material: 'gas', shape: { kind: 'box', min: [-0.5], max: [0.5] }, pressure: 1 },
        { material: 'gas_right', shape: { kind: 'box', min: [0.5], max: [1.5] }, pressure: 0.1 },
      ],
    };
    const r = referenceFor(sc, 0.2);
    expect(r?.name).toBe('exact Sod solution');
    expect(r?.x[0]).toBe(-0.5);
    expect(referenceFor({ ...sc, dim: 2 }, 0.2)).toBeNull();
    expect(referenceFor({ ...sc, bodies: [sc.bodies[0]] }, 0.2)).toBeNull();
  });
});
