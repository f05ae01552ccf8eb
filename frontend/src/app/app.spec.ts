import { TestBed } from '@angular/core/testing';
import { of, throwError } from 'rxjs';

import { App } from './app';
import { ApiError } from './core/api-error';
import { GarmentVersion } from './core/api.models';
import { ApiService } from './core/api.service';
import { APP_MEMORY, GARMENTS_KEY } from './core/memory';
import { GarmentStore } from './garment/garment.store';
import { VIEWER_SCENE } from './model-viewer/viewer-scene';

describe('App', () => {
  const api = {
    createGarment: vi.fn(() => throwError(() => new ApiError('The server is busy.', 503, 'busy'))),
    meshFile: vi.fn(() => of(new Blob())),
  };

  beforeEach(() => {
    TestBed.configureTestingModule({
      providers: [
        { provide: ApiService, useValue: api },
        { provide: VIEWER_SCENE, useValue: () => ({ dispose: () => undefined }) },
      ],
    });
    vi.spyOn(HTMLCanvasElement.prototype, 'getContext').mockReturnValue(null);
  });

  afterEach(() => vi.restoreAllMocks());

  /** A page whose browser remembers `made` as the garments made in it. */
  function madeInThisBrowser(made: readonly object[]): void {
    const memory = new Map([[GARMENTS_KEY, JSON.stringify(made)]]);
    TestBed.overrideProvider(APP_MEMORY, {
      useValue: { getItem: (k: string) => memory.get(k) ?? null } as Storage,
    });
  }

  it('puts the Sketch Pad on the left and the Model Viewer on the right', async () => {
    const fixture = TestBed.createComponent(App);
    await fixture.whenStable();
    const host = fixture.nativeElement as HTMLElement;
    expect(host.querySelector('h1')?.textContent).toBe('Sketch2Cloth');
    expect([...host.querySelectorAll('h2')].map((h) => h.textContent)).toEqual([
      'Sketch Pad',
      'Model Viewer',
    ]);
  });

  it('shows an error in plain words until it is dismissed', async () => {
    const fixture = TestBed.createComponent(App);
    await TestBed.inject(GarmentStore).save('data:image/png;base64,AA');
    await fixture.whenStable();
    const host = fixture.nativeElement as HTMLElement;
    const alert = host.querySelector('[role=alert]');
    expect(alert?.textContent).toContain('Generating the garment failed. The server is busy.');
    alert?.querySelector('button')?.click();
    await fixture.whenStable();
    expect(host.querySelector('[role=alert]')).toBeNull();
  });

  it('lists the garments made in this browser and opens the one chosen', async () => {
    const made = [
      { id: 'g1', created: '2026-12-25T10:00:00Z' },
      { id: 'g2', created: '2026-12-25T11:30:00Z' },
    ];
    madeInThisBrowser(made);
    const fixture = TestBed.createComponent(App);
    const open = vi.spyOn(TestBed.inject(GarmentStore), 'open').mockResolvedValue();
    await fixture.whenStable();
    const select = (fixture.nativeElement as HTMLElement).querySelector<HTMLSelectElement>(
      'label.made select',
    )!;
    expect([...select.options].map((o) => o.textContent?.trim())).toEqual([
      expect.stringMatching(/^Garment 1 · Dec 25, \d\d:00$/),
      expect.stringMatching(/^Garment 2 · Dec 25, \d\d:30$/),
    ]);
    select.value = 'g2';
    select.dispatchEvent(new Event('change'));
    expect(open).toHaveBeenCalledWith('g2');
    await fixture.whenStable();
    expect(select.value).toBe(''); // nothing was opened (open is a stand-in): nothing is named
  });

  it('lists nothing before a garment is made', async () => {
    const fixture = TestBed.createComponent(App);
    await fixture.whenStable();
    expect((fixture.nativeElement as HTMLElement).querySelector('label.made')).toBeNull();
  });

  it('deletes the garment on show only once the person confirms it', async () => {
    madeInThisBrowser([{ id: 'g1', created: '2026-12-25T10:00:00Z' }]);
    const fixture = TestBed.createComponent(App);
    const store = TestBed.inject(GarmentStore);
    vi.spyOn(store, 'garment').mockReturnValue({ id: 'g1' } as GarmentVersion);
    vi.spyOn(store, 'versions').mockReturnValue(3);
    const remove = vi.spyOn(store, 'deleteGarment').mockResolvedValue();
    const confirm = vi.fn(() => false);
    vi.stubGlobal('confirm', confirm);
    await fixture.whenStable();
    const button = (fixture.nativeElement as HTMLElement).querySelector<HTMLButtonElement>(
      'button[aria-label="Delete this garment"]',
    )!;
    button.click();
    expect(confirm).toHaveBeenCalledWith(
      'Delete garment 1 and all 3 versions from the server? This cannot be undone.',
    );
    expect(remove).not.toHaveBeenCalled();
    confirm.mockReturnValue(true);
    button.click();
    expect(remove).toHaveBeenCalledTimes(1);
    vi.unstubAllGlobals();
  });

  it('names the garment on show in place of the list: Enter keeps it, Escape does not', async () => {
    const made = [
      { id: 'g1', created: '2026-12-25T10:00:00Z', name: 'Summer dress' },
      { id: 'g2', created: '2026-12-25T11:30:00Z' },
    ];
    madeInThisBrowser(made);
    const fixture = TestBed.createComponent(App);
    const store = TestBed.inject(GarmentStore);
    const rename = vi.spyOn(store, 'rename').mockResolvedValue();
    vi.spyOn(store, 'garment').mockReturnValue({ id: 'g2' } as GarmentVersion);
    await fixture.whenStable();
    const host = fixture.nativeElement as HTMLElement;
    const options = () =>
      [...host.querySelectorAll('label.made option')].map((o) => o.textContent?.trim());
    expect(options()).toEqual(['Summer dress', expect.stringMatching(/^Garment 2 · Dec 25, /)]);
    const button = () =>
      host.querySelector<HTMLButtonElement>('button[aria-label="Rename this garment"]')!;
    button().click();
    await fixture.whenStable();
    const input = host.querySelector<HTMLInputElement>('label.made input')!;
    expect(host.querySelector('label.made select')).toBeNull();
    expect(document.activeElement).toBe(input);
    expect(input.value).toBe('');
    expect(input.placeholder).toMatch(/^Garment 2 · Dec 25, /);
    input.value = 'Winter coat';
    input.dispatchEvent(new KeyboardEvent('keydown', { key: 'Escape' }));
    await fixture.whenStable();
    expect(rename).not.toHaveBeenCalled();
    expect(host.querySelector('label.made select')).not.toBeNull();

    button().click();
    await fixture.whenStable();
    const again = host.querySelector<HTMLInputElement>('label.made input')!;
    again.value = 'Winter coat';
    again.dispatchEvent(new KeyboardEvent('keydown', { key: 'Enter' }));
    again.dispatchEvent(new Event('blur')); // the field closing: kept once, not twice
    await fixture.whenStable();
    expect(rename).toHaveBeenCalledTimes(1);
    expect(rename).toHaveBeenCalledWith('Winter coat');
    expect(host.querySelector('label.made input')).toBeNull();
  });

  it("names the browser's tab after the garment on show", async () => {
    const made = { id: 'g1', name: 'Summer tee', version: 1, created: '2026-12-25T10:00:00Z' };
    const fixture = TestBed.createComponent(App);
    await fixture.whenStable();
    expect(document.title).toBe('Sketch2Cloth');
    api.createGarment.mockReturnValueOnce(of({ ...made, files: { glb: '/g.glb' } }) as never);
    await TestBed.inject(GarmentStore).save('data:image/png;base64,AA');
    await fixture.whenStable();
    expect(document.title).toBe('Summer tee · Sketch2Cloth');
  });

  it('asks before deleting a named garment by its name', async () => {
    const made = [{ id: 'g1', created: '2026-12-25T10:00:00Z', name: 'Summer dress' }];
    madeInThisBrowser(made);
    const fixture = TestBed.createComponent(App);
    const store = TestBed.inject(GarmentStore);
    vi.spyOn(store, 'garment').mockReturnValue({ id: 'g1' } as GarmentVersion);
    vi.spyOn(store, 'versions').mockReturnValue(1);
    const confirm = vi.fn(() => false);
    vi.stubGlobal('confirm', confirm);
    await fixture.whenStable();
    (fixture.nativeElement as HTMLElement)
      .querySelector<HTMLButtonElement>('button[aria-label="Delete this garment"]')!
      .click();
    expect(confirm).toHaveBeenCalledWith(
      'Delete "Summer dress" and its only version from the server? This cannot be undone.',
    );
    vi.unstubAllGlobals();
  });
});
