/** Studies: the list with a JSON editor to submit one, and a study's page (table + error against wall time). */
import { api, Study, StudyRow } from '../api';
import { go, onLeave } from '../app';
import { formatDuration, formatValue } from '../colors';
import { fill, h, statusBadge, toast } from '../dom';
import { errorCostPlot } from '../studyplot';
import { studyForm } from '../studyform';

const fmt = (v: unknown, digits = 3) => (typeof v === 'number' && Number.isFinite(v) ? formatValue(v, digits) : '–');

export function renderStudies(app: HTMLElement) {
  const list = h('div.table-wrap#study-list');
  const editor = h('textarea#study-editor', { rows: 18, spellcheck: false, 'aria-label': 'study JSON', style: { width: '100%', fontFamily: 'monospace' } }) as HTMLTextAreaElement;
  const pick = h('select#study-example', { 'aria-label': 'example study' }) as HTMLSelectElement;
  const formBox = h('div#study-form-box');
  const fromForm = h('button#study-from-form', { type: 'button', disabled: true, title: 'put the form\'s study into the JSON editor' }, 'Use the form ↓') as HTMLButtonElement;
  let formSpec: unknown = null;
  const msg = h('div#study-msg');
  let examples: { name: string; title: string; study: Record<string, unknown> }[] = [];

  async function loadList() {
    try {
      const r = await api.studies({ limit: 100 });
      fill(list, r.items.length === 0 ? h('div.empty', 'No studies yet.') : h('table.jobs',
        h('thead', h('tr', ['Name', 'Owner', 'Status', 'Runs', 'Created'].map((c) => h('th', c)))),
        h('tbody', r.items.map((s) => h('tr', { 'data-id': s.id },
          h('td', h('a.study-link', { href: `#/study/${s.id}` }, s.name)), h('td', s.owner), h('td', statusBadge(s.status)),
          h('td.num', `${s.runs.filter((x) => x.status === 'succeeded').length}/${s.n_runs}`),
          h('td', new Date(s.created_at).toLocaleString()))))));
    } catch (e) {
      fill(list, h('div.error', `Could not load studies: ${(e as Error).message}`));
    }
  }

  async function submit() {
    let spec: unknown;
    try {
      spec = JSON.parse(editor.value);
    } catch (e) {
      fill(msg, h('div.error', `Not JSON: ${(e as Error).message}`));
      return;
    }
    try {
      const s = await api.submitStudy(spec);
      toast(`Study submitted: ${s.n_runs} runs`);
      go(`#/study/${s.id}`);
    } catch (e) {
      fill(msg, h('div.error#study-error', (e as Error).message));
    }
  }

  fill(app,
    h('div.page-head', h('h1', 'Studies'), h('div.spacer'), h('a.button', { href: '#/' }, '← dashboard')),
    h('p.muted', 'A study runs a base scenario over axes (dx, kernel, h/dx, Courant, AV alpha/beta, integrator) and shows the error against wall time for each run.'),
    list,
    h('div.panel',
      h('h2', 'New study'),
      h('h3', 'Form'), formBox, h('div.toolbar', fromForm),
      h('h3', 'JSON'),
      h('div.toolbar', h('label', 'example ', pick), h('div.spacer'), h('button.primary#submit-study', { onclick: submit }, 'Submit study')),
      editor, msg),
  );
  pick.addEventListener('change', () => {
    const ex = examples.find((x) => x.name === pick.value);
    if (ex) editor.value = JSON.stringify(ex.study, null, 2);
  });
  fromForm.addEventListener('click', () => { if (formSpec) editor.value = JSON.stringify(formSpec, null, 2); });
  api.examples().then((ex) => {
    fill(formBox, studyForm(ex, (spec, _runs, problems) => {
      formSpec = spec;
      fromForm.disabled = problems.length > 0;
    }));
  }).catch(() => fill(formBox, h('div.muted', 'no examples to start from')));
  api.studyExamples().then((ex) => {
    examples = ex;
    fill(pick, ex.map((x) => h('option', { value: x.name }, x.title)));
    if (ex.length && !editor.value) editor.value = JSON.stringify(ex[0].study, null, 2);
  }).catch(() => {});
  loadList();
}

function paramText(r: StudyRow, axes: string[]) {
  return axes.map((a) => `${a}=${r[a]}`).join(', ');
}

