/** Line plots with uPlot (small, fast, canvas). */
import uPlot from 'uplot';
import 'uplot/dist/uPlot.min.css';

import { formatValue } from './colors';
import { fill, h } from './dom';

export const PALETTE = ['#4e79a7', '#f28e2b', '#e15759', '#76b7b2', '#59a14f', '#edc948', '#b07aa1', '#ff9da7', '#9c755f', '#bab0ac'];

export interface Line {
  label: string;
  x: ArrayLike<number>;
  y: ArrayLike<number | null>;
  colour?: string;
  dash?: number[];
  points?: boolean;
}

export interface PlotOptions {
  title: string;
  xLabel: string;
  yLabel: string;
  logX?: boolean;
  logY?: boolean;
  height?: number;
  points?: boolean;
}

const plots = new WeakMap<HTMLElement, uPlot>();

/** Draw (or redraw) a plot of several lines with their own x into `box`. */
export function linePlot(box: HTMLElement, lines: Line[], o: PlotOptions): uPlot | null {
  plots.get(box)?.destroy();
  fill(box, );
  box.classList.add('plot');
  const usable = lines.filter((l) => l.x.length > 0);
  if (usable.length === 0) {
    box.append(h('div.plot-title', o.title), h('div.empty', 'no data yet'));
    return null;
  }
  // a time series whose x goes backwards is a data problem: say so rather than draw a zigzag silently
  const nonMonotone = usable.some((l) => {
    for (let i = 1; i < l.x.length; i++) if (l.x[i] < l.x[i - 1]) return true;
    return false;
  });
  const tables: uPlot.AlignedData[] = usable.map((l) => {
    const idx = Array.from({ length: l.x.length }, (_, i) => i)
      .filter((i) => Number.isFinite(l.x[i]) && (!o.logX || l.x[i] > 0))
      .sort((a, b) => l.x[a] - l.x[b]);
    const ys = idx.map((i) => {
      const v = l.y[i];
      return v === null || !Number.isFinite(v) || (o.logY && v <= 0) ? null : v;
    });
    return [idx.map((i) => l.x[i]), ys] as unknown as uPlot.AlignedData;
  });
  const data = usable.length === 1 ? tables[0] : uPlot.join(tables);
  const width = Math.max(240, box.clientWidth || 400);
  const fmt = (_u: uPlot, vals: number[]) => vals.map((v) => (v == null ? '' : formatValue(v)));
  const u = new uPlot(
    {
      title: o.title + (nonMonotone && o.xLabel.startsWith('time') ? '  ⚠ time not monotonic in the data' : ''),
      width,
      height: o.height ?? 220,
      scales: { x: { time: false, distr: o.logX ? 3 : 1 }, y: { distr: o.logY ? 3 : 1 } },
      axes: [
        { label: o.xLabel, values: fmt, stroke: '#bbb', grid: { stroke: '#333' }, ticks: { stroke: '#444' } },
        { label: o.yLabel, values: fmt, stroke: '#bbb', grid: { stroke: '#333' }, ticks: { stroke: '#444' }, size: 70 },
      ],
      legend: { live: true },
      cursor: { drag: { x: true, y: false } },
      series: [
        { label: o.xLabel, value: (_u, v) => (v == null ? '–' : formatValue(v)) },
        ...usable.map((l, i) => ({
          label: l.label,
          stroke: l.colour ?? PALETTE[i % PALETTE.length],
          width: 1.5,
          dash: l.dash,
          spanGaps: true,
          points: { show: l.points ?? o.points ?? false, size: 3 },
          value: (_u: uPlot, v: number | null) => (v == null ? '–' : formatValue(v, 4)),
        })),
      ],
    },
    data,
    box,
  );
  plots.set(box, u);
  return u;
}

/** Keep plots as wide as their boxes. */
export function resizePlots(root: HTMLElement) {
  root.querySelectorAll<HTMLElement>('.plot').forEach((b) => {
    const u = plots.get(b);
    if (u && b.clientWidth > 0 && Math.abs(u.width - b.clientWidth) > 4) u.setSize({ width: b.clientWidth, height: u.height });
  });
}
