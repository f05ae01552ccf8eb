import {
  SAVED_FORMAT,
  SavedHistory,
  decodeHistory,
  encodeHistory,
  fromLastPage,
  isSavedHistory,
} from './saved-drawing';
import { Page, SketchOp, Stroke } from './sketch';

const view = { tag: 'captured view' } as unknown as CanvasImageSource;
const captured: Page = { kind: 'page', width: 512, height: 384, image: view };
const blank: Page = { kind: 'page', width: 512, height: 384, image: null };
const line = (x: number): Stroke => ({
  kind: 'stroke',
  tool: 'brush',
  width: 3,
  points: [
    { x, y: 10.25 },
    { x: x + 1.5, y: 40 },
  ],
});

describe('saved drawing', () => {
  it('keeps every operation, done and undone, and each captured image once', () => {
    const done: SketchOp[] = [line(1), captured, line(2), blank, captured];
    const undone: SketchOp[] = [{ ...line(3), tool: 'eraser', width: 18, mirror: true }];
    const urls: CanvasImageSource[] = [];
    const saved = encodeHistory(done, undone, (image, width, height) => {
      urls.push(image);
      return `data:image/png;base64,${width}x${height}`;
    });
    expect(urls).toEqual([view]); // encoded once, though two pages show it
    expect(saved.images).toEqual(['data:image/png;base64,512x384']);
    const text = JSON.parse(JSON.stringify(saved)) as unknown;
    expect(isSavedHistory(text)).toBe(true);
    const decoded = { tag: 'decoded' } as unknown as CanvasImageSource;
    const back = decodeHistory(text as SavedHistory, [decoded]);
    expect(back.done).toEqual([
      line(1),
      { ...captured, image: decoded },
      line(2),
      blank,
      { ...captured, image: decoded },
    ]);
    expect(back.undone).toEqual(undone);
  });

  it('keeps from the page on show when the history must be shorter', () => {
    expect(fromLastPage([line(1), captured, line(2), line(3)])).toEqual([
      captured,
      line(2),
      line(3),
    ]);
    expect(fromLastPage([line(1), line(2)])).toEqual([line(1), line(2)]); // the first page
  });

  it('restores nothing that is not a history it wrote', () => {
    const good = { format: SAVED_FORMAT, images: [], done: [], undone: [] };
    const stroke = { kind: 'stroke', tool: 'brush', width: 3, points: [1, 2] };
    const page = { kind: 'page', width: 512, height: 512, image: null };
    expect(isSavedHistory(good)).toBe(true);
    expect(isSavedHistory({ ...good, done: [stroke, page] })).toBe(true);
    for (const bad of [
      null,
      'text',
      { ...good, format: 1 },
      { ...good, images: ['javascript:alert(1)'] },
      { ...good, done: [{ ...stroke, tool: 'spray' }] },
      { ...good, done: [{ ...stroke, points: [1, 2, 3] }] },
      { ...good, done: [{ ...stroke, points: [] }] },
      { ...good, done: [{ ...stroke, points: [1, 'x'] }] },
      { ...good, done: [{ ...stroke, width: 0 }] },
      { ...good, done: [{ ...stroke, mirror: 'yes' }] },
      { ...good, undone: [{ ...page, width: 5000 }] },
      { ...good, undone: [{ ...page, image: 0 }] }, // no such image
      { ...good, undone: 'none' },
      { png: 'data:image/png;base64,AA', width: 5, height: 5 }, // the flattened form
    ]) {
      expect(isSavedHistory(bad)).toBe(false);
    }
  });
});
