/**
 * The 3D particle viewer (vtk.js).
 *
 * - Particles are lit sphere impostors (vtkSphereMapper: one camera-facing triangle per particle,
 *   the sphere ray-cast in the fragment shader) with a radius in metres, or flat points.
 * - Colours: the RGBA bytes are computed here in one typed-array pass (`mapColours`) through a
 *   256-entry table and handed to vtk.js as direct colours (frontend.md: a ColorTransferFunction
 *   takes seconds per recolour at 1e6 points).
 * - Level of detail: while the camera moves, an evenly strided subset of the visible particles is
 *   drawn (its size adapts to the measured frame times); the full set returns when the motion stops.
 * - A mask (threshold, isolated fragments) hides particles; a plane or slab clips them.
 * - A 2D overlay draws the labelled axes and a scale bar; a line box shows the data bounds.
 */
import '@kitware/vtk.js/Rendering/Profiles/Geometry';
import '@kitware/vtk.js/Rendering/OpenGL/SphereMapper';

import vtkCellArray from '@kitware/vtk.js/Common/Core/CellArray';
import vtkDataArray from '@kitware/vtk.js/Common/Core/DataArray';
import vtkPoints from '@kitware/vtk.js/Common/Core/Points';
import vtkPlane from '@kitware/vtk.js/Common/DataModel/Plane';
import vtkPolyData from '@kitware/vtk.js/Common/DataModel/PolyData';
import vtkMouseCameraTrackballPanManipulator from '@kitware/vtk.js/Interaction/Manipulators/MouseCameraTrackballPanManipulator';
import vtkMouseCameraTrackballZoomManipulator from '@kitware/vtk.js/Interaction/Manipulators/MouseCameraTrackballZoomManipulator';
import vtkInteractorStyleManipulator from '@kitware/vtk.js/Interaction/Style/InteractorStyleManipulator';
import vtkInteractorStyleTrackballCamera from '@kitware/vtk.js/Interaction/Style/InteractorStyleTrackballCamera';
import vtkActor from '@kitware/vtk.js/Rendering/Core/Actor';
import vtkMapper from '@kitware/vtk.js/Rendering/Core/Mapper';
import vtkRenderer from '@kitware/vtk.js/Rendering/Core/Renderer';
import vtkSphereMapper from '@kitware/vtk.js/Rendering/Core/SphereMapper';
import { ColorMode, ScalarMode } from '@kitware/vtk.js/Rendering/Core/Mapper/Constants';
import vtkGenericRenderWindow from '@kitware/vtk.js/Rendering/Misc/GenericRenderWindow';

import { DEFAULT_PRESET, presetTable } from './colormaps';
import { categoricalTable, formatValue, mapColours, niceTicks } from './colors';
import {
  CameraState, cameraBasis, ClipPlane, formatLength, pickPoint, planeInBounds, robustBounds, scaleBarLength, Vec3, worldPerPixel,
} from './geometry';
import { bounds3 } from './snapshot';

export { PRESETS } from './colormaps';

export interface RenderTiming {
  cpuMs: number;
  gpuMs: number;
  totalMs: number;
}

export type CameraPreset = '+x' | '-x' | '+y' | '-y' | '+z' | '-z' | 'iso';
export type Glyph = 'spheres' | 'points';

export interface ClipState {
  mode: 'off' | 'plane' | 'slab';
  /** unit normal of the plane (the side it points to is cut away; `flip` keeps that side instead) */
  normal: Vec3;
  /** plane position across the data bounds along the normal, 0..1 */
  fraction: number;
  flip: boolean;
  /** slab thickness [m] */
  thickness: number;
}

export interface InteractionStats {
  /** frames drawn during the last interaction and their mean interval [ms] (requestAnimationFrame) */
  frames: number;
  meanMs: number;
  /** particles drawn while it lasted */
  lodPoints: number;
  /** particles drawn at rest */
  fullPoints: number;
}

type PD = ReturnType<typeof vtkPolyData.newInstance>;

/** Frame time the subsample drawn during camera motion aims at [ms] (20 fps needs 50). */
const FRAME_GOAL_MS = 30;
/**
 * Render-size factor while the camera moves: CSS scales the canvas back up. With software WebGL the
 * canvas size sets a fixed cost per frame (clear, copy to the compositor): an empty 1092 × 560 frame
 * takes 2-3 display frames on a loaded 2-core machine, at 0.33 of that size one.
 */
const MOTION_SCALE = 0.4;
/** Below this many particles there is no subsample. */
const LOD_MIN_POINTS = 1000;
/** The axes and scale-bar canvas (bottom left) [CSS px]. */
const OVERLAY_W = 300;
const OVERLAY_H = 110;

/** Point cells [1, i] for n points. */
function vertCells(n: number) {
  const cells = new Uint32Array(2 * n);
  for (let i = 0; i < n; i++) {
    cells[2 * i] = 1;
    cells[2 * i + 1] = i;
  }
  return vtkCellArray.newInstance({ values: cells });
}

/** One level of detail: its polydata, colours and the two mappers (spheres, points) that can draw it. */
class Level {
  readonly poly: PD = vtkPolyData.newInstance();
  readonly rgba = vtkDataArray.newInstance({ name: 'rgba', values: new Uint8Array(0), numberOfComponents: 4 });
  readonly spheres = vtkSphereMapper.newInstance();
  readonly points = vtkMapper.newInstance();
  readonly actor = vtkActor.newInstance();
  n = -1;

