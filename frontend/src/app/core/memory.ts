import { InjectionToken } from '@angular/core';

/** What the browser remembers across reloads of the page, each under its key: the garment on
 * show (its id), the garments made in this browser (ids and times), the captured view Save
 * edits from (its camera JSON), the Sketch Pad's drawing (a PNG data URL and its page size)
 * and whether Follow my lines is ticked. The garments themselves are kept by the server. */
export const GARMENT_KEY = 'sketch2cloth.garment';
export const GARMENTS_KEY = 'sketch2cloth.garments';
export const VIEW_KEY = 'sketch2cloth.view';
export const SKETCH_KEY = 'sketch2cloth.sketch';
export const FIT_KEY = 'sketch2cloth.fit';

/**
 * Where the app remembers them: the browser's localStorage, or null where the browser keeps
 * none (storage switched off), in which case a reload starts afresh.
 */
export const APP_MEMORY = new InjectionToken<Storage | null>('APP_MEMORY', {
  providedIn: 'root',
  factory: () => {
    try {
      return globalThis.localStorage ?? null;
    } catch {
      return null; // a browser that forbids storage throws on the first touch
    }
  },
});

/** The text remembered under `key`, if any. */
export function recall(memory: Storage | null, key: string): string | null {
  try {
    const value = memory?.getItem(key) ?? null;
    return value && value.trim() ? value : null;
  } catch {
    return null;
  }
}

/** Remembers `value` under `key` (null: forgets it); storage that refuses (full, switched off)
 * is ignored: only the reload forgets. */
export function remember(memory: Storage | null, key: string, value: string | null): void {
  try {
    if (value === null) memory?.removeItem(key);
    else memory?.setItem(key, value);
  } catch {
    // the work is still on the server and on screen
  }
}

/** JSON remembered under `key`, or null when there is none or it does not parse. */
export function recallJson<T>(memory: Storage | null, key: string): T | null {
  const text = recall(memory, key);
  if (text === null) return null;
  try {
    return JSON.parse(text) as T;
  } catch {
    return null;
  }
}

/** A garment made in this browser, as "Your garments" lists it. */
export interface MadeGarment {
  readonly id: string;
  /** When it was generated (ISO 8601, the server's `created`). */
  readonly created: string;
  /** Its name, as the server last gave it (absent or null: none). */
  readonly name?: string | null;
}

/** The most garments "Your garments" keeps (the oldest drop off the list, not the server). */
export const MAX_MADE = 50;

/** The garments made in this browser, oldest first (entries that are not garments skipped). */
export function recallMade(memory: Storage | null): MadeGarment[] {
  const list = recallJson<unknown>(memory, GARMENTS_KEY);
  if (!Array.isArray(list)) return [];
  return list.filter(
    (g): g is MadeGarment =>
      typeof g === 'object' &&
      g !== null &&
      typeof (g as MadeGarment).id === 'string' &&
      typeof (g as MadeGarment).created === 'string',
  );
}
