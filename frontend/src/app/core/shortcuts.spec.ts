import { Shortcut, findShortcut } from './shortcuts';

const TABLE: readonly Shortcut<string>[] = [
  { key: 'b', command: 'brush' },
  { key: 'z', ctrl: true, shift: false, command: 'undo' },
  { key: 'z', ctrl: true, shift: true, command: 'redo' },
];

function press(key: string, init: KeyboardEventInit = {}, target?: HTMLElement): string | null {
  const event = new KeyboardEvent('keydown', { key, bubbles: true, ...init });
  if (target) Object.defineProperty(event, 'target', { value: target });
  return findShortcut(event, TABLE);
}

describe('findShortcut', () => {
  it('matches keys whatever their case, and the Command key as Ctrl', () => {
    expect(press('b')).toBe('brush');
    expect(press('B', { shiftKey: true })).toBe('brush');
    expect(press('z', { ctrlKey: true })).toBe('undo');
    expect(press('z', { metaKey: true })).toBe('undo');
    expect(press('Z', { ctrlKey: true, shiftKey: true })).toBe('redo');
  });

  it('needs the modifiers a shortcut names, and no others', () => {
    expect(press('z')).toBeNull();
    expect(press('b', { ctrlKey: true })).toBeNull();
    expect(press('b', { altKey: true })).toBeNull();
  });

  it('leaves plain keys to text fields but not to sliders', () => {
    const text = document.createElement('input');
    const slider = document.createElement('input');
    slider.type = 'range';
    expect(press('b', {}, text)).toBeNull();
    expect(press('b', {}, document.createElement('select'))).toBeNull();
    expect(press('b', {}, slider)).toBe('brush');
    expect(press('z', { ctrlKey: true }, document.createElement('select'))).toBe('undo');
    expect(press('z', { ctrlKey: true }, slider)).toBe('undo');
  });

  it("leaves a text field's own undo and redo to it", () => {
    const text = document.createElement('input');
    expect(press('z', { ctrlKey: true }, text)).toBeNull();
    expect(
      press('Z', { ctrlKey: true, shiftKey: true }, document.createElement('textarea')),
    ).toBeNull();
  });
});