  constructor() {
    this.poly.setPoints(vtkPoints.newInstance({ values: new Float32Array(0), numberOfComponents: 3 } as never));
    this.poly.getPointData().setScalars(this.rgba);
    const colour = { scalarVisibility: true, colorByArrayName: 'rgba', colorMode: ColorMode.DIRECT_SCALARS, scalarMode: ScalarMode.USE_POINT_FIELD_DATA };
    this.spheres.setInputData(this.poly);
    this.spheres.set(colour);
    this.points.setInputData(this.poly);
    this.points.set(colour);
    this.actor.setMapper(this.spheres);
    const prop = this.actor.getProperty();
    prop.setPointSize(2);
    prop.setAmbient(0.25);
    prop.setDiffuse(0.8);
    prop.setSpecular(0.25);
    prop.setSpecularPower(20);
  }

  setPoints(pts: Float32Array) {
    const n = pts.length / 3;
    this.poly.getPoints().setData(pts, 3);
    if (n !== this.n) {
      this.poly.setVerts(vertCells(n));
      this.n = n;
    }
    this.poly.getPoints().modified();
    this.poly.modified();
  }

  setColours(bytes: Uint8Array) {
    if (bytes !== this.rgba.getData()) this.rgba.setData(bytes, 4);
    this.rgba.modified();
    this.poly.modified();
  }

  setGlyph(g: Glyph) {
    this.actor.setMapper(g === 'spheres' ? this.spheres : this.points);
    // flat points are unlit (a point has no normal to light)
    this.actor.getProperty().setLighting(g === 'spheres');
  }

  mappers() {
    return [this.spheres, this.points];
  }
}

export class ParticleViewer {
  readonly grw = vtkGenericRenderWindow.newInstance({ background: [0.1, 0.1, 0.12], listenWindowResize: false });
  readonly renderer = this.grw.getRenderer();
  readonly renderWindow = this.grw.getRenderWindow();
  private full = new Level();
  private lod = new Level();
  /** every particle of the frame, its scalar, and the visible subset (indices into them; null: all) */
  private allPts: Float32Array = new Float32Array(0);
  private values: Float32Array = new Float32Array(0);
  private mask: Uint8Array | null = null;
  private visible: Uint32Array | null = null;
  private visPts: Float32Array = new Float32Array(0);
  private visVals: Float32Array = new Float32Array(0);
  private lodStride = 1;
  /** particles drawn while the camera moves; adapted to the measured frame times */
  lodBudget = 20000;
  private geometryStale = true;
  private coloursStale = true;
  private hlData = vtkPolyData.newInstance();
  private hlMapper = vtkMapper.newInstance();
  private hlActor = vtkActor.newInstance();
  private pickData = vtkPolyData.newInstance();
  private pickMapper = vtkMapper.newInstance();
  private pickActor = vtkActor.newInstance();
  /** highlights are drawn on a layer above the particles (same camera), so no particle hides them */
  private hlRenderer = vtkRenderer.newInstance();
  private boxData = vtkPolyData.newInstance();
  private boxMapper = vtkMapper.newInstance();
  private boxActor = vtkActor.newInstance();
  private planes = [vtkPlane.newInstance(), vtkPlane.newInstance()];
  private overlay: HTMLCanvasElement;
  private overlayQueued = false;
  private dim = 3;
  private firstData = true;
  private resizeObserver: ResizeObserver;
  private interacting = false;
  private restTimer: ReturnType<typeof setTimeout> | undefined;
  private frameTimes: number[] = [];
  private rafId = 0;
  glyph: Glyph = 'spheres';
  private picked: Vec3 | null = null;
  private ring = document.createElement('div');
  radius = 0.001;
  table: Uint8Array = presetTable(DEFAULT_PRESET);
  range: [number, number] = [0, 1];
  categorical = false;
  /** when false, the full set is drawn while the camera moves too */
  lodEnabled = true;
  showBox = true;
  /** data bounds (box, clip) and the framing bounds (robust: bodies, not far ejecta) */
  bounds = [0, 1, 0, 1, 0, 1];
  frameBounds = [0, 1, 0, 1, 0, 1];
  clip: ClipState = { mode: 'off', normal: [1, 0, 0], fraction: 0.5, flip: false, thickness: 0 };
  lastInteraction: InteractionStats | null = null;
  /** the last synced full frame: particles and milliseconds (the first guess of the subsample) */
  private lastFull: { n: number; ms: number } | null = null;
  /** the subsample size was set from measured interaction frames (not only guessed) */
  private budgetFromMotion = false;
  /** called after the camera stopped moving (for the URL) */
  onCameraEnd: (() => void) | null = null;

