/**
 * The colour-map presets of the viewer, as 256-entry RGBA tables.
 *
 * Most come from vtk.js's ParaView preset list (`ColorMaps`); a name that list does not have is an
 * error, not a silent grey fallback (that fallback is what made "Turbo" and "Jet" render as
 * Grayscale: vtk.js has no "Turbo" at all and spells jet "jet"). Turbo is evaluated from its
 * published polynomial approximation.
 */
import vtkColorTransferFunction from '@kitware/vtk.js/Rendering/Core/ColorTransferFunction';
import vtkColorMaps from '@kitware/vtk.js/Rendering/Core/ColorTransferFunction/ColorMaps';
import { ColorSpace } from '@kitware/vtk.js/Rendering/Core/ColorTransferFunction/Constants';

import { rgbPointsToTable } from './colors';

import { PRESET_INFO, PRESETS } from './presets';

export { DEFAULT_DIVERGING, DEFAULT_PRESET, PRESET_INFO, PRESETS, presetName } from './presets';
export type { PresetInfo } from './presets';

/**
 * Turbo (Google, 2019) through the 5th-order polynomial approximation its author published
 * (A. Mikhailov, "Turbo, An Improved Rainbow Colormap for Visualization", Apache-2.0): x in [0, 1].
 */
export function turboRGB(x: number): [number, number, number] {
  const t = Math.min(1, Math.max(0, x));
  const p = (c: number[]) => c[0] + t * (c[1] + t * (c[2] + t * (c[3] + t * (c[4] + t * c[5]))));
  const r = p([0.13572138, 4.6153926, -42.66032258, 132.13108234, -152.94239396, 59.28637943]);
  const g = p([0.09140261, 2.19418839, 4.84296658, -14.18503333, 4.27729857, 2.82956604]);
  const b = p([0.1066733, 12.64194608, -60.58204836, 110.36276771, -89.90310912, 27.34824973]);
  const c = (v: number) => Math.min(1, Math.max(0, v));
  return [c(r), c(g), c(b)];
}

const cache = new Map<string, Uint8Array>();

/** RGBA bytes (256 entries) of a preset; throws for a name that is not in PRESET_INFO. */
export function presetTable(name: string): Uint8Array {
  const hit = cache.get(name);
  if (hit) return hit;
  const info = PRESET_INFO.find((p) => p.name === name);
  if (!info) throw new Error(`unknown colour map "${name}" (known: ${PRESETS.join(', ')})`);
  let table: Uint8Array;
  if (!info.vtkName) {
    const pts: number[] = [];
    for (let i = 0; i < 64; i++) pts.push(i / 63, ...turboRGB(i / 63));
    table = rgbPointsToTable(pts, 256);
  } else {
    const p = vtkColorMaps.getPresetByName(info.vtkName) as { RGBPoints?: number[]; ColorSpace?: string } | undefined;
    if (!p || !p.RGBPoints || p.RGBPoints.length < 8) throw new Error(`vtk.js has no colour map "${info.vtkName}"`);
    const pts = p.RGBPoints;
    if (p.ColorSpace === 'Diverging' && pts.length <= 12) {
      // a two-point diverging map (Cool to Warm): interpolate in Moreland's diverging space, as ParaView does
      const ctf = vtkColorTransferFunction.newInstance();
      ctf.applyColorMap(p as never);
      ctf.setMappingRange(0, 1);
      ctf.updateRange();
      ctf.setColorSpace(ColorSpace.DIVERGING);
      table = Uint8Array.from(ctf.getUint8Table(0, 1, 256, true));
    } else {
      // many-point maps (the matplotlib ones are tagged "Diverging" too): linear in RGB, no false band
      const lo = pts[0];
      const hi = pts[pts.length - 4];
      const norm = pts.map((v, i) => (i % 4 === 0 ? (v - lo) / (hi - lo || 1) : v));
      table = rgbPointsToTable(norm, 256);
    }
  }
  cache.set(name, table);
  return table;
}

/** Largest channel spread (max − min of r, g, b) over a table: 0 for a grey map. */
export function chroma(table: Uint8Array): number {
  let best = 0;
  for (let i = 0; i < table.length; i += 4) {
    const r = table[i], g = table[i + 1], b = table[i + 2];
    best = Math.max(best, Math.max(r, g, b) - Math.min(r, g, b));
  }
  return best;
}
