import { api, Job } from '../api';
import { go, onLeave, state } from '../app';
import { formatCount, formatDuration, formatValue } from '../colors';
import { debounce, fill, h, progressBar, progressFraction, statusBadge, toast } from '../dom';
import { on, openStream } from '../events';
import { resizePlots } from '../plot';
import { renderCompare } from './compare';

interface Column {
  key: string;
  label: string;
  title?: string;
  value: (j: Job) => number | string | null;
  cell: (j: Job) => Node | string;
  numeric?: boolean;
}

/** seconds per particle-step: the cost of a run independent of its size */
export function costPerParticleStep(j: Job): number | null {
  const ps = j.cost?.particle_steps_per_second ?? (j as unknown as Record<string, number>).particle_steps_per_second;
  if (ps && ps > 0) return 1 / ps;
  return null;
}

export function energyError(j: Job): number | null {
  const e = j.accuracy?.energy_error ?? (j as unknown as Record<string, number>).energy_error ?? j.progress?.energy_error;
  return e == null ? null : e;
}

export function wallSeconds(j: Job): number | null {
  const w = j.cost?.wall_seconds ?? (j as unknown as Record<string, number>).wall_seconds;
  if (w != null) return w;
  if (j.started_at && (j.status === 'running' || j.finished_at)) {
    const end = j.finished_at ? Date.parse(j.finished_at) : Date.now();
    return (end - Date.parse(j.started_at)) / 1000;
  }
  return null;
}

function energyCell(j: Job) {
  const e = energyError(j);
  if (e == null) return h('span.muted', '–');
  const a = Math.abs(e);
  const cls = a < 1e-3 ? 'good' : a < 1e-2 ? 'fair' : 'bad';
  return h(`span.acc.${cls}`, { title: 'relative total-energy error |E−E0|/E0' }, h('span.dot'), formatValue(e, 2));
}

function shortDate(iso: string): string {
  const d = new Date(iso);
  const s = (Date.now() - d.getTime()) / 1000;
  if (s < 60) return 'just now';
  if (s < 3600) return `${Math.floor(s / 60)} min ago`;
  if (s < 86400) return `${Math.floor(s / 3600)} h ago`;
  return d.toLocaleDateString(undefined, { month: 'short', day: 'numeric', year: '2-digit' });
}

const COLUMNS: Column[] = [
  { key: 'name', label: 'Name', value: (j) => j.name.toLowerCase(), cell: (j) => h('a', { href: `#/job/${j.id}`, class: 'job-link' }, j.name) },
  { key: 'owner', label: 'Owner', value: (j) => j.owner, cell: (j) => j.owner },
  { key: 'tags', label: 'Tags', value: (j) => j.tags.join(','), cell: (j) => h('span', j.tags.map((t) => h('span.tag', t))) },
  { key: 'status', label: 'Status', value: (j) => j.status, cell: (j) => statusBadge(j.status) },
  {
    key: 'progress', label: 'Progress', numeric: true,
    value: (j) => (j.status === 'succeeded' ? 1 : progressFraction(j.progress)),
    cell: (j) => progressBar(progressFraction(j.progress), j.status),
  },
  { key: 'n_particles', label: 'Particles', numeric: true, value: (j) => j.n_particles ?? j.estimate?.particles ?? null, cell: (j) => formatCount(j.n_particles ?? j.estimate?.particles) },
  {
    key: 'sim_time', label: 'Sim. time', numeric: true, title: 'simulated time reached / end time',
    value: (j) => j.progress?.time ?? null,
    cell: (j) => (j.progress?.time != null ? `${formatValue(j.progress.time)} s` : '–'),
  },
  { key: 'wall', label: 'Wall time', numeric: true, value: wallSeconds, cell: (j) => formatDuration(wallSeconds(j)) },
  {
    key: 'cost', label: 'Cost / particle-step', numeric: true, title: 'wall seconds per particle per step',
    value: costPerParticleStep,
    cell: (j) => {
      const c = costPerParticleStep(j);
      return c == null ? '–' : `${formatValue(c * 1e6, 3)} µs`;
    },
  },
  { key: 'energy_error', label: 'Energy error', numeric: true, value: (j) => { const e = energyError(j); return e == null ? null : Math.abs(e); }, cell: energyCell },
  { key: 'created_at', label: 'Created', value: (j) => j.created_at ?? '', cell: (j) => (j.created_at ? h('span', { title: new Date(j.created_at).toLocaleString() }, shortDate(j.created_at)) : '–') },
];

