import { TestBed } from '@angular/core/testing';
import { Observable, Subject, firstValueFrom, of, throwError } from 'rxjs';

import { ApiError } from '../core/api-error';
import { CameraJson, EditReport, GarmentInfo, GarmentVersion } from '../core/api.models';
import { ApiService } from '../core/api.service';
import { APP_MEMORY, FIT_KEY, GARMENTS_KEY, GARMENT_KEY, VIEW_KEY } from '../core/memory';
import { TRAINING_FRONT } from '../core/views';
import { GarmentStore, NOTICE_MS } from './garment.store';

const SKETCH = 'data:image/png;base64,AAAA';
const CAMERA = { position: [2, 0, 0], image_size: [512, 384] } as unknown as CameraJson;

function version(number: number): GarmentVersion {
  return {
    id: 'g1',
    name: null,
    version: number,
    created: `2026-12-25T10:0${number}:00Z`,
    source: number === 1 ? 'sketch' : 'edit',
    files: {
      obj: `/api/garments/g1/mesh.obj?version=${number}`,
      glb: `/api/garments/g1/mesh.glb?version=${number}`,
      ply: `/api/garments/g1/mesh.ply?version=${number}`,
    },
  } as GarmentVersion;
}

/** Version 2, made by an edit that went as `report` says (a fit from 12.3 to 4.56 px else). */
function edited(report: Partial<EditReport>): GarmentVersion {
  const edit: EditReport = {
    changed: true,
    steps: 32,
    seconds: 3,
    chamfer_2d_px: { before: 12.3, after: 4.56, rounds: [] },
    ...report,
  };
  return { ...version(2), edit };
}

/** An ApiService whose answers each test sets. */
class FakeApi {
  createGarment = vi.fn((): Observable<GarmentVersion> => of(version(1)));
  editGarment = vi.fn((): Observable<GarmentVersion> => of(version(2)));
  capture = vi.fn((): Observable<Blob> => of(new Blob(['png'])));
  reset = vi.fn((_id: string, number = 1): Observable<GarmentVersion> => of(version(number)));
  garment = vi.fn((): Observable<GarmentInfo> =>
    of({
      id: 'g1',
      name: null,
      created: 'then',
      current_version: 2,
      versions: [1, 2, 3].map((n) => {
        const { id: _id, name: _name, ...rest } = version(n);
        return rest;
      }),
    }),
  );
  meshFile = vi.fn((url: string): Observable<Blob> => of(new Blob([url])));
  deleteGarment = vi.fn((): Observable<void> => of(undefined));
  renameGarment = vi.fn((id: string, name: string | null): Observable<GarmentInfo> =>
    of({ id, name, created: version(1).created, current_version: 1, versions: [] }),
  );
}

