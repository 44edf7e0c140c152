/** A tiny DOM builder: h('div.card', {onclick}, child, ...). */
type Child = Node | string | number | null | undefined | false | Child[];
type Attrs = Record<string, unknown>;

export function h<K extends keyof HTMLElementTagNameMap>(sel: K | string, attrs?: Attrs | Child, ...children: Child[]): HTMLElement {
  // "tag#id.class1.class2" in any order after the tag
  const name = sel.match(/^[a-zA-Z][a-zA-Z0-9-]*/)?.[0] ?? 'div';
  const el = document.createElement(name);
  const id = sel.match(/#([A-Za-z0-9_-]+)/);
  if (id) el.id = id[1];
  const classes = [...sel.matchAll(/\.([A-Za-z0-9_-]+)/g)].map((m) => m[1]);
  if (classes.length) el.className = classes.join(' ');
  if (attrs && (typeof attrs !== 'object' || attrs instanceof Node || Array.isArray(attrs))) {
    children.unshift(attrs as Child);
  } else if (attrs) {
    for (const [k, v] of Object.entries(attrs)) {
      if (v === undefined || v === null || v === false) continue;
      if (k.startsWith('on') && typeof v === 'function') el.addEventListener(k.slice(2), v as EventListener);
      else if (k === 'class') el.className += (el.className ? ' ' : '') + v;
      else if (k === 'style' && typeof v === 'object') Object.assign(el.style, v);
      else if (k === 'dataset' && typeof v === 'object') Object.assign(el.dataset, v);
      else if (k in el && typeof v !== 'string') (el as unknown as Record<string, unknown>)[k] = v;
      else if (k === 'value' || k === 'checked') (el as unknown as Record<string, unknown>)[k] = v;
      else el.setAttribute(k, v === true ? '' : String(v));
    }
  }
  append(el, children);
  return el;
}

function append(el: HTMLElement, children: Child[]) {
  for (const c of children) {
    if (c === null || c === undefined || c === false) continue;
    if (Array.isArray(c)) append(el, c);
    else el.append(c instanceof Node ? c : String(c));
  }
}

export function clear(el: Element) {
  while (el.firstChild) el.firstChild.remove();
}

export function statusBadge(status: string) {
  return h(`span.badge.status-${status}`, { 'data-status': status }, status);
}

/** Fraction done from a progress record, in [0, 1]: the worker's `fraction`, else time / t_end (older records). */
export function progressFraction(p: { fraction?: number | null; time?: number | null; t_end?: number | null } | null | undefined): number {
  if (!p) return 0;
  let f = 0;
  if (p.fraction != null && Number.isFinite(p.fraction)) f = p.fraction;
  else if (p.time != null && p.t_end) f = p.time / p.t_end;
  return Number.isFinite(f) ? Math.min(1, Math.max(0, f)) : 0;
}

export function progressBar(fraction: number | null | undefined, status: string) {
  const f = status === 'succeeded' ? 1 : Math.max(0, Math.min(1, fraction ?? 0));
  return h(
    `div.progress.status-${status}`,
    { role: 'progressbar', 'aria-valuenow': Math.round(f * 100), 'aria-valuemin': 0, 'aria-valuemax': 100, 'data-fraction': f.toFixed(3) },
    h('div.fill', { style: { width: `${(f * 100).toFixed(1)}%` } }),
    h('span.label', `${Math.round(f * 100)}%`),
  );
}

export function toast(msg: string, kind: 'error' | 'info' = 'info') {
  const t = h(`div.toast.${kind}`, msg);
  document.body.append(t);
  setTimeout(() => t.remove(), kind === 'error' ? 8000 : 3000);
}

export function download(url: string, filename: string) {
  const a = h('a', { href: url, download: filename }) as HTMLAnchorElement;
  document.body.append(a);
  a.click();
  a.remove();
}

export function debounce<A extends unknown[]>(f: (...a: A) => void, ms: number) {
  let t: ReturnType<typeof setTimeout> | undefined;
  return (...a: A) => {
    if (t) clearTimeout(t);
    t = setTimeout(() => f(...a), ms);
  };
}

/** Replace the children of `el` (null/false children are skipped, arrays flattened). */
export function fill(el: Element, ...children: Child[]) {
  clear(el);
  append(el as HTMLElement, children);
  return el;
}
