/** An SVG sketch of a scenario's bodies (x-y projection), coloured by material, with velocity arrows. */
import { CATEGORY_COLOURS, formatValue } from './colors';

type S = Record<string, any>; // eslint-disable-line @typescript-eslint/no-explicit-any
const NS = 'http://www.w3.org/2000/svg';

function el(tag: string, attrs: Record<string, string | number>, text?: string) {
  const e = document.createElementNS(NS, tag);
  for (const [k, v] of Object.entries(attrs)) e.setAttribute(k, String(v));
  if (text) e.textContent = text;
  return e;
}

interface Shape2 { kind: 'rect' | 'circle' | 'ring'; x0: number; y0: number; x1: number; y1: number; cx: number; cy: number; r: number; r2?: number }

function project(shape: S, dim: number): Shape2 | null {
  const c = (v: number[] | undefined, i: number) => (v && v.length > i ? Number(v[i]) : 0);
  const oneD = dim === 1;
  if (shape?.kind === 'box') {
    const x0 = c(shape.min, 0), x1 = c(shape.max, 0);
    const y0 = oneD ? 0 : c(shape.min, 1), y1 = oneD ? (x1 - x0) * 0.05 : c(shape.max, 1);
    return { kind: 'rect', x0, y0, x1, y1, cx: (x0 + x1) / 2, cy: (y0 + y1) / 2, r: 0 };
  }
  if (shape?.kind === 'sphere') {
    const cx = c(shape.center, 0), cy = oneD ? 0 : c(shape.center, 1), r = Number(shape.radius) || 0;
    if (oneD) return { kind: 'rect', x0: cx - r, x1: cx + r, y0: 0, y1: r * 0.1, cx, cy: r * 0.05, r };
    return { kind: 'circle', x0: cx - r, x1: cx + r, y0: cy - r, y1: cy + r, cx, cy, r };
  }
  if (shape?.kind === 'cylinder') {
    const cx = c(shape.center, 0), cy = c(shape.center, 1), r = Number(shape.radius) || 0, L = Number(shape.length) || 0;
    if (shape.axis === 'z' || !shape.axis) return { kind: 'circle', x0: cx - r, x1: cx + r, y0: cy - r, y1: cy + r, cx, cy, r };
    const [hx, hy] = shape.axis === 'x' ? [L / 2, r] : [r, L / 2];
    return { kind: 'rect', x0: cx - hx, x1: cx + hx, y0: cy - hy, y1: cy + hy, cx, cy, r };
  }
  if (shape?.kind === 'ring') {
    const cx = c(shape.center, 0), cy = c(shape.center, 1), r = Number(shape.outer_radius) || 0, r2 = Number(shape.inner_radius) || 0;
    return { kind: 'ring', x0: cx - r, x1: cx + r, y0: cy - r, y1: cy + r, cx, cy, r, r2 };
  }
  return null;
}

