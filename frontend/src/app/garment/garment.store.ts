import { Injectable, computed, effect, inject, signal } from '@angular/core';
import { firstValueFrom } from 'rxjs';

import { ApiError, describeError } from '../core/api-error';
import { CameraJson, GarmentVersion, MeshFormat, VersionEntry } from '../core/api.models';
import { ApiService } from '../core/api.service';
import {
  APP_MEMORY,
  FIT_KEY,
  GARMENTS_KEY,
  GARMENT_KEY,
  MAX_MADE,
  MadeGarment,
  VIEW_KEY,
  recall,
  recallJson,
  recallMade,
  remember,
} from '../core/memory';
import { meshFileName, saveFile } from '../core/save-file';
import { TRAINING_FRONT, facesView } from '../core/views';

/** The GLB of the version on show; `frame` asks the viewer to frame it with the camera. */
export interface ShownMesh {
  readonly version: GarmentVersion;
  readonly glb: ArrayBuffer;
  readonly frame: boolean;
}

interface Task {
  readonly label: string;
  readonly started: number;
}

const TICK_MS = 100;

/** The side of an example's page on the Sketch Pad (pixels): a blank page's. */
const EXAMPLE_SIZE = 512;

/** How long what an edit did stays on show (it sits over the Model Viewer's foot, where the
 * version line is): long enough to read twice. Any new action clears it sooner. */
export const NOTICE_MS = 12_000;

/**
 * The garment being made and everything the server is asked about it. One action runs at a
 * time; while it runs, `task` names it and `elapsed` counts its seconds. A failed action leaves
 * the garment, the Sketch Pad and the captured view as they were and sets `error`.
 */
@Injectable({ providedIn: 'root' })
export class GarmentStore {
  private readonly api = inject(ApiService);
  private readonly memory = inject(APP_MEMORY);
  private readonly now = signal(Date.now());
  private ticker: ReturnType<typeof setInterval> | undefined;
  private noticeTimer: ReturnType<typeof setTimeout> | undefined;

  private readonly shownMesh = signal<ShownMesh | null>(null);
  private readonly capturedContour = signal<ImageBitmap | null>(null);
  private readonly editView = signal<CameraJson | null>(null);
  private readonly running = signal<Task | null>(null);
  private readonly failure = signal<string | null>(null);
  private readonly remark = signal<string | null>(null);
  private readonly entries = signal<readonly VersionEntry[]>([]);
  private readonly madeHere = signal<readonly MadeGarment[]>(recallMade(this.memory));

  /** The version on show, with its mesh. */
  readonly mesh = this.shownMesh.asReadonly();
  readonly garment = computed(() => this.shownMesh()?.version ?? null);
  /** The garments made in this browser, oldest first ("Your garments"). */
  readonly made = this.madeHere.asReadonly();
  /** The name of the garment on show, as the server last gave it (null: none). */
  readonly name = computed(() => {
    const garment = this.garment();
    if (!garment) return null;
    const made = this.madeHere().find((g) => g.id === garment.id);
    return (made ? made.name : garment.name) ?? null;
  });
  /** The versions of the garment on show, oldest first (each with how it was made). */
  readonly history = this.entries.asReadonly();
  /** How many versions the garment on show has (its newest version's number; 0: none). */
  readonly versions = computed(() => Math.max(0, ...this.entries().map((v) => v.version)));
  /** Whether there is an earlier version to step back to, or a later one to step on to. */
  readonly hasPrevious = computed(() => (this.garment()?.version ?? 1) > 1);
  readonly hasNext = computed(() => {
    const garment = this.garment();
    return garment !== null && garment.version < this.versions();
  });
  /** The latest page for the Sketch Pad, which takes each new one: a captured view as a
   * contour sketch (Save then edits from its camera), or an example sketch (Save generates). */
  readonly contour = this.capturedContour.asReadonly();
  /** Whether Save edits the garment (after a Capture) rather than generating a new one. */
  readonly editing = computed(() => this.editView() !== null && this.garment() !== null);
  readonly task = this.running.asReadonly();
  readonly busy = computed(() => this.running() !== null);
  /** Seconds the running task has taken so far (0 when idle). */
  readonly elapsed = computed(() => {
    const task = this.running();
    return task ? Math.max(0, this.now() - task.started) / 1000 : 0;
  });
  /** What went wrong last, in plain words (the action, then why); cleared by a dismissal and
   * whenever an action starts. */
  readonly error = this.failure.asReadonly();
  /** What the last edit did, in plain words; cleared whenever an action starts. */
  readonly notice = this.remark.asReadonly();
  /** Whether a new garment's code is also fitted to the drawing's lines after it is generated
   * (a few seconds more); the Sketch Pad's "Follow my lines" box, remembered across reloads.
   * Off at first: every garment's
   * outline already follows the drawing (the server's silhouette warp), and on clean sketches
   * the plain garments lie closer to the truth than fitted ones (models/MODEL_CARD.md). */
  readonly fitToLines = signal(recall(this.memory, FIT_KEY) === 'true');

