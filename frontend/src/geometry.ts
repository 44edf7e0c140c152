/**
 * Camera and particle geometry without vtk.js (pure, unit-tested): screen projection and picking,
 * robust framing bounds, clip planes, scale-bar lengths.
 */

export type Vec3 = [number, number, number];

export interface CameraState {
  position: Vec3;
  focalPoint: Vec3;
  viewUp: Vec3;
  /** vertical view angle [deg] (perspective) */
  viewAngle: number;
  parallel: boolean;
  /** half the view height in world units (parallel projection) */
  parallelScale: number;
}

const sub = (a: Vec3, b: Vec3): Vec3 => [a[0] - b[0], a[1] - b[1], a[2] - b[2]];
const dot = (a: Vec3, b: Vec3) => a[0] * b[0] + a[1] * b[1] + a[2] * b[2];
const cross = (a: Vec3, b: Vec3): Vec3 => [a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]];
export function normalize(a: Vec3): Vec3 {
  const l = Math.hypot(a[0], a[1], a[2]) || 1;
  return [a[0] / l, a[1] / l, a[2] / l];
}

/** The camera's orthonormal frame: right, up and the viewing direction (towards the focal point). */
export function cameraBasis(c: CameraState): { right: Vec3; up: Vec3; dir: Vec3 } {
  const dir = normalize(sub(c.focalPoint, c.position));
  const right = normalize(cross(dir, c.viewUp));
  const up = cross(right, dir);
  return { right, up, dir };
}

/** World units per CSS pixel at the focal point (for the scale bar). */
export function worldPerPixel(c: CameraState, heightPx: number): number {
  const half = c.parallel ? c.parallelScale : Math.hypot(...sub(c.focalPoint, c.position)) * Math.tan((c.viewAngle * Math.PI) / 360);
  return (2 * half) / Math.max(1, heightPx);
}

/**
 * Project 3D points (xyz interleaved) to CSS pixels from the top left of a w × h view; returns
 * [x, y, depth] per point (depth along the view direction; <= 0 behind the camera).
 */
export function projectPoints(c: CameraState, pts: Float32Array, w: number, h: number, out?: Float32Array): Float32Array {
  const n = pts.length / 3;
  const res = out && out.length === 3 * n ? out : new Float32Array(3 * n);
  const { right, up, dir } = cameraBasis(c);
  const aspect = w / h;
  const t = Math.tan((c.viewAngle * Math.PI) / 360);
  const [px, py, pz] = c.position;
  for (let i = 0; i < n; i++) {
    const vx = pts[3 * i] - px, vy = pts[3 * i + 1] - py, vz = pts[3 * i + 2] - pz;
    const z = vx * dir[0] + vy * dir[1] + vz * dir[2];
    const xs = vx * right[0] + vy * right[1] + vz * right[2];
    const ys = vx * up[0] + vy * up[1] + vz * up[2];
    const sx = c.parallel ? c.parallelScale : z * t;
    const nx = xs / (sx * aspect);
    const ny = ys / sx;
    res[3 * i] = ((nx + 1) / 2) * w;
    res[3 * i + 1] = ((1 - ny) / 2) * h;
    res[3 * i + 2] = z;
  }
  return res;
}

export interface ClipPlane {
  origin: Vec3;
  /** unit normal; a point x is kept when (x − origin)·normal <= 0 (and >= −thickness for a slab) */
  normal: Vec3;
  /** > 0: a slab of this thickness behind the plane instead of a half-space */
  thickness: number;
}

export function clipped(p: ClipPlane | null, x: number, y: number, z: number): boolean {
  if (!p) return false;
  const s = (x - p.origin[0]) * p.normal[0] + (y - p.origin[1]) * p.normal[1] + (z - p.origin[2]) * p.normal[2];
  return s > 0 || (p.thickness > 0 && s < -p.thickness);
}

/**
 * The particle under a pixel: among the points whose drawn sphere (radius `radius` world units, at
 * least `minPx` pixels) covers (sx, sy), the one nearest the camera; -1 if none. Clipped points
 * are skipped.
 */
