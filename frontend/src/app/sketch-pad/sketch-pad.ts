import {
  ChangeDetectionStrategy,
  Component,
  ElementRef,
  afterRenderEffect,
  computed,
  effect,
  inject,
  input,
  model,
  output,
  signal,
  untracked,
  viewChild,
} from '@angular/core';

import { APP_MEMORY, SKETCH_KEY, recallJson, remember } from '../core/memory';
import { Shortcut, findShortcut } from '../core/shortcuts';
import { paintSketch, paintStroke, pagePoint } from './paint';
import { Point, SketchHistory, Stroke, Tool, clampWidth, MAX_WIDTH, MIN_WIDTH } from './sketch';

type PadCommand = Tool | 'clear' | 'save' | 'undo' | 'redo' | 'thinner' | 'thicker';

const SHORTCUTS: readonly Shortcut<PadCommand>[] = [
  { key: 'b', command: 'brush' },
  { key: 'e', command: 'eraser' },
  { key: 'Delete', command: 'clear' },
  { key: 'Enter', ctrl: true, command: 'save' },
  { key: 'z', ctrl: true, shift: false, command: 'undo' },
  { key: 'z', ctrl: true, shift: true, command: 'redo' },
  { key: 'y', ctrl: true, command: 'redo' },
  { key: '[', command: 'thinner' },
  { key: ']', command: 'thicker' },
];

/** The pointer button a pen's eraser end reports (Pointer Events). */
const PEN_ERASER_BUTTON = 5;

/** The drawing as the browser remembers it across reloads: the page flattened to a PNG. */
interface SavedDrawing {
  readonly width: number;
  readonly height: number;
  readonly png: string;
}

interface LiveStroke {
  readonly pointerId: number;
  readonly tool: Tool;
  readonly width: number;
  readonly points: Point[];
}

/** The left half of the app: draw a garment with brush and eraser, then Save it. */
@Component({
  selector: 'app-sketch-pad',
  templateUrl: './sketch-pad.html',
  styleUrl: './sketch-pad.css',
  changeDetection: ChangeDetectionStrategy.OnPush,
  host: { '(document:keydown)': 'onShortcut($event)' },
})
export class SketchPad {
  /** While true, Save waits (the server is working); drawing goes on. */
  readonly busy = input(false);
  /** Whether Save edits the garment from a captured view rather than generating a new one. */
  readonly editing = input(false);
  /** A captured view to redraw: each new one becomes a page of the pad (undoable). */
  readonly contour = input<ImageBitmap | null>(null);
  /** Whether a new garment's code is then fitted to the drawing's lines ("Follow my lines",
   * off at first). */
  readonly fit = model(false);

  /** The drawing as a PNG data URL: dark strokes on white, the page's size. */
  readonly save = output<string>();
  /** The user leaves editing to draw a new garment. */
  readonly startNew = output<void>();

  protected readonly history = new SketchHistory();
  protected readonly tool = signal<Tool>('brush');
  private readonly widths = signal<Record<Tool, number>>({ brush: 3, eraser: 18 });
  protected readonly width = computed(() => this.widths()[this.tool()]);
  protected readonly canSave = computed(() => !this.busy() && !this.history.blank());
  protected readonly minWidth = MIN_WIDTH;
  protected readonly maxWidth = MAX_WIDTH;

  private readonly canvas = viewChild.required<ElementRef<HTMLCanvasElement>>('canvas');
  private readonly memory = inject(APP_MEMORY);
  private live: LiveStroke | null = null;
  /** Until the drawing before a reload is back, the blank first page is not remembered over it. */
  private restoring = true;

  constructor() {
    effect(() => {
      const image = this.contour();
      if (image) {
        untracked(() =>
          this.history.push({ kind: 'page', width: image.width, height: image.height, image }),
        );
      }
    });
    afterRenderEffect(() => {
      const page = this.history.page();
      const strokes = this.history.strokes();
      const canvas = this.canvas().nativeElement;
      if (canvas.width !== page.width) canvas.width = page.width;
      if (canvas.height !== page.height) canvas.height = page.height;
      const context = this.context();
      if (!context) return;
      paintSketch(context, page, strokes);
      this.rememberDrawing(canvas);
    });
    void this.restoreDrawing();
  }

  protected setTool(tool: Tool): void {
    this.tool.set(tool);
  }

  protected setWidth(width: number): void {
    this.widths.update((widths) => ({ ...widths, [this.tool()]: clampWidth(width) }));
  }