  constructor(public container: HTMLElement, dim = 3) {
    this.dim = dim;
    this.grw.setContainer(container);
    this.grw.resize();
    const cv = container.querySelector('canvas');
    if (cv) Object.assign(cv.style, { width: '100%', height: '100%' });
    for (const L of [this.full, this.lod]) this.renderer.addActor(L.actor);
    this.lod.actor.setVisibility(false);

    this.boxMapper.setInputData(this.boxData);
    this.boxActor.setMapper(this.boxMapper);
    this.boxActor.getProperty().setColor(0.55, 0.55, 0.6);
    this.boxActor.getProperty().setLighting(false);
    this.boxActor.setPickable(false);
    this.renderer.addActor(this.boxActor);

    // flat-coloured point markers, hidden until used: the diagnostic's particles and the picked one
    const marker = (mapper: typeof this.hlMapper, data: typeof this.hlData, actor: typeof this.hlActor,
      rgb: [number, number, number], size: number) => {
      mapper.setInputData(data);
      mapper.setScalarVisibility(false);
      actor.setMapper(mapper);
      actor.getProperty().setColor(...rgb);
      actor.getProperty().setPointSize(size);
      actor.setVisibility(false);
    };
    marker(this.hlMapper, this.hlData, this.hlActor, [1, 0, 1], 8);
    marker(this.pickMapper, this.pickData, this.pickActor, [1, 1, 1], 4);
    this.renderWindow.setNumberOfLayers(2);
    this.hlRenderer.setLayer(1);
    this.hlRenderer.setInteractive(false);
    this.hlRenderer.setActiveCamera(this.renderer.getActiveCamera());
    this.hlRenderer.addActor(this.hlActor);
    this.hlRenderer.addActor(this.pickActor);
    this.renderWindow.addRenderer(this.hlRenderer);

    this.overlay = document.createElement('canvas');
    this.overlay.className = 'viewer-overlay';
    this.overlay.setAttribute('aria-hidden', 'true');
    Object.assign(this.overlay.style, { width: `${OVERLAY_W}px`, height: `${OVERLAY_H}px` });
    this.ring.className = 'pick-ring';
    this.ring.style.display = 'none';
    container.append(this.overlay, this.ring);
    this.renderer.getActiveCamera().onModified(() => this.queueOverlay());

    this.setInteraction(dim);
    this.resizeObserver = new ResizeObserver(() => {
      this.grw.resize();
      this.queueOverlay();
      if (this.full.n > 0) this.render(); // before the first data there is nothing to draw
    });
    this.resizeObserver.observe(container);
  }

  // ------------------------------------------------------------------ data and colours
  /** Set the particles: 3D points (padded), one scalar per particle and its colour range. */
  setData(points3: Float32Array, scalars: Float32Array, dim: number, range: [number, number] = this.range) {
    this.dim = dim;
    this.allPts = points3;
    this.values = scalars;
    this.range = [range[0], range[1]];
    if (this.mask && this.mask.length !== points3.length / 3) this.mask = null;
    this.geometryStale = true;
    this.coloursStale = true;
    this.bounds = bounds3(points3);
    this.frameBounds = robustBounds(points3);
    this.updateBox();
    this.updateClip();
    if (this.firstData) {
      this.firstData = false;
      this.cameraPreset(dim === 3 ? 'iso' : '+z', false);
    }
  }

  setScalars(values: Float32Array) {
    this.values = values;
    this.coloursStale = true;
  }

  /** Particles with mask[i] = 0 are hidden (null: all shown). */
  setMask(mask: Uint8Array | null) {
    this.mask = mask;
    this.geometryStale = true;
    this.coloursStale = true;
  }

  /** How many particles are shown (after the mask). */
  visibleCount(): number {
    return this.visible ? this.visible.length : this.allPts.length / 3;
  }

  setPreset(name: string) {
    this.categorical = false;
    this.table = presetTable(name);
    this.coloursStale = true;
  }

  setCategorical(range: [number, number], table?: Uint8Array) {
    this.categorical = true;
    this.range = range;
    this.table = table ?? categoricalTable(range[0], range[1]);
    this.coloursStale = true;
  }

  setRange(lo: number, hi: number) {
    if (lo === this.range[0] && hi === this.range[1]) return;
    this.range = [lo, hi];
    this.coloursStale = true;
  }

  setPointSize(px: number) {
    for (const L of [this.full, this.lod]) L.actor.getProperty().setPointSize(px);
    this.hlActor.getProperty().setPointSize(Math.max(8, 2 * px + 2));
  }

  /** Sphere radius [m]. */
  setRadius(r: number) {
    this.radius = r;
    for (const L of [this.full, this.lod]) L.spheres.setRadius(r);
  }

  setGlyph(g: Glyph) {
    this.glyph = g;
    for (const L of [this.full, this.lod]) L.setGlyph(g);
  }

  setBoxVisible(on: boolean) {
    this.showBox = on;
    this.boxActor.setVisibility(on);
  }