export function renderDashboard(app: HTMLElement, params: URLSearchParams) {
  const filters = {
    q: params.get('q') ?? '',
    status: params.get('status') ?? '',
    owner: params.get('owner') ?? '',
    tag: params.get('tag') ?? '',
  };
  let sortKey = params.get('sort') ?? 'created_at';
  let sortDir = params.get('order') === 'asc' ? 1 : -1;
  let jobs: Job[] = [];
  let total = 0;
  const selected = new Set<string>();

  const q = h('input#search', { type: 'search', 'aria-label': 'search', placeholder: 'Search name, tags, scenario…', value: filters.q }) as HTMLInputElement;
  const status = h('select#filter-status', { 'aria-label': 'status' }, h('option', { value: '' }, 'any status'),
    ['queued', 'running', 'succeeded', 'failed', 'cancelled'].map((s) => h('option', { value: s }, s))) as HTMLSelectElement;
  status.value = filters.status;
  const owner = h('input#filter-owner', { 'aria-label': 'owner', placeholder: 'owner', value: filters.owner, list: 'owners' }) as HTMLInputElement;
  const tag = h('input#filter-tag', { 'aria-label': 'tag', placeholder: 'tag', value: filters.tag, list: 'tags' }) as HTMLInputElement;
  const mine = h('button.small', { onclick: () => { owner.value = state.user?.name ?? ''; changed(); } }, 'mine');
  const ownersList = h('datalist#owners');
  const tagsList = h('datalist#tags');
  const compareBtn = h('button.primary#compare', { disabled: true, onclick: () => compare() }, 'Compare selected') as HTMLButtonElement;
  const count = h('span.muted#job-count');
  const table = h('table.jobs#jobs');
  const compareBox = h('section.compare#compare-panel', { hidden: true });

  function saveUrl() {
    const p = new URLSearchParams();
    for (const [k, v] of Object.entries(filters)) if (v) p.set(k, v);
    if (sortKey !== 'created_at') p.set('sort', sortKey);
    if (sortDir === 1) p.set('order', 'asc');
    history.replaceState(null, '', `#/${p.toString() ? '?' + p : ''}`);
  }
  const changed = debounce(() => {
    filters.q = q.value.trim();
    filters.status = status.value;
    filters.owner = owner.value.trim();
    filters.tag = tag.value.trim();
    const p = new URLSearchParams();
    for (const [k, v] of Object.entries(filters)) if (v) p.set(k, v);
    if (sortKey !== 'created_at') p.set('sort', sortKey);
    if (sortDir === 1) p.set('order', 'asc');
    history.replaceState(null, '', `#/${p.toString() ? '?' + p : ''}`);
    load();
  }, 250);
  for (const el of [q, owner, tag]) el.addEventListener('input', changed);
  status.addEventListener('change', changed);

  app.append(
    h('div.page-head',
      h('h1', 'Lab results'),
      h('div.spacer'),
      h('a.button.primary', { href: '#/new' }, '+ New job')),
    h('div.toolbar', q, status, owner, mine, tag, ownersList, tagsList, h('div.spacer'), count, compareBtn, h('a.button#studies-link', { href: '#/studies', title: 'accuracy against cost over a set of runs' }, 'Studies')),
    h('div.table-wrap', table),
    compareBox,
  );

  async function load() {
    try {
      const r = await api.jobs({ ...filters, limit: 500 });
      jobs = r.items;
      total = r.total;
      draw();
      fill(ownersList, ...[...new Set(jobs.map((j) => j.owner))].map((o) => h('option', { value: o })));
      fill(tagsList, ...[...new Set(jobs.flatMap((j) => j.tags))].map((t) => h('option', { value: t })));
    } catch (e) {
      fill(table, h('tr', h('td.error', `Could not load jobs: ${(e as Error).message}`)));
    }
  }

  function sorted(): Job[] {
    const col = COLUMNS.find((c) => c.key === sortKey) ?? COLUMNS[COLUMNS.length - 1];
    return jobs.slice().sort((a, b) => {
      const va = col.value(a);
      const vb = col.value(b);
      if (va == null && vb == null) return 0;
      if (va == null) return 1; // missing values last, either direction
      if (vb == null) return -1;
      return (va < vb ? -1 : va > vb ? 1 : 0) * sortDir;
    });
  }

  function row(j: Job) {
    const id = String(j.id);
    const cb = h('input.select', { type: 'checkbox', checked: selected.has(id), 'aria-label': `select ${j.name}` }) as HTMLInputElement;
    cb.addEventListener('change', () => {
      if (cb.checked) selected.add(id);
      else selected.delete(id);
      compareBtn.disabled = selected.size < 2;
      compareBtn.textContent = selected.size >= 2 ? `Compare ${selected.size} runs` : 'Compare selected';
    });
    const actions = h('td.actions',
      h('a.icon', { href: `#/job/${id}`, title: 'open' }, 'open'),
      h('button.icon.rerun', {
        title: 're-run with the same scenario',
        onclick: async () => {
          try {
            const nj = await api.rerun(id);
            toast(`Re-run submitted: ${nj.name}`);
            go(`#/job/${nj.id}`);
          } catch (e) {
            toast(`Re-run failed: ${(e as Error).message}`, 'error');
          }
        },
      }, 're-run'),
      h('a.icon', { href: `#/new?from=${id}`, title: 'edit the scenario and submit a new job' }, 'edit'),
      j.study_id ? h('a.icon.study', { href: `#/study/${j.study_id}`, title: 'the study this run belongs to' }, 'study') : null,
      j.status === 'succeeded' || j.status === 'failed' || j.status === 'cancelled'
        ? h('a.icon', { href: api.resultUrl(id), download: `${j.name}.h5`, title: 'download the HDF5 result' }, 'h5')
        : null,
    );
    return h('tr', { 'data-id': id, 'data-status': j.status, class: selected.has(id) ? 'selected' : '' },
      h('td', cb), COLUMNS.map((c) => h(`td.col-${c.key}${c.numeric ? '.num' : ''}`, c.cell(j))), actions);
  }

  function draw() {
    const head = h('tr', h('th', ''), COLUMNS.map((c) => h('th', {
      class: `sortable${c.key === sortKey ? ' sorted' : ''}${c.numeric ? ' num' : ''}`,
      title: c.title ?? `sort by ${c.label}`,
      'data-key': c.key,
      tabindex: 0,
      'aria-sort': c.key === sortKey ? (sortDir > 0 ? 'ascending' : 'descending') : 'none',
      onkeydown: (e: KeyboardEvent) => {
        if (e.key !== 'Enter' && e.key !== ' ') return;
        e.preventDefault();
        (e.currentTarget as HTMLElement).click();
        // the header was redrawn: keep the focus on this column
        (table.querySelector(`th[data-key='${c.key}']`) as HTMLElement | null)?.focus();
      },
      onclick: () => {
        if (sortKey === c.key) sortDir = -sortDir;
        else {
          sortKey = c.key;
          sortDir = c.numeric ? -1 : 1;
        }
        saveUrl();
        draw();
      },
    }, c.label, c.key === sortKey ? (sortDir > 0 ? ' ▲' : ' ▼') : '')), h('th', ''));
    const rows = sorted().map(row);
    fill(table, h('thead', head), h('tbody', rows.length ? rows : h('tr', h('td.empty', { colSpan: COLUMNS.length + 2 }, 'No jobs match. Submit one from “New job”.'))));
    count.textContent = `${jobs.length}${total > jobs.length ? ` of ${total}` : ''} jobs`;
  }

  function updateRow(jobId: string, patch: Partial<Job>) {
    const j = jobs.find((x) => String(x.id) === jobId);
    if (!j) return false;
    Object.assign(j, patch);
    const old = table.querySelector(`tr[data-id="${CSS.escape(jobId)}"]`);
    if (old) old.replaceWith(row(j));
    return true;
  }

  const reload = debounce(load, 600);
  openStream('/api/v1/events');
  on('*', (data, type) => {
    const d = (data ?? {}) as Record<string, unknown>;
    const id = d.job_id != null ? String(d.job_id) : d.id != null ? String(d.id) : null;
    if (type === 'progress' && id) {
      if (!updateRow(id, { progress: d as never, status: 'running' })) reload();
    } else if (type === 'status' && id && typeof d.status === 'string') {
      if (!updateRow(id, { status: d.status as Job['status'] })) reload();
      reload();
    } else if (type !== 'snapshot') {
      reload();
    }
  });
  // the stream is best effort: poll slowly as well
  const timer = setInterval(() => { if (jobs.some((j) => j.status === 'running' || j.status === 'queued')) load(); }, 5000);
  const onResize = () => resizePlots(compareBox);
  window.addEventListener('resize', onResize);
  onLeave(() => {
    clearInterval(timer);
    window.removeEventListener('resize', onResize);
  });
  load();

  async function compare() {
    compareBox.hidden = false;
    try {
      await renderCompare(compareBox, [...selected]);
    } catch (e) {
      fill(compareBox, h('div.error', `Could not compare: ${(e as Error).message}`));
    }
  }
}
