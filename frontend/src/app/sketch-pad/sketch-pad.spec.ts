import { ComponentRef } from '@angular/core';
import { ComponentFixture, TestBed } from '@angular/core/testing';

import { SketchPad } from './sketch-pad';

/** jsdom has no 2D canvas: a context that accepts every call, and a fixed PNG export. */
function stubCanvas(): void {
  const context = new Proxy({}, { get: () => () => undefined, set: () => true });
  vi.spyOn(HTMLCanvasElement.prototype, 'getContext').mockReturnValue(
    context as unknown as CanvasRenderingContext2D,
  );
  vi.spyOn(HTMLCanvasElement.prototype, 'toDataURL').mockReturnValue('data:image/png;base64,PAD');
  vi.spyOn(HTMLCanvasElement.prototype, 'getBoundingClientRect').mockReturnValue(
    new DOMRect(0, 0, 256, 256),
  );
  HTMLCanvasElement.prototype.setPointerCapture = vi.fn();
}

describe('SketchPad', () => {
  let fixture: ComponentFixture<SketchPad>;
  let pad: ComponentRef<SketchPad>;
  let host: HTMLElement;
  let saved: string[];

  const button = (name: string) =>
    [...host.querySelectorAll('button')].find(
      (b) => (b.getAttribute('aria-label') ?? b.textContent ?? '').trim() === name,
    ) as HTMLButtonElement;
  const canvas = () => host.querySelector('canvas') as HTMLCanvasElement;

  function pointer(type: string, x: number, y: number, button = 0): void {
    canvas().dispatchEvent(
      new PointerEvent(type, { pointerId: 1, button, clientX: x, clientY: y, bubbles: true }),
    );
  }

  async function stroke(): Promise<void> {
    pointer('pointerdown', 10, 10);
    pointer('pointermove', 100, 100);
    pointer('pointerup', 100, 100);
    await fixture.whenStable();
  }

  async function key(key: string, init: KeyboardEventInit = {}): Promise<void> {
    document.dispatchEvent(new KeyboardEvent('keydown', { key, bubbles: true, ...init }));
    await fixture.whenStable();
  }

  beforeEach(async () => {
    stubCanvas();
    fixture = TestBed.createComponent(SketchPad);
    pad = fixture.componentRef;
    host = fixture.nativeElement;
    saved = [];
    fixture.componentInstance.save.subscribe((png) => saved.push(png));
    await fixture.whenStable();
  });

  afterEach(() => vi.restoreAllMocks());

  it('has Brush, Eraser, Clear and Save first, then Undo and Redo', () => {
    const names = [...host.querySelectorAll('button')].map((b) =>
      (b.getAttribute('aria-label') ?? b.textContent ?? '').trim(),
    );
    expect(names).toEqual(['Brush', 'Eraser', 'Clear', 'Save', 'Undo', 'Redo']);
  });

  it('switches tools by button and by B and E, each with its own width', async () => {
    expect(button('Brush').getAttribute('aria-pressed')).toBe('true');
    button('Eraser').click();
    await fixture.whenStable();
    expect(button('Eraser').getAttribute('aria-pressed')).toBe('true');
    expect(host.querySelector('output')?.textContent).toBe('18 px');
    await key('b');
    expect(button('Brush').getAttribute('aria-pressed')).toBe('true');
    await key(']');
    expect(host.querySelector('output')?.textContent).toBe('4 px');
  });

  it('records a stroke drawn with the pointer; Save sends the page as PNG', async () => {
    expect(button('Save').disabled).toBe(true);
    expect(button('Undo').disabled).toBe(true);
    await stroke();
    expect(button('Save').disabled).toBe(false);
    expect(button('Undo').disabled).toBe(false);
    expect(canvas().setPointerCapture).toHaveBeenCalledWith(1);
    button('Save').click();
    await key('Enter', { ctrlKey: true });
    expect(saved).toEqual(['data:image/png;base64,PAD', 'data:image/png;base64,PAD']);
  });

  it('ignores the right button, and Save while the server works', async () => {
    pointer('pointerdown', 10, 10, 2);
    pointer('pointerup', 10, 10, 2);
    await fixture.whenStable();
    expect(button('Undo').disabled).toBe(true);
    await stroke();
    pad.setInput('busy', true);
    await fixture.whenStable();
    expect(button('Save').disabled).toBe(true);
    await key('Enter', { ctrlKey: true });
    expect(saved).toEqual([]);
  });

  it('undoes, redoes and clears from the keyboard', async () => {
    await stroke();
    await key('z', { ctrlKey: true });
    expect(button('Save').disabled).toBe(true);
    await key('z', { ctrlKey: true, shiftKey: true });
    expect(button('Save').disabled).toBe(false);
    await key('Delete');
    expect(button('Clear').disabled).toBe(true);
    await key('y', { ctrlKey: true });
    expect(button('Clear').disabled).toBe(true);
    await key('z', { metaKey: true });
    expect(button('Clear').disabled).toBe(false);
  });

  it('takes a captured view as an undoable page of its own size', async () => {
    await stroke();
    pad.setInput('contour', { width: 512, height: 384 } as ImageBitmap);
    await fixture.whenStable();
    expect([canvas().width, canvas().height]).toEqual([512, 384]);
    await key('z', { ctrlKey: true });
    expect([canvas().width, canvas().height]).toEqual([512, 512]);
    expect(button('Save').disabled).toBe(false);
  });

  it('says what Save will do, and offers to start a new garment while editing', async () => {
    expect(host.querySelector('.mode')?.textContent).toContain('generates it in 3D');
    pad.setInput('editing', true);
    await fixture.whenStable();
    expect(host.querySelector('.mode')?.textContent).toContain('edits the garment');
    let started = 0;
    fixture.componentInstance.startNew.subscribe(() => started++);
    await stroke();
    button('Start a new garment').click();
    await fixture.whenStable();
    expect(started).toBe(1);
    expect(button('Clear').disabled).toBe(true);
  });

  it('offers to follow the drawn lines when generating, off at first', async () => {
    const box = () => host.querySelector<HTMLInputElement>('.fit input');
    expect(box()?.checked).toBe(false);
    const seen: boolean[] = [];
    fixture.componentInstance.fit.subscribe((value) => seen.push(value));
    box()!.click();
    await fixture.whenStable();
    expect(seen).toEqual([true]);
    expect(fixture.componentInstance.fit()).toBe(true);
    pad.setInput('editing', true);
    await fixture.whenStable();
    expect(box()).toBeNull();
  });
});