  /** Compact the visible particles and rebuild the subsample drawn during interaction. */
  private updateGeometry() {
    this.geometryStale = false;
    const n = this.allPts.length / 3;
    if (this.mask) {
      let k = 0;
      for (let i = 0; i < n; i++) if (this.mask[i]) k++;
      const idx = new Uint32Array(k);
      const pts = new Float32Array(3 * k);
      const vals = new Float32Array(k);
      k = 0;
      for (let i = 0; i < n; i++) {
        if (!this.mask[i]) continue;
        idx[k] = i;
        pts[3 * k] = this.allPts[3 * i];
        pts[3 * k + 1] = this.allPts[3 * i + 1];
        pts[3 * k + 2] = this.allPts[3 * i + 2];
        k++;
      }
      this.visible = idx;
      this.visPts = pts;
      this.visVals = vals;
    } else {
      this.visible = null;
      this.visPts = this.allPts;
      this.visVals = this.values;
    }
    this.full.setPoints(this.visPts);
    const m = this.visPts.length / 3;
    this.lodStride = Math.max(1, Math.ceil(m / Math.max(LOD_MIN_POINTS, this.lodBudget)));
    if (this.lodStride > 1) {
      const k = Math.ceil(m / this.lodStride);
      const pts = new Float32Array(3 * k);
      for (let j = 0; j < k; j++) {
        const i = j * this.lodStride;
        pts[3 * j] = this.visPts[3 * i];
        pts[3 * j + 1] = this.visPts[3 * i + 1];
        pts[3 * j + 2] = this.visPts[3 * i + 2];
      }
      this.lod.setPoints(pts);
    }
  }

  /** Recompute the RGBA bytes of both levels from the values, the table and the range. */
  private updateColours() {
    this.coloursStale = false;
    if (this.visible) {
      const idx = this.visible;
      const vals = this.visVals;
      for (let k = 0; k < idx.length; k++) vals[k] = this.values[idx[k]];
    } else this.visVals = this.values;
    const old = this.full.rgba.getData() as Uint8Array;
    this.full.setColours(mapColours(this.visVals, this.table, this.range[0], this.range[1], old));
    if (this.lodStride > 1) {
      const src = new Uint32Array((this.full.rgba.getData() as Uint8Array).buffer);
      const k = Math.ceil(src.length / this.lodStride);
      const prev = this.lod.rgba.getData() as Uint8Array;
      const bytes = prev.length === 4 * k ? prev : new Uint8Array(4 * k);
      const dst = new Uint32Array(bytes.buffer);
      for (let j = 0; j < k; j++) dst[j] = src[j * this.lodStride];
      this.lod.setColours(bytes);
    }
  }

  /**
   * Draw a one-point cloud (and one highlighted point, if there will be highlights) once, so that the
   * shaders are compiled while the first snapshot is still downloading: software WebGL takes a good
   * part of the first frame for that.
   */
  warmUp(highlight = false): RenderTiming {
    const one = new Float32Array([0, 0, 0]);
    this.allPts = one;
    this.values = new Float32Array([0.5]);
    this.geometryStale = true;
    this.coloursStale = true;
    this.bounds = [-1, 1, -1, 1, -1, 1];
    this.updateBox(); // the box's line shader too
    this.boxActor.setVisibility(true);
    if (highlight) this.setHighlight(one);
    // both glyphs: the first real frame may use either
    const glyph = this.glyph;
    this.setGlyph(glyph === 'spheres' ? 'points' : 'spheres');
    const first = this.renderSync();
    this.setGlyph(glyph);
    const timing = this.renderSync();
    this.hlActor.setVisibility(false);
    this.boxActor.setVisibility(this.showBox);
    return { cpuMs: first.cpuMs + timing.cpuMs, gpuMs: first.gpuMs + timing.gpuMs, totalMs: first.totalMs + timing.totalMs };
  }

  /** Highlight particles (e.g. the ones a diagnostic names) as large magenta points. */
  setHighlight(points3: Float32Array | null) {
    if (!points3 || points3.length === 0) {
      this.hlActor.setVisibility(false);
      return;
    }
    this.hlData.setPoints(vtkPoints.newInstance({ values: points3, numberOfComponents: 3 } as never));
    this.hlData.setVerts(vertCells(points3.length / 3));
    this.hlData.modified();
    this.hlActor.setVisibility(true);
  }

  /** Mark the picked particle (a white ring on the overlay, whatever the colour map); null hides it. */
  setPicked(p: Vec3 | null) {
    this.picked = p;
    this.queueOverlay();
    if (!p) {
      this.pickActor.setVisibility(false);
      return;
    }
    this.pickData.setPoints(vtkPoints.newInstance({ values: new Float32Array(p), numberOfComponents: 3 } as never));
    this.pickData.setVerts(vertCells(1));
    this.pickData.modified();
    this.pickActor.setVisibility(true);
  }

  private updateBox() {
    const b = this.bounds;
    const pts = new Float32Array(24);
    for (let i = 0; i < 8; i++) {
      pts[3 * i] = b[i & 1 ? 1 : 0];
      pts[3 * i + 1] = b[i & 2 ? 3 : 2];
      pts[3 * i + 2] = b[i & 4 ? 5 : 4];
    }
    const edges = [0, 1, 2, 3, 4, 5, 6, 7, 0, 2, 1, 3, 4, 6, 5, 7, 0, 4, 1, 5, 2, 6, 3, 7];
    const lines = new Uint32Array(36);
    for (let e = 0; e < 12; e++) lines.set([2, edges[2 * e], edges[2 * e + 1]], 3 * e);
    this.boxData.setPoints(vtkPoints.newInstance({ values: pts, numberOfComponents: 3 } as never));
    this.boxData.setLines(vtkCellArray.newInstance({ values: lines }));
    this.boxData.modified();
  }

