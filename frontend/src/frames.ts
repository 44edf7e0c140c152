/** Snapshot frames: fetched per (index, resolution), arrays cached per field, LRU by bytes. */
import { api } from './api';
import { decodeSnapshot, DecodedField, SnapshotHeader } from './snapshot';

export interface FetchTiming {
  /** request sent → body received [ms] */
  networkMs: number;
  /** header parse and array views [ms] */
  decodeMs: number;
  bytes: number;
}

export interface Frame {
  index: number;
  header: SnapshotHeader;
  fields: Record<string, DecodedField>;
  bytes: number;
  /** timing of the latest fetch of this frame */
  fetch?: FetchTiming;
}

export class FrameStore {
  private cache = new Map<string, Frame>();
  private inflight = new Map<string, Promise<Frame>>();
  private bytes = 0;

  constructor(private jobId: string, private budgetBytes = 400e6) {}

  private key(index: number, maxParticles: number | undefined) {
    return `${index}|${maxParticles ?? 'all'}`;
  }

  has(index: number, fields: string[], maxParticles?: number): boolean {
    const f = this.cache.get(this.key(index, maxParticles));
    return !!f && fields.every((n) => n in f.fields);
  }

  /** The frame with at least `fields`; fetches only the missing fields. */
  async get(index: number, fields: string[], maxParticles?: number): Promise<Frame> {
    const key = this.key(index, maxParticles);
    const have = this.cache.get(key);
    const missing = fields.filter((f) => !have || !(f in have.fields));
    if (have && missing.length === 0) {
      this.cache.delete(key);
      this.cache.set(key, have); // LRU touch
      return have;
    }
    const ik = `${key}|${missing.join(',')}`;
    let p = this.inflight.get(ik);
    if (!p) {
      p = (async () => {
        const t0 = performance.now();
        const buf = await api.snapshot(this.jobId, index, missing, maxParticles);
        const t1 = performance.now();
        const s = decodeSnapshot(buf);
        const timing = { networkMs: t1 - t0, decodeMs: performance.now() - t1, bytes: buf.byteLength };
        const cur: Frame = this.cache.get(key) ?? { index, header: s.header, fields: {}, bytes: 0 };
        cur.fetch = timing;
        for (const [name, f] of Object.entries(s.fields)) {
          cur.fields[name] = f;
          cur.bytes += f.values.byteLength;
          this.bytes += f.values.byteLength;
        }
        cur.header = { ...s.header, fields: [...(cur.header.fields ?? []), ...s.header.fields] };
        this.cache.set(key, cur);
        this.evict(key);
        return cur;
      })();
      this.inflight.set(ik, p);
      p.finally(() => this.inflight.delete(ik)).catch(() => {});
    }
    return p;
  }

  private evict(keep: string) {
    for (const [k, f] of this.cache) {
      if (this.bytes <= this.budgetBytes) break;
      if (k === keep) continue;
      this.cache.delete(k);
      this.bytes -= f.bytes;
    }
  }

  /** Forget a frame (a live run rewrote it). */
  drop(index: number) {
    for (const [k, f] of this.cache) if (f.index === index) {
      this.cache.delete(k);
      this.bytes -= f.bytes;
    }
  }
}