export function sceneSketch(sc: S, width = 360, height = 220): SVGSVGElement {
  const svg = el('svg', { viewBox: `0 0 ${width} ${height}`, width, height, class: 'scene-sketch' }) as SVGSVGElement;
  const dim = Number(sc?.dim) || 3;
  const mats = Object.keys(sc?.materials ?? {});
  const shapes = ((sc?.bodies ?? []) as S[]).map((b) => ({ b, s: project(b.shape, dim) })).filter((x) => x.s) as { b: S; s: Shape2 }[];
  if (!shapes.length) {
    svg.append(el('text', { x: width / 2, y: height / 2, 'text-anchor': 'middle', fill: '#888' }, 'no bodies'));
    return svg;
  }
  let x0 = Math.min(...shapes.map((x) => x.s.x0)), x1 = Math.max(...shapes.map((x) => x.s.x1));
  let y0 = Math.min(...shapes.map((x) => x.s.y0)), y1 = Math.max(...shapes.map((x) => x.s.y1));
  const pad = 0.12 * Math.max(x1 - x0, y1 - y0, 1e-12);
  x0 -= pad; x1 += pad; y0 -= pad; y1 += pad;
  const k = Math.min((width - 20) / (x1 - x0), (height - 30) / (y1 - y0));
  const ox = (width - k * (x1 - x0)) / 2, oy = (height - 10 - k * (y1 - y0)) / 2;
  const X = (x: number) => ox + (x - x0) * k;
  const Y = (y: number) => height - 10 - oy - (y - y0) * k;
  // walls
  for (const w of (sc?.boundaries?.walls ?? []) as S[]) {
    const p = w.point ?? [0, 0], nrm = w.normal ?? [0, 1];
    const nx = Number(nrm[0]) || 0, ny = dim > 1 ? Number(nrm[1]) || 0 : 0;
    const tx = -ny, ty = nx, L = 2 * (x1 - x0);
    svg.append(el('line', { x1: X(p[0] - tx * L), y1: Y((p[1] ?? 0) - ty * L), x2: X(p[0] + tx * L), y2: Y((p[1] ?? 0) + ty * L), stroke: '#aaa', 'stroke-width': 3, 'stroke-dasharray': '6 3' }));
  }
  for (const { b, s } of shapes) {
    const mi = Math.max(0, mats.indexOf(b.material));
    const [r, g, bl] = CATEGORY_COLOURS[mi % 10];
    const fill = `rgba(${r},${g},${bl},0.55)`, stroke = `rgb(${r},${g},${bl})`;
    if (s.kind === 'rect') svg.append(el('rect', { x: X(s.x0), y: Y(s.y1), width: Math.max(1, (s.x1 - s.x0) * k), height: Math.max(1, (s.y1 - s.y0) * k), fill, stroke }));
    else if (s.kind === 'circle') svg.append(el('circle', { cx: X(s.cx), cy: Y(s.cy), r: Math.max(1, s.r * k), fill, stroke }));
    else {
      svg.append(el('circle', { cx: X(s.cx), cy: Y(s.cy), r: s.r * k, fill, stroke }));
      svg.append(el('circle', { cx: X(s.cx), cy: Y(s.cy), r: (s.r2 ?? 0) * k, fill: '#16161a', stroke }));
    }
    svg.append(el('text', { x: X(s.cx), y: Y(s.cy) + 4, 'text-anchor': 'middle', fill: '#fff', 'font-size': 11 }, String(b.name ?? '')));
    const v = b.velocity as number[] | undefined;
    if (v && v.some((c) => c)) {
      const vx = Number(v[0]) || 0, vy = dim > 1 ? Number(v[1]) || 0 : 0;
      const sp = Math.hypot(vx, vy);
      if (sp > 0) {
        const len = 40, ex = X(s.cx) + (vx / sp) * len, ey = Y(s.cy) - (vy / sp) * len;
        svg.append(el('line', { x1: X(s.cx), y1: Y(s.cy), x2: ex, y2: ey, stroke: '#ffd166', 'stroke-width': 2, 'marker-end': 'url(#arrow)' }));
        svg.append(el('text', { x: ex + 4, y: ey - 4, fill: '#ffd166', 'font-size': 10 }, `${formatValue(Math.hypot(...v.map(Number)))} m/s`));
      }
    }
  }
  const defs = el('defs', {});
  const marker = el('marker', { id: 'arrow', markerWidth: 8, markerHeight: 8, refX: 6, refY: 4, orient: 'auto' });
  marker.append(el('path', { d: 'M0,0 L8,4 L0,8 z', fill: '#ffd166' }));
  defs.append(marker);
  svg.prepend(defs);
  // scale bar
  const span = (x1 - x0) / 4;
  const mag = Math.pow(10, Math.floor(Math.log10(span)));
  const bar = [1, 2, 5].map((m) => m * mag).filter((v) => v <= span).pop() ?? mag;
  svg.append(el('line', { x1: 10, y1: height - 6, x2: 10 + bar * k, y2: height - 6, stroke: '#ccc', 'stroke-width': 2 }));
  svg.append(el('text', { x: 14 + bar * k, y: height - 3, fill: '#ccc', 'font-size': 10 }, `${formatValue(bar)} m`));
  svg.append(el('text', { x: width - 6, y: 12, 'text-anchor': 'end', fill: '#888', 'font-size': 10 }, dim === 3 ? 'x–y projection' : dim === 2 ? 'x–y plane' : 'x axis'));
  return svg;
}