  // ------------------------------------------------------------------ interaction and level of detail
  private setInteraction(dim: number) {
    const interactor = this.grw.getInteractor();
    let style;
    if (dim === 3) {
      style = vtkInteractorStyleTrackballCamera.newInstance();
    } else {
      // 2D and 1D runs are flat: pan with the left button, zoom with the wheel or the right button
      style = vtkInteractorStyleManipulator.newInstance();
      style.addMouseManipulator(vtkMouseCameraTrackballPanManipulator.newInstance({ button: 1 }));
      style.addMouseManipulator(vtkMouseCameraTrackballZoomManipulator.newInstance({ button: 3 }));
      style.addMouseManipulator(vtkMouseCameraTrackballZoomManipulator.newInstance({ scrollEnabled: true, dragEnabled: false }));
    }
    interactor.setInteractorStyle(style);
    style.onStartInteractionEvent(() => this.startMotion());
    style.onEndInteractionEvent(() => this.endMotion());
  }

  /**
   * The camera starts moving: draw the subsample at half the resolution, and time the frames. The
   * subsample starts from the cost of the last full frame and shrinks while the frames are slower
   * than FRAME_GOAL_MS (software WebGL on a loaded machine can be 5x slower than on a quiet one).
   */
  private startMotion() {
    if (this.restTimer) clearTimeout(this.restTimer);
    if (this.interacting) return;
    this.interacting = true;
    const lod = this.lodEnabled && this.full.n > LOD_MIN_POINTS;
    if (lod) {
      if (!this.budgetFromMotion && this.lastFull) {
        // first guess: a frame of this many particles at full resolution costs about FRAME_GOAL_MS
        const perPoint = this.lastFull.ms / Math.max(1, this.lastFull.n);
        this.setLodBudget(FRAME_GOAL_MS / Math.max(1e-6, perPoint));
      }
      if (this.geometryStale) this.updateGeometry();
      if (this.coloursStale) this.updateColours();
      if (this.lodStride > 1) {
        this.full.actor.setVisibility(false);
        this.lod.actor.setVisibility(true);
      }
      const [w, h] = (this.grw.getApiSpecificRenderWindow() as unknown as { getSize(): number[] }).getSize();
      (this.grw.getApiSpecificRenderWindow() as unknown as { setSize(w: number, h: number): void }).setSize(Math.max(1, Math.floor(w * MOTION_SCALE)), Math.max(1, Math.floor(h * MOTION_SCALE)));
    }
    this.frameTimes = [];
    let last = performance.now();
    const tick = () => {
      const now = performance.now();
      this.frameTimes.push(now - last);
      last = now;
      const ft = this.frameTimes;
      // too slow: a smaller subsample from the next frame on
      if (lod && ft.length >= 5 && ft.length % 3 === 2 && this.lodStride > 1) {
        const recent = ft.slice(-3).reduce((a, b) => a + b, 0) / 3;
        if (recent > 1.4 * FRAME_GOAL_MS && this.lod.n > LOD_MIN_POINTS) {
          this.setLodBudget((this.lod.n * FRAME_GOAL_MS) / recent);
          this.budgetFromMotion = true;
          this.updateGeometry();
          this.updateColours();
        }
      }
      if (this.interacting) this.rafId = requestAnimationFrame(tick);
    };
    this.rafId = requestAnimationFrame(tick);
  }

  private setLodBudget(n: number) {
    const b = Math.round(Math.max(LOD_MIN_POINTS, n));
    if (Math.abs(b - this.lodBudget) <= 0.1 * this.lodBudget) return;
    this.lodBudget = b;
    this.geometryStale = true;
    this.coloursStale = true;
  }

  /** The camera stopped: full detail after a short pause (a wheel turn is many short interactions). */
  private endMotion() {
    if (this.restTimer) clearTimeout(this.restTimer);
    this.restTimer = setTimeout(() => this.rest(), 180);
  }

  private rest() {
    this.interacting = false;
    cancelAnimationFrame(this.rafId);
    const lod = this.lodEnabled && this.lodStride > 1 && this.lod.actor.getVisibility();
    const drawn = lod ? this.lod.n : this.full.n;
    const ft = this.frameTimes.slice(1);
    const mean = ft.length ? ft.reduce((a, b) => a + b, 0) / ft.length : 0;
    this.lastInteraction = { frames: ft.length, meanMs: mean, lodPoints: drawn, fullPoints: this.full.n };
    // the next interaction's subsample: as many particles as fit the frame goal (at most twice as many)
    if (lod && ft.length >= 3) {
      const recent = ft.slice(-Math.min(ft.length, 8));
      const m = recent.reduce((a, b) => a + b, 0) / recent.length;
      this.setLodBudget(drawn * Math.min(2, FRAME_GOAL_MS / Math.max(1, m)));
      this.budgetFromMotion = true;
    }
    this.full.actor.setVisibility(true);
    this.lod.actor.setVisibility(false);
    this.grw.resize();
    this.render();
    this.onCameraEnd?.();
  }

  // ------------------------------------------------------------------ camera
  getCamera(): CameraState {
    const cam = this.renderer.getActiveCamera();
    return {
      position: cam.getPosition() as Vec3,
      focalPoint: cam.getFocalPoint() as Vec3,
      viewUp: cam.getViewUp() as Vec3,
      viewAngle: cam.getViewAngle(),
      parallel: !!cam.getParallelProjection(),
      parallelScale: cam.getParallelScale(),
    };
  }

