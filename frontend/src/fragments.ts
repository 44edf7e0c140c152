/**
 * Fragments in the browser: friends-of-friends over the particles with damage < 1 (links shorter
 * than the linking length), the rule of the worker's `sphcore.fracture.fragments`. Labels are
 * numbered by mass, descending (0 = the largest); debris (damage >= 1) gets -1.
 */

export interface FragmentInfo {
  label: number;
  particles: number;
  mass: number;
  /** |centre-of-mass velocity| [m/s] */
  speed: number;
}

export interface FragmentResult {
  labels: Int32Array;
  fragments: FragmentInfo[];
  /** mass of all particles (debris included) */
  totalMass: number;
}

function find(parent: Int32Array, i: number): number {
  while (parent[i] !== i) {
    parent[i] = parent[parent[i]];
    i = parent[i];
  }
  return i;
}

/**
 * pos: xyz interleaved (3 per particle, padded for 1D/2D); vel: `vdim` components per particle
 * (or null); mass and damage per particle (null: unit mass, no damage).
 */
export function findFragments(pos: Float32Array, mass: Float32Array | null, vel: Float32Array | null, vdim: number,
  damage: Float32Array | null, link: number): FragmentResult {
  const n = pos.length / 3;
  const parent = new Int32Array(n);
  for (let i = 0; i < n; i++) parent[i] = i;
  const intact = (i: number) => !damage || damage[i] < 1;
  const L2 = link * link;
  const cell = (v: number) => Math.floor(v / link);
  // hashed cell list: key "ix,iy,iz" → particle indices
  const cells = new Map<string, number[]>();
  for (let i = 0; i < n; i++) {
    if (!intact(i)) continue;
    const k = `${cell(pos[3 * i])},${cell(pos[3 * i + 1])},${cell(pos[3 * i + 2])}`;
    let list = cells.get(k);
    if (!list) cells.set(k, (list = []));
    list.push(i);
  }
  const union = (a: number, b: number) => {
    const ra = find(parent, a), rb = find(parent, b);
    if (ra === rb) return;
    if (ra < rb) parent[rb] = ra;
    else parent[ra] = rb;
  };
  for (const [k, list] of cells) {
    const [cx, cy, cz] = k.split(',').map(Number);
    for (let dx = -1; dx <= 1; dx++) for (let dy = -1; dy <= 1; dy++) for (let dz = -1; dz <= 1; dz++) {
      const other = cells.get(`${cx + dx},${cy + dy},${cz + dz}`);
      if (!other) continue;
      for (const i of list) {
        const xi = pos[3 * i], yi = pos[3 * i + 1], zi = pos[3 * i + 2];
        for (const j of other) {
          if (j <= i) continue;
          const ex = pos[3 * j] - xi, ey = pos[3 * j + 1] - yi, ez = pos[3 * j + 2] - zi;
          if (ex * ex + ey * ey + ez * ez < L2) union(i, j);
        }
      }
    }
  }
  // gather per root
  const byRoot = new Map<number, { particles: number; mass: number; p: number[]; first: number }>();
  let totalMass = 0;
  for (let i = 0; i < n; i++) {
    const m = mass ? mass[i] : 1;
    totalMass += m;
    if (!intact(i)) continue;
    const r = find(parent, i);
    let f = byRoot.get(r);
    if (!f) byRoot.set(r, (f = { particles: 0, mass: 0, p: [0, 0, 0], first: i }));
    f.particles++;
    f.mass += m;
    if (vel) for (let c = 0; c < vdim; c++) f.p[c] += m * vel[vdim * i + c];
  }
  const roots = [...byRoot.entries()].sort((a, b) => b[1].mass - a[1].mass || a[1].first - b[1].first);
  const labelOf = new Map<number, number>();
  const fragments: FragmentInfo[] = roots.map(([r, f], k) => {
    labelOf.set(r, k);
    return { label: k, particles: f.particles, mass: f.mass, speed: f.mass > 0 ? Math.hypot(...f.p) / f.mass : 0 };
  });
  const labels = new Int32Array(n).fill(-1);
  for (let i = 0; i < n; i++) if (intact(i)) labels[i] = labelOf.get(find(parent, i))!;
  return { labels, fragments, totalMass };
}

/** Median of the finite values (for the linking length: about one smoothing length). */
export function median(values: Float32Array): number {
  const a = Float32Array.from(values).filter(Number.isFinite).sort();
  return a.length ? a[Math.floor(a.length / 2)] : 0;
}
