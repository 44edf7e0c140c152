/**
 * A form generated from the scenario's JSON Schema (pydantic v2: $defs, $ref, anyOf-with-null for
 * optional values, oneOf + discriminator for the physics slots). The form edits a plain JSON object;
 * `onChange` fires after every edit so the JSON view and the validation stay in sync.
 */
import { h } from './dom';

type S = Record<string, any>; // eslint-disable-line @typescript-eslint/no-explicit-any
type Path = (string | number)[];

export const GROUPS: { key: string; title: string; icon: string; props: string[]; help: string }[] = [
  { key: 'general', title: 'General', icon: '⚙', props: ['name', 'description', 'dim', 'seed'], help: 'name, dimension, random seed' },
  { key: 'bodies', title: 'Bodies', icon: '⬤', props: ['bodies'], help: 'shapes filled with particles, their material and initial state' },
  { key: 'materials', title: 'Materials', icon: '◆', props: ['materials'], help: 'equation of state, strength and fracture per material' },
  { key: 'physics', title: 'Physics', icon: '∿', props: ['physics', 'boundaries'], help: 'artificial viscosity/stress, XSPH, gravity, walls' },
  { key: 'resolution', title: 'Resolution', icon: '⋯', props: ['resolution'], help: 'particle spacing, smoothing length, kernel' },
  { key: 'time', title: 'Time', icon: '⏱', props: ['time', 'integrator'], help: 'end time, step control' },
  { key: 'output', title: 'Output', icon: '⤓', props: ['output', 'guards'], help: 'snapshots, fields, run-time guards' },
];

