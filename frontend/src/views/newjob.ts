import { api, ApiError, Example, ValidateResult } from '../api';
import { go, onLeave } from '../app';
import { formatBytes, formatCount, formatDuration, formatValue } from '../colors';
import { debounce, h, toast, fill } from '../dom';
import { sceneSketch } from '../scene';
import { SchemaForm } from '../schemaform';

type S = Record<string, any>; // eslint-disable-line @typescript-eslint/no-explicit-any

export const BLANK: S = {
  name: 'my_scenario',
  dim: 2,
  materials: { rock: { preset: 'basalt' } },
  bodies: [{ name: 'target', material: 'rock', shape: { kind: 'box', min: [0, 0], max: [0.1, 0.05] } }],
  resolution: { dx: 0.005 },
  time: { t_end: 1e-5 },
  output: { snapshot_interval: 1e-6 },
};

function clone<T>(x: T): T {
  return JSON.parse(JSON.stringify(x));
}

export async function renderNewJob(app: HTMLElement, params: URLSearchParams) {
  document.title = 'New job · sphlab';
  app.append(h('div.muted', 'loading the scenario schema…'));
  let schema: S, examples: Example[], presets: Record<string, S>;
  try {
    const [s, ex, mats] = await Promise.all([api.schema(), api.examples().catch(() => [] as Example[]), api.materials().catch(() => ({}))]);
    schema = s as S;
    examples = ex;
    presets = Array.isArray(mats) ? Object.fromEntries((mats as S[]).map((m) => (typeof m === 'string' ? [m, {}] : [m.name, m]))) : ((mats as S) ?? {});
  } catch (e) {
    fill(app, h('div.error', `Could not load the schema: ${(e as Error).message}`));
    return;
  }

  let model: S = clone(BLANK);
  let source = 'blank';
  const fromId = params.get('from');
  if (fromId) {
    try {
      const j = await api.job(fromId);
      model = clone(j.scenario as S);
      source = `job ${j.name}`;
    } catch {
      toast(`Could not load job ${fromId}`, 'error');
    }
  } else if (params.get('example')) {
    const ex = examples.find((e) => e.name === params.get('example'));
    if (ex) {
      model = clone(ex.scenario);
      source = ex.name;
    }
  }

  const jobName = h('input#job-name', { type: 'text', 'aria-label': 'job name', placeholder: 'job name (default: scenario name)' }) as HTMLInputElement;
  const jobTags = h('input#job-tags', { type: 'text', 'aria-label': 'tags', placeholder: 'tags, comma separated' }) as HTMLInputElement;
  const json = h('textarea#scenario-json', { spellcheck: false, rows: 30, 'aria-label': 'scenario JSON' }) as HTMLTextAreaElement;
  const jsonErr = h('div.error#json-error');
  const planBox = h('div#plan-panel.panel');
  const sketchBox = h('div#scene-sketch');
  const summary = h('div#error-summary');
  const submit = h('button.primary#submit-job', { type: 'button' }, 'Submit job') as HTMLButtonElement;
  let lastResult: ValidateResult | null = null;

  const form = new SchemaForm(schema, model, (m) => {
    model = m;
    syncJson();
    revalidate();
  }, presets);

  function syncJson() {
    if (document.activeElement !== json) json.value = JSON.stringify(model, null, 2);
    fill(sketchBox, sceneSketch(model));
  }

  json.addEventListener('input', debounce(() => {
    try {
      const m = JSON.parse(json.value);
      jsonErr.textContent = '';
      model = m;
      form.setModel(model);
      if (lastResult) form.showErrors([...(lastResult.errors ?? []), ...(((lastResult as S).limit_errors as ValidateResult['errors']) ?? [])]);
      fill(sketchBox, sceneSketch(model));
      revalidate();
    } catch (e) {
      jsonErr.textContent = `JSON: ${(e as Error).message}`;
      // the last validation no longer describes this text: say so instead, and nothing can be submitted
      ctrl?.abort();
      lastResult = null;
      fill(summary, h('div.error-summary#json-syntax-summary', h('strong', 'JSON syntax error'), h('div', (e as Error).message)));
      submit.disabled = true;
    }
  }, 400));

  let ctrl: AbortController | null = null;
  const revalidate = debounce(async () => {
    ctrl?.abort();
    ctrl = new AbortController();
    planBox.classList.add('busy');
    try {
      const r = await api.validate(model, ctrl.signal);
      lastResult = r;
      showResult(r);
    } catch (e) {
      if ((e as Error).name === 'AbortError') return;
      // a 422 from the endpoint itself still carries field errors
      const body = e instanceof ApiError ? (e.body as S) : null;
      const detail = body?.detail;
      if (Array.isArray(detail)) showResult({ valid: false, errors: detail.map((d: S) => ({ loc: (d.loc ?? []).filter((x: unknown) => x !== 'body'), path: d.path, msg: d.msg })) });
      else fill(planBox, h('div.error', `validation unavailable: ${(e as Error).message}`));
    } finally {
      planBox.classList.remove('busy');
    }
  }, 350);

  function showResult(r: ValidateResult) {
    const errors = [...(r.errors ?? []), ...(((r as S).limit_errors as ValidateResult['errors']) ?? [])];
    const unplaced = form.showErrors(errors);
    fill(summary, 
      errors.length
        ? h('div.error-summary', h('strong', `${errors.length} problem${errors.length > 1 ? 's' : ''}`),
            h('ul', errors.map((e) => h('li', h('code', e.path || (e.loc ?? []).join('.') || 'scenario'), ' ', e.msg.replace(/^Value error,\s*/, '')))))
        : h('div.ok-summary', '✓ scenario is valid'),
    );
    void unplaced;
    submit.disabled = !r.valid || errors.length > 0;
    const est = r.estimate;
    const plan = r.plan;
    fill(planBox, 
      h('h3', 'Resolved plan'),
      plan?.effects?.length
        ? h('div.chips#plan-effects', plan.effects.map((e) => h('span.chip', e)))
        : h('div.muted', r.valid ? 'no plan' : 'fix the errors to see the plan'),
      est
        ? h('div.estimate#estimate',
            h('div.big', h('span.num#est-particles', formatCount(est.particles)), h('span.lbl', 'particles')),
            h('div.big', h('span.num', formatCount(est.steps)), h('span.lbl', 'steps')),
            h('div.big', h('span.num#est-wall', formatDuration(est.wall_seconds)), h('span.lbl', 'est. wall time')),
            h('div.big', h('span.num', formatBytes(est.output_bytes)), h('span.lbl', `output${est.snapshots ? ` · ${est.snapshots} snapshots` : ''}`)),
            est.dt_estimate ? h('div.small.muted', `dt ≈ ${formatValue(est.dt_estimate)} s · cost ≈ ${formatValue(est.particles * est.steps)} particle-steps`) : null,
            costGauge(est.wall_seconds))
        : null,
      plan?.key ? h('div.small.muted', `plan key ${plan.key}${(plan as S).fields ? ` · fields: ${((plan as S).fields as string[]).join(', ')}` : ''}`) : null,
    );
  }

  function costGauge(sec: number) {
    // log scale: 1 s .. 1 day
    const f = Math.max(0, Math.min(1, Math.log10(Math.max(1, sec)) / Math.log10(86400)));
    const cls = sec < 60 ? 'good' : sec < 3600 ? 'fair' : 'bad';
    return h('div.gauge', { title: 'estimated wall time on one worker (log scale, 1 s – 1 day)' },
      h(`div.gauge-fill.${cls}`, { style: { width: `${(f * 100).toFixed(0)}%` } }),
      h('div.gauge-ticks', h('span', '1 s'), h('span', '1 min'), h('span', '1 h'), h('span', '1 day')));
  }

  submit.addEventListener('click', async () => {
    submit.disabled = true;
    try {
      const tags = jobTags.value.split(',').map((t) => t.trim()).filter(Boolean);
      const j = await api.submit({ name: jobName.value.trim() || undefined, tags: tags.length ? tags : undefined, scenario: model });
      toast(`Submitted ${j.name}`);
      go(`#/job/${j.id}`);
    } catch (e) {
      const body = e instanceof ApiError ? (e.body as S) : null;
      if (Array.isArray(body?.detail)) showResult({ valid: false, errors: body!.detail.map((d: S) => ({ loc: (d.loc ?? []).filter((x: unknown) => x !== 'body' && x !== 'scenario'), path: String(d.path ?? '').replace(/^scenario\./, ''), msg: d.msg })) });
      toast(`Submission failed: ${(e as Error).message}`, 'error');
      submit.disabled = false;
    }
  });

  // the example gallery: cards are buttons (focusable, Enter or Space picks)
  const cardKeys = (f: () => void, label: string) => ({
    onclick: f, tabindex: 0, role: 'button', 'aria-label': label,
    onkeydown: (e: KeyboardEvent) => { if (e.key === 'Enter' || e.key === ' ') { e.preventDefault(); f(); } },
  });
  const pick = (name: string, sc: S) => {
    source = name;
    model = clone(sc);
    form.setModel(model);
    jobName.value = '';
    syncJson();
    revalidate();
    gallery.querySelectorAll('.example').forEach((c) => c.classList.toggle('active', (c as HTMLElement).dataset.name === name));
    history.replaceState(null, '', name === 'blank' ? '#/new' : `#/new?example=${encodeURIComponent(name)}`);
  };
  const gallery = h('div.gallery#examples',
    h('div.example.card', { 'data-name': 'blank', class: source === 'blank' ? 'active' : '', ...cardKeys(() => pick('blank', BLANK), 'Blank scenario') },
      h('div.ex-sketch', sceneSketch(BLANK, 160, 90)), h('strong', 'Blank'), h('div.small.muted', 'one body, one material: start from scratch')),
    examples.map((ex) => h('div.example.card', { 'data-name': ex.name, class: source === ex.name ? 'active' : '', title: ex.description, ...cardKeys(() => pick(ex.name, ex.scenario), `example ${ex.title || ex.name}`) },
      h('div.ex-sketch', sceneSketch(ex.scenario, 160, 90)),
      h('strong', ex.title || ex.name),
      h('span.badge.dim', `${(ex.scenario as S).dim ?? '?'}D`),
      h('div.small.muted.clamp', ex.description ?? ''))));

  const tabForm = h('button.tab.active#tab-form', 'Form');
  const tabJson = h('button.tab#tab-json', 'JSON');
  const formPane = h('div.pane#form-pane', form.el);
  const jsonPane = h('div.pane#json-pane', { hidden: true }, h('div.help', 'The same scenario as JSON; edits here update the form.'), json, jsonErr);
  tabForm.addEventListener('click', () => { tabForm.classList.add('active'); tabJson.classList.remove('active'); formPane.hidden = false; jsonPane.hidden = true; form.setModel(model); if (lastResult) showResult(lastResult); });
  tabJson.addEventListener('click', () => { tabJson.classList.add('active'); tabForm.classList.remove('active'); formPane.hidden = true; jsonPane.hidden = false; json.value = JSON.stringify(model, null, 2); });

  fill(app, 
    h('div.page-head', h('h1', 'New job'), h('span.muted', fromId ? ` editing the scenario of ${source}` : ' pick an example or start blank')),
    gallery,
    h('div.newjob',
      h('div.left', h('div.tabs', tabForm, tabJson), formPane, jsonPane),
      h('div.right',
        h('div.panel.sticky',
          h('h3', 'Scene'), sketchBox,
          planBox,
          summary,
          h('div.submit-row', jobName, jobTags, submit)))),
  );
  syncJson();
  revalidate();
  onLeave(() => ctrl?.abort());
}