  constructor() {
    // Follow my lines stays as the person set it across reloads.
    effect(() => remember(this.memory, FIT_KEY, this.fitToLines() ? 'true' : null));
  }

  /** Save of the Sketch Pad: generates a garment, or after a Capture edits it from that view.
   * A view captured from the side (the viewer's Side button) holds the front the person drew,
   * as `generate` with a side view does (models/MODEL_CARD.md, session 45). */
  save(sketch: string): Promise<void> {
    const garment = this.garment();
    const camera = this.editView();
    if (garment && camera) {
      const hold = facesView(camera, 'side') ? [TRAINING_FRONT] : undefined;
      return this.run('Editing the garment', async () => {
        const version = await firstValueFrom(
          this.api.editGarment(garment.id, sketch, camera, hold),
        );
        await this.show(version, false);
        this.tell(editNotice(version));
      });
    }
    const fit = this.fitToLines();
    const label = fit ? 'Generating and fitting the garment' : 'Generating the garment';
    return this.run(label, async () => {
      const created = await firstValueFrom(this.api.createGarment(sketch, fit));
      await this.show(created, true);
      this.setEditView(null); // one remembered from a garment a reload could not open
      this.addMade({ id: created.id, created: created.created, name: created.name });
    });
  }

  /** Renders the garment from `camera` as a contour sketch and makes Save edit from that view. */
  capture(camera: CameraJson): Promise<void> {
    const garment = this.garment();
    if (!garment) return Promise.resolve();
    return this.run('Capturing the view', async () => {
      const png = await firstValueFrom(this.api.capture(garment.id, camera));
      this.capturedContour.set(await createImageBitmap(png));
      this.setEditView(camera);
    });
  }

  /** Puts the example sketch at `url` on the Sketch Pad as a page of its own (undoable), at
   * the pad's size; the next Save generates a garment from it (or from what is drawn over). */
  startFromExample(url: string): Promise<void> {
    return this.run('Opening the example', async () => {
      const png = await firstValueFrom(this.api.meshFile(url));
      const size = { resizeWidth: EXAMPLE_SIZE, resizeHeight: EXAMPLE_SIZE };
      this.capturedContour.set(await createImageBitmap(png, { ...size, resizeQuality: 'high' }));
      this.setEditView(null);
    });
  }

  /** Makes version `number` of the garment on show current (the versions list): the next
   * edit starts from it and is stored as a new version. */
  goToVersion(number: number): Promise<void> {
    const garment = this.garment();
    if (!garment || garment.version === number) return Promise.resolve();
    if (!this.entries().some((v) => v.version === number)) return Promise.resolve();
    return this.goTo(number, `Going to version ${number}`);
  }

  /** Back to the garment generated from the first sketch. */
  reset(): Promise<void> {
    return this.goTo(1, 'Resetting the garment');
  }

  /** Steps back to the version before the one on show (versions are numbered in the order
   * they were made); the next edit starts from it and is stored as a new version. */
  previous(): Promise<void> {
    const garment = this.garment();
    if (!garment || !this.hasPrevious()) return Promise.resolve();
    return this.goTo(garment.version - 1, `Going back to version ${garment.version - 1}`);
  }

