import { Page, Point, Rect, Stroke } from './sketch';

/** Ink colours: the model reads dark strokes on a white page (conventions.md). */
export const INK = '#111111';
export const PAPER = '#ffffff';

/** Paints the whole drawing: the page (white, or the captured view) and the strokes on it. */
export function paintSketch(
  context: CanvasRenderingContext2D,
  page: Page,
  strokes: readonly Stroke[],
): void {
  context.fillStyle = PAPER;
  context.fillRect(0, 0, page.width, page.height);
  if (page.image) context.drawImage(page.image, 0, 0, page.width, page.height);
  strokes.forEach((stroke) => paintStroke(context, stroke));
}

/** Paints `stroke`, or only its points from `from` on (joined to the point before them); a
 * mirrored stroke also reflected about the middle of the canvas (its page). */
export function paintStroke(context: CanvasRenderingContext2D, stroke: Stroke, from = 0): void {
  const points = stroke.points.slice(Math.max(0, from - 1));
  paintPoints(context, stroke, points);
  if (stroke.mirror) {
    const width = context.canvas.width;
    paintPoints(
      context,
      stroke,
      points.map((p) => ({ x: width - p.x, y: p.y })),
    );
  }
}

function paintPoints(
  context: CanvasRenderingContext2D,
  stroke: Stroke,
  points: readonly Point[],
): void {
  if (points.length === 0) return;
  const colour = stroke.tool === 'brush' ? INK : PAPER;
  context.lineCap = 'round';
  context.lineJoin = 'round';
  context.lineWidth = stroke.width;
  context.strokeStyle = colour;
  context.fillStyle = colour;
  if (points.length === 1) {
    context.beginPath();
    context.arc(points[0].x, points[0].y, stroke.width / 2, 0, 2 * Math.PI);
    context.fill();
    return;
  }
  context.beginPath();
  context.moveTo(points[0].x, points[0].y);
  points.slice(1).forEach((p) => context.lineTo(p.x, p.y));
  context.stroke();
}

/**
 * The page point under a pointer at (`clientX`, `clientY`), for a canvas of `width` x `height`
 * pixels shown in `rect` with `object-fit: contain` (scaled to fit, centred).
 */
export function pagePoint(
  clientX: number,
  clientY: number,
  rect: Rect,
  width: number,
  height: number,
): Point {
  const scale = Math.min(rect.width / width, rect.height / height);
  const left = rect.left + (rect.width - width * scale) / 2;
  const top = rect.top + (rect.height - height * scale) / 2;
  return { x: (clientX - left) / scale, y: (clientY - top) / scale };
}
