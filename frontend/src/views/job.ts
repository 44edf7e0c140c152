import { api, asList, Job, SnapshotInfo } from '../api';
import { go, onLeave, state } from '../app';
import {
  availableFields, computeRange, FieldInfo, fieldInfo, formatBytes, formatCount, formatDuration, formatValue, parseRange, RangeMode,
} from '../colors';
import { debounce, download, fill, h, progressBar, progressFraction, statusBadge, toast } from '../dom';
import { closeStream, on, openStream } from '../events';
import { FrameStore } from '../frames';
import { linePlot, PALETTE, resizePlots } from '../plot';
import { seriesValues } from '../series';
import { component, padTo3D } from '../snapshot';
import { costPerParticleStep, energyError, wallSeconds } from './dashboard';

type S = Record<string, any>; // eslint-disable-line @typescript-eslint/no-explicit-any

/** Above this many particles the viewer first asks for a subsample, then refines. */
export const COARSE_PARTICLES = 100_000;
/** The viewer refines to full resolution up to this many particles. */
export const MAX_FULL_PARTICLES = 2_000_000;

const DERIVED_FROM: Record<string, string> = { velocity_magnitude: 'velocity', von_mises: 'deviatoric_stress' };

function fieldsOfJob(job: Job): FieldInfo[] {
  const plan = (job.plan ?? {}) as S;
  const raw: string[] | undefined = plan.fields ?? (job.scenario as S)?.output?.fields ?? undefined;
  if (!raw) return availableFields(plan);
  return availableFields(plan).filter((f) => raw.includes(f.request) || (DERIVED_FROM[f.request] && raw.includes(DERIVED_FROM[f.request])));
}

/** Where the time of one snapshot display went [ms] (window.__sphlab.lastShow; see frontend.md). */
export interface ShowTiming {
  k: number;
  n: number;
  nTotal: number;
  field: string;
  /** the frame was in the cache (no request) */
  cached: boolean;
  /** show() called → frame decoded (includes waiting for a prefetch in flight) */
  fetchMs: number;
  networkMs: number;
  decodeMs: number;
  /** frame ready → viewer ready (the lazily loaded chunk, the WebGL context) */
  viewerWaitMs: number;
  /** points, colours, bounds, camera, highlight */
  buildMs: number;
  renderCpuMs: number;
  renderGpuMs: number;
  renderMs: number;
  /** show() called → picture on the canvas */
  totalMs: number;
  /** job view opened → picture */
  sinceOpenMs: number;
}

