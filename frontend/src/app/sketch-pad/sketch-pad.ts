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
import {
  MAX_SAVED_CHARS,
  decodeHistory,
  encodeHistory,
  fromLastPage,
  isSavedHistory,
} from './saved-drawing';
import { Point, SketchHistory, Stroke, Tool, clampWidth, MAX_WIDTH, MIN_WIDTH } from './sketch';

type PadCommand = Tool | 'clear' | 'save' | 'undo' | 'redo' | 'thinner' | 'thicker' | 'mirror';

const SHORTCUTS: readonly Shortcut<PadCommand>[] = [
  { key: 'b', command: 'brush' },
  { key: 'e', command: 'eraser' },
  { key: 'm', command: 'mirror' },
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

/** A drawing too large to remember with its history: the page flattened to a PNG (and what
 * browsers remembered before histories were). */
interface SavedDrawing {
  readonly width: number;
  readonly height: number;
  readonly png: string;
}

interface LiveStroke {
  readonly pointerId: number;
  readonly tool: Tool;
  readonly width: number;
  readonly mirror: boolean;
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
  /** Whether each stroke is also drawn reflected about the page's middle (a garment's other
   * half); the page's middle shows as a guide while it is on. */
  protected readonly mirror = signal(false);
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
  /** Each captured view's image as a PNG data URL, encoded once. */
  private readonly imageUrls = new WeakMap<CanvasImageSource, string>();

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

  protected toggleMirror(): void {
    this.mirror.update((on) => !on);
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
      mirror: this.mirror(),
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
    const { tool, width, points } = live;
    this.history.push({
      kind: 'stroke',
      tool,
      width,
      points,
      ...(live.mirror && { mirror: true }),
    });
  }

  protected onShortcut(event: KeyboardEvent): void {
    const command = findShortcut(event, SHORTCUTS);
    if (!command) return;
    event.preventDefault();
    switch (command) {
      case 'brush':
      case 'eraser':
        return this.setTool(command);
      case 'mirror':
        return this.toggleMirror();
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
      mirror: live.mirror,
    };
    paintStroke(context, stroke, from);
  }

  /** Remembers the pad's work as painted, Undo and Redo included (a reload brings it all
   * back); a pad with nothing to undo or redo is forgotten. A history too long to keep is
   * kept from the page on show, and a page too large even then as one flattened image. */
  private rememberDrawing(canvas: HTMLCanvasElement): void {
    if (this.restoring && !this.history.canUndo()) return;
    const done = this.history.doneOps();
    const undone = this.history.undoneOps();
    if (done.length === 0 && undone.length === 0) {
      remember(this.memory, SKETCH_KEY, null);
      return;
    }
    const url = (image: CanvasImageSource, width: number, height: number) =>
      this.imageUrl(image, width, height);
    for (const [ops, redo] of [
      [done, undone],
      [fromLastPage(done), []],
    ] as const) {
      const text = JSON.stringify(encodeHistory(ops, redo, url));
      if (text.length <= MAX_SAVED_CHARS) {
        remember(this.memory, SKETCH_KEY, text);
        return;
      }
    }
    const { width, height } = canvas;
    const drawing: SavedDrawing = { width, height, png: canvas.toDataURL('image/png') };
    remember(this.memory, SKETCH_KEY, JSON.stringify(drawing));
  }

  private imageUrl(image: CanvasImageSource, width: number, height: number): string {
    let url = this.imageUrls.get(image);
    if (url === undefined) {
      const canvas = document.createElement('canvas');
      canvas.width = width;
      canvas.height = height;
      canvas.getContext('2d')?.drawImage(image, 0, 0, width, height);
      url = canvas.toDataURL('image/png');
      this.imageUrls.set(image, url);
    }
    return url;
  }

  /** The pad's work before a reload, with its Undo and Redo, unless something was drawn or
   * captured since. */
  private async restoreDrawing(): Promise<void> {
    try {
      await this.bringBack();
    } finally {
      this.restoring = false;
    }
  }

  private async bringBack(): Promise<void> {
    const saved = recallJson<unknown>(this.memory, SKETCH_KEY);
    if (isSavedHistory(saved)) {
      const images = await Promise.all(saved.images.map((url) => decodedImage(url)));
      if (images.includes(null) || this.history.canUndo()) return;
      const { done, undone } = decodeHistory(saved, images as HTMLImageElement[]);
      // Their data URLs are known: remembering the work again need not encode them.
      images.forEach((image, k) => image && this.imageUrls.set(image, saved.images[k]));
      this.history.restore(done, undone);
      return;
    }
    const flat = saved as SavedDrawing | null;
    if (!flat || typeof flat.png !== 'string' || !flat.png.startsWith('data:image/png')) {
      return;
    }
    const { width, height } = flat;
    if (![width, height].every((n) => Number.isInteger(n) && n > 0 && n <= 4096)) return;
    const image = await decodedImage(flat.png);
    if (!image || this.history.canUndo()) return;
    this.history.push({ kind: 'page', width, height, image });
  }

  private context(): CanvasRenderingContext2D | null {
    return this.canvas().nativeElement.getContext('2d');
  }
}

/** The image of a PNG data URL, or null when it is not one after all. */
async function decodedImage(url: string): Promise<HTMLImageElement | null> {
  const image = new Image();
  image.src = url;
  try {
    await image.decode();
    return image;
  } catch {
    return null;
  }
}
