/** The colour-map presets the viewer offers (names only: the tables are in colormaps.ts, with vtk.js). */

export interface PresetInfo {
  /** shown in the drop-down, kept in the URL */
  name: string;
  /** the vtk.js preset it is built from (absent: computed here) */
  vtkName?: string;
  /** a two-sided map, white or grey in the middle: the default for signed fields */
  diverging?: boolean;
  /** meant to be grey (Grayscale, X Ray) */
  grey?: boolean;
}

export const PRESET_INFO: PresetInfo[] = [
  { name: 'Viridis', vtkName: 'Viridis (matplotlib)' },
  { name: 'Inferno', vtkName: 'Inferno (matplotlib)' },
  { name: 'Plasma', vtkName: 'Plasma (matplotlib)' },
  { name: 'Turbo' },
  { name: 'Jet', vtkName: 'jet' },
  { name: 'Black-Body', vtkName: 'Black-Body Radiation' },
  { name: 'Cool to Warm', vtkName: 'Cool to Warm', diverging: true },
  { name: 'Blue–Red', vtkName: 'BuRd', diverging: true },
  { name: 'Grayscale', vtkName: 'Grayscale', grey: true },
  { name: 'X Ray', vtkName: 'X Ray', grey: true },
];

export const PRESETS = PRESET_INFO.map((p) => p.name);
export const DEFAULT_PRESET = 'Viridis';
export const DEFAULT_DIVERGING = 'Cool to Warm';

/** Earlier URLs named presets by their vtk.js names ("Viridis (matplotlib)"): accept both. */
export function presetName(name: string | null | undefined): string | null {
  if (!name) return null;
  const p = PRESET_INFO.find((q) => q.name === name || q.vtkName === name);
  return p ? p.name : null;
}