export function renderStudy(app: HTMLElement, id: string) {
  let timer: ReturnType<typeof setTimeout> | undefined;
  let gone = false;
  onLeave(() => {
    gone = true;
    if (timer) clearTimeout(timer);
  });

  async function load() {
    let s: Study;
    try {
      s = await api.study(id);
    } catch (e) {
      fill(app, h('div.error', `Could not load study ${id}: ${(e as Error).message}`), h('a', { href: '#/studies' }, '← studies'));
      return;
    }
    if (gone) return;
    draw(s);
    if (s.status === 'running') timer = setTimeout(load, 2000);
  }

  function draw(s: Study) {
    const t = s.table;
    const axes = t?.axes ?? [];
    const rows = t?.rows ?? [];
    const plot = h('div.plot-box#study-plot');
    if (rows.some((r) => r.error != null && r.wall_seconds != null)) {
      const groupAxes = axes.filter((a) => a !== 'dx');
      plot.append(errorCostPlot(rows.map((r) => ({
        x: r.wall_seconds, y: r.error, id: r.job_id, label: paramText(r, axes),
        group: groupAxes.map((a) => String(r[a])).join(', '),
      })), {
        xLabel: 'wall time [s]', yLabel: `error (${t?.metric ?? ''})`,
        onPick: (i) => { const j = rows[i].job_id; if (j) go(`#/job/${j}`); },
      }));
    } else {
      plot.append(h('div.empty', s.status === 'running' ? 'waiting for the first runs…' : 'no run has an error to plot'));
    }
    const cols = [...axes, 'status', 'error', 'wall', 'predicted', 'particles', 'steps', 'particle-steps', 'Pareto'];
    const table = h('table.jobs#study-table',
      h('thead', h('tr', cols.map((c) => h('th', c)))),
      h('tbody', rows.map((r) => h('tr', { 'data-index': r.index, class: r.pareto ? 'pareto' : '' },
        axes.map((a) => h('td', String(r[a]))),
        h('td', statusBadge(r.status)),
        h('td.num', fmt(r.error)),
        h('td.num', r.wall_seconds != null ? formatDuration(r.wall_seconds) : '–'),
        h('td.num', r.predicted_wall_seconds != null ? formatDuration(r.predicted_wall_seconds) : '–'),
        h('td.num', String(r.n_particles ?? '–')), h('td.num', String(r.steps ?? '–')), h('td.num', fmt(r.particle_steps)),
        h('td', r.pareto ? '★' : ''),
        h('td', r.job_id ? h('a.icon', { href: `#/job/${r.job_id}` }, 'open') : '')))));
    const est = s.estimate as { probe?: { seconds_per_particle_step?: number; n_particles?: number }; total_predicted_wall_seconds?: number; error?: string } | null;
    fill(app,
      h('div.page-head', h('a.back', { href: '#/studies' }, '←'), h('h1#study-title', s.name), statusBadge(s.status),
        h('span.muted', `${s.owner} · ${s.n_runs} runs`), h('div.spacer'),
        s.status === 'running' ? h('button.danger#cancel-study', { onclick: async () => { await api.cancelStudy(id).catch((e) => toast(e.message, 'error')); load(); } }, 'Cancel') : null,
        h('a.button#study-csv', { href: api.studyCsvUrl(id), download: `study-${id}.csv` }, '⤓ CSV')),
      h('div.muted#study-summary',
        t ? `error: ${t.metric ?? '–'} against ${t.reference}` : '',
        t?.order != null ? ` · observed order ${t.order.toFixed(2)} (least squares, log error vs log dx)` : '',
        est?.probe?.seconds_per_particle_step ? ` · probe ${formatValue(est.probe.seconds_per_particle_step * 1e6, 3)} µs per particle-step, predicted total ${formatDuration(est.total_predicted_wall_seconds)}` : '',
        est?.error ? ` · estimate failed: ${est.error}` : ''),
      s.error ? h('div.error', s.error) : null,
      plot,
      h('p.muted', 'Orange points (dashed line) are the Pareto front: no other run is both faster and more accurate. Click a point to open its run.'),
      h('div.table-wrap', table),
    );
  }
  fill(app, h('div.muted', 'loading…'));
  load();
}