  protected onWidthInput(event: Event): void {
    this.setWidth((event.target as HTMLInputElement).valueAsNumber);
  }

  protected onFitChange(event: Event): void {
    this.fit.set((event.target as HTMLInputElement).checked);
  }

  protected clear(): void {
    this.history.clear();
  }

  protected newGarment(): void {
    this.history.clear();
    this.startNew.emit();
  }

  protected requestSave(): void {
    if (this.canSave()) this.save.emit(this.canvas().nativeElement.toDataURL('image/png'));
  }

  protected onPointerDown(event: PointerEvent): void {
    if (this.live || (event.button !== 0 && event.button !== PEN_ERASER_BUTTON)) return;
    event.preventDefault();
    const canvas = this.canvas().nativeElement;
    canvas.setPointerCapture(event.pointerId);
    const tool = event.button === PEN_ERASER_BUTTON ? 'eraser' : this.tool();
    this.live = {
      pointerId: event.pointerId,
      tool,
      width: this.widths()[tool],
      points: [this.point(event)],
    };
    this.paintLive(0);
  }

  protected onPointerMove(event: PointerEvent): void {
    const live = this.live;
    if (!live || event.pointerId !== live.pointerId) return;
    const from = live.points.length;
    const events = event.getCoalescedEvents?.() ?? [];
    (events.length > 0 ? events : [event]).forEach((e) => live.points.push(this.point(e)));
    this.paintLive(from);
  }

  /** Pointer up or cancelled: the stroke so far is kept either way. */
  protected onPointerEnd(event: PointerEvent): void {
    const live = this.live;
    if (!live || event.pointerId !== live.pointerId) return;
    this.live = null;
    this.history.push({ kind: 'stroke', tool: live.tool, width: live.width, points: live.points });
  }

  protected onShortcut(event: KeyboardEvent): void {
    const command = findShortcut(event, SHORTCUTS);
    if (!command) return;
    event.preventDefault();
    switch (command) {
      case 'brush':
      case 'eraser':
        return this.setTool(command);
      case 'clear':
        return this.clear();
      case 'save':
        return this.requestSave();
      case 'undo':
        return this.history.undo();
      case 'redo':
        return this.history.redo();
      case 'thinner':
        return this.setWidth(this.width() - 1);
      case 'thicker':
        return this.setWidth(this.width() + 1);
    }
  }

  private point(event: PointerEvent): Point {
    const canvas = this.canvas().nativeElement;
    const rect = canvas.getBoundingClientRect();
    return pagePoint(event.clientX, event.clientY, rect, canvas.width, canvas.height);
  }

  private paintLive(from: number): void {
    const live = this.live;
    const context = this.context();
    if (!live || !context) return;
    const stroke: Stroke = {
      kind: 'stroke',
      tool: live.tool,
      width: live.width,
      points: live.points,
    };
    paintStroke(context, stroke, from);
  }

  /** Remembers the drawing as painted (a reload brings it back); a page with nothing to send
   * is forgotten. */
  private rememberDrawing(canvas: HTMLCanvasElement): void {
    if (this.restoring && !this.history.canUndo()) return;
    if (this.history.blank()) {
      remember(this.memory, SKETCH_KEY, null);
      return;
    }
    const { width, height } = canvas;
    const drawing: SavedDrawing = { width, height, png: canvas.toDataURL('image/png') };
    remember(this.memory, SKETCH_KEY, JSON.stringify(drawing));
  }

  /** The drawing of the page before a reload, as a page of its own (Undo clears it), unless
   * something was drawn or captured since. */
  private async restoreDrawing(): Promise<void> {
    try {
      await this.bringBack();
    } finally {
      this.restoring = false;
    }
  }

  private async bringBack(): Promise<void> {
    const saved = recallJson<SavedDrawing>(this.memory, SKETCH_KEY);
    if (!saved || typeof saved.png !== 'string' || !saved.png.startsWith('data:image/png')) {
      return;
    }
    const { width, height } = saved;
    if (![width, height].every((n) => Number.isInteger(n) && n > 0 && n <= 4096)) return;
    const image = new Image();
    image.src = saved.png;
    try {
      await image.decode();
    } catch {
      return; // not an image after all: start afresh
    }
    if (this.history.canUndo()) return;
    this.history.push({ kind: 'page', width, height, image });
  }

  private context(): CanvasRenderingContext2D | null {
    return this.canvas().nativeElement.getContext('2d');
  }
}