describe('GarmentStore', () => {
  let store: GarmentStore;
  let api: FakeApi;
  let memory: Map<string, string>;
  const bitmap = { width: 512, height: 384 } as ImageBitmap;
  /** A Storage over `memory`, as the browser's localStorage. */
  const storage = () =>
    ({
      getItem: (key: string) => memory.get(key) ?? null,
      setItem: (key: string, value: string) => void memory.set(key, value),
      removeItem: (key: string) => void memory.delete(key),
    }) as Storage;

  beforeEach(() => {
    vi.stubGlobal(
      'createImageBitmap',
      vi.fn(async () => bitmap),
    );
    api = new FakeApi();
    memory = new Map();
    store = pageStore();
  });

  /** The store of a freshly loaded page: a new injector, the same server and storage. */
  function pageStore(): GarmentStore {
    TestBed.resetTestingModule();
    TestBed.configureTestingModule({
      providers: [
        { provide: ApiService, useValue: api },
        { provide: APP_MEMORY, useFactory: storage },
      ],
    });
    return TestBed.inject(GarmentStore);
  }

  afterEach(() => {
    vi.unstubAllGlobals();
    vi.useRealTimers();
  });

  it('generates a garment on the first Save and asks the viewer to frame it', async () => {
    await store.save(SKETCH);
    expect(api.createGarment).toHaveBeenCalledWith(SKETCH, false);
    expect(api.meshFile).toHaveBeenCalledWith(version(1).files.glb);
    expect(store.garment()?.version).toBe(1);
    expect(store.mesh()?.frame).toBe(true);
    expect(new TextDecoder().decode(store.mesh()?.glb)).toBe(version(1).files.glb);
    expect(store.editing()).toBe(false);
    expect(store.busy()).toBe(false);
    expect(store.error()).toBeNull();
  });

  it('fits new garments to the lines only when told to, and remembers being told', async () => {
    await store.save(SKETCH);
    expect(api.createGarment).toHaveBeenCalledWith(SKETCH, false);
    store.fitToLines.set(true);
    await store.save(SKETCH);
    expect(api.createGarment).toHaveBeenLastCalledWith(SKETCH, true);
    TestBed.tick();
    expect(memory.get(FIT_KEY)).toBe('true');
    expect(pageStore().fitToLines()).toBe(true);
    TestBed.inject(GarmentStore).fitToLines.set(false);
    TestBed.tick();
    expect(memory.has(FIT_KEY)).toBe(false);
  });

  it('edits with the captured camera once a view was captured', async () => {
    await store.save(SKETCH);
    await store.capture(CAMERA);
    expect(api.capture).toHaveBeenCalledWith('g1', CAMERA);
    expect(store.contour()).toBe(bitmap);
    expect(store.editing()).toBe(true);

    await store.save('data:image/png;base64,EDIT');
    // CAMERA looks from +x, the side: the edit holds the front the first sketch drew.
    expect(api.editGarment).toHaveBeenCalledWith('g1', 'data:image/png;base64,EDIT', CAMERA, [
      TRAINING_FRONT,
    ]);
    expect(api.createGarment).toHaveBeenCalledTimes(1);
    expect(store.garment()?.version).toBe(2);
    expect(store.mesh()?.frame).toBe(false);
  });

  it('holds nothing when the captured view is not the side', async () => {
    await store.save(SKETCH);
    const turned = { ...CAMERA, position: [2, 0, 1] } as CameraJson;
    await store.capture(turned);
    await store.save('data:image/png;base64,EDIT');
    expect(api.editGarment).toHaveBeenLastCalledWith(
      'g1',
      'data:image/png;base64,EDIT',
      turned,
      undefined,
    );
  });

  it('says what an edit did, and that a garment nothing fitted better was kept', async () => {
    api.editGarment
      .mockReturnValueOnce(of(edited({})))
      .mockReturnValueOnce(of(edited({ changed: false })));
    await store.save(SKETCH);
    expect(store.notice()).toBeNull();
    await store.capture(CAMERA);
    await store.save(SKETCH);
    expect(store.notice()).toContain('4.6 px');
    expect(store.notice()).toContain('12.3 px');
    await store.save(SKETCH);
    expect(store.notice()).toContain('unchanged');
    store.dismissNotice();
    expect(store.notice()).toBeNull();
  });

  it("takes what an edit did off the screen after a while, a second edit's words afresh", async () => {
    vi.useFakeTimers();
    api.editGarment.mockReturnValue(of(edited({})));
    await store.save(SKETCH);
    await store.capture(CAMERA);
    await store.save(SKETCH);
    vi.advanceTimersByTime(NOTICE_MS - 1000);
    expect(store.notice()).toContain('4.6 px');
    await store.save(SKETCH); // the next edit's words get their own time
    vi.advanceTimersByTime(NOTICE_MS - 1000);
    expect(store.notice()).toContain('4.6 px');
    vi.advanceTimersByTime(1000);
    expect(store.notice()).toBeNull();
  });

  it('says when a side edit went only part of the way to keep the front as drawn', async () => {
    const unchanged = { before: 12.3, after: 12.3, rounds: [] };
    api.editGarment
      .mockReturnValueOnce(of(edited({ held: { moved_px: 1.9, limited: true } })))
      .mockReturnValueOnce(of(edited({ held: { moved_px: 1.2, limited: false } })))
      .mockReturnValueOnce(
        of(
          edited({
            changed: false,
            chamfer_2d_px: unchanged,
            held: { moved_px: 0, limited: true },
          }),
        ),
      );
    await store.save(SKETCH);
    await store.capture(CAMERA);
    await store.save(SKETCH);
    expect(store.notice()).toContain('4.6 px');
    expect(store.notice()).toContain('only part of the way');
    await store.save(SKETCH);
    expect(store.notice()).toContain('4.6 px');
    expect(store.notice()).not.toContain('part of the way');
    await store.save(SKETCH);
    expect(store.notice()).toContain('unchanged');
    expect(store.notice()).toContain('changing the front you drew');
  });

  it('generates a new garment again after Start a new garment', async () => {
    await store.save(SKETCH);
    await store.capture(CAMERA);
    store.startNew();
    expect(store.editing()).toBe(false);
    await store.save(SKETCH);
    expect(api.createGarment).toHaveBeenCalledTimes(2);
    expect(api.editGarment).not.toHaveBeenCalled();
  });

  it('says what failed and keeps the garment and the captured view', async () => {
    await store.save(SKETCH);
    await store.capture(CAMERA);
    const mesh = store.mesh();
    api.editGarment.mockReturnValue(
      throwError(() => new ApiError('The sketch is blank.', 422, 'blank_sketch')),
    );
    await store.save(SKETCH);
    expect(store.error()).toBe('Editing the garment failed. The sketch is blank.');
    expect(store.mesh()).toBe(mesh);
    expect(store.editing()).toBe(true);
    expect(store.busy()).toBe(false);
    store.dismissError();
    expect(store.error()).toBeNull();
  });

  it('counts the seconds of the running task and runs one task at a time', async () => {
    vi.useFakeTimers();
    const reply = new Subject<GarmentVersion>();
    api.createGarment.mockReturnValue(reply);
    const saving = store.save(SKETCH);
    expect(store.task()?.label).toBe('Generating the garment');
    await vi.advanceTimersByTimeAsync(1500);
    expect(store.elapsed()).toBeCloseTo(1.5, 1);

    await store.save(SKETCH);
    expect(api.createGarment).toHaveBeenCalledTimes(1);

    reply.next(version(1));
    reply.complete();
    await saving;
    expect(store.task()).toBeNull();
    expect(store.elapsed()).toBe(0);
  });

  it('does nothing for Capture, Reset and Save Model before there is a garment', async () => {
    await store.capture(CAMERA);
    await store.reset();
    await store.download('obj');
    expect(api.capture).not.toHaveBeenCalled();
    expect(api.reset).not.toHaveBeenCalled();
    expect(api.meshFile).not.toHaveBeenCalled();
  });

  it('resets to the first version without moving the camera', async () => {
    await store.save(SKETCH);
    await store.capture(CAMERA);
    await store.save(SKETCH);
    await store.reset();
    expect(api.reset).toHaveBeenCalledWith('g1', 1);
    expect(store.garment()?.version).toBe(1);
    expect(store.mesh()?.frame).toBe(false);
  });

  it('steps back and on through the versions, each made current on the server', async () => {
    await store.save(SKETCH);
    expect([store.versions(), store.hasPrevious(), store.hasNext()]).toEqual([1, false, false]);
    await store.capture(CAMERA);
    api.editGarment.mockReturnValueOnce(of(version(2))).mockReturnValueOnce(of(version(3)));
    await store.save(SKETCH);
    await store.save(SKETCH);
    expect([store.versions(), store.hasPrevious(), store.hasNext()]).toEqual([3, true, false]);

    await store.previous();
    expect(api.reset).toHaveBeenLastCalledWith('g1', 2);
    expect(store.garment()?.version).toBe(2);
    expect(store.mesh()?.frame).toBe(false);
    expect([store.versions(), store.hasPrevious(), store.hasNext()]).toEqual([3, true, true]);
    await store.previous();
    await store.previous(); // nothing before version 1
    expect(api.reset).toHaveBeenCalledTimes(2);
    expect(store.garment()?.version).toBe(1);
    await store.next();
    expect(api.reset).toHaveBeenLastCalledWith('g1', 2);

    // An edit of version 2 is the newest version, 4; the history is kept.
    api.editGarment.mockReturnValueOnce(of(version(4)));
    await store.save(SKETCH);
    expect([store.versions(), store.hasNext()]).toEqual([4, false]);
    await store.next();
    expect(api.reset).toHaveBeenCalledTimes(3);
    expect(store.editing()).toBe(true);
  });

  it('counts the versions of each new garment afresh', async () => {
    await store.save(SKETCH);
    await store.capture(CAMERA);
    await store.save(SKETCH);
    expect(store.versions()).toBe(2);
    store.startNew();
    api.createGarment.mockReturnValueOnce(of({ ...version(1), id: 'g2' }));
    await store.save(SKETCH);
    expect([store.versions(), store.hasNext()]).toEqual([1, false]);
  });

  it('remembers the garment on show and opens it again after a reload', async () => {
    await store.restore();
    expect(api.garment).not.toHaveBeenCalled(); // nothing remembered yet
    await store.save(SKETCH);
    expect(memory.get(GARMENT_KEY)).toBe('g1');

    const reloaded = pageStore(); // the page reloads; the browser's storage stays
    expect(reloaded.garment()).toBeNull();
    await reloaded.restore();
    expect(api.garment).toHaveBeenCalledWith('g1');
    expect(reloaded.garment()).toEqual(version(2)); // the current version, of 3
    expect(reloaded.mesh()?.frame).toBe(true);
    expect([reloaded.versions(), reloaded.hasPrevious(), reloaded.hasNext()]).toEqual([
      3,
      true,
      true,
    ]);
    expect(reloaded.editing()).toBe(false);
    await reloaded.restore(); // once a garment is on show, nothing more
    expect(api.garment).toHaveBeenCalledTimes(1);
  });

  it('remembers the captured view, so Save after a reload still edits from it', async () => {
    await store.save(SKETCH);
    await store.capture(CAMERA);
    expect(JSON.parse(memory.get(VIEW_KEY)!)).toEqual(CAMERA);

    const reloaded = pageStore();
    await reloaded.restore();
    expect(reloaded.editing()).toBe(true);
    await reloaded.save('data:image/png;base64,EDIT');
    expect(api.editGarment).toHaveBeenLastCalledWith('g1', 'data:image/png;base64,EDIT', CAMERA, [
      TRAINING_FRONT,
    ]);
    reloaded.startNew();
    expect(memory.has(VIEW_KEY)).toBe(false);
    expect(memory.get(GARMENT_KEY)).toBe('g1');
  });

  it('lists the garments made in this browser and opens each again', async () => {
    expect(store.made()).toEqual([]);
    await store.save(SKETCH);
    await store.capture(CAMERA);
    await store.save(SKETCH); // an edit is not a new garment
    store.startNew();
    const second = { ...version(1), id: 'g2', created: '2026-12-25T11:00:00Z' };
    api.createGarment.mockReturnValueOnce(of(second));
    await store.save(SKETCH);
    expect(store.made()).toEqual([
      { id: 'g1', created: version(1).created, name: null },
      { id: 'g2', created: second.created, name: null },
    ]);
    expect(JSON.parse(memory.get(GARMENTS_KEY)!)).toEqual(store.made());
    await store.capture(CAMERA);

    await store.open('g1');
    expect(api.garment).toHaveBeenCalledWith('g1');
    expect(store.garment()).toEqual(version(2)); // its current version
    expect(store.mesh()?.frame).toBe(true);
    expect(store.versions()).toBe(3);
    expect(store.editing()).toBe(false); // the view was captured of the other garment
    expect(memory.get(GARMENT_KEY)).toBe('g1');
    await store.open('g1'); // on show already
    expect(api.garment).toHaveBeenCalledTimes(1);
  });

  it('takes a garment the server lost off the list and says so', async () => {
    await store.save(SKETCH);
    memory.set(
      GARMENTS_KEY,
      JSON.stringify([{ id: 'gone', created: '2026-01-01T00:00:00Z' }, ...store.made()]),
    );
    const reloaded = pageStore();
    await reloaded.restore();
    expect(reloaded.made().map((g) => g.id)).toEqual(['gone', 'g1']);
    api.garment.mockReturnValueOnce(
      throwError(() => new ApiError("No garment 'gone'.", 404, 'not_found')),
    );
    const shown = reloaded.mesh();
    await reloaded.open('gone');
    expect(reloaded.error()).toBe(
      'Opening the garment failed. It is no longer on the server, so it was taken off your garments.',
    );
    expect(reloaded.mesh()).toBe(shown);
    expect(reloaded.made().map((g) => g.id)).toEqual(['g1']);
    expect(JSON.parse(memory.get(GARMENTS_KEY)!).map((g: { id: string }) => g.id)).toEqual(['g1']);
  });

  it('deletes the garment on show: off the server, off the list, off the screen', async () => {
    await store.save(SKETCH);
    await store.capture(CAMERA);
    store.startNew();
    const second = { ...version(1), id: 'g2', created: '2026-12-25T11:00:00Z' };
    api.createGarment.mockReturnValueOnce(of(second));
    await store.save(SKETCH);
    await store.capture(CAMERA);

    await store.deleteGarment();
    expect(api.deleteGarment).toHaveBeenCalledWith('g2');
    expect(store.garment()).toBeNull();
    expect(store.mesh()).toBeNull();
    expect([store.versions(), store.editing()]).toEqual([0, false]);
    expect(store.made().map((g) => g.id)).toEqual(['g1']);
    expect(memory.has(GARMENT_KEY)).toBe(false);
    expect(memory.has(VIEW_KEY)).toBe(false);
    await store.deleteGarment(); // nothing on show: nothing to delete
    expect(api.deleteGarment).toHaveBeenCalledTimes(1);

    // Deleted elsewhere already: it goes all the same. A server that cannot be reached keeps it.
    await store.open('g1');
    api.deleteGarment.mockReturnValueOnce(
      throwError(() => new ApiError("No garment 'g1'.", 404, 'not_found')),
    );
    await store.deleteGarment();
    expect(store.garment()).toBeNull();
    expect(store.error()).toBeNull();
    expect(store.made()).toEqual([]);
    await store.save(SKETCH);
    api.deleteGarment.mockReturnValueOnce(
      throwError(() => new ApiError('The server cannot be reached.', 0, 'network')),
    );
    await store.deleteGarment();
    expect(store.error()).toBe('Deleting the garment failed. The server cannot be reached.');
    expect(store.garment()?.id).toBe('g1');
    expect(store.made().map((g) => g.id)).toEqual(['g1']);
  });

  it('forgets a remembered garment the server no longer has, and says why it cannot open one', async () => {
    memory.set(GARMENT_KEY, 'gone');
    api.garment.mockReturnValueOnce(
      throwError(() => new ApiError("No garment 'gone'.", 404, 'not_found')),
    );
    await store.restore();
    expect(memory.has(GARMENT_KEY)).toBe(false);
    expect(store.garment()).toBeNull();
    expect(store.error()).toBeNull();

    memory.set(GARMENT_KEY, 'g1');
    api.garment.mockReturnValueOnce(
      throwError(() => new ApiError('The server cannot be reached.', 0, 'network')),
    );
    await store.restore();
    expect(store.error()).toBe('Opening your last garment failed. The server cannot be reached.');
    expect(memory.get(GARMENT_KEY)).toBe('g1');
  });

  it('downloads the mesh of the version on show under its name', async () => {
    const click = vi.spyOn(HTMLAnchorElement.prototype, 'click').mockImplementation(() => {});
    vi.stubGlobal('URL', { createObjectURL: vi.fn(() => 'blob:mesh'), revokeObjectURL: vi.fn() });
    await store.save(SKETCH);
    await store.download('obj');
    expect(api.meshFile).toHaveBeenLastCalledWith(version(1).files.obj);
    const link = click.mock.contexts[0] as HTMLAnchorElement;
    expect(link.download).toBe('garment-g1-v1.obj');
    expect(link.getAttribute('href')).toBe('blob:mesh');
    click.mockRestore();
  });

  it('names the garment on show: the list, a reload and the downloads go by the name', async () => {
    const click = vi.spyOn(HTMLAnchorElement.prototype, 'click').mockImplementation(() => {});
    vi.stubGlobal('URL', { createObjectURL: vi.fn(() => 'blob:mesh'), revokeObjectURL: vi.fn() });
    await store.rename('Summer dress'); // nothing on show: nothing to name
    expect(api.renameGarment).not.toHaveBeenCalled();
    await store.save(SKETCH);
    expect(store.name()).toBeNull();
    await store.rename('  Summer dress: 2/3 ');
    expect(api.renameGarment).toHaveBeenCalledWith('g1', 'Summer dress: 2/3');
    expect(store.name()).toBe('Summer dress: 2/3');
    expect(store.made()).toEqual([
      { id: 'g1', created: version(1).created, name: 'Summer dress: 2/3' },
    ]);
    await store.download('glb');
    expect((click.mock.contexts[0] as HTMLAnchorElement).download).toBe('Summer dress- 2-3-v1.glb');
    store.saveImage(new Blob(['png'], { type: 'image/png' })); // a picture of the view
    expect((click.mock.contexts[1] as HTMLAnchorElement).download).toBe('Summer dress- 2-3-v1.png');
    await store.rename('Summer dress: 2/3'); // unchanged: the server is not asked
    expect(api.renameGarment).toHaveBeenCalledTimes(1);

    // Renamed elsewhere (another tab): opening it again lists the server's name.
    api.garment.mockReturnValueOnce(
      of({ ...(await firstValueFrom(api.garment())), name: 'Winter dress' }),
    );
    const reloaded = pageStore();
    expect(reloaded.made()[0].name).toBe('Summer dress: 2/3'); // remembered
    await reloaded.restore();
    expect(reloaded.name()).toBe('Winter dress');
    expect(JSON.parse(memory.get(GARMENTS_KEY)!)[0].name).toBe('Winter dress');

    api.renameGarment.mockReturnValueOnce(
      throwError(() => new ApiError('A name must not hold control characters.', 400, 'bad')),
    );
    await reloaded.rename('bad\u0007');
    expect(reloaded.error()).toBe(
      'Renaming the garment failed. A name must not hold control characters.',
    );
    expect(reloaded.name()).toBe('Winter dress');
    await reloaded.rename('   '); // blank: the name is removed
    expect(api.renameGarment).toHaveBeenLastCalledWith('g1', null);
    expect(reloaded.name()).toBeNull();
    click.mockRestore();
  });

  it('names a garment while another action runs, so neither is lost', async () => {
    await store.save(SKETCH);
    const edit = new Subject<GarmentVersion>();
    api.editGarment.mockReturnValueOnce(edit);
    await store.capture(CAMERA);
    const saving = store.save(SKETCH);
    expect(store.busy()).toBe(true);
    await store.rename('Tee');
    expect(store.name()).toBe('Tee');
    edit.next(version(2));
    edit.complete();
    await saving;
    expect(store.garment()?.version).toBe(2);
    expect(store.name()).toBe('Tee');
  });

  it('puts an example sketch on the Sketch Pad at its size, for Save to generate from', async () => {
    await store.startFromExample('examples/skirt.png');
    expect(api.meshFile).toHaveBeenCalledWith('examples/skirt.png');
    expect(createImageBitmap).toHaveBeenCalledWith(expect.any(Blob), {
      resizeWidth: 512,
      resizeHeight: 512,
      resizeQuality: 'high',
    });
    expect(store.contour()).toBe(bitmap);
    expect(store.editing()).toBe(false);
    await store.save(SKETCH);
    expect(api.createGarment).toHaveBeenCalledTimes(1);

    await store.capture(CAMERA); // an example chosen while editing: Save generates again
    expect(store.editing()).toBe(true);
    api.meshFile.mockReturnValueOnce(
      throwError(() => new ApiError('The server cannot be reached.', 0, 'network')),
    );
    await store.startFromExample('examples/skirt.png');
    expect(store.error()).toBe('Opening the example failed. The server cannot be reached.');
    expect(store.editing()).toBe(true); // a failure changes nothing
    await store.startFromExample('examples/skirt.png');
    expect(store.editing()).toBe(false);
  });

  it('keeps the list of versions and goes to the one chosen', async () => {
    await store.save(SKETCH);
    expect(store.history()).toEqual([{ version: 1, source: 'sketch' }]);
    await store.capture(CAMERA);
    api.editGarment.mockReturnValueOnce(of({ ...version(2), parent: 1 }));
    await store.save(SKETCH);
    expect(store.history()).toEqual([
      { version: 1, source: 'sketch' },
      { version: 2, source: 'edit', parent: 1 },
    ]);
    await store.goToVersion(1);
    expect(api.reset).toHaveBeenLastCalledWith('g1', 1);
    expect(store.garment()?.version).toBe(1);
    expect(store.history()).toHaveLength(2); // going back keeps every version
    await store.goToVersion(1); // on show already
    await store.goToVersion(7); // no such version
    expect(api.reset).toHaveBeenCalledTimes(1);

    store.startNew();
    api.createGarment.mockReturnValueOnce(of({ ...version(1), id: 'g2' }));
    await store.save(SKETCH); // another garment: its own list
    expect(store.history()).toEqual([{ version: 1, source: 'sketch' }]);
    await store.open('g1'); // the server's list
    expect(store.history().map((v) => v.version)).toEqual([1, 2, 3]);
    expect(store.versions()).toBe(3);
  });
});