  /** Steps on to the version after the one on show. */
  next(): Promise<void> {
    const garment = this.garment();
    if (!garment || !this.hasNext()) return Promise.resolve();
    return this.goTo(garment.version + 1, `Going on to version ${garment.version + 1}`);
  }

  /** Shows the garment the page showed before it was reloaded (the browser remembers its id;
   * the server keeps the garment), at its current version, framed, and makes Save edit from
   * the view captured before the reload, if any. A garment the server no longer has is
   * forgotten quietly. */
  restore(): Promise<void> {
    const id = recall(this.memory, GARMENT_KEY);
    if (!id || this.garment()) return Promise.resolve();
    const view = recallJson<CameraJson>(this.memory, VIEW_KEY);
    return this.run('Opening your last garment', async () => {
      if (!(await this.load(id))) return;
      // A view captured before the reload: Save edits from it, as the Sketch Pad shows it.
      this.setEditView(view);
    });
  }

  /** Shows another garment made in this browser ("Your garments"), at its current version,
   * framed; the next Save generates a new garment, or edits this one after a Capture. */
  open(id: string): Promise<void> {
    if (this.garment()?.id === id) return Promise.resolve();
    return this.run('Opening the garment', async () => {
      if (!(await this.load(id))) {
        const gone = 'It is no longer on the server, so it was taken off your garments.';
        throw new ApiError(gone, 404, 'not_found');
      }
      this.setEditView(null); // a view captured of the other garment
    });
  }

  /** Downloads the mesh of the version on show, named after the garment. */
  download(format: MeshFormat): Promise<void> {
    const garment = this.garment();
    if (!garment) return Promise.resolve();
    return this.run('Preparing the download', async () => {
      const file = await firstValueFrom(this.api.meshFile(garment.files[format]));
      saveFile(file, meshFileName({ id: garment.id, name: this.name() }, garment.version, format));
    });
  }

  /** Downloads a picture of the view on screen (a PNG the viewer drew), named as the
   * garment's mesh files are. */
  saveImage(png: Blob): void {
    const garment = this.garment();
    if (garment)
      saveFile(png, meshFileName({ id: garment.id, name: this.name() }, garment.version, 'png'));
  }

  /** Names the garment on show (an empty or blank name removes its name); "Your garments"
   * and its downloads then go by it. It runs beside any other action (a name touches no mesh,
   * and a Save pressed as the name field closes must not be lost); a name the server refuses
   * leaves the old one and says why. */
  async rename(name: string): Promise<void> {
    const garment = this.garment();
    const wanted = name.trim() || null;
    if (!garment || wanted === this.name()) return;
    try {
      const info = await firstValueFrom(this.api.renameGarment(garment.id, wanted));
      this.addMade({ id: info.id, created: info.created, name: info.name });
    } catch (error) {
      this.failure.set(`Renaming the garment failed. ${describeError(error)}`);
    }
  }

  /** Deletes the garment on show from the server, with all its versions, and takes it off
   * "Your garments"; the viewer is then empty and the next Save generates a new garment. */
  deleteGarment(): Promise<void> {
    const garment = this.garment();
    if (!garment) return Promise.resolve();
    return this.run('Deleting the garment', async () => {
      try {
        await firstValueFrom(this.api.deleteGarment(garment.id));
      } catch (error) {
        if (!(error instanceof ApiError && error.status === 404)) throw error;
      }
      this.forget(garment.id);
      this.shownMesh.set(null);
      this.entries.set([]);
      this.setEditView(null);
    });
  }

  /** Leaves editing: the next Save generates a new garment. */
  startNew(): void {
    this.setEditView(null);
  }

  dismissError(): void {
    this.failure.set(null);
  }

  dismissNotice(): void {
    this.tell(null);
  }

