/** The sphlab API client: every call goes through /api/v1 with the session cookie. */

export const API = '/api/v1';

export interface Progress {
  step?: number;
  time?: number;
  t_end?: number;
  fraction?: number;
  eta_seconds?: number | null;
  energy_error?: number | null;
}

export interface Cost {
  wall_seconds?: number | null;
  compile_seconds?: number | null;
  setup_seconds?: number | null;
  stepping_seconds?: number | null;
  output_seconds?: number | null;
  particle_steps_per_second?: number | null;
  peak_memory_bytes?: number | null;
  [k: string]: unknown;
}

export interface Accuracy {
  energy_error?: number | null;
  momentum_drift?: number | null;
  angular_momentum_drift?: number | null;
  max_density_change?: number | null;
  reference_error?: ReferenceError | null;
  [k: string]: unknown;
}

/** Error against the scenario's analytic reference: `metric` names the primary value. */
export interface ReferenceError {
  kind?: string;
  metric?: string;
  value?: number | null;
  note?: string;
  [k: string]: unknown;
}

export interface StudyRow {
  index: number;
  status: string;
  error: number | null;
  wall_seconds: number | null;
  predicted_wall_seconds: number | null;
  n_particles: number | null;
  steps: number | null;
  particle_steps: number | null;
  pareto: boolean;
  job_id: string | null;
  [k: string]: unknown;
}

export interface StudyTable {
  columns: string[];
  rows: StudyRow[];
  axes: string[];
  metric: string | null;
  reference: string;
  order: number | null;
  pareto: number[];
  n_runs: number;
  n_succeeded: number;
}

export interface Study {
  id: string;
  owner: string;
  name: string;
  status: 'running' | 'succeeded' | 'failed' | 'cancelled';
  spec: Record<string, unknown>;
  created_at: string;
  finished_at?: string | null;
  n_runs: number;
  runs: { index: number; params: Record<string, unknown>; job_id: string; status: string }[];
  estimate?: Record<string, unknown> | null;
  table?: StudyTable | null;
  error?: string | null;
}

export interface Diagnostic {
  quantity?: string;
  particles?: number[];
  time?: number;
  step?: number;
  message?: string;
  [k: string]: unknown;
}

export type JobStatus = 'queued' | 'running' | 'succeeded' | 'failed' | 'cancelled';

export interface Job {
  id: string | number;
  name: string;
  owner: string;
  tags: string[];
  status: JobStatus;
  created_at?: string;
  started_at?: string | null;
  finished_at?: string | null;
  attempt?: number;
  progress?: Progress | null;
  n_particles?: number | null;
  dim?: number;
  plan?: Record<string, unknown> & { effects?: string[] };
  estimate?: Record<string, number>;
  cost?: Cost | null;
  accuracy?: Accuracy | null;
  error?: string | null;
  diagnostic?: Diagnostic | null;
  scenario?: Record<string, unknown>;
  study_id?: string | number | null;
}

export interface ValidationError {
  loc: (string | number)[];
  path?: string;
  msg: string;
  type?: string;
}

export interface ValidateResult {
  valid: boolean;
  errors: ValidationError[];
  plan?: (Record<string, unknown> & { effects?: string[]; key?: string }) | null;
  estimate?: Record<string, number> | null;
}

export interface SnapshotInfo {
  index: number;
  time: number;
  step: number;
}

export interface Example {
  name: string;
  title?: string;
  description?: string;
  scenario: Record<string, unknown>;
}

export class ApiError extends Error {
  constructor(public status: number, message: string, public body: unknown) {
    super(message);
  }
}

/** Called on a 401 from any request (the app sends the user to the sign-in page). */
export let onUnauthorized: () => void = () => {};
export function setUnauthorizedHandler(f: () => void) {
  onUnauthorized = f;
}

function errorText(body: unknown, status: number): string {
  if (body && typeof body === 'object' && 'detail' in body) {
    const d = (body as { detail: unknown }).detail;
    if (typeof d === 'string') return d;
    if (Array.isArray(d)) return d.map((e) => (e && typeof e === 'object' && 'msg' in e ? String(e.msg) : String(e))).join('; ');
    return JSON.stringify(d);
  }
  return `HTTP ${status}`;
}

