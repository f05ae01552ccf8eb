import { InjectionToken } from '@angular/core';

/** The key under which the browser remembers the garment on show (its id). */
export const LAST_GARMENT_KEY = 'sketch2cloth.garment';

/**
 * Where the app remembers the garment on show across reloads of the page: the browser's
 * localStorage, or null where the browser keeps none (storage switched off or full), in which
 * case a reload starts afresh. The garments themselves are kept by the server.
 */
export const GARMENT_MEMORY = new InjectionToken<Storage | null>('GARMENT_MEMORY', {
  providedIn: 'root',
  factory: () => {
    try {
      return globalThis.localStorage ?? null;
    } catch {
      return null; // a browser that forbids storage throws on the first touch
    }
  },
});

/** The remembered garment id, if any. */
export function recallGarment(memory: Storage | null): string | null {
  try {
    const id = memory?.getItem(LAST_GARMENT_KEY) ?? null;
    return id && id.trim() ? id : null;
  } catch {
    return null;
  }
}

/** Remembers the garment on show (null: forgets it); storage that refuses is ignored. */
export function rememberGarment(memory: Storage | null, id: string | null): void {
  try {
    if (id === null) memory?.removeItem(LAST_GARMENT_KEY);
    else memory?.setItem(LAST_GARMENT_KEY, id);
  } catch {
    // full or switched off: the garment is still on the server, only the reload forgets it
  }
}