  /** Shows garment `id` at its current version, framed; false (and forgets the garment) when
   * the server no longer has it. */
  private async load(id: string): Promise<boolean> {
    let info;
    try {
      info = await firstValueFrom(this.api.garment(id));
    } catch (error) {
      if (error instanceof ApiError && error.status === 404) {
        this.forget(id);
        return false;
      }
      throw error;
    }
    const current = info.versions.find((v) => v.version === info.current_version);
    if (!current) return false;
    await this.show({ ...current, id: info.id, name: info.name }, true);
    this.entries.set(info.versions.map(entryOf));
    // Listed with the name the server has now (it may have been renamed elsewhere).
    this.addMade({ id: info.id, created: info.created, name: info.name });
    return true;
  }

  private addMade(garment: MadeGarment): void {
    const list = [...this.madeHere().filter((g) => g.id !== garment.id), garment]
      .sort((a, b) => a.created.localeCompare(b.created))
      .slice(-MAX_MADE);
    this.madeHere.set(list);
    remember(this.memory, GARMENTS_KEY, JSON.stringify(list));
  }

  private forget(id: string): void {
    if (recall(this.memory, GARMENT_KEY) === id) {
      remember(this.memory, GARMENT_KEY, null);
      remember(this.memory, VIEW_KEY, null);
    }
    const list = this.madeHere().filter((g) => g.id !== id);
    this.madeHere.set(list);
    remember(this.memory, GARMENTS_KEY, list.length ? JSON.stringify(list) : null);
  }

  private goTo(number: number, label: string): Promise<void> {
    const garment = this.garment();
    if (!garment) return Promise.resolve();
    return this.run(label, async () => {
      await this.show(await firstValueFrom(this.api.reset(garment.id, number)), false);
    });
  }

  private async show(version: GarmentVersion, frame: boolean): Promise<void> {
    const glb = await (await firstValueFrom(this.api.meshFile(version.files.glb))).arrayBuffer();
    const same = this.garment()?.id === version.id;
    this.shownMesh.set({ version, glb, frame });
    const known = same && this.entries().some((v) => v.version === version.version);
    if (!known) this.entries.set([...(same ? this.entries() : []), entryOf(version)]);
    remember(this.memory, GARMENT_KEY, version.id);
  }

  /** Shows what an edit did, for ``NOTICE_MS``. */
  private tell(message: string | null): void {
    clearTimeout(this.noticeTimer);
    this.remark.set(message);
    if (message !== null) {
      this.noticeTimer = setTimeout(() => this.remark.set(null), NOTICE_MS);
    }
  }

  /** The view Save edits from, remembered with it for a reload. */
  private setEditView(view: CameraJson | null): void {
    this.editView.set(view);
    remember(this.memory, VIEW_KEY, view && JSON.stringify(view));
  }

  private async run(label: string, work: () => Promise<void>): Promise<void> {
    if (this.running()) return;
    this.failure.set(null);
    this.tell(null);
    this.now.set(Date.now());
    this.running.set({ label, started: this.now() });
    this.ticker = setInterval(() => this.now.set(Date.now()), TICK_MS);
    try {
      await work();
    } catch (error) {
      this.failure.set(`${label} failed. ${describeError(error)}`);
    } finally {
      clearInterval(this.ticker);
      this.running.set(null);
    }
  }
}

/** What an edit's answer says, for the person who drew it. */
export function editNotice(version: GarmentVersion): string | null {
  const report = version.edit;
  if (!report) return null;
  const { before, after } = report.chamfer_2d_px;
  const limited = report.held?.limited
    ? ' Following them closer would have changed the front you drew, so the garment went only ' +
      'part of the way: draw the side in proportion and upright to get closer.'
    : '';
  if (!report.changed) {
    return report.held?.limited
      ? 'Your new lines could not be followed without changing the front you drew, so the ' +
          'garment is unchanged. Draw the side in proportion and upright.'
      : 'Nothing fitted your new lines better than the garment as it was, so it is unchanged. ' +
          'Try redrawing more of the contour, or a clearer change.';
  }
  return (
    `Edited: the contour now keeps within ${after.toFixed(1)} px of your lines on average ` +
    `(it was ${before.toFixed(1)} px).${limited}`
  );
}

/** A version's entry in the list of versions. */
function entryOf(version: VersionEntry): VersionEntry {
  const { version: number, source, parent } = version;
  return parent === undefined ? { version: number, source } : { version: number, source, parent };
}
