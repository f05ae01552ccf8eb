/** The Sketch Pad's drawing as a list of operations, with undo and redo. */
import { computed, signal } from '@angular/core';

export type Tool = 'brush' | 'eraser';

export interface Point {
  readonly x: number;
  readonly y: number;
}

/** Where an element lies on screen, as `getBoundingClientRect` gives it. */
export interface Rect {
  readonly left: number;
  readonly top: number;
  readonly width: number;
  readonly height: number;
}

/** A line drawn with a tool; points and width are in page pixels. A mirrored stroke is drawn
 * twice: as drawn and reflected about the page's middle (x -> width - x), as the two halves of
 * a garment are; it is one operation (one Undo). */
export interface Stroke {
  readonly kind: 'stroke';
  readonly tool: Tool;
  readonly width: number;
  readonly points: readonly Point[];
  readonly mirror?: boolean;
}

/** A fresh page: blank (Clear, a new garment) or a captured view to redraw. */
export interface Page {
  readonly kind: 'page';
  readonly width: number;
  readonly height: number;
  readonly image: CanvasImageSource | null;
}

export type SketchOp = Stroke | Page;

/** The page a new sketch starts on: square, as the model's training sketches are. */
export const BLANK_PAGE: Page = { kind: 'page', width: 512, height: 512, image: null };

export const MIN_WIDTH = 1;
export const MAX_WIDTH = 40;

export function clampWidth(width: number): number {
  return Math.min(MAX_WIDTH, Math.max(MIN_WIDTH, Math.round(width)));
}

/**
 * Every operation since the pad opened. The drawing is the last page with the strokes after
 * it, so Clear and Capture are undone like strokes, and nothing drawn is ever thrown away
 * except by a new operation after an undo.
 */
export class SketchHistory {
  private readonly done = signal<readonly SketchOp[]>([]);
  private readonly undone = signal<readonly SketchOp[]>([]);

  readonly page = computed(() => {
    const ops = this.done();
    const index = lastPageIndex(ops);
    return index < 0 ? BLANK_PAGE : (ops[index] as Page);
  });
  readonly strokes = computed(
    () => this.done().slice(lastPageIndex(this.done()) + 1) as readonly Stroke[],
  );
  /** A white page with nothing on it: Clear has nothing to do. */
  readonly empty = computed(() => this.page().image === null && this.strokes().length === 0);
  /** Nothing to send: no captured view and no brush stroke on the page. */
  readonly blank = computed(
    () => this.page().image === null && !this.strokes().some((s) => s.tool === 'brush'),
  );
  readonly canUndo = computed(() => this.done().length > 0);
  readonly canRedo = computed(() => this.undone().length > 0);
  /** The operations done, oldest first, and those undone, the last undone last. */
  readonly doneOps = this.done.asReadonly();
  readonly undoneOps = this.undone.asReadonly();

  /** Puts back a history (a reload's): `done` drawn, `undone` to redo. */
  restore(done: readonly SketchOp[], undone: readonly SketchOp[]): void {
    this.done.set(done);
    this.undone.set(undone);
  }

  push(op: SketchOp): void {
    this.done.update((ops) => [...ops, op]);
    this.undone.set([]);
  }

  /** A blank page of the current size (a drawing on a captured view keeps that view's size). */
  clear(): void {
    if (this.empty()) return;
    const { width, height } = this.page();
    this.push({ kind: 'page', width, height, image: null });
  }

  undo(): void {
    const ops = this.done();
    if (ops.length === 0) return;
    this.done.set(ops.slice(0, -1));
    this.undone.update((undone) => [...undone, ops[ops.length - 1]]);
  }

  redo(): void {
    const undone = this.undone();
    if (undone.length === 0) return;
    this.undone.set(undone.slice(0, -1));
    this.done.update((ops) => [...ops, undone[undone.length - 1]]);
  }
}

function lastPageIndex(ops: readonly SketchOp[]): number {
  let index = ops.length - 1;
  while (index >= 0 && ops[index].kind !== 'page') index--;
  return index;
}
