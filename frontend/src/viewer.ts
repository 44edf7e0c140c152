/**
 * The 3D particle viewer (vtk.js): points coloured through a 256-entry colour table. The RGBA bytes
 * are computed here in one typed-array pass (`mapColours`) and handed to vtk.js as direct colours:
 * a ColorTransferFunction takes seconds per recolour at 1e6 points, vtkLookupTable's own mapping
 * ~35 ms at 1e5, this pass under 1 ms at 1e5 and ~6 ms at 1e6 (frontend.md).
 */
import '@kitware/vtk.js/Rendering/Profiles/Geometry';

import vtkCellArray from '@kitware/vtk.js/Common/Core/CellArray';
import vtkDataArray from '@kitware/vtk.js/Common/Core/DataArray';
import vtkPoints from '@kitware/vtk.js/Common/Core/Points';
import vtkPlane from '@kitware/vtk.js/Common/DataModel/Plane';
import vtkPolyData from '@kitware/vtk.js/Common/DataModel/PolyData';
import vtkMouseCameraTrackballPanManipulator from '@kitware/vtk.js/Interaction/Manipulators/MouseCameraTrackballPanManipulator';
import vtkMouseCameraTrackballZoomManipulator from '@kitware/vtk.js/Interaction/Manipulators/MouseCameraTrackballZoomManipulator';
import vtkInteractorStyleManipulator from '@kitware/vtk.js/Interaction/Style/InteractorStyleManipulator';
import vtkInteractorStyleTrackballCamera from '@kitware/vtk.js/Interaction/Style/InteractorStyleTrackballCamera';
import vtkOrientationMarkerWidget from '@kitware/vtk.js/Interaction/Widgets/OrientationMarkerWidget';
import vtkActor from '@kitware/vtk.js/Rendering/Core/Actor';
import vtkAxesActor from '@kitware/vtk.js/Rendering/Core/AxesActor';
import vtkColorTransferFunction from '@kitware/vtk.js/Rendering/Core/ColorTransferFunction';
import vtkColorMaps from '@kitware/vtk.js/Rendering/Core/ColorTransferFunction/ColorMaps';
import { ColorSpace } from '@kitware/vtk.js/Rendering/Core/ColorTransferFunction/Constants';
import vtkMapper from '@kitware/vtk.js/Rendering/Core/Mapper';
import vtkRenderer from '@kitware/vtk.js/Rendering/Core/Renderer';
import { ColorMode, ScalarMode } from '@kitware/vtk.js/Rendering/Core/Mapper/Constants';
import vtkGenericRenderWindow from '@kitware/vtk.js/Rendering/Misc/GenericRenderWindow';

import { categoricalTable, formatValue, mapColours, niceTicks, rgbPointsToTable } from './colors';
import { bounds3 } from './snapshot';

export const PRESETS = [
  'Viridis (matplotlib)',
  'Inferno (matplotlib)',
  'Plasma (matplotlib)',
  'Cool to Warm',
  'Turbo',
  'Jet',
  'Black-Body Radiation',
  'Grayscale',
  'X Ray',
];

/** RGBA bytes (256 entries) of a preset; Diverging presets with more than 3 points are interpolated in RGB. */
export function presetTable(name: string): Uint8Array {
  const p = vtkColorMaps.getPresetByName(name) as { RGBPoints?: number[]; ColorSpace?: string } | undefined;
  if (!p || !p.RGBPoints) return rgbPointsToTable([0, 0, 0, 0, 1, 1, 1, 1]);
  const pts = p.RGBPoints;
  if (p.ColorSpace === 'Diverging' && pts.length <= 12) {
    const ctf = vtkColorTransferFunction.newInstance();
    ctf.applyColorMap(p as never);
    ctf.setMappingRange(0, 1);
    ctf.updateRange();
    ctf.setColorSpace(ColorSpace.DIVERGING);
    return Uint8Array.from(ctf.getUint8Table(0, 1, 256, true));
  }
  const lo = pts[0];
  const hi = pts[pts.length - 4];
  const norm = pts.map((v, i) => (i % 4 === 0 ? (v - lo) / (hi - lo || 1) : v));
  return rgbPointsToTable(norm, 256);
}