  setCamera(c: CameraState, render = true) {
    const cam = this.renderer.getActiveCamera();
    cam.setPosition(...c.position);
    cam.setFocalPoint(...c.focalPoint);
    cam.setViewUp(...c.viewUp);
    cam.setParallelProjection(c.parallel);
    cam.setParallelScale(c.parallelScale);
    this.renderer.resetCameraClippingRange(this.bounds as never);
    if (render) this.render();
  }

  /** Where a world point is drawn: CSS pixels from the top left of the container (for tests). */
  toScreen(x: number, y: number, z: number): [number, number] {
    const w = this.container.clientWidth;
    const hgt = this.container.clientHeight;
    const [nx, ny] = this.renderer.worldToNormalizedDisplay(x, y, z, w / hgt) as number[];
    return [nx * w, (1 - ny) * hgt];
  }

  cameraPreset(p: CameraPreset, render = true) {
    const cam = this.renderer.getActiveCamera();
    const b = this.frameBounds;
    const c = [(b[0] + b[1]) / 2, (b[2] + b[3]) / 2, (b[4] + b[5]) / 2];
    const dirs: Record<CameraPreset, [number[], number[]]> = {
      '+x': [[1, 0, 0], [0, 0, 1]],
      '-x': [[-1, 0, 0], [0, 0, 1]],
      '+y': [[0, 1, 0], [0, 0, 1]],
      '-y': [[0, -1, 0], [0, 0, 1]],
      '+z': [[0, 0, 1], [0, 1, 0]],
      '-z': [[0, 0, -1], [0, 1, 0]],
      iso: [[1, -1, 0.8], [0, 0, 1]],
    };
    const [d, up] = dirs[p];
    cam.setFocalPoint(c[0], c[1], c[2]);
    cam.setPosition(c[0] + d[0], c[1] + d[1], c[2] + d[2]);
    cam.setViewUp(up[0], up[1], up[2]);
    cam.setParallelProjection(this.dim < 3);
    this.resetCamera(render);
  }

  /** Frame the bodies (robust bounds: far ejecta do not count), or every particle with `all`. */
  resetCamera(render = true, all = false) {
    const b = (all ? this.bounds : this.frameBounds).slice();
    // a flat cloud (all z equal) has zero depth: give resetCamera a small box (vtk-js#2926)
    const span = Math.max(b[1] - b[0], b[3] - b[2], b[5] - b[4], 1e-12);
    for (let c = 0; c < 3; c++) {
      if (b[2 * c + 1] - b[2 * c] < 1e-6 * span) {
        b[2 * c] -= 1e-3 * span;
        b[2 * c + 1] += 1e-3 * span;
      }
    }
    this.renderer.resetCamera(b as never);
    this.renderer.resetCameraClippingRange(this.bounds as never);
    if (render) this.render();
  }

  /** Use another view's camera (side-by-side comparison: one camera moves every view). */
  shareCamera(cam: ReturnType<ParticleViewer['renderer']['getActiveCamera']>) {
    this.renderer.setActiveCamera(cam);
    this.hlRenderer.setActiveCamera(cam);
    cam.onModified(() => this.queueOverlay());
  }

  /** Frame the particles shown now (after threshold or fragment isolation). */
  frameVisible(render = true) {
    if (this.geometryStale) this.updateGeometry();
    if (this.visPts.length < 3) return;
    const keep = this.frameBounds;
    this.frameBounds = robustBounds(this.visPts);
    this.resetCamera(render);
    this.frameBounds = keep;
  }

  /** A world length in CSS pixels at the focal point. */
  radiusPixels(r: number): number {
    return r / worldPerPixel(this.getCamera(), Math.max(1, this.container.clientHeight));
  }

  /** Rotate the camera about the focal point (keyboard). */
  rotate(azimuthDeg: number, elevationDeg: number) {
    const cam = this.renderer.getActiveCamera();
    if (azimuthDeg) cam.azimuth(azimuthDeg);
    if (elevationDeg) {
      cam.elevation(elevationDeg);
      cam.orthogonalizeViewUp();
    }
    this.renderer.resetCameraClippingRange(this.bounds as never);
    this.render();
  }

  /** Zoom in by `factor` (> 1): dolly towards the focal point in perspective (the view angle stays). */
  zoom(factor: number) {
    const cam = this.renderer.getActiveCamera();
    if (cam.getParallelProjection()) cam.zoom(factor);
    else cam.dolly(factor);
    this.renderer.resetCameraClippingRange(this.bounds as never);
    this.render();
  }

  // ------------------------------------------------------------------ clipping
  setClip(clip: ClipState) {
    this.clip = { ...clip, normal: [...clip.normal] as Vec3 };
    this.updateClip();
  }

  /** The clip as a plane in world coordinates (null when off); points with (x−o)·n > 0 are cut. */
  clipPlane(): ClipPlane | null {
    const { mode, fraction, flip, thickness } = this.clip;
    if (mode === 'off') return null;
    const n = this.clip.normal;
    const origin = planeInBounds(this.bounds, n, fraction);
    const normal: Vec3 = flip ? [-n[0], -n[1], -n[2]] : [n[0], n[1], n[2]];
    return { origin, normal, thickness: mode === 'slab' ? Math.max(thickness, 1e-12) : 0 };
  }

