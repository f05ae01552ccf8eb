import { ComponentFixture, TestBed } from '@angular/core/testing';

import { CameraJson, GarmentVersion, MeshFormat } from '../core/api.models';
import { ShownMesh } from '../garment/garment.store';
import { ModelViewer } from './model-viewer';
import { VIEWER_SCENE, ViewerScene } from './viewer-scene';

const CAMERA = { position: [0, 0, 3] } as unknown as CameraJson;

function shown(version: number): ShownMesh {
  const stats = { faces: 1200, boundary_loops: 4 };
  return {
    version: { id: 'g', version, source: 'sketch', stats } as unknown as GarmentVersion,
    glb: new ArrayBuffer(8),
    frame: version === 1,
  };
}

describe('ModelViewer', () => {
  let fixture: ComponentFixture<ModelViewer>;
  let host: HTMLElement;
  let scene: { [K in keyof ViewerScene]: ReturnType<typeof vi.fn> };

  /** A button's accessible name: its aria-label, else its text. */
  const nameOf = (b: HTMLButtonElement) => b.getAttribute('aria-label') ?? b.textContent?.trim();
  const button = (name: string) =>
    [...host.querySelectorAll('button')].find((b) => nameOf(b) === name)!;
  const canvas = () => host.querySelector('canvas')!;

  beforeEach(async () => {
    scene = {
      show: vi.fn(async () => true),
      cameraJson: vi.fn(() => CAMERA),
      key: vi.fn((key: string) => key === 'ArrowLeft'),
      view: vi.fn(),
      clear: vi.fn(),
      snapshot: vi.fn(async () => new Blob(['png'], { type: 'image/png' })),
      dispose: vi.fn(),
    };
    TestBed.configureTestingModule({
      providers: [{ provide: VIEWER_SCENE, useValue: () => scene }],
    });
    fixture = TestBed.createComponent(ModelViewer);
    host = fixture.nativeElement;
    await fixture.whenStable();
  });

  async function show(version: number): Promise<void> {
    fixture.componentRef.setInput('mesh', shown(version));
    await fixture.whenStable();
  }

  it('has Front, Side, Capture, the versions and Save Model, idle until a garment is shown', () => {
    const names = [...host.querySelectorAll('header button')]
      .filter((b) => !b.closest('.examples'))
      .map((b) => nameOf(b as HTMLButtonElement));
    expect(names).toEqual([
      'Front',
      'Side',
      'Capture',
      'Previous version',
      'Next version',
      'Reset',
      'Save Model',
    ]);
    expect(names.every((name) => button(name!).disabled)).toBe(true);
    expect(host.querySelector('.hint')?.textContent).toContain('Draw a garment');
  });

  it('shows each new mesh, framing it only when asked', async () => {
    await show(1);
    expect(scene.show).toHaveBeenLastCalledWith(expect.any(ArrayBuffer), true);
    expect(canvas().dataset['version']).toBe('1');
    expect(host.querySelector('.facts')?.textContent).toContain('Version 1 (sketch)');
    expect(button('Reset').disabled).toBe(true);
    await show(2);
    expect(scene.show).toHaveBeenLastCalledWith(expect.any(ArrayBuffer), false);
    expect(canvas().dataset['version']).toBe('2');
    expect(button('Reset').disabled).toBe(false);
  });

  const HISTORY = [
    { version: 1, source: 'sketch' },
    { version: 2, source: 'edit', parent: 1 },
    { version: 3, source: 'edit', parent: 1 },
  ];
  const versionList = () => host.querySelector<HTMLSelectElement>('select[aria-label="Version"]')!;
  const chosen = () => versionList().selectedOptions[0]?.textContent?.trim();

  it('lists the versions, each with what it was made from, to choose one', async () => {
    const chosenVersions: number[] = [];
    fixture.componentInstance.goTo.subscribe((n) => chosenVersions.push(n));
    await show(1);
    expect(host.querySelector('select[aria-label="Version"]')).toBeNull(); // one version
    expect(host.querySelector('.facts')?.textContent).toContain('Version 1 (sketch)');
    fixture.componentRef.setInput('history', HISTORY);
    await fixture.whenStable();
    expect([...versionList().options].map((o) => o.textContent?.trim())).toEqual([
      'Version 1 of 3 (sketch)',
      'Version 2 of 3 (edit of 1)',
      'Version 3 of 3 (edit of 1)',
    ]);
    versionList().value = '3';
    versionList().dispatchEvent(new Event('change'));
    expect(chosenVersions).toEqual([3]);
    expect(versionList().value).toBe('1'); // the version drawn, until the chosen one is
    fixture.componentRef.setInput('task', 'Going to version 3');
    await fixture.whenStable();
    expect(versionList().disabled).toBe(true);
  });

  it('steps back and on through the versions it is told there are', async () => {
    const steps: string[] = [];
    fixture.componentInstance.previous.subscribe(() => steps.push('previous'));
    fixture.componentInstance.next.subscribe(() => steps.push('next'));
    fixture.componentRef.setInput('history', HISTORY);
    await show(1);
    expect(versionList().value).toBe('1');
    expect(chosen()).toBe('Version 1 of 3 (sketch)');
    expect(button('Previous version').disabled).toBe(true);
    expect(button('Next version').disabled).toBe(false);
    button('Previous version').click();
    button('Next version').click();
    fixture.componentRef.setInput('mesh', {
      ...shown(3),
      version: { ...shown(3).version, source: 'edit', parent: 1 },
    });
    await fixture.whenStable();
    expect(chosen()).toBe('Version 3 of 3 (edit of 1)');
    expect(button('Previous version').disabled).toBe(false);
    expect(button('Next version').disabled).toBe(true);
    button('Previous version').click();
    button('Next version').click();
    expect(steps).toEqual(['next', 'previous']);
    const pageUp = new KeyboardEvent('keydown', { key: 'PageUp', cancelable: true });
    canvas().dispatchEvent(pageUp);
    canvas().dispatchEvent(new KeyboardEvent('keydown', { key: 'PageDown' })); // none after 3
    expect(steps).toEqual(['next', 'previous', 'previous']);
    expect(pageUp.defaultPrevented).toBe(true);
    fixture.componentRef.setInput('task', 'Editing the garment');
    await fixture.whenStable();
    expect(button('Previous version').disabled).toBe(true);
  });

  it('offers the example sketches while it is empty, and says which one was chosen', async () => {
    const chosen: string[] = [];
    fixture.componentInstance.example.subscribe((url) => chosen.push(url));
    const examples = () => [...host.querySelectorAll<HTMLButtonElement>('.examples button')];
    expect(examples().map((b) => b.textContent?.trim())).toEqual([
      'T-shirt',
      'Long sleeve',
      'Tank top',
      'Jacket',
      'Dress',
      'Skirt',
      'Trousers',
      'Shorts',
      'T-shirt doodle',
      'Skirt doodle',
    ]);
    expect(examples()[5].querySelector('img')?.getAttribute('src')).toBe('examples/skirt.png');
    button('Put the Skirt example on the Sketch Pad').click();
    expect(chosen).toEqual(['examples/skirt.png']);
    await show(1);
    expect(examples()).toEqual([]); // a garment on show: the examples go
  });

  it('is empty again when the garment is taken away (deleted)', async () => {
    await show(2);
    fixture.componentRef.setInput('mesh', null);
    await fixture.whenStable();
    expect(scene.clear).toHaveBeenCalledTimes(1);
    expect(canvas().dataset['version']).toBeUndefined();
    expect(host.querySelector('.facts')).toBeNull();
    expect(host.querySelector('.hint')?.textContent).toContain('Draw a garment');
    expect(button('Capture').disabled).toBe(true);
  });

  it("sends the scene's camera on Capture, by button and by C", async () => {
    const captures: CameraJson[] = [];
    fixture.componentInstance.capture.subscribe((c) => captures.push(c));
    await show(1);
    button('Capture').click();
    document.dispatchEvent(new KeyboardEvent('keydown', { key: 'c' }));
    expect(captures).toEqual([CAMERA, CAMERA]);
  });

  it('saves the model in the chosen format', async () => {
    const formats: MeshFormat[] = [];
    fixture.componentInstance.saveModel.subscribe((f) => formats.push(f));
    await show(1);
    button('Save Model').click();
    const select = host.querySelector('select')!;
    select.value = 'glb';
    select.dispatchEvent(new Event('change'));
    document.dispatchEvent(new KeyboardEvent('keydown', { key: 's', ctrlKey: true }));
    expect(formats).toEqual(['obj', 'glb']);

    const pictures: Blob[] = [];
    fixture.componentInstance.saveImage.subscribe((png) => pictures.push(png));
    select.value = 'png';
    select.dispatchEvent(new Event('change'));
    button('Save Model').click();
    await fixture.whenStable();
    expect(scene.snapshot).toHaveBeenCalledTimes(1);
    expect(pictures.map((png) => png.type)).toEqual(['image/png']);
    expect(formats).toEqual(['obj', 'glb']); // a picture is no mesh download
  });

  it('shows the running task with its seconds and waits for it', async () => {
    await show(2);
    fixture.componentRef.setInput('task', 'Editing the garment');
    fixture.componentRef.setInput('elapsed', 3.27);
    await fixture.whenStable();
    expect(host.querySelector('[role=status]')?.textContent).toContain(
      'Editing the garment… 3.3 s',
    );
    expect(button('Capture').disabled).toBe(true);
    expect(button('Reset').disabled).toBe(true);
  });

  it('turns the view with keys on the canvas and lets other keys through', () => {
    const left = new KeyboardEvent('keydown', { key: 'ArrowLeft', cancelable: true });
    canvas().dispatchEvent(left);
    expect(scene.key).toHaveBeenCalledWith('ArrowLeft');
    expect(left.defaultPrevented).toBe(true);
    const tab = new KeyboardEvent('keydown', { key: 'Tab', cancelable: true });
    canvas().dispatchEvent(tab);
    expect(tab.defaultPrevented).toBe(false);
  });

  it('turns to the front or the side view once a garment is shown, and says why the side', async () => {
    button('Side').click();
    expect(scene.view).not.toHaveBeenCalled();
    const help = host.querySelector('#viewer-help')?.textContent ?? '';
    expect(help).toContain('End for the side');
    expect(help).toContain('redraw its outline to set it');
    await show(1);
    button('Side').click();
    expect(scene.view).toHaveBeenLastCalledWith('side');
    button('Front').click();
    expect(scene.view).toHaveBeenLastCalledWith('front');
  });

  it('says so when a mesh cannot be shown', async () => {
    scene.show.mockRejectedValue(new Error('no mesh in the file'));
    await show(1);
    expect(host.querySelector('[role=alert]')?.textContent).toContain(
      'The garment could not be shown: no mesh in the file.',
    );
  });

  it('disposes of the scene with the component', () => {
    fixture.destroy();
    expect(scene.dispose).toHaveBeenCalled();
  });
});