export interface RenderTiming {
  cpuMs: number;
  gpuMs: number;
  totalMs: number;
}

export type CameraPreset = '+x' | '-x' | '+y' | '-y' | '+z' | '-z' | 'iso';

export interface ClipState {
  axis: 'off' | 'x' | 'y' | 'z';
  /** position across the bounds, 0..1 */
  fraction: number;
  flip: boolean;
}

export class ParticleViewer {
  readonly grw = vtkGenericRenderWindow.newInstance({ background: [0.1, 0.1, 0.12], listenWindowResize: false });
  readonly renderer = this.grw.getRenderer();
  readonly renderWindow = this.grw.getRenderWindow();
  private polydata = vtkPolyData.newInstance();
  private mapper = vtkMapper.newInstance();
  private actor = vtkActor.newInstance();
  /** the scalar per particle and its RGBA bytes through `table` over `range` */
  private values: Float32Array = new Float32Array(0);
  private rgba = vtkDataArray.newInstance({ name: 'rgba', values: new Uint8Array(0), numberOfComponents: 4 });
  private coloursStale = true;
  private hlData = vtkPolyData.newInstance();
  private hlMapper = vtkMapper.newInstance();
  private hlActor = vtkActor.newInstance();
  /** the highlights are drawn on a layer above the particles (same camera), so no particle hides them */
  private hlRenderer = vtkRenderer.newInstance();
  private plane = vtkPlane.newInstance();
  private orientation: ReturnType<typeof vtkOrientationMarkerWidget.newInstance> | null = null;
  private nPoints = -1;
  private dim = 3;
  private firstData = true;
  private resizeObserver: ResizeObserver;
  table: Uint8Array = presetTable(PRESETS[0]);
  range: [number, number] = [0, 1];
  categorical = false;
  bounds = [0, 1, 0, 1, 0, 1];
  clip: ClipState = { axis: 'off', fraction: 0.5, flip: false };

  constructor(public container: HTMLElement, dim = 3) {
    this.dim = dim;
    this.grw.setContainer(container);
    this.grw.resize();
    this.polydata.setPoints(vtkPoints.newInstance({ values: new Float32Array(0), numberOfComponents: 3 } as never));
    this.mapper.setInputData(this.polydata);
    this.polydata.getPointData().setScalars(this.rgba);
    this.mapper.set({
      scalarVisibility: true,
      colorByArrayName: 'rgba',
      colorMode: ColorMode.DIRECT_SCALARS,
      scalarMode: ScalarMode.USE_POINT_FIELD_DATA,
    });
    this.actor.setMapper(this.mapper);
    this.actor.getProperty().setPointSize(2);
    this.renderer.addActor(this.actor);

    this.hlMapper.setInputData(this.hlData);
    this.hlMapper.setScalarVisibility(false);
    this.hlActor.setMapper(this.hlMapper);
    this.hlActor.getProperty().setColor(1, 0, 1);
    this.hlActor.getProperty().setPointSize(8);
    this.hlActor.setVisibility(false);
    this.renderWindow.setNumberOfLayers(2);
    this.hlRenderer.setLayer(1);
    this.hlRenderer.setInteractive(false);
    this.hlRenderer.setActiveCamera(this.renderer.getActiveCamera());
    this.hlRenderer.addActor(this.hlActor);
    this.renderWindow.addRenderer(this.hlRenderer);

    this.setInteraction(dim);
    this.resizeObserver = new ResizeObserver(() => {
      this.grw.resize();
      if (this.nPoints > 0) this.render(); // before the first data there is nothing to draw
    });
    this.resizeObserver.observe(container);
  }

