/** Time series helpers (pure): which quantities a /series answer has and how to plot them. */
import type { Line } from './plot';

export interface Quantity {
  key: string;
  label: string;
  unit: string;
  /** vector quantity: plot the norm */
  vector?: boolean;
}

const KNOWN: Quantity[] = [
  { key: 'total_energy', label: 'Total energy', unit: 'J' },
  { key: 'kinetic_energy', label: 'Kinetic energy', unit: 'J' },
  { key: 'internal_energy', label: 'Internal energy', unit: 'J' },
  { key: 'elastic_energy', label: 'Elastic (strain) energy', unit: 'J' },
  { key: 'potential_energy', label: 'Potential energy', unit: 'J' },
  { key: 'energy_error', label: 'Energy error', unit: '–' },
  { key: 'momentum', label: '|Momentum|', unit: 'kg m/s', vector: true },
  { key: 'angular_momentum', label: '|Angular momentum|', unit: 'kg m²/s', vector: true },
  { key: 'dt', label: 'Time step', unit: 's' },
  { key: 'damaged_fraction', label: 'Damaged fraction', unit: '–' },
  { key: 'damage_fraction', label: 'Damaged fraction', unit: '–' },
  { key: 'mean_damage', label: 'Mean damage', unit: '–' },
  { key: 'max_density_change', label: 'Max density change', unit: '–' },
];

function isNumArray(v: unknown): v is number[] {
  return Array.isArray(v) && v.length > 0 && (typeof v[0] === 'number' || v[0] === null);
}
function isVecArray(v: unknown): v is number[][] {
  return Array.isArray(v) && v.length > 0 && Array.isArray(v[0]);
}

/** Quantities present in any of the series, known ones first. */
export function seriesQuantities(all: Record<string, unknown>[]): Quantity[] {
  const keys = new Set<string>();
  for (const s of all) for (const [k, v] of Object.entries(s ?? {})) if (k !== 'time' && k !== 'step' && (isNumArray(v) || isVecArray(v))) keys.add(k);
  const out: Quantity[] = KNOWN.filter((q) => keys.has(q.key));
  for (const k of keys) if (!out.some((q) => q.key === k)) out.push({ key: k, label: k.replace(/_/g, ' '), unit: '', vector: all.some((s) => isVecArray(s?.[k])) });
  return out;
}

/** Values of a quantity (the norm for vectors). */
export function seriesValues(s: Record<string, unknown>, key: string): number[] {
  const v = s?.[key];
  if (isVecArray(v)) return v.map((row) => Math.sqrt(row.reduce((a, b) => a + (b ?? 0) * (b ?? 0), 0)));
  if (isNumArray(v)) return v.map((x) => (x === null ? NaN : x));
  return [];
}

/** q relative to its first value: (q - q0)/|q0| for energies, q/q0 otherwise; drift from 0 for vectors. */
export function relative(values: number[], key: string): number[] {
  if (values.length === 0) return values;
  const q0 = values[0];
  if (key.endsWith('energy')) return values.map((v) => (q0 === 0 ? v - q0 : (v - q0) / Math.abs(q0)));
  if (q0 === 0) return values.map((v) => v - q0);
  return values.map((v) => v / q0);
}

export function seriesLine(s: Record<string, unknown>, q: Quantity, label: string, rel = false): Line {
  const t = seriesValues(s, 'time');
  let y = seriesValues(s, q.key);
  if (rel) y = relative(y, q.key);
  const n = Math.min(t.length, y.length);
  return { label, x: t.slice(0, n), y: y.slice(0, n) };
}