  private updateClip() {
    const mappers = [...this.full.mappers(), ...this.lod.mappers(), this.hlMapper, this.pickMapper];
    for (const m of mappers) m.removeAllClippingPlanes();
    const p = this.clipPlane();
    if (!p) return;
    const [a, b] = this.planes;
    // vtk.js keeps the side where the plane function is >= 0
    a.setOrigin(p.origin as never);
    a.setNormal([-p.normal[0], -p.normal[1], -p.normal[2]] as never);
    const use = [a];
    if (p.thickness > 0) {
      b.setOrigin([p.origin[0] - p.thickness * p.normal[0], p.origin[1] - p.thickness * p.normal[1], p.origin[2] - p.thickness * p.normal[2]] as never);
      b.setNormal(p.normal as never);
      use.push(b);
    }
    for (const m of mappers) for (const pl of use) m.addClippingPlane(pl);
  }

  // ------------------------------------------------------------------ picking
  /**
   * The particle under a point of the view (CSS pixels from its top left): its index into the
   * frame's arrays, or -1. Hidden (masked) and clipped particles cannot be picked.
   */
  pick(sx: number, sy: number): number {
    if (this.geometryStale) this.updateGeometry();
    const w = this.container.clientWidth;
    const h = this.container.clientHeight;
    const r = this.glyph === 'spheres' ? this.radius : 0;
    const j = pickPoint(this.getCamera(), this.visPts, w, h, sx, sy, r, 5, this.clipPlane());
    if (j < 0) return -1;
    return this.visible ? this.visible[j] : j;
  }

  // ------------------------------------------------------------------ drawing
  render() {
    if (this.geometryStale) this.updateGeometry();
    if (this.coloursStale) this.updateColours();
    this.renderWindow.render();
    this.queueOverlay();
  }

  /**
   * Render and wait for the GPU (a 1-pixel readPixels), for honest timings: `cpuMs` is vtk.js's part
   * (colours, vertex buffers, draw calls), `gpuMs` the wait for the (software) GPU to finish.
   */
  renderSync(): RenderTiming {
    const t0 = performance.now();
    this.render();
    const t1 = performance.now();
    const gl = (this.grw.getApiSpecificRenderWindow() as unknown as { getContext(): WebGL2RenderingContext }).getContext();
    if (gl) gl.readPixels(0, 0, 1, 1, gl.RGBA, gl.UNSIGNED_BYTE, new Uint8Array(4));
    const t2 = performance.now();
    if (this.full.n > LOD_MIN_POINTS && this.full.actor.getVisibility()) this.lastFull = { n: this.full.n, ms: t2 - t0 };
    return { cpuMs: t1 - t0, gpuMs: t2 - t1, totalMs: t2 - t0 };
  }

  private queueOverlay() {
    if (this.overlayQueued) return;
    this.overlayQueued = true;
    requestAnimationFrame(() => {
      this.overlayQueued = false;
      this.drawOverlay();
    });
  }

  /**
   * The labelled axes and the scale bar (bottom left, on a small canvas: a full-size 2D canvas
   * redrawn every frame costs as much as the particles while the camera moves), and the ring
   * around the picked particle (a positioned element).
   */
  drawOverlay() {
    const w = OVERLAY_W;
    const h = OVERLAY_H;
    const dpr = window.devicePixelRatio || 1;
    if (this.overlay.width !== Math.round(w * dpr) || this.overlay.height !== Math.round(h * dpr)) {
      this.overlay.width = Math.round(w * dpr);
      this.overlay.height = Math.round(h * dpr);
    }
    const g = this.overlay.getContext('2d');
    if (!g) return;
    g.setTransform(dpr, 0, 0, dpr, 0, 0);
    g.clearRect(0, 0, w, h);
    if (this.picked) {
      const [x, y] = this.toScreen(...this.picked);
      Object.assign(this.ring.style, { left: `${x}px`, top: `${y}px`, display: 'block' });
    } else this.ring.style.display = 'none';
    if (this.full.n <= 1) return;
    drawAxesAndScale(g, this.getCamera(), w, h, this.dim, 1, this.container.clientHeight);
  }

  /**
   * A PNG of the view at `size` pixels (default: the view's own) with the title, colour bar, axes
   * and scale bar drawn in.
   */
  async screenshot(title: string, unit: string, size?: [number, number]): Promise<string> {
    this.render();
    const opts = size ? { size } : {};
    const [p] = this.renderWindow.captureImages('image/png', opts as never);
    const url = await p;
    this.grw.resize();
    this.render();
    const img = new Image();
    await new Promise((res, rej) => {
      img.onload = res;
      img.onerror = rej;
      img.src = url;
    });
    const cv = document.createElement('canvas');
    cv.width = img.width;
    cv.height = img.height;
    const g = cv.getContext('2d')!;
    g.drawImage(img, 0, 0);
    const scale = Math.max(1, img.width / 900);
    const barW = 18 * scale;
    const barH = Math.min(img.height * 0.6, 320 * scale);
    const x0 = img.width - barW - 80 * scale;
    const y0 = (img.height - barH) / 2;
    drawColourBar(g, this.table, x0, y0, barW, barH, this.range, this.categorical, scale);
    g.fillStyle = '#eee';
    g.font = `${14 * scale}px sans-serif`;
    g.fillText(`${title}${unit ? ` [${unit}]` : ''}`, 12 * scale, 22 * scale);
    // the overlay at the image's size: the scale bar in image pixels (world per pixel scales with 1/height)
    drawAxesAndScale(g, this.getCamera(), img.width, img.height, this.dim, scale);
    return cv.toDataURL('image/png');
  }

