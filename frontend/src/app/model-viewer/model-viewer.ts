import { DecimalPipe } from '@angular/common';
import {
  ChangeDetectionStrategy,
  Component,
  DestroyRef,
  ElementRef,
  afterNextRender,
  computed,
  effect,
  inject,
  input,
  output,
  signal,
  untracked,
  viewChild,
} from '@angular/core';

import { CameraJson, GarmentVersion, MeshFormat, VersionEntry } from '../core/api.models';
import { EXAMPLES, Example, exampleUrl } from '../core/examples';
import { Shortcut, findShortcut } from '../core/shortcuts';
import { NamedView, VIEW_KEYS } from '../core/views';
import { ShownMesh } from '../garment/garment.store';
import { VIEWER_SCENE, ViewerScene } from './viewer-scene';

type ViewerCommand = 'capture' | 'saveModel';

const SHORTCUTS: readonly Shortcut<ViewerCommand>[] = [
  { key: 'c', command: 'capture' },
  { key: 's', ctrl: true, command: 'saveModel' },
];

/** The views a garment is drawn from, with their buttons' labels and keys (on the canvas). */
const VIEWS: readonly { name: NamedView; label: string; key: string; title: string }[] = [
  { name: 'front', label: 'Front', key: VIEW_KEYS.front, title: `Front view (${VIEW_KEYS.front})` },
  {
    name: 'side',
    label: 'Side',
    key: VIEW_KEYS.side,
    title: `Side view (${VIEW_KEYS.side}): capture it and redraw the side outline to set the depth`,
  },
];

/** What Save Model saves: the mesh in a file format, or a picture of the view on screen. */
type SaveFormat = MeshFormat | 'png';

const FORMATS: readonly { value: SaveFormat; label: string }[] = [
  { value: 'obj', label: 'OBJ' },
  { value: 'glb', label: 'GLB' },
  { value: 'png', label: 'PNG image' },
];

/** The right half of the app: the garment in 3D, with Front and Side views, Capture, the
 * versions (back, on, Reset) and Save Model. */
@Component({
  selector: 'app-model-viewer',
  imports: [DecimalPipe],
  templateUrl: './model-viewer.html',
  styleUrl: './model-viewer.css',
  changeDetection: ChangeDetectionStrategy.OnPush,
  host: { '(document:keydown)': 'onShortcut($event)' },
})
export class ModelViewer {
  /** The garment version to show, with its GLB. */
  readonly mesh = input<ShownMesh | null>(null);
  /** What the server is doing, if anything, and for how many seconds so far. */
  readonly task = input<string | null>(null);
  readonly elapsed = input(0);
  /** The garment's versions, oldest first (the footer lists them to choose from). */
  readonly history = input<readonly VersionEntry[]>([]);
  /** How many versions the garment has (the newest one's number). */
  protected readonly versions = computed(() =>
    Math.max(0, ...this.history().map((v) => v.version)),
  );

  /** The camera of the view on screen, for the server to render as a sketch. */
  readonly capture = output<CameraJson>();
  /** An example sketch chosen (from the empty viewer) to start from, by its URL. */
  readonly example = output<string>();
  protected readonly examples = EXAMPLES;
  protected readonly exampleUrl = exampleUrl;
  readonly reset = output<void>();
  /** Step to the version before or after the one on show. */
  readonly previous = output<void>();
  readonly next = output<void>();
  readonly saveModel = output<MeshFormat>();
  /** A version chosen from the list, to make current. */
  readonly goTo = output<number>();
  /** A picture of the view on screen (Save Model with "PNG image"), to download. */
  readonly saveImage = output<Blob>();

  protected readonly views = VIEWS;
  protected readonly formats = FORMATS;
  protected readonly format = signal<SaveFormat>('obj');
  /** The version drawn on the canvas (the one in `mesh` once it is parsed and shown). */
  protected readonly shown = signal<GarmentVersion | null>(null);
  protected readonly problem = signal<string | null>(null);
  protected readonly ready = computed(() => this.shown() !== null && this.task() === null);
  protected readonly canReset = computed(() => this.ready() && this.shown()?.version !== 1);
  /** "Version 1 (sketch)" for the version drawn, while it is the only one. */
  protected readonly versionLabel = computed(() => {
    const shown = this.shown();
    return shown ? this.label(shown) : '';
  });
  protected readonly canGoBack = computed(() => this.ready() && (this.shown()?.version ?? 1) > 1);
  protected readonly canGoOn = computed(
    () => this.ready() && (this.shown()?.version ?? Infinity) < this.versions(),
  );