export async function renderJob(app: HTMLElement, id: string, params: URLSearchParams) {
  const openedAt = performance.now();
  let job: Job;
  try {
    job = await api.job(id);
  } catch (e) {
    fill(app, h('div.error', `Could not load job ${id}: ${(e as Error).message}`), h('a', { href: '#/' }, '← dashboard'));
    return;
  }
  const dim = Number(job.dim ?? (job.scenario as S)?.dim ?? 3);
  const fields = fieldsOfJob(job);
  const store = new FrameStore(id);
  const nTotal = job.n_particles ?? job.estimate?.particles ?? 0;
  let snaps: SnapshotInfo[] = [];
  let current = -1;
  let disposed = false;

  // ------------------------------------------------------------------ header
  const head = h('div.job-head');
  const progressBox = h('div.job-progress#job-progress');
  function drawHead() {
    const canCancel = job.status === 'queued' || job.status === 'running';
    const finished = !canCancel;
    fill(head, 
      h('div.title-row',
        h('a.back', { href: '#/' }, '←'),
        h('h1#job-title', job.name),
        statusBadge(job.status),
        h('span.muted', `#${String(job.id).slice(0, 8)} · ${job.owner} · ${dim}D · ${formatCount(job.n_particles ?? job.estimate?.particles)} particles`),
        job.tags.map((t) => h('span.tag', t)),
        h('div.spacer'),
        canCancel ? h('button.danger#cancel-job', { onclick: async () => { await api.cancel(id).catch((e) => toast(e.message, 'error')); refresh(); } }, 'Cancel') : null,
        h('button#rerun-job', { onclick: async () => { try { const nj = await api.rerun(id); go(`#/job/${nj.id}`); } catch (e) { toast((e as Error).message, 'error'); } } }, 'Re-run'),
        h('a.button', { href: `#/new?from=${id}` }, 'Edit & re-run'),
        job.study_id ? h('a.button#job-study', { href: `#/study/${job.study_id}` }, 'Study') : null,
        finished ? h('a.button#download-h5', { href: api.resultUrl(id), download: `${job.name}.h5` }, '⤓ HDF5') : null,
        state.user && (state.user.name === job.owner || state.user.is_admin) && finished
          ? h('button.danger.small', { onclick: async () => { if (confirm(`Delete job ${job.name}?`)) { await api.remove(id).catch((e) => toast(e.message, 'error')); go('#/'); } } }, 'Delete')
          : null),
    );
    drawProgress();
  }
  function drawProgress() {
    const p = job.progress ?? {};
    fill(progressBox, 
      progressBar(progressFraction(p), job.status),
      h('span.muted', p.time != null ? `t = ${formatValue(p.time)} / ${formatValue(p.t_end ?? (job.scenario as S)?.time?.t_end)} s` : '',
        p.step != null ? ` · step ${p.step}` : '',
        p.eta_seconds != null && job.status === 'running' ? ` · ETA ${formatDuration(p.eta_seconds)}` : '',
        p.energy_error != null ? ` · energy error ${formatValue(p.energy_error, 2)}` : ''),
    );
  }

  // ------------------------------------------------------------------ time bar
  const slider = h('input#time-slider', { type: 'range', min: 0, max: 0, step: 1, value: 0, disabled: true }) as HTMLInputElement;
  const play = h('button#play', { title: 'play / pause (space)' }, '▶') as HTMLButtonElement;
  const prev = h('button.small', { title: 'previous snapshot' }, '◀︎|');
  const next = h('button.small', { title: 'next snapshot' }, '|▶︎');
  const timeLabel = h('span.time-label#time-label', 'no snapshots yet');
  const follow = h('input#follow-live', { type: 'checkbox', checked: job.status === 'running' || job.status === 'queued' }) as HTMLInputElement;
  const timebar = h('div.timebar', play, prev, slider, next, timeLabel, h('label.check', { title: 'jump to each new snapshot while the job runs' }, follow, ' follow live'));
  let playing = false;
  let playTimer: ReturnType<typeof setTimeout> | undefined;
  function setPlaying(p: boolean) {
    playing = p;
    play.textContent = p ? '❚❚' : '▶';
    if (p) step();
    else if (playTimer) clearTimeout(playTimer);
  }
  async function step() {
    if (!playing || disposed) return;
    const t0 = performance.now();
    const nextK = current + 1 >= snaps.length ? 0 : current + 1;
    await show(nextK, true);
    playTimer = setTimeout(step, Math.max(0, 120 - (performance.now() - t0)));
  }
  play.addEventListener('click', () => setPlaying(!playing));
  prev.addEventListener('click', () => { setPlaying(false); if (current > 0) show(current - 1); });
  next.addEventListener('click', () => { setPlaying(false); if (current < snaps.length - 1) show(current + 1); });
  slider.addEventListener('input', () => { setPlaying(false); follow.checked = false; show(Number(slider.value)); });
  follow.addEventListener('change', () => { if (follow.checked && snaps.length) { setPlaying(false); show(snaps.length - 1); } });
  const onKey = (e: KeyboardEvent) => {
    if ((e.target as HTMLElement).closest('input,textarea,select')) return;
    if (e.key === ' ') { e.preventDefault(); setPlaying(!playing); }
    if (e.key === 'ArrowRight' && current < snaps.length - 1) show(current + 1);
    if (e.key === 'ArrowLeft' && current > 0) show(current - 1);
    if (e.key === 'r' && viewer) viewer.resetCamera();
  };
  document.addEventListener('keydown', onKey);

  function drawTimeLabel() {
    const s = snaps[current];
    timeLabel.textContent = s ? `snapshot ${current + 1}/${snaps.length} · t = ${formatValue(s.time, 4)} s · step ${s.step}` : 'no snapshots yet';
  }

  // ------------------------------------------------------------------ viewer (2D/3D) or line plots (1D)
  const defaultField = fields.find((f) => f.key === 'damage') ?? fields.find((f) => f.key === 'density') ?? fields[0];
  let field: FieldInfo = fieldInfo(params.get('field') ?? defaultField.key);
  let preset = 'Viridis (matplotlib)';
  let rangeMode: 'auto' | 'manual' = 'auto';
  let robust = false;
  let range: [number, number] = [0, 1];
  let refineTimer: ReturnType<typeof setTimeout> | undefined;

  const viewBox = h('div.viewer#viewer', { 'data-ready': '0' });
  const viewerInfo = h('div.viewer-info#viewer-info');
  const barCanvas = h('canvas.colourbar#colourbar', { width: 24, height: 256 }) as HTMLCanvasElement;
  const rangeLo = h('input.range#range-min', { type: 'text', title: 'lower end of the colour range (Enter to apply)' }) as HTMLInputElement;
  const rangeHi = h('input.range#range-max', { type: 'text', title: 'upper end of the colour range (Enter to apply)' }) as HTMLInputElement;
  const barTicks = h('div.bar-ticks');
  const barTitle = h('div.bar-title');
  const overlay = h('div.bar-overlay', barTitle, rangeHi, h('div.bar-mid', barCanvas, barTicks), rangeLo);
  const lineBox = h('div.lineplots#lineplots');
  let viewer: import('../viewer').ParticleViewer | null = null;
  let viewerMod: typeof import('../viewer') | null = null;

  const fieldSel = h('select#field', fields.map((f) => h('option', { value: f.key }, f.label))) as HTMLSelectElement;
  fieldSel.value = field.key;
  const presetSel = h('select#preset') as HTMLSelectElement;
  const autoBtn = h('button.small#range-auto', { title: 'range from the data of each snapshot' }, 'auto range');
  const robustCb = h('input#range-robust', { type: 'checkbox' }) as HTMLInputElement;
  // bigger points for small runs (a few hundred particles are hard to see at 2 px)
  const autoPoint = nTotal < 3000 ? 5 : nTotal < 30000 ? 3 : 2;
  const pointSize = h('input#point-size', { type: 'range', min: 1, max: 12, step: 1, value: autoPoint }) as HTMLInputElement;
  const clipAxis = h('select#clip-axis', ['off', 'x', 'y', 'z'].filter((a) => a !== 'z' || dim === 3).map((a) => h('option', { value: a }, a === 'off' ? 'no clipping' : `clip along ${a}`))) as HTMLSelectElement;
  const clipPos = h('input#clip-pos', { type: 'range', min: 0, max: 1, step: 0.01, value: 0.5, disabled: true }) as HTMLInputElement;
  const clipFlip = h('input#clip-flip', { type: 'checkbox', disabled: true }) as HTMLInputElement;
  const highlightCb = h('input#highlight', { type: 'checkbox', checked: true }) as HTMLInputElement;
  const camButtons = h('div.cam-buttons',
    h('button.small#cam-reset', { title: 'reset camera (r)', onclick: () => viewer?.resetCamera() }, '⟲ reset'),
    dim === 3 ? (['+x', '-x', '+y', '-y', '+z', '-z', 'iso'] as const).map((p) => h('button.small', { 'data-cam': p, onclick: () => viewer?.cameraPreset(p) }, p)) : null);
  const shotBtn = h('button#screenshot', { title: 'PNG of the view with the colour bar' }, 'Screenshot (PNG)');

  /** the particles the run's diagnostic names (indices into the full, input-ordered set) */
  const flagged = () => job.diagnostic?.particles ?? [];
  const highlightLabel = h('span');
  const highlightRow = h('label.check.warn#highlight-row', highlightCb, highlightLabel);
  function drawHighlightRow() {
    const n = flagged().length;
    highlightRow.style.display = n === 0 ? 'none' : ''; // (label.check sets display, which beats `hidden`)
    highlightLabel.textContent = ` highlight the ${n === 1 ? 'particle' : `${n} particles`} the diagnostic names`;
  }
  drawHighlightRow();
  const controls = h('div.controls',
    h('label', 'colour by', fieldSel),
    h('label', 'colour map', presetSel),
    h('div.row', autoBtn, h('label.check', { title: 'ignore the 1 % extremes on each side' }, robustCb, ' clip outliers')),
    h('label', 'point size', pointSize),
    h('label', 'clipping plane', clipAxis),
    h('label', 'plane position', clipPos),
    h('label.check', clipFlip, ' keep the other side'),
    h('div.label', 'camera'), camButtons,
    highlightRow,
    shotBtn,
  );

  function drawBar() {
    if (!viewer) return;
    const t = viewer.table;
    const g = barCanvas.getContext('2d')!;
    const n = t.length / 4;
    for (let i = 0; i < 256; i++) {
      const k = Math.min(n - 1, Math.floor(((255 - i) / 256) * n));
      g.fillStyle = `rgb(${t[4 * k]},${t[4 * k + 1]},${t[4 * k + 2]})`;
      g.fillRect(0, i, 24, 1);
    }
    if (document.activeElement !== rangeLo) rangeLo.value = formatValue(range[0], 4);
    if (document.activeElement !== rangeHi) rangeHi.value = formatValue(range[1], 4);
    barTitle.textContent = `${field.label}${field.unit && field.unit !== '–' ? ` [${field.unit}]` : ''}`;
    const mid = (range[0] + range[1]) / 2;
    fill(barTicks, ...(field.categorical
      ? materialLabels().map((m, i) => h('span', { style: { top: `${100 - ((i + 0.5) / Math.max(1, materialLabels().length)) * 100}%` } }, m))
      : [h('span', { style: { top: '50%' } }, formatValue(mid))]));
    overlay.classList.toggle('manual', rangeMode === 'manual');
  }
  function materialLabels(): string[] {
    return Object.keys(((job.scenario as S)?.materials ?? {}) as S);
  }

  const applyRange = () => {
    const r = parseRange(rangeLo.value, rangeHi.value);
    rangeLo.classList.toggle('invalid', !r);
    rangeHi.classList.toggle('invalid', !r);
    if (!r) return;
    rangeMode = 'manual';
    range = r;
    viewer?.setRange(r[0], r[1]);
    viewer?.render();
    drawBar();
    markRendered();
  };
  for (const el of [rangeLo, rangeHi]) {
    el.addEventListener('keydown', (e) => { if ((e as KeyboardEvent).key === 'Enter') applyRange(); });
    el.addEventListener('change', applyRange);
  }
  autoBtn.addEventListener('click', () => { rangeMode = 'auto'; show(current); });
  robustCb.addEventListener('change', () => { robust = robustCb.checked; rangeMode = 'auto'; show(current); });
  fieldSel.addEventListener('change', () => {
    field = fieldInfo(fieldSel.value);
    rangeMode = 'auto';
    const p = new URLSearchParams(location.hash.split('?')[1] ?? '');
    p.set('field', field.key);
    history.replaceState(null, '', `#/job/${id}?${p}`);
    show(current);
  });
  presetSel.addEventListener('change', () => {
    preset = presetSel.value;
    if (!viewer || field.categorical) return;
    viewer.setPreset(preset);
    viewer.setRange(range[0], range[1]);
    viewer.render();
    drawBar();
    markRendered();
  });
  pointSize.addEventListener('input', () => { viewer?.setPointSize(Number(pointSize.value)); viewer?.render(); markRendered(); });
  const clipChanged = () => {
    const on = clipAxis.value !== 'off';
    clipPos.disabled = !on;
    clipFlip.disabled = !on;
    viewer?.setClip({ axis: clipAxis.value as 'off', fraction: Number(clipPos.value), flip: clipFlip.checked });
    viewer?.render();
    markRendered();
  };
  clipAxis.addEventListener('change', clipChanged);
  clipPos.addEventListener('input', clipChanged);
  clipFlip.addEventListener('change', clipChanged);
  highlightCb.addEventListener('change', () => show(current));
  shotBtn.addEventListener('click', async () => {
    if (!viewer) return;
    const url = await viewer.screenshot(`${job.name} · ${field.label} · t = ${formatValue(snaps[current]?.time ?? 0, 4)} s`, field.unit === '–' ? '' : field.unit);
    download(url, `${job.name}_${field.key}_${current}.png`);
  });

  let renderCount = 0;
  function markRendered() {
    renderCount++;
    viewBox.dataset.renders = String(renderCount);
  }

  /** Fields to ask for in 1D: the classic shock-tube panels. */
  function lineFields(): FieldInfo[] {
    const keys = ['density', 'pressure', 'velocity', 'internal_energy', 'damage', 'von_mises'];
    const have = new Set(fields.map((f) => f.key));
    return keys.filter((k) => k === 'velocity' || have.has(k)).map((k) => (k === 'velocity' ? { key: 'velocity', label: 'Velocity', unit: 'm/s', request: 'velocity' } : fieldInfo(k)));
  }

  let showSeq = 0;
  /** Show snapshot k (coarse first for large runs, refined when idle). */
  async function show(k: number, fromPlay = false, refine = false) {
    if (k < 0 || k >= snaps.length || disposed) return;
    const seq = ++showSeq;
    current = k;
    slider.value = String(k);
    drawTimeLabel();
    const coarse = nTotal > COARSE_PARTICLES && !refine;
    const mp = coarse ? COARSE_PARTICLES : nTotal > MAX_FULL_PARTICLES ? MAX_FULL_PARTICLES : undefined;
    const t0 = performance.now();
    try {
      if (dim === 1) {
        const lf = lineFields();
        const fr = await store.get(k, ['position', ...lf.map((f) => f.request)], mp);
        if (seq !== showSeq) return;
        const x = fr.fields.position.values;
        fill(lineBox, ...lf.map((f) => h('div.plot-box', { 'data-field': f.key })));
        lf.forEach((f, i) => {
          const arr = fr.fields[f.request];
          if (!arr) return;
          const y = arr.components > 1 ? component(arr.values, arr.components, 0) : arr.values;
          linePlot(lineBox.children[i] as HTMLElement, [{ label: f.label, x, y, colour: PALETTE[i], points: true }], {
            title: `${f.label}${f.unit && f.unit !== '–' ? ` [${f.unit}]` : ''}`, xLabel: 'x [m]', yLabel: f.label, height: 200,
          });
        });
        viewBox.dataset.ready = '1';
        viewBox.dataset.frame = String(k);
        viewBox.dataset.field = 'lines';
        markRendered();
        return;
      }
      const want = ['position', field.request];
      const cached = store.has(k, want, mp);
      const viewerReady = ensureViewer(); // the viewer chunk and its WebGL context load while the snapshot downloads
      const fr = await store.get(k, want, mp);
      const tFetched = performance.now();
      // a live snapshot event has no step (and, from the polling fallback, no time): the frame has both
      if (snaps[k] && fr.header.step != null) { snaps[k].time = fr.header.time; snaps[k].step = fr.header.step; drawTimeLabel(); }
      await viewerReady;
      if (!viewer || seq !== showSeq) return;
      const tViewer = performance.now();
      const pos = fr.fields.position;
      const vals = fr.fields[field.request];
      const n = fr.header.n;
      const pts = padTo3D(pos.values, n, pos.components);
      let scalars = vals.values;
      if (vals.components > 1) scalars = component(vals.values, vals.components, 0);
      if (rangeMode === 'auto') range = computeRange(scalars, field, robust ? 'robust' as RangeMode : 'minmax');
      if (field.categorical) viewer.setCategorical(range);
      else if (viewer.categorical || viewer.table.length === 0) viewer.setPreset(preset);
      viewer.setData(pts, scalars, dim, range);
      // the particles a diagnostic names (indices into the full set; present when i % stride == 0)
      if (flagged().length && highlightCb.checked) {
        const stride = fr.header.stride || 1;
        const hl: number[] = [];
        for (const i of flagged()) {
          if (i % stride !== 0) continue;
          const j = i / stride;
          if (j < n) hl.push(pts[3 * j], pts[3 * j + 1], pts[3 * j + 2]);
        }
        viewer.setHighlight(new Float32Array(hl));
        viewBox.dataset.highlighted = String(hl.length / 3);
      } else {
        viewer.setHighlight(null);
        viewBox.dataset.highlighted = '0';
      }
      const tBuilt = performance.now();
      const render = viewer.renderSync();
      const total = performance.now() - t0;
      setTimeout(() => viewer?.showOrientationMarker(), 0); // after the first picture (a no-op later)
      drawBar();
      viewBox.dataset.ready = '1';
      viewBox.dataset.frame = String(k);
      viewBox.dataset.field = field.key;
      viewBox.dataset.n = String(n);
      viewBox.dataset.nTotal = String(fr.header.n_total);
      viewBox.dataset.loadMs = total.toFixed(0);
      markRendered();
      const timing: ShowTiming = {
        k, n, nTotal: fr.header.n_total, field: field.key, cached,
        fetchMs: tFetched - t0,
        networkMs: cached ? 0 : fr.fetch?.networkMs ?? 0,
        decodeMs: cached ? 0 : fr.fetch?.decodeMs ?? 0,
        viewerWaitMs: tViewer - tFetched,
        buildMs: tBuilt - tViewer,
        renderCpuMs: render.cpuMs,
        renderGpuMs: render.gpuMs,
        renderMs: render.totalMs,
        totalMs: total,
        sinceOpenMs: performance.now() - openedAt,
      };
      (window as unknown as S).__sphlab = { ...(window as unknown as S).__sphlab, lastShow: timing };
      fill(viewerInfo, 
        h('span', `${formatCount(n)}${fr.header.n_total > n ? ` of ${formatCount(fr.header.n_total)}` : ''} particles`),
        fr.header.stride > 1 ? h('span.warn', coarse ? ' · subsample, refining…' : ` · every ${fr.header.stride}th particle`) : null,
        h('span.muted', ` · ${total.toFixed(0)} ms`),
      );
      if (coarse && !fromPlay) {
        if (refineTimer) clearTimeout(refineTimer);
        refineTimer = setTimeout(() => { if (!playing && current === k) show(k, false, true); }, 250);
      }
      // prefetch the next snapshot at the same resolution
      if (k + 1 < snaps.length && !store.has(k + 1, want, mp)) store.get(k + 1, want, mp).catch(() => {});
    } catch (e) {
      if (seq !== showSeq) return;
      fill(viewerInfo, h('span.error', `snapshot ${k}: ${(e as Error).message}`));
    }
  }

  let viewerLoading: Promise<void> | null = null;
  /** Load the viewer once (a lazily loaded chunk); it compiles its shaders on a one-point cloud. */
  function ensureViewer(): Promise<void> {
    viewerLoading ??= (async () => {
      try {
        const t0 = performance.now();
        viewerMod = await import('../viewer');
        if (disposed) return;
        const t1 = performance.now();
        viewer = new viewerMod.ParticleViewer(viewBox, dim);
        fill(presetSel, ...viewerMod.PRESETS.map((p) => h('option', { value: p }, p)));
        presetSel.value = preset;
        viewer.setPointSize(Number(pointSize.value));
        const t2 = performance.now();
        const warm = viewer.warmUp(!!job.diagnostic?.particles?.length);
        // for tests and benchmarks: the viewer, and where its start-up time went [ms]
        const viewerInit = { sinceOpenMs: t0 - openedAt, importMs: t1 - t0, createMs: t2 - t1, warmUpCpuMs: warm.cpuMs, warmUpGpuMs: warm.gpuMs };
        (window as unknown as S).__sphlab = { ...(window as unknown as S).__sphlab, viewer, viewerInit };
      } catch (e) {
        fill(viewerInfo, h('span.error', `3D viewer unavailable (WebGL2 needed): ${(e as Error).message}`));
      }
    })();
    return viewerLoading;
  }

  // ------------------------------------------------------------------ plots
  const plotsBox = h('div.plots#plots');
  const fragBox = h('div.plot-box#fragments-plot');
  let seriesCache: S | null = null;
  let hasFragments = (job.plan as S)?.fracture !== false;
  async function loadSeries() {
    try {
      seriesCache = await api.series(id);
    } catch {
      seriesCache = null;
    }
    drawSeries();
  }
  function drawSeries() {
    const s = seriesCache;
    if (!s || !Array.isArray(s.time) || s.time.length === 0) {
      fill(plotsBox, h('div.empty', job.status === 'queued' ? 'waiting for the job to start…' : 'no time series yet'), hasFragments ? fragBox : null);
      return;
    }
    const t = seriesValues(s, 'time');
    const boxes: HTMLElement[] = [];
    const add = (key: string) => { const b = h('div.plot-box', { 'data-plot': key }); boxes.push(b); return b; };
    const energyKeys = Object.keys(s).filter((k) => k.endsWith('energy') && Array.isArray(s[k]) && typeof s[k][0] === 'number');
    const order = ['kinetic_energy', 'internal_energy', 'elastic_energy', 'potential_energy', 'total_energy'];
    energyKeys.sort((a, b) => (order.indexOf(a) + 1 || 99) - (order.indexOf(b) + 1 || 99));
    const eBox = add('energy'), errBox = add('energy_error'), pBox = add('momentum'), dtBox = add('dt'), dBox = add('damage');
    fill(plotsBox, boxes, hasFragments ? fragBox : null);
    linePlot(eBox, energyKeys.map((k) => ({ label: k.replace(/_energy$/, '').replace(/_/g, ' '), x: t, y: seriesValues(s, k), dash: k === 'total_energy' ? [6, 3] : undefined })), { title: 'Energy [J]', xLabel: 'time [s]', yLabel: 'E [J]' });
    const E = seriesValues(s, 'total_energy');
    if (E.length) {
      const E0 = E[0] || 1;
      linePlot(errBox, [{ label: '(E−E0)/|E0|', x: t, y: E.map((e) => (e - E[0]) / Math.abs(E0)), colour: '#e15759' }], { title: 'Energy conservation', xLabel: 'time [s]', yLabel: 'relative error' });
    } else errBox.remove();
    const mom = s.momentum as number[][] | undefined;
    if (Array.isArray(mom) && mom.length) {
      const comps = Math.min(dim, Array.isArray(mom[0]) ? mom[0].length : 1);
      const lines = Array.from({ length: comps }, (_, c) => ({ label: `p${'xyz'[c]}`, x: t, y: mom.map((r) => (Array.isArray(r) ? r[c] : (r as number))) }));
      linePlot(pBox, lines, { title: 'Momentum [kg m/s]', xLabel: 'time [s]', yLabel: 'p' });
    } else pBox.remove();
    const dt = seriesValues(s, 'dt');
    if (dt.length) linePlot(dtBox, [{ label: 'dt', x: t.slice(0, dt.length), y: dt, colour: '#76b7b2' }], { title: 'Time step [s]', xLabel: 'time [s]', yLabel: 'dt [s]', logY: true });
    else dtBox.remove();
    const dk = ['damaged_fraction', 'damage_fraction', 'mean_damage', 'fraction_damaged'].filter((k) => Array.isArray(s[k]));
    if (dk.length && (job.plan as S)?.fracture !== false) linePlot(dBox, dk.map((k) => ({ label: k.replace(/_/g, ' '), x: t, y: seriesValues(s, k) })), { title: 'Damage', xLabel: 'time [s]', yLabel: 'fraction', });
    else dBox.remove();
  }
  async function loadFragments() {
    const plan = (job.plan ?? {}) as S;
    if (plan.fracture === false) { hasFragments = false; fragBox.remove(); return; }
    try {
      const f = await api.fragments(id, snaps.length ? snaps.length - 1 : undefined);
      const masses = ((f.masses as number[]) ?? []).slice().sort((a, b) => b - a);
      const M = masses.reduce((a, b) => a + b, 0) || 1;
      linePlot(fragBox, [{ label: 'N(≥ m)', x: masses.map((m) => m / M), y: masses.map((_, i) => i + 1), colour: '#f28e2b', points: true }],
        { title: `Fragments: ${f.count ?? masses.length}, largest ${formatValue(Number(f.largest_fraction ?? masses[0] / M), 3)} of the mass`, xLabel: 'fragment mass / total', yLabel: 'cumulative number', logX: true, logY: true });
    } catch {
      fill(fragBox, h('div.plot-title', 'Fragments'), h('div.empty', 'no fragment analysis for this run'));
    }
  }

  // ------------------------------------------------------------------ details
  const details = h('div.details#details');
  function drawDetails() {
    const c = job.cost ?? {};
    const parts = [['compile', c.compile_seconds], ['setup', c.setup_seconds], ['stepping', c.stepping_seconds], ['output', c.output_seconds]] as [string, number | null | undefined][];
    const tot = parts.reduce((a, [, v]) => a + (v ?? 0), 0);
    const acc = job.accuracy ?? {};
    const accRow = (label: string, v: number | null | undefined, good = 1e-3, fair = 1e-2) => {
      if (v == null) return null;
      const a = Math.abs(v);
      return h('tr', h('td', label), h('td.num', h(`span.acc.${a < good ? 'good' : a < fair ? 'fair' : 'bad'}`, h('span.dot'), formatValue(v, 3))));
    };
    const cpps = costPerParticleStep(job);
    const diag = job.diagnostic;
    drawHighlightRow();
    fill(details, 
      job.error || diag
        ? h('div.panel.diagnostic#diagnostic',
            h('h3', '⚠ ', job.status === 'failed' ? 'The run failed' : 'Diagnostic'),
            job.error ? h('pre.error', job.error) : null,
            diag ? h('div', diag.message && diag.message !== job.error ? h('p', diag.message) : null,
              h('div.small', [diag.quantity ? `quantity: ${diag.quantity}` : '', diag.time != null ? ` · t = ${formatValue(diag.time)} s` : '', diag.step != null ? ` · step ${diag.step}` : ''].join('')),
              diag.particles?.length ? h('div.small', `particles: ${diag.particles.slice(0, 20).join(', ')}${diag.particles.length > 20 ? ` … (${diag.particles.length})` : ''} — shown in magenta in the viewer`) : null) : null)
        : null,
      h('div.panel',
        h('h3', 'Plan'),
        h('div.chips', (job.plan?.effects ?? []).map((e) => h('span.chip', e))),
        h('table.kv',
          h('tr', h('td', 'particles'), h('td.num', formatCount(job.n_particles)), h('td.muted', `estimated ${formatCount(job.estimate?.particles)}`)),
          h('tr', h('td', 'steps'), h('td.num', formatCount((job as S).n_steps ?? job.progress?.step)), h('td.muted', `estimated ${formatCount(job.estimate?.steps)}`)),
          h('tr', h('td', 'wall time'), h('td.num', formatDuration(wallSeconds(job))), h('td.muted', `estimated ${formatDuration(job.estimate?.wall_seconds)}`)),
          h('tr', h('td', 'cost'), h('td.num', cpps == null ? '–' : `${formatValue(cpps * 1e6)} µs`), h('td.muted', 'per particle-step')),
          h('tr', h('td', 'peak memory'), h('td.num', formatBytes(c.peak_memory_bytes ?? (job as S).peak_memory_bytes)), h('td')),
          h('tr', h('td', 'attempt'), h('td.num', String(job.attempt ?? 1)), h('td.muted', (job as S).worker ?? '')))),
      h('div.panel',
        h('h3', 'Cost breakdown'),
        tot > 0
          ? h('div.stack', parts.filter(([, v]) => v).map(([k, v], i) => h('div.seg', { style: { width: `${((v as number) / tot) * 100}%`, background: PALETTE[i] }, title: `${k}: ${formatDuration(v)}` })))
          : h('div.muted', 'available when the run has finished'),
        tot > 0 ? h('div.legend', parts.filter(([, v]) => v).map(([k, v], i) => h('span', h('span.sw', { style: { background: PALETTE[i] } }), ` ${k} ${formatDuration(v)}`))) : null,
        h('h3', 'Accuracy'),
        h('table.kv',
          accRow('energy error', energyError(job)),
          accRow('momentum drift', acc.momentum_drift ?? (job as S).momentum_error),
          accRow('angular momentum drift', acc.angular_momentum_drift),
          accRow('max density change', acc.max_density_change, 0.05, 0.2),
          accRow(`reference error${acc.reference_error?.metric ? ` (${acc.reference_error.metric})` : ''}`, acc.reference_error?.value, 0.02, 0.1),
          acc.reference_error?.note ? h('tr', h('td', 'reference'), h('td.muted', acc.reference_error.note)) : null)),
      h('details.panel',
        h('summary', 'Scenario (JSON)'),
        h('button.small', { onclick: () => download(URL.createObjectURL(new Blob([JSON.stringify(job.scenario, null, 2)], { type: 'application/json' })), `${job.name}.json`) }, '⤓ scenario.json'),
        h('pre.json#scenario-view', JSON.stringify(job.scenario, null, 2))),
    );
  }

  // ------------------------------------------------------------------ layout
  fill(app,
    head, progressBox,
    dim === 1
      ? h('section.view-1d', h('div.section-head', h('h2', 'Fields along x'), h('div.spacer'), viewerInfo), timebar, lineBox, viewBox)
      : h('section.view-3d', h('div.viewer-wrap', viewBox, overlay, h('div.info-bar', viewerInfo)), h('aside', controls)),
    dim === 1 ? null : timebar,
    h('h2', 'Time series'), plotsBox,
    h('h2', 'Details'), details,
  );
  if (dim === 1) viewBox.hidden = true;
  else ensureViewer(); // in parallel with the snapshot list and the first snapshot
  drawHead();
  drawDetails();

  async function loadSnapshots(jumpToLast: boolean) {
    try {
      snaps = asList<SnapshotInfo>(await api.snapshots(id));
    } catch {
      snaps = [];
    }
    slider.max = String(Math.max(0, snaps.length - 1));
    slider.disabled = snaps.length < 2;
    if (snaps.length && (current < 0 || jumpToLast)) {
      const want = params.get('frame');
      const k = want != null && current < 0 ? Math.min(snaps.length - 1, Number(want)) : snaps.length - 1;
      // a failed run: show the snapshot nearest the diagnostic
      const tDiag = job.diagnostic?.time;
      await show(tDiag != null && current < 0 ? nearest(tDiag) : k);
    } else drawTimeLabel();
  }
  function nearest(t: number) {
    let best = snaps.length - 1;
    for (let i = 0; i < snaps.length; i++) if (Math.abs(snaps[i].time - t) < Math.abs(snaps[best].time - t)) best = i;
    return best;
  }

  async function refresh() {
    try {
      job = await api.job(id);
    } catch {
      return;
    }
    drawHead();
    drawDetails();
  }

  // ------------------------------------------------------------------ live
  // a finished job does not change: no stream (the server ends it, and EventSource would reconnect forever)
  const active = () => job.status === 'queued' || job.status === 'running';
  if (active()) openStream(`/api/v1/jobs/${encodeURIComponent(id)}/events`);
  const seriesSoon = debounce(loadSeries, 1500);
  on('progress', (d) => {
    job.progress = { ...(job.progress ?? {}), ...(d as S) };
    if (job.status === 'queued') job.status = 'running';
    drawProgress();
  });
  on('status', (d) => {
    const st = (d as S)?.status;
    if (st && st !== job.status) {
      job.status = st;
      refresh();
    }
  });
  on('snapshot', async (d) => {
    const idx = Number((d as S)?.index);
    if (!Number.isFinite(idx)) return;
    if (!snaps.some((s) => s.index === idx)) snaps.push({ index: idx, time: Number((d as S).time ?? 0), step: Number((d as S).step ?? 0) });
    snaps.sort((a, b) => a.index - b.index);
    slider.max = String(snaps.length - 1);
    slider.disabled = snaps.length < 2;
    if (follow.checked || current < 0) show(snaps.length - 1);
    else drawTimeLabel();
    seriesSoon();
  });
  on('deleted', () => {
    closeStream();
    toast('This job was deleted.', 'error');
  });
  on('done', async () => {
    closeStream();
    await refresh();
    await loadSnapshots(follow.checked);
    // a run that tripped a guard: go to the snapshot nearest the trip, where the flagged particles are drawn
    const tDiag = job.diagnostic?.time;
    if (tDiag != null && flagged().length && snaps.length) await show(nearest(tDiag));
    loadSeries();
    loadFragments();
    follow.checked = false;
  });
  // the stream is best effort: poll while the job is active
  const poll = setInterval(async () => {
    if (job.status !== 'running' && job.status !== 'queued') return;
    const before = job.status;
    await refresh();
    if (job.status !== before || snaps.length === 0) await loadSnapshots(follow.checked);
    if (job.status !== 'running' && job.status !== 'queued') { loadSeries(); loadFragments(); }
  }, 4000);
  const onResize = () => resizePlots(app);
  window.addEventListener('resize', onResize);

  onLeave(() => {
    disposed = true;
    setPlaying(false);
    clearInterval(poll);
    if (refineTimer) clearTimeout(refineTimer);
    document.removeEventListener('keydown', onKey);
    window.removeEventListener('resize', onResize);
    viewer?.dispose();
    viewer = null;
  });

  await loadSnapshots(true);
  loadSeries();
  loadFragments();
}