  /** The view's canvas (for the movie recorder). */
  canvas(): HTMLCanvasElement | null {
    return this.container.querySelector('canvas:not(.viewer-overlay)');
  }

  dispose() {
    if (this.restTimer) clearTimeout(this.restTimer);
    cancelAnimationFrame(this.rafId);
    this.resizeObserver.disconnect();
    this.overlay.remove();
    this.ring.remove();
    this.grw.delete();
  }
}

/** Axis triad with x, y, z labels in the bottom-left corner and a scale bar next to it. */
export function drawAxesAndScale(g: CanvasRenderingContext2D, cam: CameraState, w: number, h: number, dim: number, scale: number, viewH = h) {
  void w;
  const { right, up, dir } = cameraBasis(cam);
  const ox = 50 * scale, oy = h - 50 * scale, L = 34 * scale;
  const axes: { v: Vec3; label: string; colour: string }[] = [
    { v: [1, 0, 0], label: 'x', colour: '#ff6b6b' },
    { v: [0, 1, 0], label: 'y', colour: '#6bdc6b' },
    { v: [0, 0, 1], label: 'z', colour: '#6ba8ff' },
  ];
  const shown = axes.slice(0, dim === 1 ? 1 : dim === 2 ? 2 : 3);
  // far axes first
  shown.sort((a, b) => b.v[0] * dir[0] + b.v[1] * dir[1] + b.v[2] * dir[2] - (a.v[0] * dir[0] + a.v[1] * dir[1] + a.v[2] * dir[2]));
  g.lineWidth = 2 * scale;
  g.font = `bold ${12 * scale}px sans-serif`;
  g.textAlign = 'center';
  g.textBaseline = 'middle';
  for (const a of shown) {
    const dx = a.v[0] * right[0] + a.v[1] * right[1] + a.v[2] * right[2];
    const dy = -(a.v[0] * up[0] + a.v[1] * up[1] + a.v[2] * up[2]);
    g.strokeStyle = a.colour;
    g.fillStyle = a.colour;
    g.beginPath();
    g.moveTo(ox, oy);
    g.lineTo(ox + L * dx, oy + L * dy);
    g.stroke();
    g.fillText(a.label, ox + (L + 9 * scale) * dx, oy + (L + 9 * scale) * dy);
  }
  // scale bar: the length of a 1-2-5 world distance at the focal plane
  const wpp = worldPerPixel(cam, viewH);
  const len = scaleBarLength(wpp, 140 * scale);
  if (len > 0) {
    const px = len / wpp;
    const x0 = 115 * scale, y0 = h - 22 * scale;
    g.strokeStyle = '#e8e8e8';
    g.fillStyle = '#e8e8e8';
    g.lineWidth = 2 * scale;
    g.beginPath();
    g.moveTo(x0, y0 - 5 * scale);
    g.lineTo(x0, y0);
    g.lineTo(x0 + px, y0);
    g.lineTo(x0 + px, y0 - 5 * scale);
    g.stroke();
    g.textAlign = 'left';
    g.textBaseline = 'bottom';
    g.font = `${12 * scale}px sans-serif`;
    g.fillText(formatLength(len) + (dim === 3 && !cam.parallel ? ' (at the focal point)' : ''), x0, y0 - 6 * scale);
  }
  g.textAlign = 'start';
  g.textBaseline = 'alphabetic';
}

/** A vertical colour bar with ticks (used in the screenshot; the page uses the same drawing). */
export function drawColourBar(
  g: CanvasRenderingContext2D, table: Uint8Array, x: number, y: number, w: number, h: number,
  range: [number, number], categorical: boolean, scale = 1,
) {
  const n = table.length / 4;
  for (let i = 0; i < h; i++) {
    const k = Math.min(n - 1, Math.floor(((h - 1 - i) / h) * n));
    g.fillStyle = `rgb(${table[4 * k]},${table[4 * k + 1]},${table[4 * k + 2]})`;
    g.fillRect(x, y + i, w, 1.5);
  }
  g.strokeStyle = '#ccc';
  g.strokeRect(x, y, w, h);
  g.fillStyle = '#eee';
  g.font = `${11 * scale}px sans-serif`;
  const [lo, hi] = range;
  const count = Math.round(hi - lo);
  const ticks = categorical ? (count <= 12 ? Array.from({ length: count }, (_, i) => lo + 0.5 + i) : []) : niceTicks(lo, hi, 5);
  for (const t of ticks) {
    const ty = y + h - ((t - lo) / (hi - lo)) * h;
    g.fillRect(x + w, ty, 4 * scale, 1);
    g.fillText(formatValue(t), x + w + 6 * scale, ty + 4 * scale);
  }
}
