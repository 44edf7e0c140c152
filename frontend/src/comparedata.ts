/** Comparing runs (pure): scenario differences, matched snapshots, the t/t_end axis. */

type S = Record<string, unknown>;

/** Leaf values of a JSON object by dotted path ("bodies.0.velocity": "[0,0,-190]"). */
export function flatten(x: unknown, prefix = '', out = new Map<string, string>()): Map<string, string> {
  if (x !== null && typeof x === 'object' && !(Array.isArray(x) && x.every((v) => v === null || typeof v !== 'object'))) {
    for (const [k, v] of Object.entries(x as S)) flatten(v, prefix ? `${prefix}.${k}` : k, out);
  } else out.set(prefix, JSON.stringify(x));
  return out;
}

export interface DiffRow {
  path: string;
  /** one per scenario; null where the path is absent */
  values: (string | null)[];
}

/** The paths where the scenarios differ (absent counts as different), sorted. */
export function scenarioDiff(scenarios: unknown[], ignore: string[] = ['name', 'description']): DiffRow[] {
  const flat = scenarios.map((s) => flatten(s ?? {}));
  const paths = new Set<string>();
  for (const f of flat) for (const k of f.keys()) paths.add(k);
  const rows: DiffRow[] = [];
  for (const p of [...paths].sort()) {
    if (ignore.includes(p)) continue;
    const values = flat.map((f) => f.get(p) ?? null);
    if (values.some((v) => v !== values[0])) rows.push({ path: p, values });
  }
  return rows;
}

/** Index of the snapshot nearest time t (snapshot times ascending); -1 for none. */
export function nearestSnapshot(times: number[], t: number): number {
  let best = -1;
  for (let i = 0; i < times.length; i++) if (best < 0 || Math.abs(times[i] - t) < Math.abs(times[best] - t)) best = i;
  return best;
}

/** x values divided by t_end (for runs of very different durations on one plot). */
export function normalisedTime(t: number[], tEnd: number | null | undefined): number[] {
  return tEnd && tEnd > 0 ? t.map((v) => v / tEnd) : t;
}