export async function request<T>(method: string, path: string, body?: unknown, opts: { raw?: boolean; signal?: AbortSignal } = {}): Promise<T> {
  const init: RequestInit = { method, credentials: 'same-origin', signal: opts.signal, headers: {} };
  if (body !== undefined) {
    init.body = JSON.stringify(body);
    (init.headers as Record<string, string>)['Content-Type'] = 'application/json';
  }
  const r = await fetch(API + path, init);
  if (r.status === 401 && !path.startsWith('/auth/session')) onUnauthorized();
  if (!r.ok) {
    let b: unknown = null;
    try {
      b = await r.json();
    } catch {
      /* not JSON */
    }
    throw new ApiError(r.status, errorText(b, r.status), b);
  }
  if (opts.raw) return (await r.arrayBuffer()) as T;
  if (r.status === 204) return undefined as T;
  const text = await r.text();
  return (text ? JSON.parse(text) : undefined) as T;
}

export const api = {
  login: (token: string) => request<unknown>('POST', '/auth/session', { token }),
  logout: () => request<unknown>('DELETE', '/auth/session'),
  me: () => request<{ name: string; is_admin: boolean }>('GET', '/auth/me'),

  schema: () => request<Record<string, unknown>>('GET', '/scenario/schema'),
  materials: () => request<unknown>('GET', '/scenario/materials'),
  examples: () => request<Example[]>('GET', '/scenario/examples'),
  validate: (scenario: unknown, signal?: AbortSignal) => request<ValidateResult>('POST', '/scenario/validate', scenario, { signal }),

  jobs: (params: Record<string, string | number | undefined>) => {
    const q = new URLSearchParams();
    for (const [k, v] of Object.entries(params)) if (v !== undefined && v !== '') q.set(k, String(v));
    return request<{ items: Job[]; total: number }>('GET', `/jobs?${q}`);
  },
  job: (id: string) => request<Job>('GET', `/jobs/${id}`),
  submit: (body: { name?: string; tags?: string[]; scenario: unknown }) => request<Job>('POST', '/jobs', body),
  cancel: (id: string) => request<Job>('POST', `/jobs/${id}/cancel`),
  remove: (id: string) => request<unknown>('DELETE', `/jobs/${id}`),
  patch: (id: string, body: { tags?: string[]; name?: string }) => request<Job>('PATCH', `/jobs/${id}`, body),
  rerun: (id: string, body: Record<string, unknown> = {}) => request<Job>('POST', `/jobs/${id}/rerun`, body),

  snapshots: (id: string) => request<SnapshotInfo[]>('GET', `/jobs/${id}/snapshots`),
  snapshot: (id: string, k: number, fields: string[], maxParticles?: number, signal?: AbortSignal) => {
    const q = new URLSearchParams({ fields: fields.join(',') });
    if (maxParticles) q.set('max_particles', String(maxParticles));
    return request<ArrayBuffer>('GET', `/jobs/${id}/snapshots/${k}?${q}`, undefined, { raw: true, signal });
  },
  series: (id: string) => request<Record<string, unknown>>('GET', `/jobs/${id}/series`),
  fragments: (id: string, snapshot?: number) =>
    request<Record<string, unknown>>('GET', `/jobs/${id}/fragments${snapshot !== undefined ? `?snapshot=${snapshot}` : ''}`),
  resultUrl: (id: string) => `${API}/jobs/${id}/result.h5`,

  studies: (params: Record<string, string | number | undefined> = {}) => {
    const q = new URLSearchParams();
    for (const [k, v] of Object.entries(params)) if (v !== undefined && v !== '') q.set(k, String(v));
    return request<{ items: Study[]; total: number }>('GET', `/studies?${q}`);
  },
  study: (id: string) => request<Study>('GET', `/studies/${id}`),
  submitStudy: (study: unknown) => request<Study>('POST', '/studies', { study }),
  cancelStudy: (id: string) => request<Study>('POST', `/studies/${id}/cancel`),
  studyExamples: () => request<{ name: string; title: string; description: string; study: Record<string, unknown> }[]>('GET', '/studies/examples'),
  studyCsvUrl: (id: string) => `${API}/studies/${id}/table.csv`,
};

/** The list shape of GET /snapshots may be a bare list or {items}. */
export function asList<T>(x: unknown): T[] {
  if (Array.isArray(x)) return x as T[];
  if (x && typeof x === 'object') {
    for (const k of ['items', 'snapshots', 'data']) if (Array.isArray((x as Record<string, unknown>)[k])) return (x as Record<string, T[]>)[k];
  }
  return [];
}
