/**
 * The Sketch Pad's work as the browser remembers it across reloads: every operation, done and
 * undone, so Undo and Redo go on after a reload as before it. Strokes are their points;
 * pages are their size and, for a captured view, its image as a PNG data URL (each image
 * once, however many pages show it).
 */
import { Page, SketchOp, Stroke, Tool } from './sketch';

export const SAVED_FORMAT = 2;

/** The largest remembered work (characters of JSON); a longer history keeps only the page on
 * show and its strokes, and a page too large even then is flattened to one image. */
export const MAX_SAVED_CHARS = 2_000_000;

type SavedOp =
  | {
      readonly kind: 'stroke';
      readonly tool: Tool;
      readonly width: number;
      /** x0, y0, x1, y1, ... in page pixels. */
      readonly points: readonly number[];
      /** Only for a mirrored stroke. */
      readonly mirror?: true;
    }
  | {
      readonly kind: 'page';
      readonly width: number;
      readonly height: number;
      /** Index into `images`, or null for a blank page. */
      readonly image: number | null;
    };

export interface SavedHistory {
  readonly format: typeof SAVED_FORMAT;
  readonly images: readonly string[];
  readonly done: readonly SavedOp[];
  readonly undone: readonly SavedOp[];
}

/** The history as JSON-able data; `imageUrl` encodes a captured view's image (once each). */
export function encodeHistory(
  done: readonly SketchOp[],
  undone: readonly SketchOp[],
  imageUrl: (image: CanvasImageSource, width: number, height: number) => string,
): SavedHistory {
  const images: string[] = [];
  const seen = new Map<CanvasImageSource, number>();
  const encode = (op: SketchOp): SavedOp => {
    if (op.kind === 'stroke') {
      return {
        kind: 'stroke',
        tool: op.tool,
        width: op.width,
        points: op.points.flatMap((p) => [p.x, p.y]),
        ...(op.mirror && { mirror: true as const }),
      };
    }
    let image: number | null = null;
    if (op.image !== null) {
      image = seen.get(op.image) ?? images.push(imageUrl(op.image, op.width, op.height)) - 1;
      seen.set(op.image, image);
    }
    return { kind: 'page', width: op.width, height: op.height, image };
  };
  return { format: SAVED_FORMAT, images, done: done.map(encode), undone: undone.map(encode) };
}

/** The history from the page on show on (what is drawn now, without the undo before it). */
export function fromLastPage(done: readonly SketchOp[]): readonly SketchOp[] {
  let index = done.length - 1;
  while (index >= 0 && done[index].kind !== 'page') index--;
  return done.slice(Math.max(index, 0));
}

function isSize(n: unknown): n is number {
  return Number.isInteger(n) && (n as number) > 0 && (n as number) <= 4096;
}

function isSavedOp(op: unknown, images: number): op is SavedOp {
  if (typeof op !== 'object' || op === null) return false;
  const o = op as Record<string, unknown>;
  if (o['kind'] === 'stroke') {
    const points = o['points'];
    return (
      (o['tool'] === 'brush' || o['tool'] === 'eraser') &&
      typeof o['width'] === 'number' &&
      o['width'] > 0 &&
      o['width'] <= 100 &&
      Array.isArray(points) &&
      points.length >= 2 &&
      points.length % 2 === 0 &&
      points.every((v) => typeof v === 'number' && Number.isFinite(v)) &&
      (o['mirror'] === undefined || o['mirror'] === true)
    );
  }
  return (
    o['kind'] === 'page' &&
    isSize(o['width']) &&
    isSize(o['height']) &&
    (o['image'] === null ||
      (Number.isInteger(o['image']) &&
        (o['image'] as number) >= 0 &&
        (o['image'] as number) < images))
  );
}

/** Whether `data` is a history `encodeHistory` wrote (anything else is not restored). */
export function isSavedHistory(data: unknown): data is SavedHistory {
  if (typeof data !== 'object' || data === null) return false;
  const d = data as Record<string, unknown>;
  const images = d['images'];
  if (d['format'] !== SAVED_FORMAT || !Array.isArray(images)) return false;
  if (!images.every((url) => typeof url === 'string' && url.startsWith('data:image/png'))) {
    return false;
  }
  return ['done', 'undone'].every(
    (key) =>
      Array.isArray(d[key]) && (d[key] as unknown[]).every((op) => isSavedOp(op, images.length)),
  );
}

/** The operations of a saved history, given its images decoded (in `images`' order). */
export function decodeHistory(
  saved: SavedHistory,
  images: readonly CanvasImageSource[],
): { done: SketchOp[]; undone: SketchOp[] } {
  const decode = (op: SavedOp): SketchOp => {
    if (op.kind === 'page') {
      const page: Page = {
        kind: 'page',
        width: op.width,
        height: op.height,
        image: op.image === null ? null : images[op.image],
      };
      return page;
    }
    const points = [];
    for (let i = 0; i < op.points.length; i += 2)
      points.push({ x: op.points[i], y: op.points[i + 1] });
    const stroke: Stroke = { kind: 'stroke', tool: op.tool, width: op.width, points };
    if (op.mirror) return { ...stroke, mirror: true };
    return stroke;
  };
  return { done: saved.done.map(decode), undone: saved.undone.map(decode) };
}