export function pickPoint(c: CameraState, pts: Float32Array, w: number, h: number, sx: number, sy: number, radius: number, minPx = 5, clip: ClipPlane | null = null): number {
  const proj = projectPoints(c, pts, w, h);
  const t = Math.tan((c.viewAngle * Math.PI) / 360);
  let best = -1;
  let bestZ = Infinity;
  const n = pts.length / 3;
  for (let i = 0; i < n; i++) {
    const z = proj[3 * i + 2];
    if (!c.parallel && z <= 0) continue;
    const rPx = Math.max(minPx, (radius / (c.parallel ? c.parallelScale : z * t)) * (h / 2));
    const dx = proj[3 * i] - sx, dy = proj[3 * i + 1] - sy;
    if (dx * dx + dy * dy > rPx * rPx) continue;
    // the front of the sphere: its centre depth less the radius decides ties between overlaps
    if (z < bestZ && !clipped(clip, pts[3 * i], pts[3 * i + 1], pts[3 * i + 2])) {
      bestZ = z;
      best = i;
    }
  }
  return best;
}

/**
 * Bounds that frame the bodies rather than far ejecta: per axis the `q` and 1 − `q` quantiles of
 * the points (over at most `sample` of them, evenly strided), padded by `pad` of the span.
 */
export function robustBounds(pts: Float32Array, q = 0.005, pad = 0.05, sample = 20000): number[] {
  const n = pts.length / 3;
  if (n === 0) return [0, 0, 0, 0, 0, 0];
  const step = Math.max(1, Math.floor(n / sample));
  const m = Math.ceil(n / step);
  const col = new Float32Array(m);
  const out: number[] = [];
  for (let c = 0; c < 3; c++) {
    let k = 0;
    for (let i = 0; i < n; i += step) col[k++] = pts[3 * i + c];
    const s = col.subarray(0, k).sort();
    const lo = s[Math.floor(q * (k - 1))];
    const hi = s[Math.ceil((1 - q) * (k - 1))];
    out.push(lo, hi);
  }
  const span = Math.max(out[1] - out[0], out[3] - out[2], out[5] - out[4]);
  for (let c = 0; c < 3; c++) {
    out[2 * c] -= pad * span;
    out[2 * c + 1] += pad * span;
  }
  return out;
}

/** A scale-bar length: the largest 1-2-5 × 10^k world length not longer than maxPx pixels. */
export function scaleBarLength(worldPerPx: number, maxPx = 120): number {
  const max = worldPerPx * maxPx;
  if (!(max > 0) || !Number.isFinite(max)) return 0;
  const mag = Math.pow(10, Math.floor(Math.log10(max)));
  for (const m of [5, 2, 1]) if (m * mag <= max) return m * mag;
  return mag;
}

/** A length with an SI prefix: 0.0254 → "25.4 mm", 2e-6 → "2 µm". */
export function formatLength(m: number): string {
  const a = Math.abs(m);
  const units: [number, string][] = [[1e3, 'km'], [1, 'm'], [1e-3, 'mm'], [1e-6, 'µm'], [1e-9, 'nm']];
  const [f, u] = units.find(([f]) => a >= f) ?? units[units.length - 1];
  return `${Number((m / f).toPrecision(3))} ${u}`;
}

/** A unit normal from azimuth (about z, from +x) and elevation (from the x-y plane) in degrees. */
export function normalFromAngles(azDeg: number, elDeg: number): Vec3 {
  const az = (azDeg * Math.PI) / 180, el = (elDeg * Math.PI) / 180;
  return [Math.cos(el) * Math.cos(az), Math.cos(el) * Math.sin(az), Math.sin(el)];
}

/** The plane through the bounds at `fraction` (0..1) of their extent along the unit normal. */
export function planeInBounds(b: number[], normal: Vec3, fraction: number): Vec3 {
  const c: Vec3 = [(b[0] + b[1]) / 2, (b[2] + b[3]) / 2, (b[4] + b[5]) / 2];
  const ext = Math.abs(normal[0]) * (b[1] - b[0]) + Math.abs(normal[1]) * (b[3] - b[2]) + Math.abs(normal[2]) * (b[5] - b[4]);
  const s = (fraction - 0.5) * ext;
  return [c[0] + s * normal[0], c[1] + s * normal[1], c[2] + s * normal[2]];
}

export { dot, cross, sub };
