/** Error against wall time on log axes for a study (SVG; pure helpers are unit-tested). */

export interface Pt {
  x: number | null | undefined; // cost (wall seconds)
  y: number | null | undefined; // error
}

function usable(p: Pt): boolean {
  return p.x != null && p.y != null && Number.isFinite(p.x) && Number.isFinite(p.y) && p.x > 0 && p.y > 0;
}

/**
 * Indices of the points not dominated by another (lower or equal in both, lower in one), ordered
 * by cost.  Same rule as sphcore.study.pareto_front; points with a missing, non-finite or
 * non-positive coordinate are never on the front (they cannot be drawn on log axes).
 */
export function paretoFront(points: Pt[]): number[] {
  const ok = points.map((p, i) => [p, i] as const).filter(([p]) => usable(p));
  const front = ok.filter(([p, i]) =>
    !ok.some(([q, j]) => j !== i && q.x! <= p.x! && q.y! <= p.y! && (q.x! < p.x! || q.y! < p.y!)));
  return front.map(([, i]) => i).sort((a, b) => points[a].x! - points[b].x! || points[a].y! - points[b].y!);
}

/** Decade-aligned log domain covering the positive finite values ([1, 10] when there are none). */
export function logDomain(values: (number | null | undefined)[]): [number, number] {
  const v = values.filter((x): x is number => x != null && Number.isFinite(x) && x > 0);
  if (v.length === 0) return [1, 10];
  let lo = Math.floor(Math.log10(Math.min(...v)) + 1e-12);
  let hi = Math.ceil(Math.log10(Math.max(...v)) - 1e-12);
  if (hi <= lo) hi = lo + 1;
  return [10 ** lo, 10 ** hi];
}

/** Map v in [lo, hi] (log) to [a, b] (pixels; b < a for an upward y axis). */
export function logScale(v: number, lo: number, hi: number, a: number, b: number): number {
  const t = (Math.log10(v) - Math.log10(lo)) / (Math.log10(hi) - Math.log10(lo));
  return a + t * (b - a);
}

/** Decades (and, over at most two decades, 2x and 5x) inside [lo, hi]. */
export function logTicks(lo: number, hi: number): number[] {
  const out: number[] = [];
  const d0 = Math.floor(Math.log10(lo) + 1e-12);
  const d1 = Math.ceil(Math.log10(hi) - 1e-12);
  const minor = d1 - d0 <= 2;
  for (let d = d0; d <= d1; d++) {
    for (const m of minor ? [1, 2, 5] : [1]) {
      const v = m * 10 ** d;
      if (v >= lo * (1 - 1e-9) && v <= hi * (1 + 1e-9)) out.push(Number(v.toPrecision(12)));
    }
  }
  return out;
}

export function tickLabel(v: number): string {
  const e = Math.floor(Math.log10(v) + 1e-12);
  const m = Math.round(v / 10 ** e);
  if (e >= -2 && e <= 3) return String(Number(v.toPrecision(3)));
  return m === 1 ? `1e${e}` : `${m}e${e}`;
}

const SVG = 'http://www.w3.org/2000/svg';

function el(name: string, attrs: Record<string, string | number>, ...children: (Node | string)[]) {
  const e = document.createElementNS(SVG, name);
  for (const [k, v] of Object.entries(attrs)) e.setAttribute(k, String(v));
  for (const c of children) e.append(c);
  return e;
}

export interface PlotPoint extends Pt {
  label: string;
  id?: string | null;
  group?: string;
}

/** Draw the plot; `onPick(i)` is called when point i is clicked. */
export function errorCostPlot(points: PlotPoint[], o: { xLabel: string; yLabel: string; width?: number; height?: number; onPick?: (i: number) => void }): SVGSVGElement {
  const W = o.width ?? 640, H = o.height ?? 380, L = 70, R = 16, T = 16, B = 46;
  const [x0, x1] = logDomain(points.map((p) => p.x));
  const [y0, y1] = logDomain(points.map((p) => p.y));
  const sx = (v: number) => logScale(v, x0, x1, L, W - R);
  const sy = (v: number) => logScale(v, y0, y1, H - B, T);
  const svg = el('svg', { viewBox: `0 0 ${W} ${H}`, class: 'study-plot', role: 'img' }) as SVGSVGElement;
  svg.append(el('rect', { x: L, y: T, width: W - L - R, height: H - T - B, fill: 'none', stroke: '#555' }));
  for (const t of logTicks(x0, x1)) {
    svg.append(el('line', { x1: sx(t), x2: sx(t), y1: T, y2: H - B, stroke: '#333' }),
      el('text', { x: sx(t), y: H - B + 16, 'text-anchor': 'middle', fill: '#bbb', 'font-size': 11 }, tickLabel(t)));
  }
  for (const t of logTicks(y0, y1)) {
    svg.append(el('line', { x1: L, x2: W - R, y1: sy(t), y2: sy(t), stroke: '#333' }),
      el('text', { x: L - 6, y: sy(t) + 4, 'text-anchor': 'end', fill: '#bbb', 'font-size': 11 }, tickLabel(t)));
  }
  svg.append(el('text', { x: (L + W - R) / 2, y: H - 8, 'text-anchor': 'middle', fill: '#ddd', 'font-size': 12 }, o.xLabel),
    el('text', { x: 14, y: (T + H - B) / 2, 'text-anchor': 'middle', fill: '#ddd', 'font-size': 12, transform: `rotate(-90 14 ${(T + H - B) / 2})` }, o.yLabel));
  const front = paretoFront(points);
  if (front.length > 1) {
    svg.append(el('polyline', { points: front.map((i) => `${sx(points[i].x!)},${sy(points[i].y!)}`).join(' '), fill: 'none', stroke: '#f28e2b', 'stroke-width': 1.5, 'stroke-dasharray': '4 3' }));
  }
  const groups = [...new Set(points.map((p) => p.group ?? ''))];
  const colours = ['#4e79a7', '#59a14f', '#b07aa1', '#76b7b2', '#edc948', '#e15759'];
  points.forEach((p, i) => {
    if (!usable(p)) return;
    const onFront = front.includes(i);
    const c = el('circle', {
      cx: sx(p.x!), cy: sy(p.y!), r: onFront ? 7 : 5, class: onFront ? 'pt pareto' : 'pt',
      fill: onFront ? '#f28e2b' : colours[groups.indexOf(p.group ?? '') % colours.length],
      stroke: onFront ? '#fff' : 'none', 'stroke-width': 1.5, 'data-index': i, style: 'cursor: pointer',
    }, el('title', {}, `${p.label}\nwall ${p.x!.toPrecision(3)} s, error ${p.y!.toPrecision(3)}${onFront ? ' (Pareto)' : ''}`));
    if (o.onPick) c.addEventListener('click', () => o.onPick!(i));
    svg.append(c);
  });
  return svg;
}
