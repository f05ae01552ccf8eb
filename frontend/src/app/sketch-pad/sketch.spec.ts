import { BLANK_PAGE, Page, SketchHistory, Stroke, clampWidth } from './sketch';

const brush = (x: number): Stroke => ({
  kind: 'stroke',
  tool: 'brush',
  width: 3,
  points: [{ x, y: x }],
});
const eraser: Stroke = { kind: 'stroke', tool: 'eraser', width: 18, points: [{ x: 1, y: 1 }] };
const captured: Page = {
  kind: 'page',
  width: 512,
  height: 384,
  image: {} as ImageBitmap,
};

describe('SketchHistory', () => {
  let history: SketchHistory;

  beforeEach(() => (history = new SketchHistory()));

  it('starts as a blank square page with nothing to undo', () => {
    expect(history.page()).toBe(BLANK_PAGE);
    expect(history.strokes()).toEqual([]);
    expect(history.blank()).toBe(true);
    expect(history.empty()).toBe(true);
    expect(history.canUndo()).toBe(false);
    expect(history.canRedo()).toBe(false);
  });

  it('undoes and redoes strokes in order', () => {
    history.push(brush(1));
    history.push(brush(2));
    history.undo();
    expect(history.strokes()).toEqual([brush(1)]);
    expect(history.canRedo()).toBe(true);
    history.redo();
    expect(history.strokes()).toEqual([brush(1), brush(2)]);
    expect(history.canRedo()).toBe(false);
  });

  it('forgets the redo list when something new is drawn', () => {
    history.push(brush(1));
    history.undo();
    history.push(brush(3));
    expect(history.canRedo()).toBe(false);
    history.redo();
    expect(history.strokes()).toEqual([brush(3)]);
  });

  it('counts only brush ink as something to send', () => {
    history.push(eraser);
    expect(history.blank()).toBe(true);
    expect(history.empty()).toBe(false);
    history.push(brush(1));
    expect(history.blank()).toBe(false);
  });

  it('draws on a captured view at its size, and Clear keeps that size', () => {
    history.push(brush(1));
    history.push(captured);
    expect(history.page()).toBe(captured);
    expect(history.strokes()).toEqual([]);
    expect(history.blank()).toBe(false);
    history.push(brush(2));
    history.clear();
    expect(history.page()).toMatchObject({ width: 512, height: 384, image: null });
    expect(history.strokes()).toEqual([]);
  });

  it('brings back the drawing from before a Capture or a Clear by undo', () => {
    history.push(brush(1));
    history.clear();
    expect(history.blank()).toBe(true);
    history.undo();
    expect(history.strokes()).toEqual([brush(1)]);
    history.push(captured);
    history.undo();
    expect(history.page()).toBe(BLANK_PAGE);
    expect(history.strokes()).toEqual([brush(1)]);
  });

  it('does not record a Clear of an empty page', () => {
    history.clear();
    expect(history.canUndo()).toBe(false);
  });
});

describe('clampWidth', () => {
  it('keeps widths whole and within the slider', () => {
    expect(clampWidth(0)).toBe(1);
    expect(clampWidth(7.6)).toBe(8);
    expect(clampWidth(99)).toBe(40);
  });
});