  private readonly canvas = viewChild.required<ElementRef<HTMLCanvasElement>>('canvas');
  private readonly createScene = inject(VIEWER_SCENE);
  private readonly scene = signal<ViewerScene | null>(null);

  constructor() {
    afterNextRender(() => {
      try {
        this.scene.set(this.createScene(this.canvas().nativeElement));
      } catch {
        this.problem.set('This browser cannot show 3D graphics (WebGL is not available).');
      }
    });
    effect(() => {
      const scene = this.scene();
      const mesh = this.mesh();
      if (!scene) return;
      untracked(() => (mesh ? this.display(scene, mesh) : this.empty(scene)));
    });
    inject(DestroyRef).onDestroy(() => this.scene()?.dispose());
  }

  /** Turns to a named view; any time a garment is on screen, even while the server works. */
  protected turnTo(which: NamedView): void {
    if (this.shown() !== null) this.scene()?.view(which);
  }

  protected requestCapture(): void {
    const scene = this.scene();
    if (scene && this.ready()) this.capture.emit(scene.cameraJson());
  }

  protected requestSave(): void {
    const format = this.format();
    if (!this.ready()) return;
    if (format !== 'png') {
      this.saveModel.emit(format);
      return;
    }
    this.scene()
      ?.snapshot()
      .then((png) => this.saveImage.emit(png))
      .catch(() => this.problem.set('This browser could not draw the view as a PNG image.'));
  }

  protected requestReset(): void {
    if (this.canReset()) this.reset.emit();
  }

  protected requestPrevious(): void {
    if (this.canGoBack()) this.previous.emit();
  }

  protected requestNext(): void {
    if (this.canGoOn()) this.next.emit();
  }

  /** "Version 1 (sketch)", or "Version 4 of 4 (edit of 2)" once there are several. */
  protected label(entry: VersionEntry): string {
    const of = this.versions() > 1 ? ` of ${this.versions()}` : '';
    const made = entry.parent ? `${entry.source} of ${entry.parent}` : entry.source;
    return `Version ${entry.version}${of} (${made})`;
  }

  protected chooseVersion(event: Event): void {
    const select = event.target as HTMLSelectElement;
    const number = Number(select.value);
    // The list names the version drawn until the chosen one is (if it cannot be, it stays).
    select.value = String(this.shown()?.version ?? '');
    if (this.ready() && number !== this.shown()?.version) this.goTo.emit(number);
  }

  protected chooseFormat(event: Event): void {
    this.format.set((event.target as HTMLSelectElement).value as SaveFormat);
  }

  protected onCanvasKey(event: KeyboardEvent): void {
    if (event.ctrlKey || event.metaKey || event.altKey) return;
    if (event.key === 'PageUp' || event.key === 'PageDown') {
      // The versions, as the arrows beside Reset step them.
      event.preventDefault();
      if (event.key === 'PageUp') this.requestPrevious();
      else this.requestNext();
    } else if (this.scene()?.key(event.key)) {
      event.preventDefault();
    }
  }

  protected onShortcut(event: KeyboardEvent): void {
    const command = findShortcut(event, SHORTCUTS);
    if (!command) return;
    event.preventDefault();
    if (command === 'capture') this.requestCapture();
    else this.requestSave();
  }

  /** No garment (none yet, or the one on show was deleted). */
  private empty(scene: ViewerScene): void {
    if (this.shown() === null) return;
    scene.clear();
    this.shown.set(null);
    this.problem.set(null);
  }

  private async display(scene: ViewerScene, mesh: ShownMesh): Promise<void> {
    try {
      if (await scene.show(mesh.glb, mesh.frame)) {
        this.shown.set(mesh.version);
        this.problem.set(null);
      }
    } catch (error) {
      const detail = error instanceof Error ? error.message : String(error);
      this.problem.set(`The garment could not be shown: ${detail}.`);
    }
  }
}