/** "length [m]" -> {text: "length", unit: "m"} (the schema's descriptions carry units in brackets). */
export function splitUnit(desc: string | undefined): { text: string; unit: string } {
  if (!desc) return { text: '', unit: '' };
  const m = desc.match(/^(.*?)\s*\[([^\]'",]{1,16})\]\s*(.*)$/s);
  if (!m) return { text: desc, unit: '' };
  const unit = m[2] === '-' ? '' : m[2];
  const text = (m[1] + (m[3] ? (/^[,;.:)]/.test(m[3]) ? '' : ' ') + m[3] : '')).trim();
  return { text, unit };
}

export function singular(title: string): string {
  const t = title.toLowerCase();
  if (t.endsWith('ies')) return t.slice(0, -3) + 'y';
  return t.replace(/s$/, '');
}

export function pretty(name: string): string {
  const t = String(name).replace(/_/g, ' ');
  return t.charAt(0).toUpperCase() + t.slice(1);
}

export function pathKey(p: Path): string {
  return p.join('.');
}

export function getAt(obj: unknown, p: Path): unknown {
  let o = obj as S | undefined;
  for (const k of p) {
    if (o == null || typeof o !== 'object') return undefined;
    o = o[k as string];
  }
  return o;
}

/** Set (or delete, for undefined) a value, creating objects/arrays on the way. */
export function setAt(obj: S, p: Path, v: unknown) {
  let o = obj;
  for (let i = 0; i < p.length - 1; i++) {
    const k = p[i];
    if (o[k as string] == null || typeof o[k as string] !== 'object') o[k as string] = typeof p[i + 1] === 'number' ? [] : {};
    o = o[k as string];
  }
  const last = p[p.length - 1];
  if (v === undefined) {
    if (Array.isArray(o)) o.splice(last as number, 1);
    else delete o[last as string];
  } else o[last as string] = v;
}

/**
 * Map an error location onto the model: pydantic puts the union tag (e.g. "tillotson") and
 * validator names into `loc`; skip the segments the scenario does not have.
 */
export function locToPath(model: unknown, loc: Path): Path {
  const out: Path = [];
  let o = model as S | undefined;
  for (const seg of loc) {
    if (o != null && typeof o === 'object' && (seg in o || (Array.isArray(o) && typeof seg === 'string' && /^\d+$/.test(seg) && Number(seg) < o.length))) {
      const k = Array.isArray(o) ? Number(seg) : seg;
      out.push(k);
      o = (o as S)[k as string];
    } else if (o != null && typeof o === 'object' && !Array.isArray(o) && typeof seg === 'string' && !/[[\]()]/.test(seg) && seg === loc[loc.length - 1]) {
      // a missing field (e.g. "required"): keep it, the form has a row for it
      out.push(seg);
      o = undefined;
    }
  }
  return out;
}

/** "Value error, bodies[0].dx: spacing ..." -> ["bodies", 0, "dx"] */
export function pathFromMessage(msg: string): Path | null {
  const m = msg.replace(/^Value error,\s*/, '').match(/^([A-Za-z_][A-Za-z0-9_]*(?:\[\d+\]|\.[A-Za-z_][A-Za-z0-9_]*)*):/);
  if (!m) return null;
  const out: Path = [];
  for (const part of m[1].matchAll(/([A-Za-z_][A-Za-z0-9_]*)|\[(\d+)\]/g)) out.push(part[1] !== undefined ? part[1] : Number(part[2]));
  return out;
}

export class SchemaForm {
  readonly el = h('div.schema-form');
  private defs: S;
  private materialPresets: string[];
  /** paths of open sections, kept across re-renders */
  private open = new Set<string>(['general', 'bodies', 'materials']);

  constructor(
    private schema: S,
    public model: S,
    private onChange: (model: S) => void,
    private materialLib: Record<string, S> = {},
  ) {
    this.materialPresets = Object.keys(materialLib);
    this.defs = schema.$defs ?? {};
    this.render();
  }

  setModel(model: S) {
    this.model = model;
    this.render();
  }

  private resolve(node: S | undefined): S {
    let n = node ?? {};
    let guard = 0;
    while (n.$ref && guard++ < 20) {
      const name = String(n.$ref).split('/').pop()!;
      const { $ref: _r, ...rest } = n;
      n = { ...this.defs[name], ...rest };
    }
    return n;
  }

  private changed(structural = false) {
    this.onChange(this.model);
    if (structural) this.render();
  }

  render() {
    const scroll = this.el.scrollTop;
    const props: S = this.schema.properties ?? {};
    const required: string[] = this.schema.required ?? [];
    const sections = GROUPS.map((g) => {
      const det = h('details.group', { 'data-group': g.key, open: this.open.has(g.key) }) as HTMLDetailsElement;
      det.addEventListener('toggle', () => (det.open ? this.open.add(g.key) : this.open.delete(g.key)));
      det.append(
        h('summary', h('span.gicon', g.icon), h('span.gtitle', g.title), h('span.ghelp', g.help), h('span.gerr')),
        h('div.group-body', g.props.filter((p) => props[p]).map((p) => this.node(props[p], [p], p, required.includes(p), true))),
      );
      return det;
    });
    this.el.replaceChildren(...sections);
    this.el.scrollTop = scroll;
  }

  /** Render the editor of one schema node at `path`. */
  private node(raw: S, path: Path, name: string, required: boolean, top = false, inherited?: unknown): HTMLElement {
    let n = this.resolve(raw);
    let nullable = false;
    if (n.anyOf) {
      const opts = (n.anyOf as S[]).filter((o) => o.type !== 'null');
      nullable = opts.length < n.anyOf.length;
      if (opts.length === 1) n = { ...this.resolve(opts[0]), ...Object.fromEntries(Object.entries(n).filter(([k]) => k !== 'anyOf')) };
    }
    const value = getAt(this.model, path);
    const title = raw.title ?? (typeof name === 'string' && !raw.$ref && !raw.anyOf ? n.title : undefined) ?? pretty(name);
    const { text: help, unit } = splitUnit(n.description);

    if (n.oneOf && n.discriminator) return this.union(n, path, title, help, required, value as S | undefined, inherited as S | undefined);
    if (n.type === 'object' && n.properties) {
      if (nullable && value == null) {
        // an optional block (e.g. a body's velocity_mode): off until the user adds it
        const add = h('button.small', { onclick: () => { setAt(this.model, path, this.defaults(n)); this.changed(true); } }, `+ add ${title.toLowerCase()}`);
        return this.row(path, title, '', help || n.description || '', add);
      }
      const obj = this.object(n, path, title, help, value as S | undefined, top);
      if (nullable && !required) {
        const rm = h('button.small.danger', { onclick: () => { setAt(this.model, path, undefined); this.changed(true); } }, 'remove');
        obj.querySelector('legend')?.append(' ', rm);
      }
      return obj;
    }
    if (n.type === 'object' && n.additionalProperties) return this.dict(n, path, title, help);
    if (n.type === 'array' && n.items) {
      const it = this.resolve(n.items);
      if (it.type === 'object' || it.properties) return this.list(n, it, path, title, help);
      if (it.enum) return this.multi(it.enum, path, title, help, n, value);
    }
    return this.scalar(n, path, name, title, help, unit, required, nullable, value, inherited);
  }

  private row(path: Path, title: string, unit: string, help: string, input: HTMLElement, required = false) {
    // the label names its control (for screen readers and clicks): the input itself or the first one inside
    const control = input.matches('input,select,textarea') ? input : input.querySelector('input,select,textarea');
    if (control && !control.id) control.id = `f-${pathKey(path).replace(/[^A-Za-z0-9_-]/g, '_')}`;
    return h('div.field', { 'data-path': pathKey(path) },
      h('label', { title: help, for: control?.id }, title, required ? h('span.req', ' *') : null, unit ? h('span.unit', ` [${unit}]`) : null),
      h('div.input-wrap', input),
      help ? h('div.help', help) : null,
      h('div.field-error'));
  }

  private scalar(n: S, path: Path, name: string, title: string, help: string, unit: string, required: boolean, nullable: boolean, value: unknown, inherited?: unknown) {
    const id = `f-${pathKey(path).replace(/[^A-Za-z0-9_-]/g, '_')}`;
    const placeholder = inherited !== undefined && inherited !== null && typeof inherited !== 'object' ? `preset: ${inherited}` : n.default !== undefined && n.default !== null ? `default ${JSON.stringify(n.default)}` : nullable ? 'optional' : '';
    let input: HTMLElement;
    // the material preset names come from /scenario/materials
    const bodyMaterial = name === 'material' && path[0] === 'bodies' ? Object.keys((this.model.materials ?? {}) as S) : [];
    const enumVals: unknown[] | undefined = n.enum ?? (n.const !== undefined ? [n.const] : undefined)
      ?? (name === 'preset' && this.materialPresets.length ? this.materialPresets : undefined)
      ?? (bodyMaterial.length ? bodyMaterial : undefined);
    if (n.type === 'boolean') {
      const cb = h('input', { id, type: 'checkbox', checked: (value ?? n.default) === true }) as HTMLInputElement;
      cb.addEventListener('change', () => {
        setAt(this.model, path, cb.checked);
        this.changed();
      });
      input = cb;
    } else if (enumVals) {
      const sel = h('select', { id },
        !required || nullable ? h('option', { value: '' }, inherited != null ? `(preset: ${inherited})` : n.default !== undefined && n.default !== null ? `(default: ${n.default})` : '(none)') : null,
        enumVals.map((v) => h('option', { value: JSON.stringify(v) }, String(v))),
        // a value that is not among the choices (a body naming a material that is not defined) stays visible
        value != null && !enumVals.some((v) => JSON.stringify(v) === JSON.stringify(value))
          ? h('option', { value: JSON.stringify(value), class: 'invalid-choice' }, `${String(value)} (not defined)`) : null) as HTMLSelectElement;
      sel.value = value === undefined || value === null ? '' : JSON.stringify(value);
      sel.addEventListener('change', () => {
        setAt(this.model, path, sel.value === '' ? undefined : JSON.parse(sel.value));
        this.changed(name === 'dim' || name === 'preset');
      });
      input = sel;
    } else if (n.type === 'array' || n.prefixItems) {
      // vectors: "0, 0.5, 1"; matrices as JSON
      const isMatrix = n.items && this.resolve(n.items).type === 'array';
      const inp = h('input', { id, type: 'text', placeholder: isMatrix ? '[[…], […]]' : placeholder || 'x, y, z', value: value == null ? '' : isMatrix ? JSON.stringify(value) : (value as unknown[]).join(', ') }) as HTMLInputElement;
      inp.addEventListener('change', () => {
        const t = inp.value.trim();
        if (t === '') setAt(this.model, path, undefined);
        else if (isMatrix) {
          try {
            setAt(this.model, path, JSON.parse(t));
          } catch {
            setAt(this.model, path, t);
          }
        } else {
          const parts = t.replace(/^\[|\]$/g, '').split(/[\s,;]+/).filter(Boolean);
          setAt(this.model, path, parts.map((p) => (Number.isFinite(Number(p)) ? Number(p) : p)));
        }
        this.changed();
      });
      input = inp;
    } else if (n.type === 'number' || n.type === 'integer') {
      const inp = h('input.num', { id, type: 'text', inputmode: 'decimal', placeholder, value: value == null ? '' : String(value) }) as HTMLInputElement;
      const bounds = [n.minimum != null ? `≥ ${n.minimum}` : n.exclusiveMinimum != null ? `> ${n.exclusiveMinimum}` : '', n.maximum != null ? `≤ ${n.maximum}` : n.exclusiveMaximum != null ? `< ${n.exclusiveMaximum}` : ''].filter(Boolean).join(', ');
      if (bounds) inp.title = bounds;
      inp.addEventListener('change', () => {
        const t = inp.value.trim();
        if (t === '') setAt(this.model, path, undefined);
        else {
          const v = Number(t);
          // an unparseable entry goes to the server as is: the validate endpoint names the field
          setAt(this.model, path, Number.isFinite(v) && (n.type !== 'integer' || Number.isInteger(v)) ? v : t);
        }
        this.changed();
      });
      input = inp;
    } else {
      const long = name === 'description';
      const inp = h(long ? 'textarea' : 'input', { id, type: 'text', rows: long ? 2 : undefined, placeholder, value: value == null ? '' : String(value) }) as HTMLInputElement;
      inp.addEventListener('change', () => {
        setAt(this.model, path, inp.value === '' && !required ? undefined : inp.value);
        this.changed();
      });
      input = inp;
    }
    return this.row(path, title, unit, help, input, required);
  }

  private object(n: S, path: Path, title: string, help: string, value: S | undefined, top: boolean, skip: string[] = []) {
    const req: string[] = n.required ?? [];
    const base = typeof value?.preset === 'string' ? this.materialLib[value.preset] : undefined;
    const body = h('div.fields', Object.entries(n.properties as S)
      .filter(([k]) => !skip.includes(k))
      .map(([k, sub]) => this.node(sub as S, [...path, k], k, req.includes(k) && !base, false, base?.[k])));
    if (top && GROUPS.some((g) => g.props.length === 1 && g.props[0] === path[0])) return h('div.obj', { 'data-path': pathKey(path) }, h('div.field-error'), body);
    return h('fieldset.obj', { 'data-path': pathKey(path) }, title ? h('legend', { title: help }, title) : null, n.description && !top && !skip.length ? h('div.help', n.description) : null, h('div.field-error'), body);
    void value;
  }

  private variants(n: S): { kind: string; schema: S }[] {
    return (n.oneOf as S[]).map((o) => {
      const r = this.resolve(o);
      const kind = r.properties?.kind?.const ?? r.properties?.kind?.default ?? r.title;
      return { kind: String(kind), schema: r };
    });
  }

  /** Defaults of an object schema (required fields without defaults are left out). */
  defaults(n: S): S {
    const r = this.resolve(n);
    const out: S = {};
    for (const [k, raw] of Object.entries((r.properties ?? {}) as S)) {
      const p = this.resolve(raw as S);
      if (k === 'kind') out.kind = p.const ?? p.default;
      else if (p.default !== undefined && p.default !== null && (r.required ?? []).includes(k)) out[k] = p.default;
    }
    return out;
  }

  private union(n: S, path: Path, title: string, help: string, required: boolean, value: S | undefined, inherited?: S) {
    const vs = this.variants(n);
    const current = vs.find((v) => v.kind === value?.kind);
    const id = `f-${pathKey(path).replace(/[^A-Za-z0-9_-]/g, '_')}-kind`;
    const sel = h('select.kind', { id },
      !required ? h('option', { value: '' }, inherited?.kind ? `(preset: ${inherited.kind})` : '(default)') : !current ? h('option', { value: '' }, '— choose —') : null,
      vs.map((v) => h('option', { value: v.kind, title: v.schema.description ?? '' }, v.kind))) as HTMLSelectElement;
    sel.value = current?.kind ?? '';
    sel.addEventListener('change', () => {
      const v = vs.find((x) => x.kind === sel.value);
      setAt(this.model, path, v ? this.defaults(v.schema) : undefined);
      this.changed(true);
    });
    const desc = current?.schema.description ?? n.description ?? '';
    const head = this.row([...path, 'kind'], title, '', desc || help, sel, required);
    head.dataset.path = pathKey(path);
    if (!current) return h('div.union', head);
    return h('div.union', head, h('div.variant', this.object(current.schema, path, '', '', value, false, ['kind'])));
  }

  private dict(n: S, path: Path, title: string, help: string) {
    const value = (getAt(this.model, path) ?? {}) as S;
    const valueSchema = n.additionalProperties as S;
    const entries = Object.keys(value).map((key) => {
      const keyInput = h('input.key', { type: 'text', value: key, title: 'name used by the bodies', 'aria-label': `name of ${title || 'entry'} ${key}` }) as HTMLInputElement;
      keyInput.addEventListener('change', () => {
        const nk = keyInput.value.trim();
        if (!nk || nk === key || nk in value) return;
        const renamed: S = {};
        for (const [k, v] of Object.entries(value)) renamed[k === key ? nk : k] = v;
        setAt(this.model, path, renamed);
        // bodies that used the old name follow it
        for (const b of (this.model.bodies ?? []) as S[]) if (b.material === key) b.material = nk;
        this.changed(true);
      });
      return h('div.card.entry', { 'data-path': pathKey([...path, key]) },
        h('div.entry-head', h('span.muted', singular(title), ' '), keyInput, h('div.spacer'),
          h('button.small.danger', { onclick: () => { setAt(this.model, [...path, key], undefined); this.changed(true); } }, 'remove')),
        h('div.field-error'),
        this.node(valueSchema, [...path, key], key, true));
    });
    const add = h('button.small', {
      onclick: () => {
        let i = Object.keys(value).length + 1;
        while (`material${i}` in value) i++;
        setAt(this.model, [...path, `material${i}`], this.materialPresets.length ? { preset: this.materialPresets[0] } : this.defaults(valueSchema));
        this.changed(true);
      },
    }, `+ add ${singular(title)}`);
    return h('div.dict', { 'data-path': pathKey(path) }, help ? h('div.help', help) : null, h('div.field-error'), entries, add);
  }

  private list(n: S, item: S, path: Path, title: string, help: string) {
    const value = (getAt(this.model, path) ?? []) as S[];
    const entries = value.map((v, i) =>
      h('div.card.entry', { 'data-path': pathKey([...path, i]) },
        h('div.entry-head', h('strong', `${singular(title)} ${i + 1}`, v?.name ? `: ${v.name}` : ''), h('div.spacer'),
          h('button.small.danger', { onclick: () => { value.splice(i, 1); setAt(this.model, path, value); this.changed(true); } }, 'remove')),
        h('div.field-error'),
        this.object(item, [...path, i], '', '', v, true)));
    const add = h('button.small', {
      onclick: () => {
        const d = this.defaults(item);
        if (item.properties?.name) d.name = `${singular(title)}${value.length + 1}`;
        setAt(this.model, [...path, value.length], d);
        this.changed(true);
      },
    }, `+ add ${singular(title)}`);
    return h('div.list', { 'data-path': pathKey(path) }, help ? h('div.help', help) : null, h('div.field-error'), entries,
      n.maxItems === undefined || value.length < n.maxItems ? add : null);
  }

  private multi(options: string[], path: Path, title: string, help: string, n: S, value: unknown) {
    const chosen = new Set((value as string[] | null | undefined) ?? []);
    const all = value == null;
    const boxes = options.map((o) => {
      const cb = h('input', { type: 'checkbox', checked: all || chosen.has(o), value: o }) as HTMLInputElement;
      cb.addEventListener('change', () => {
        const cur = new Set(((getAt(this.model, path) as string[] | null) ?? options).slice());
        if (cb.checked) cur.add(o);
        else cur.delete(o);
        setAt(this.model, path, options.filter((x) => cur.has(x)));
        this.changed();
      });
      return h('label.check', cb, ` ${o}`);
    });
    const reset = h('button.small', { onclick: () => { setAt(this.model, path, undefined); this.changed(true); } }, 'all the scene has');
    const { text, unit } = splitUnit(n.description ?? help);
    return this.row(path, title, unit, text, h('div.multi', boxes, reset));
  }

  /** Show validation errors next to their fields; returns the errors no field took. */
  showErrors(errors: { loc: Path; path?: string; msg: string }[]): { path: string; msg: string }[] {
    this.el.querySelectorAll('.field-error').forEach((e) => (e.textContent = ''));
    this.el.querySelectorAll('.has-error').forEach((e) => e.classList.remove('has-error'));
    this.el.querySelectorAll('.gerr').forEach((e) => (e.textContent = ''));
    const unplaced: { path: string; msg: string }[] = [];
    const perGroup = new Map<string, number>();
    for (const err of errors) {
      const fromMsg = pathFromMessage(err.msg);
      let p: Path = err.path ? err.path.split('.').map((s) => (/^\d+$/.test(s) ? Number(s) : s)) : locToPath(this.model, err.loc ?? []);
      if ((!p.length || p.length < (fromMsg?.length ?? 0)) && fromMsg) p = fromMsg;
      p = locToPath(this.model, p);
      // next to the field its own path prefix is noise: "bodies[0].velocity: needs 3 entries" -> "needs 3 entries"
      const msg = err.msg.replace(/^Value error,\s*/, '').replace(fromMsg ? /^[A-Za-z0-9_.[\]]+:\s*/ : /^$/, '');
      let target: Element | null = null;
      for (let k = p.length; k > 0 && !target; k--) target = this.el.querySelector(`[data-path="${CSS.escape(pathKey(p.slice(0, k)))}"]`);
      if (!target) {
        unplaced.push({ path: pathKey(p) || '(scenario)', msg });
        continue;
      }
      target.classList.add('has-error');
      const slot = target.querySelector(':scope > .field-error');
      if (slot) slot.textContent = slot.textContent ? `${slot.textContent}; ${msg}` : msg;
      const group = target.closest('details.group') as HTMLDetailsElement | null;
      if (group) {
        group.open = true;
        perGroup.set(group.dataset.group!, (perGroup.get(group.dataset.group!) ?? 0) + 1);
      }
    }
    for (const [g, c] of perGroup) {
      const el = this.el.querySelector(`details[data-group="${g}"] .gerr`);
      if (el) el.textContent = `${c} error${c > 1 ? 's' : ''}`;
    }
    return unplaced;
  }
}
