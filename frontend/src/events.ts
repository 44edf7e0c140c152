/**
 * One EventSource per page (browsers allow only ~6 HTTP/1.1 connections per host).
 * The page asks for one stream (the job list, or one job) and listens to named events.
 */

type Handler = (data: unknown, type: string) => void;

let current: { url: string; es: EventSource; handlers: Map<string, Set<Handler>> } | null = null;

const KNOWN = ['message', 'status', 'progress', 'snapshot', 'done', 'job', 'jobs', 'created', 'updated', 'deleted', 'error_event'];

function parse(e: MessageEvent): unknown {
  try {
    return JSON.parse(e.data);
  } catch {
    return e.data;
  }
}

/** Open the page's stream (closing any other); returns an unsubscribe-all function. */
export function openStream(url: string): () => void {
  closeStream();
  const es = new EventSource(url, { withCredentials: true });
  const handlers = new Map<string, Set<Handler>>();
  current = { url, es, handlers };
  for (const type of KNOWN) {
    es.addEventListener(type, (e) => {
      const data = parse(e as MessageEvent);
      for (const h of handlers.get(type) ?? []) h(data, type);
      for (const h of handlers.get('*') ?? []) h(data, type);
    });
  }
  return closeStream;
}

export function on(type: string, h: Handler) {
  if (!current) return;
  let s = current.handlers.get(type);
  if (!s) current.handlers.set(type, (s = new Set()));
  s.add(h);
}

export function closeStream() {
  if (current) {
    current.es.close();
    current = null;
  }
}

export function streamState(): number {
  return current ? current.es.readyState : EventSource.CLOSED;
}
