import { TestBed } from '@angular/core/testing';
import { of, throwError } from 'rxjs';

import { App } from './app';
import { ApiError } from './core/api-error';
import { ApiService } from './core/api.service';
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
});
