import { HttpErrorResponse, provideHttpClient } from '@angular/common/http';
import { HttpTestingController, provideHttpClientTesting } from '@angular/common/http/testing';
import { TestBed } from '@angular/core/testing';
import { firstValueFrom } from 'rxjs';

import { ApiError, describeError, toApiError } from './api-error';
import { CameraJson, GarmentVersion } from './api.models';
import { ApiService } from './api.service';

const CAMERA: CameraJson = {
  position: [0, 0, 2.5],
  target: [0, 0, 0],
  up: [0, 1, 0],
  projection: 'perspective',
  ortho_height: 2,
  fov_deg: 35,
  image_size: [512, 384],
};

const VERSION = { id: 'abc', version: 2, files: { glb: '/api/garments/abc/mesh.glb?version=2' } };

describe('ApiService', () => {
  let api: ApiService;
  let http: HttpTestingController;

  beforeEach(() => {
    TestBed.configureTestingModule({
      providers: [provideHttpClient(), provideHttpClientTesting()],
    });
    api = TestBed.inject(ApiService);
    http = TestBed.inject(HttpTestingController);
  });

  afterEach(() => http.verify());

  it('creates a garment from a sketch data URL', async () => {
    const reply = firstValueFrom(api.createGarment('data:image/png;base64,AAAA'));
    const request = http.expectOne('/api/garments');
    expect(request.request.method).toBe('POST');
    expect(request.request.body).toEqual({ sketch: 'data:image/png;base64,AAAA' });
    request.flush(VERSION, { status: 201, statusText: 'Created' });
    expect(await reply).toEqual(VERSION);
  });

  it('asks for a fit to the sketch only when told', async () => {
    const reply = firstValueFrom(api.createGarment('data:image/png;base64,AAAA', true));
    const request = http.expectOne('/api/garments');
    expect(request.request.body).toEqual({ sketch: 'data:image/png;base64,AAAA', fit: true });
    request.flush(VERSION, { status: 201, statusText: 'Created' });
    expect(await reply).toEqual(VERSION);
  });

  it('edits with the sketch and the captured camera', async () => {
    const reply = firstValueFrom(api.editGarment('a/b', 'data:image/png;base64,BB', CAMERA));
    const request = http.expectOne('/api/garments/a%2Fb/edit');
    expect(request.request.method).toBe('POST');
    expect(request.request.body).toEqual({ sketch: 'data:image/png;base64,BB', camera: CAMERA });
    request.flush(VERSION);
    expect((await reply).version).toBe(2);
  });

  it('sends the views to hold only when there are some', async () => {
    const held = firstValueFrom(api.editGarment('g', 'data:image/png;base64,BB', CAMERA, [CAMERA]));
    const request = http.expectOne('/api/garments/g/edit');
    expect(request.request.body).toEqual({
      sketch: 'data:image/png;base64,BB',
      camera: CAMERA,
      hold: [CAMERA],
    });
    request.flush(VERSION);
    await held;
    const none = firstValueFrom(api.editGarment('g', 'data:image/png;base64,BB', CAMERA, []));
    const plain = http.expectOne('/api/garments/g/edit');
    expect(plain.request.body).not.toHaveProperty('hold');
    plain.flush(VERSION);
    await none;
  });

  it('captures a view as a PNG blob', async () => {
    const reply = firstValueFrom(api.capture('abc', CAMERA));
    const request = http.expectOne('/api/garments/abc/capture');
    expect(request.request.body).toEqual({ camera: CAMERA });
    expect(request.request.responseType).toBe('blob');
    request.flush(new Blob([new Uint8Array([137, 80, 78, 71])], { type: 'image/png' }));
    expect((await reply).size).toBe(4);
  });

  it('resets to version 1 or to a named version, and downloads mesh files by their URLs', async () => {
    const reset = firstValueFrom(api.reset('abc'));
    const first = http.expectOne({ method: 'POST', url: '/api/garments/abc/reset' });
    expect(first.request.body).toEqual({ version: 1 });
    first.flush(VERSION);
    expect((await reset).id).toBe('abc');
    const back = firstValueFrom(api.reset('a/b', 2));
    const named = http.expectOne({ method: 'POST', url: '/api/garments/a%2Fb/reset' });
    expect(named.request.body).toEqual({ version: 2 });
    named.flush(VERSION);
    expect((await back).version).toBe(2);
    const file = firstValueFrom(api.meshFile(VERSION.files.glb));
    const request = http.expectOne(VERSION.files.glb);
    expect(request.request.method).toBe('GET');
    request.flush(new Blob(['glTF']));
    expect(await (await file).text()).toBe('glTF');
  });

  it('deletes a garment', async () => {
    const reply = firstValueFrom(api.deleteGarment('a/b'), { defaultValue: undefined });
    http
      .expectOne({ method: 'DELETE', url: '/api/garments/a%2Fb' })
      .flush(null, { status: 204, statusText: 'No Content' });
    await expect(reply).resolves.toBeNull();
  });

  it('names a garment, or removes its name', async () => {
    const info = { id: 'a/b', name: 'Tee', created: 'now', current_version: 1, versions: [] };
    const named = firstValueFrom(api.renameGarment('a/b', 'Tee'));
    const request = http.expectOne({ method: 'PATCH', url: '/api/garments/a%2Fb' });
    expect(request.request.body).toEqual({ name: 'Tee' });
    request.flush(info);
    expect((await named).name).toBe('Tee');
    const unnamed = firstValueFrom(api.renameGarment('a/b', null));
    const again = http.expectOne({ method: 'PATCH', url: '/api/garments/a%2Fb' });
    expect(again.request.body).toEqual({ name: null });
    again.flush({ ...info, name: null });
    expect((await unnamed).name).toBeNull();
  });

  it('reads a garment with its versions', async () => {
    const info = { id: 'abc', created: 'now', current_version: 2, versions: [VERSION, VERSION] };
    const reply = firstValueFrom(api.garment('abc'));
    http.expectOne({ method: 'GET', url: '/api/garments/abc' }).flush(info);
    expect((await reply).current_version).toBe(2);
  });

  it("turns the server's JSON error into an ApiError with its message", async () => {
    const reply = firstValueFrom(api.createGarment('data:image/png;base64,'));
    http
      .expectOne('/api/garments')
      .flush(
        { error: { code: 'blank_sketch', message: 'the sketch is blank' } },
        { status: 422, statusText: 'Unprocessable Entity' },
      );
    const error = await reply.catch((e: unknown) => e);
    expect(error).toBeInstanceOf(ApiError);
    expect(error).toMatchObject({
      status: 422,
      code: 'blank_sketch',
      message: 'The sketch is blank.',
    });
  });

  it('reads the JSON error of a request that expected a blob', async () => {
    const reply = firstValueFrom(api.capture('gone', CAMERA));
    const body = JSON.stringify({ error: { code: 'not_found', message: 'no garment gone' } });
    http
      .expectOne('/api/garments/gone/capture')
      .flush(new Blob([body], { type: 'application/json' }), {
        status: 404,
        statusText: 'NOT FOUND',
      });
    await expect(reply).rejects.toMatchObject({ code: 'not_found', message: 'No garment gone.' });
  });
});

describe('toApiError', () => {
  it('explains an unreachable server', async () => {
    const error = await toApiError(
      new HttpErrorResponse({ status: 0, error: new ProgressEvent('error') }),
    );
    expect(error.message).toBe(
      'The server could not be reached. Check that Sketch2Cloth is running, then try again.',
    );
  });

  it('asks to retry when the server is busy', async () => {
    const body = { error: { code: 'busy', message: 'the queue is full' } };
    const error = await toApiError(new HttpErrorResponse({ status: 503, error: body }));
    expect(error.message).toBe('The queue is full. Please try again in a moment.');
  });

  it('falls back to the status line for a body that is not the API error', async () => {
    const error = await toApiError(
      new HttpErrorResponse({ status: 502, statusText: 'Bad Gateway', error: '<html>' }),
    );
    expect(error.message).toBe('The server could not do this (it answered 502 Bad Gateway).');
    expect(error.code).toBe('http_error');
  });

  it('describes errors that are not from the API', () => {
    expect(describeError(new ApiError('Gone.', 404, 'not_found'))).toBe('Gone.');
    expect(describeError(new Error('bad glTF'))).toBe('Something went wrong in the app: bad glTF.');
  });
});
