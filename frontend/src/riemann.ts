/**
 * The exact solution of the 1D Riemann problem for an ideal gas (Toro, "Riemann Solvers and
 * Numerical Methods for Fluid Dynamics", ch. 4): the reference the 1D job page overlays on a shock
 * tube (two touching ideal-gas bodies, such as the shipped Sod example).
 */

export interface GasState {
  rho: number;
  u: number;
  p: number;
}

export interface RiemannProfile {
  name: string;
  x: Float64Array;
  density: Float64Array;
  velocity: Float64Array;
  pressure: Float64Array;
  internal_energy: Float64Array;
}

/** Pressure function f_K(p) of one side and its derivative. */
function fK(p: number, s: GasState, g: number): [number, number] {
  const c = Math.sqrt((g * s.p) / s.rho);
  if (p > s.p) {
    const A = 2 / ((g + 1) * s.rho);
    const B = ((g - 1) / (g + 1)) * s.p;
    const q = Math.sqrt(A / (p + B));
    return [(p - s.p) * q, q * (1 - (p - s.p) / (2 * (B + p)))];
  }
  const r = p / s.p;
  return [((2 * c) / (g - 1)) * (Math.pow(r, (g - 1) / (2 * g)) - 1), (1 / (s.rho * c)) * Math.pow(r, -(g + 1) / (2 * g))];
}

/** Star-region pressure and velocity (Newton iteration from the two-rarefaction guess). */
export function starState(L: GasState, R: GasState, g: number): { p: number; u: number } {
  const cL = Math.sqrt((g * L.p) / L.rho), cR = Math.sqrt((g * R.p) / R.rho);
  const z = (g - 1) / (2 * g);
  let p = Math.pow((cL + cR - 0.5 * (g - 1) * (R.u - L.u)) / (cL / Math.pow(L.p, z) + cR / Math.pow(R.p, z)), 1 / z);
  p = Math.max(p, 1e-12);
  for (let it = 0; it < 100; it++) {
    const [fl, dl] = fK(p, L, g);
    const [fr, dr] = fK(p, R, g);
    const next = Math.max(1e-12, p - (fl + fr + R.u - L.u) / (dl + dr));
    const done = Math.abs(next - p) / (0.5 * (next + p)) < 1e-12;
    p = next;
    if (done) break;
  }
  const u = 0.5 * (L.u + R.u) + 0.5 * (fK(p, R, g)[0] - fK(p, L, g)[0]);
  return { p, u };
}

/** The state at similarity coordinate s = (x − x0) / t. */
export function sample(L: GasState, R: GasState, g: number, star: { p: number; u: number }, s: number): GasState {
  const { p: ps, u: us } = star;
  const gm = (g - 1) / (g + 1);
  if (s <= us) {
    const c = Math.sqrt((g * L.p) / L.rho);
    if (ps > L.p) {
      const SL = L.u - c * Math.sqrt(((g + 1) / (2 * g)) * (ps / L.p) + (g - 1) / (2 * g));
      if (s <= SL) return L;
      return { rho: L.rho * ((ps / L.p + gm) / (gm * (ps / L.p) + 1)), u: us, p: ps };
    }
    const cs = c * Math.pow(ps / L.p, (g - 1) / (2 * g));
    if (s <= L.u - c) return L;
    if (s >= us - cs) return { rho: L.rho * Math.pow(ps / L.p, 1 / g), u: us, p: ps };
    const k = 2 / (g + 1) + (gm / c) * (L.u - s);
    return { rho: L.rho * Math.pow(k, 2 / (g - 1)), u: (2 / (g + 1)) * (c + ((g - 1) / 2) * L.u + s), p: L.p * Math.pow(k, (2 * g) / (g - 1)) };
  }
  const c = Math.sqrt((g * R.p) / R.rho);
  if (ps > R.p) {
    const SR = R.u + c * Math.sqrt(((g + 1) / (2 * g)) * (ps / R.p) + (g - 1) / (2 * g));
    if (s >= SR) return R;
    return { rho: R.rho * ((ps / R.p + gm) / (gm * (ps / R.p) + 1)), u: us, p: ps };
  }
  const cs = c * Math.pow(ps / R.p, (g - 1) / (2 * g));
  if (s >= R.u + c) return R;
  if (s <= us + cs) return { rho: R.rho * Math.pow(ps / R.p, 1 / g), u: us, p: ps };
  const k = 2 / (g + 1) - (gm / c) * (R.u - s);
  return { rho: R.rho * Math.pow(k, 2 / (g - 1)), u: (2 / (g + 1)) * (-c + ((g - 1) / 2) * R.u + s), p: R.p * Math.pow(k, (2 * g) / (g - 1)) };
}

/** The exact profile on [x0, x1] at time t (m points). */
export function riemannProfile(L: GasState, R: GasState, g: number, xd: number, t: number, x0: number, x1: number, m = 800): RiemannProfile {
  const star = starState(L, R, g);
  const out: RiemannProfile = {
    name: 'exact Riemann solution', x: new Float64Array(m), density: new Float64Array(m), velocity: new Float64Array(m),
    pressure: new Float64Array(m), internal_energy: new Float64Array(m),
  };
  for (let i = 0; i < m; i++) {
    const x = x0 + ((x1 - x0) * i) / (m - 1);
    const st = t > 0 ? sample(L, R, g, star, (x - xd) / t) : x < xd ? L : R;
    out.x[i] = x;
    out.density[i] = st.rho;
    out.velocity[i] = st.u;
    out.pressure[i] = st.p;
    out.internal_energy[i] = st.p / ((g - 1) * st.rho);
  }
  return out;
}

type S = Record<string, any>; // eslint-disable-line @typescript-eslint/no-explicit-any

/**
 * The exact solution for a 1D scenario that is a shock tube: two ideal-gas box bodies of one γ that
 * touch (the left one's max is the right one's min). null for anything else.
 */
export function referenceFor(sc: S | null | undefined, t: number): RiemannProfile | null {
  if (!sc || Number(sc.dim) !== 1 || !Array.isArray(sc.bodies) || sc.bodies.length !== 2) return null;
  const bodies = [...sc.bodies].filter((b: S) => b?.shape?.kind === 'box');
  if (bodies.length !== 2) return null;
  bodies.sort((a: S, b: S) => Number(a.shape.min[0]) - Number(b.shape.min[0]));
  const [bl, br] = bodies;
  const xd = Number(bl.shape.max[0]);
  if (Math.abs(xd - Number(br.shape.min[0])) > 1e-9 * Math.max(1, Math.abs(xd))) return null;
  const state = (b: S): [GasState, number] | null => {
    const m = sc.materials?.[b.material];
    const eos = m?.eos;
    if (!m || (eos?.kind ?? (m.preset === 'ideal_gas' ? 'ideal_gas' : '')) !== 'ideal_gas') return null;
    const g = Number(eos?.gamma ?? 1.4);
    const rho = Number(b.density ?? m.density);
    const p = Number(b.pressure);
    if (!(rho > 0) || !(p > 0) || !(g > 1)) return null;
    return [{ rho, u: Number(b.velocity?.[0] ?? 0), p }, g];
  };
  const a = state(bl), b = state(br);
  if (!a || !b || Math.abs(a[1] - b[1]) > 1e-12) return null;
  const prof = riemannProfile(a[0], b[0], a[1], xd, t, Number(bl.shape.min[0]), Number(br.shape.max[0]));
  if (sc.reference === 'sod_shock_tube') prof.name = 'exact Sod solution';
  return prof;
}