  /** Mark the colours stale: `render()` recomputes them once, whatever changed in between. */
  private recolour() {
    this.coloursStale = true;
  }

  /** Recompute the RGBA bytes from the values, the table and the range (reusing the byte array). */
  private updateColours() {
    this.coloursStale = false;
    const old = this.rgba.getData() as Uint8Array;
    const bytes = mapColours(this.values, this.table, this.range[0], this.range[1], old);
    if (bytes !== old) this.rgba.setData(bytes, 4);
    this.rgba.modified();
    this.polydata.modified();
  }

  setPreset(name: string) {
    this.categorical = false;
    this.table = presetTable(name);
    this.recolour();
  }

  setCategorical(range: [number, number]) {
    this.categorical = true;
    this.range = range;
    this.table = categoricalTable(range[0], range[1]);
    this.recolour();
  }

  setRange(lo: number, hi: number) {
    if (lo === this.range[0] && hi === this.range[1]) return;
    this.range = [lo, hi];
    this.recolour();
  }

  setPointSize(px: number) {
    this.actor.getProperty().setPointSize(px);
    this.hlActor.getProperty().setPointSize(Math.max(8, 2 * px + 2));
  }

  /** Set the particles: 3D points (padded), one scalar per particle and its colour range. */
  setData(points3: Float32Array, scalars: Float32Array, dim: number, range: [number, number] = this.range) {
    const n = points3.length / 3;
    this.dim = dim;
    this.polydata.getPoints().setData(points3, 3);
    if (n !== this.nPoints) {
      const cells = new Uint32Array(2 * n);
      for (let i = 0; i < n; i++) {
        cells[2 * i] = 1;
        cells[2 * i + 1] = i;
      }
      this.polydata.setVerts(vtkCellArray.newInstance({ values: cells }));
      this.nPoints = n;
    }
    this.range = [range[0], range[1]];
    this.setScalars(scalars);
    this.polydata.getPoints().modified();
    this.polydata.modified();
    this.bounds = bounds3(points3);
    this.updateClip();
    if (this.firstData) {
      this.firstData = false;
      this.cameraPreset(dim === 3 ? 'iso' : '+z', false);
    }
  }

  setScalars(values: Float32Array) {
    this.values = values;
    this.recolour();
  }

  /**
   * Draw a one-point cloud (and one highlighted point, if there will be highlights) once, so that the
   * shaders are compiled while the first snapshot is still downloading: software WebGL takes a good
   * part of the first frame for that.
   */
  warmUp(highlight = false): RenderTiming {
    const one = new Float32Array([0, 0, 0]);
    this.polydata.getPoints().setData(one, 3);
    this.polydata.setVerts(vtkCellArray.newInstance({ values: new Uint32Array([1, 0]) }));
    this.setScalars(new Float32Array([0.5]));
    if (highlight) this.setHighlight(one);
    const timing = this.renderSync();
    this.hlActor.setVisibility(false);
    this.nPoints = 1;
    return timing;
  }

  /** Highlight particles (e.g. the ones a diagnostic names) as large magenta points. */
  setHighlight(points3: Float32Array | null) {
    if (!points3 || points3.length === 0) {
      this.hlActor.setVisibility(false);
      return;
    }
    const n = points3.length / 3;
    this.hlData.setPoints(vtkPoints.newInstance({ values: points3, numberOfComponents: 3 } as never));
    const cells = new Uint32Array(2 * n);
    for (let i = 0; i < n; i++) {
      cells[2 * i] = 1;
      cells[2 * i + 1] = i;
    }
    this.hlData.setVerts(vtkCellArray.newInstance({ values: cells }));
    this.hlData.modified();
    this.hlActor.setVisibility(true);
  }

