import { ComponentRef } from '@angular/core';
import { ComponentFixture, TestBed } from '@angular/core/testing';

import { APP_MEMORY, SKETCH_KEY } from '../core/memory';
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
  let memory: Map<string, string>;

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

  /** A pad on a freshly loaded page: what the browser remembers stays. */
  async function reload(): Promise<void> {
    fixture.destroy();
    fixture = TestBed.createComponent(SketchPad);
    pad = fixture.componentRef;
    host = fixture.nativeElement;
    await fixture.whenStable();
    await new Promise((resolve) => setTimeout(resolve));
    await fixture.whenStable();
  }

  beforeEach(async () => {
    stubCanvas();
    memory = new Map();
    TestBed.configureTestingModule({
      providers: [
        {
          provide: APP_MEMORY,
          useValue: {
            getItem: (k: string) => memory.get(k) ?? null,
            setItem: (k: string, v: string) => void memory.set(k, v),
            removeItem: (k: string) => void memory.delete(k),
          } as Storage,
        },
      ],
    });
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
    expect(names).toEqual(['Brush', 'Eraser', 'Clear', 'Save', 'Undo', 'Redo', 'Mirror']);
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

  it('mirrors strokes about the page while Mirror is on (button or M), one Undo each', async () => {
    const mirror = button('Mirror');
    expect(mirror.getAttribute('aria-pressed')).toBe('false');
    await stroke();
    mirror.click();
    await fixture.whenStable();
    expect(mirror.getAttribute('aria-pressed')).toBe('true');
    expect(host.querySelector('.surface')?.classList).toContain('mirrored'); // the guide
    await stroke();
    await key('m');
    expect(mirror.getAttribute('aria-pressed')).toBe('false');
    await stroke();
    const strokes = JSON.parse(memory.get(SKETCH_KEY)!).done;
    expect(strokes.map((s: { mirror?: boolean }) => s.mirror ?? false)).toEqual([
      false,
      true,
      false,
    ]);
    await key('z', { ctrlKey: true });
    await key('z', { ctrlKey: true });
    expect(JSON.parse(memory.get(SKETCH_KEY)!).done).toHaveLength(1);
  });

  it('brings its work back after a reload, Undo and Redo included', async () => {
    await stroke();
    await stroke();
    await key('z', { ctrlKey: true });
    const remembered = JSON.parse(memory.get(SKETCH_KEY)!);
    expect([remembered.done.length, remembered.undone.length]).toEqual([1, 1]);
    await reload();
    expect([button('Save').disabled, button('Undo').disabled, button('Redo').disabled]).toEqual([
      false,
      false,
      false,
    ]);
    await key('z', { ctrlKey: true });
    expect(button('Save').disabled).toBe(true); // the first stroke was undone too
    await key('z', { ctrlKey: true, shiftKey: true });
    await key('z', { ctrlKey: true, shiftKey: true });
    expect(button('Redo').disabled).toBe(true);

    await key('Delete'); // a cleared pad comes back clear, and its Undo with it
    await reload();
    expect([button('Save').disabled, button('Undo').disabled]).toEqual([true, false]);
    await key('z', { ctrlKey: true });
    expect(button('Save').disabled).toBe(false);

    memory.set(SKETCH_KEY, '{"format": 2, "images": [], "done": [{"kind": "spray"}]}');
    await reload();
    expect(button('Undo').disabled).toBe(true); // what it did not write is not restored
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
