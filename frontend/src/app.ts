/** Shared app state and navigation (kept apart from main.ts so views do not import it). */
export interface AppState {
  user: { name: string; is_admin: boolean } | null;
}

export const state: AppState = { user: null };

let cleanup: (() => void) | null = null;
let routeFn: () => void = () => {};

/** Register cleanup of the current view (viewer, timers, streams); run on navigation. */
export function onLeave(f: () => void) {
  const prev = cleanup;
  cleanup = () => {
    prev?.();
    f();
  };
}

export function runCleanup() {
  const c = cleanup;
  cleanup = null;
  c?.();
}

export function setRouter(f: () => void) {
  routeFn = f;
}

export function go(hash: string) {
  if (location.hash === hash) routeFn();
  else location.hash = hash;
}
