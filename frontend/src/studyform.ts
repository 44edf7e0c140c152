/**
 * A form for convergence and sensitivity studies: a base scenario (a shipped example), the axes to
 * vary, the reference and the metric. It writes the study JSON (`sphcore.study.Study`); the number
 * of runs is the product of the axes' lengths.
 */
import { fill, h } from './dom';

type S = Record<string, any>; // eslint-disable-line @typescript-eslint/no-explicit-any

export const KERNELS = ['cubic_spline', 'wendland_c2', 'wendland_c4', 'quintic_spline'];
export const SCHEMES = ['predictor_corrector', 'rk2_midpoint', 'leapfrog'];
const NUMERIC_AXES: [string, string][] = [
  ['dx', 'particle spacing dx [m]'], ['h_over_dx', 'h / dx'], ['courant', 'Courant factor'], ['av_alpha', 'AV alpha'], ['av_beta', 'AV beta'],
];
export const MAX_RUNS = 64;

/** "0.005, 0.0025 0.00125" → numbers; null when a part is not a number. */
export function parseList(text: string): number[] | null {
  const parts = text.split(/[\s,;]+/).filter(Boolean);
  const vals = parts.map(Number);
  return vals.every(Number.isFinite) ? vals : null;
}

/** Runs of a study: the product of the varied axes' lengths (1 with none). */
export function runCount(axes: Record<string, unknown[]>): number {
  return Object.values(axes).reduce((n, v) => n * (v.length || 1), 1);
}

export interface StudyFormState {
  name: string;
  base: S | null;
  axes: Record<string, unknown[]>;
  reference: 'analytic' | 'finest';
  metric: string;
}

/** The study JSON the form describes. */
export function studySpec(s: StudyFormState): S {
  const spec: S = { name: s.name || 'study', base: s.base, axes: s.axes, reference: s.reference };
  if (s.metric.trim()) spec.metric = s.metric.trim();
  return spec;
}

export function studyForm(examples: { name: string; title?: string; scenario: S }[], onChange: (spec: S, runs: number, problems: string[]) => void): HTMLElement {
  const name = h('input#sf-name', { type: 'text', value: 'convergence study', 'aria-label': 'study name' }) as HTMLInputElement;
  const base = h('select#sf-base', { 'aria-label': 'base scenario' }, examples.map((e) => h('option', { value: e.name }, e.title || e.name))) as HTMLSelectElement;
  const num: Record<string, HTMLInputElement> = {};
  for (const [k, label] of NUMERIC_AXES) num[k] = h(`input#sf-${k}`, { type: 'text', placeholder: 'values, comma separated (empty: the base value)', 'aria-label': label }) as HTMLInputElement;
  const checks = (kind: string, opts: string[]) => opts.map((o) => h('label.check', h('input', { type: 'checkbox', value: o, 'data-axis': kind, 'aria-label': `${kind} ${o}` }), ` ${o}`));
  const reference = h('select#sf-reference', { 'aria-label': 'reference' },
    h('option', { value: 'analytic' }, 'analytic solution of the base scenario'), h('option', { value: 'finest' }, 'the finest run (smallest dx)')) as HTMLSelectElement;
  const metric = h('input#sf-metric', { type: 'text', placeholder: "default: the reference's primary metric", 'aria-label': 'metric' }) as HTMLInputElement;
  const count = h('div#sf-runs.small');
  const root = h('div.study-form#study-form',
    h('div.sf-grid',
      h('label', 'name', name), h('label', 'base scenario', base),
      ...NUMERIC_AXES.map(([k, label]) => h('label', label, num[k])),
      h('div', h('div.small.muted', 'kernels'), ...checks('kernel', KERNELS)),
      h('div', h('div.small.muted', 'integrators'), ...checks('scheme', SCHEMES)),
      h('label', 'compare against', reference), h('label', 'metric', metric)),
    count);
  const emit = () => {
    const problems: string[] = [];
    const axes: Record<string, unknown[]> = {};
    for (const [k, label] of NUMERIC_AXES) {
      if (!num[k].value.trim()) {
        num[k].classList.remove('invalid');
        continue;
      }
      const v = parseList(num[k].value);
      num[k].classList.toggle('invalid', !v);
      if (!v) problems.push(`${label}: not a list of numbers`);
      else axes[k] = v;
    }
    for (const kind of ['kernel', 'scheme']) {
      const on = [...root.querySelectorAll<HTMLInputElement>(`input[data-axis='${kind}']:checked`)].map((c) => c.value);
      if (on.length) axes[kind] = on;
    }
    if (!Object.keys(axes).length) problems.push('vary at least one axis');
    if (reference.value === 'finest' && !axes.dx) problems.push("'the finest run' needs dx values");
    const ex = examples.find((e) => e.name === base.value);
    const runs = runCount(axes);
    if (runs > MAX_RUNS) problems.push(`${runs} runs exceed the limit of ${MAX_RUNS}`);
    fill(count, `${runs} run${runs === 1 ? '' : 's'}`, problems.length ? h('span.error', ` · ${problems.join('; ')}`) : null);
    onChange(studySpec({ name: name.value, base: ex ? ex.scenario : null, axes, reference: reference.value as 'analytic', metric: metric.value }), runs, problems);
  };
  root.addEventListener('input', emit);
  root.addEventListener('change', emit);
  queueMicrotask(emit);
  return root;
}