  private setInteraction(dim: number) {
    const interactor = this.grw.getInteractor();
    if (dim === 3) {
      interactor.setInteractorStyle(vtkInteractorStyleTrackballCamera.newInstance());
      const axes = vtkAxesActor.newInstance();
      // enabled by showOrientationMarker() after the first picture: its lit shaders cost ~0.2 s of
      // software-WebGL compile time, which would otherwise delay that picture
      this.orientation = vtkOrientationMarkerWidget.newInstance({ actor: axes, interactor });
      this.orientation.setViewportCorner(vtkOrientationMarkerWidget.Corners.BOTTOM_LEFT);
      this.orientation.setViewportSize(0.12);
      this.orientation.setMinPixelSize(60);
      this.orientation.setMaxPixelSize(110);
    } else {
      // 2D and 1D runs are flat: pan with the left button, zoom with the wheel or the right button
      const style = vtkInteractorStyleManipulator.newInstance();
      style.addMouseManipulator(vtkMouseCameraTrackballPanManipulator.newInstance({ button: 1 }));
      style.addMouseManipulator(vtkMouseCameraTrackballZoomManipulator.newInstance({ button: 3 }));
      style.addMouseManipulator(vtkMouseCameraTrackballZoomManipulator.newInstance({ scrollEnabled: true, dragEnabled: false }));
      interactor.setInteractorStyle(style);
    }
  }

  /** Show the x-y-z axes in the corner (3D runs; a no-op once shown or in 2D). */
  showOrientationMarker() {
    if (!this.orientation || this.orientation.getEnabled()) return;
    this.orientation.setEnabled(true);
    this.render();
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
    const b = this.bounds;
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

  resetCamera(render = true) {
    const b = this.bounds.slice();
    // a flat cloud (all z equal) has zero depth: give resetCamera a small box (vtk-js#2926)
    const span = Math.max(b[1] - b[0], b[3] - b[2], b[5] - b[4], 1e-12);
    for (let c = 0; c < 3; c++) {
      if (b[2 * c + 1] - b[2 * c] < 1e-6 * span) {
        b[2 * c] -= 1e-3 * span;
        b[2 * c + 1] += 1e-3 * span;
      }
    }
    this.renderer.resetCamera(b as never);
    this.renderer.resetCameraClippingRange(b as never);
    if (render) this.render();
  }

  setClip(clip: ClipState) {
    this.clip = { ...clip };
    this.updateClip();
  }

  private updateClip() {
    const { axis, fraction, flip } = this.clip;
    this.mapper.removeAllClippingPlanes();
    this.hlMapper.removeAllClippingPlanes();
    if (axis === 'off') return;
    const a = { x: 0, y: 1, z: 2 }[axis];
    const b = this.bounds;
    const origin = [0, 0, 0];
    origin[a] = b[2 * a] + fraction * (b[2 * a + 1] - b[2 * a]);
    const normal = [0, 0, 0];
    normal[a] = flip ? 1 : -1;
    this.plane.setOrigin(origin as never);
    this.plane.setNormal(normal as never);
    this.mapper.addClippingPlane(this.plane);
  }

  render() {
    if (this.coloursStale) this.updateColours();
    this.renderWindow.render();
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
    return { cpuMs: t1 - t0, gpuMs: t2 - t1, totalMs: t2 - t0 };
  }

  /** A PNG of the view with the colour bar, field name and time drawn in. */
  async screenshot(title: string, unit: string): Promise<string> {
    this.render();
    const [p] = this.grw.getRenderWindow().captureImages('image/png');
    const url = await p;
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
    return cv.toDataURL('image/png');
  }

  dispose() {
    this.resizeObserver.disconnect();
    this.orientation?.setEnabled(false);
    this.grw.delete();
  }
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
  const ticks = categorical ? Array.from({ length: Math.round(hi - lo) }, (_, i) => lo + 0.5 + i) : niceTicks(lo, hi, 5);
  for (const t of ticks) {
    const ty = y + h - ((t - lo) / (hi - lo)) * h;
    g.fillRect(x + w, ty, 4 * scale, 1);
    g.fillText(formatValue(t), x + w + 6 * scale, ty + 4 * scale);
  }
}
