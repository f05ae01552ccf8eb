/** A keyboard shortcut: `ctrl` also matches the Command key; an unset `shift` matches either. */
export interface Shortcut<C> {
  readonly key: string;
  readonly command: C;
  readonly ctrl?: boolean;
  readonly shift?: boolean;
}

const NON_TEXT_INPUTS = new Set(['range', 'checkbox', 'radio', 'button', 'submit', 'reset']);

/** Whether keys typed at `target` are text for it (so plain-key shortcuts must not fire). */
export function isTextField(target: EventTarget | null): boolean {
  if (!(target instanceof HTMLElement)) return false;
  if (target.isContentEditable || target instanceof HTMLTextAreaElement) return true;
  if (target instanceof HTMLSelectElement) return true;
  return target instanceof HTMLInputElement && !NON_TEXT_INPUTS.has(target.type);
}

/** Ctrl keys a field that takes typing keeps for its own text: undo, redo, select all, copy,
 * paste, cut (a garment's name field must not undo a stroke on the pad). */
const FIELD_EDIT_KEYS = new Set(['z', 'y', 'a', 'c', 'v', 'x']);

function takesTyping(target: EventTarget | null): boolean {
  return isTextField(target) && !(target instanceof HTMLSelectElement);
}

/** The command of the first shortcut in `table` that `event` presses, or null. */
export function findShortcut<C>(event: KeyboardEvent, table: readonly Shortcut<C>[]): C | null {
  if (event.altKey || event.isComposing) return null;
  const ctrl = event.ctrlKey || event.metaKey;
  if (!ctrl && isTextField(event.target)) return null;
  const key = event.key.toLowerCase();
  if (ctrl && FIELD_EDIT_KEYS.has(key) && takesTyping(event.target)) return null;
  const hit = table.find(
    (s) =>
      s.key.toLowerCase() === key &&
      (s.ctrl ?? false) === ctrl &&
      (s.shift === undefined || s.shift === event.shiftKey),
  );
  return hit?.command ?? null;
}
