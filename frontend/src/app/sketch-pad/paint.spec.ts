import { INK, PAPER, paintSketch, paintStroke, pagePoint } from './paint';
import { BLANK_PAGE, Stroke } from './sketch';

/** A 2D context that records what is done to it. */
function recorder() {
  const calls: string[] = [];
  const state: Record<string, unknown> = {};
  const context = new Proxy(state, {
    get: (target, name: string) =>
      name in target
        ? target[name]
        : (...args: unknown[]) => calls.push(`${name}(${args.join(',')})`),
    set: (target, name: string, value) => {
      target[name] = value;
      calls.push(`${name}=${value}`);
      return true;
    },
  });
  return { context: context as unknown as CanvasRenderingContext2D, calls };
}

const line: Stroke = {
  kind: 'stroke',
  tool: 'brush',
  width: 3,
  points: [
    { x: 0, y: 0 },
    { x: 10, y: 0 },
    { x: 10, y: 5 },
  ],
};

describe('pagePoint', () => {
  it('maps a pointer through the scaling and centring of object-fit: contain', () => {
    // A 512 x 256 page shown in a 400 x 400 box at (100, 50): scale 400/512, 100 px bands.
    const rect = { left: 100, top: 50, width: 400, height: 400 };
    expect(pagePoint(100, 150, rect, 512, 256)).toEqual({ x: 0, y: 0 });
    expect(pagePoint(300, 250, rect, 512, 256)).toEqual({ x: 256, y: 128 });
    expect(pagePoint(500, 350, rect, 512, 256)).toEqual({ x: 512, y: 256 });
  });
});

describe('paintSketch', () => {
  it('paints a white page, then the strokes', () => {
    const { context, calls } = recorder();
    paintSketch(context, BLANK_PAGE, [line]);
    expect(calls.slice(0, 2)).toEqual([`fillStyle=${PAPER}`, 'fillRect(0,0,512,512)']);
    expect(calls).toContain(`strokeStyle=${INK}`);
    expect(calls.filter((c) => c.startsWith('lineTo'))).toEqual(['lineTo(10,0)', 'lineTo(10,5)']);
  });

  it('paints a captured view under the strokes, at the page size', () => {
    const { context, calls } = recorder();
    const image = { toString: () => 'image' } as unknown as ImageBitmap;
    paintSketch(context, { kind: 'page', width: 300, height: 200, image }, []);
    expect(calls).toEqual([
      `fillStyle=${PAPER}`,
      'fillRect(0,0,300,200)',
      'drawImage(image,0,0,300,200)',
    ]);
  });
});

describe('paintStroke', () => {
  it('continues a live stroke from the point before the new ones', () => {
    const { context, calls } = recorder();
    paintStroke(context, line, 2);
    expect(calls).toContain('moveTo(10,0)');
    expect(calls.filter((c) => c.startsWith('lineTo'))).toEqual(['lineTo(10,5)']);
  });

  it('paints a single point as a dot, and the eraser in paper white', () => {
    const { context, calls } = recorder();
    paintStroke(context, { kind: 'stroke', tool: 'eraser', width: 8, points: [{ x: 4, y: 4 }] });
    expect(calls).toContain(`fillStyle=${PAPER}`);
    expect(calls).toContain(`arc(4,4,4,0,${2 * Math.PI})`);
    expect(calls).toContain('fill()');
  });
});

describe('a mirrored stroke', () => {
  it('is painted as drawn and reflected about the middle of the page', () => {
    const { context, calls } = recorder();
    (context as unknown as { canvas: { width: number } }).canvas = { width: 512 };
    paintStroke(context, { ...line, mirror: true });
    expect(calls.filter((c) => c.startsWith('moveTo') || c.startsWith('lineTo'))).toEqual([
      'moveTo(0,0)',
      'lineTo(10,0)',
      'lineTo(10,5)',
      'moveTo(512,0)',
      'lineTo(502,0)',
      'lineTo(502,5)',
    ]);
    const live = recorder();
    (live.context as unknown as { canvas: { width: number } }).canvas = { width: 512 };
    paintStroke(live.context, { ...line, mirror: true }, 2); // its newest points, both sides
    expect(live.calls.filter((c) => c.startsWith('moveTo') || c.startsWith('lineTo'))).toEqual([
      'moveTo(10,0)',
      'lineTo(10,5)',
      'moveTo(502,0)',
      'lineTo(502,5)',
    ]);
  });
});
