import { formatDate } from '@angular/common';
import { Title } from '@angular/platform-browser';
import {
  ChangeDetectionStrategy,
  Component,
  ElementRef,
  LOCALE_ID,
  effect,
  inject,
  signal,
  viewChild,
} from '@angular/core';

import { MAX_NAME_LENGTH } from './core/api.models';
import { MadeGarment } from './core/memory';
import { GarmentStore } from './garment/garment.store';
import { ModelViewer } from './model-viewer/model-viewer';
import { SketchPad } from './sketch-pad/sketch-pad';

/** The paper's interface: the Sketch Pad on the left, the Model Viewer on the right. */
@Component({
  selector: 'app-root',
  imports: [SketchPad, ModelViewer],
  template: `
    <header class="app-head">
      <h1>Sketch2Cloth</h1>
      <p>Draw a garment, see it in 3D, turn it, capture a view and redraw it to edit.</p>
      @if (store.made().length > 0) {
        @if (renaming()) {
          <label class="made">
            Name
            <input
              #nameInput
              type="text"
              [value]="store.name() ?? ''"
              [placeholder]="shownLabel()"
              [maxLength]="maxName"
              (keydown.enter)="finishRename(nameInput.value)"
              (keydown.escape)="cancelRename()"
              (blur)="finishRename(nameInput.value)"
              title="Enter keeps the name, Escape leaves it as it was; an empty name removes it"
            />
          </label>
        } @else {
          <label class="made">
            Your garments
            <select [disabled]="store.busy()" (change)="open($event)">
              @for (made of store.made(); track made.id; let i = $index) {
                <option [value]="made.id" [selected]="made.id === store.garment()?.id">
                  {{ label(made, i) }}
                </option>
              }
            </select>
          </label>
          <button
            type="button"
            class="icon"
            [disabled]="!store.garment()"
            (click)="startRename()"
            title="Name the garment on show (its downloads take the name)"
            aria-label="Rename this garment"
          >
            <svg aria-hidden="true" viewBox="0 0 24 24">
              <path d="M4 20h4L19 9l-4-4L4 16v4zM13 7l4 4" />
            </svg>
          </button>
        }
        <button
          type="button"
          class="icon delete"
          [disabled]="store.busy() || !store.garment()"
          (click)="deleteGarment()"
          title="Delete the garment on show, with all its versions, from the server"
          aria-label="Delete this garment"
        >
          <svg aria-hidden="true" viewBox="0 0 24 24">
            <path d="M5 7h14M10 7V4h4v3M7 7l1 13h8l1-13" />
          </svg>
        </button>
      }
    </header>
    @if (store.error(); as message) {
      <div class="error" role="alert">
        <p>{{ message }}</p>
        <button type="button" (click)="store.dismissError()">Dismiss</button>
      </div>
    }
    @if (store.notice(); as message) {
      <div class="notice" role="status">
        <p>{{ message }}</p>
        <button type="button" (click)="store.dismissNotice()">Dismiss</button>
      </div>
    }
    <main class="panels">
      <app-sketch-pad
        [busy]="store.busy()"
        [editing]="store.editing()"
        [contour]="store.contour()"
        [(fit)]="store.fitToLines"
        (save)="store.save($event)"
        (startNew)="store.startNew()"
      />
      <app-model-viewer
        [mesh]="store.mesh()"
        [task]="store.task()?.label ?? null"
        [elapsed]="store.elapsed()"
        [history]="store.history()"
        (capture)="store.capture($event)"
        (example)="store.startFromExample($event)"
        (reset)="store.reset()"
        (previous)="store.previous()"
        (next)="store.next()"
        (goTo)="store.goToVersion($event)"
        (saveModel)="store.download($event)"
        (saveImage)="store.saveImage($event)"
      />
    </main>
  `,
  styleUrl: './app.css',
  changeDetection: ChangeDetectionStrategy.OnPush,
})
export class App {
  protected readonly store = inject(GarmentStore);
  private readonly locale = inject(LOCALE_ID);
  private readonly title = inject(Title);
  protected readonly maxName = MAX_NAME_LENGTH;
  /** Whether the garment's name is being typed (in place of "Your garments"). */
  protected readonly renaming = signal(false);
  private readonly nameInput = viewChild<ElementRef<HTMLInputElement>>('nameInput');

  constructor() {
    // A reload shows the garment the page showed (the server keeps every garment).
    void this.store.restore();
    // The browser's tab names the garment on show once it has a name.
    effect(() => {
      const name = this.store.name();
      this.title.setTitle(name ? `${name} · Sketch2Cloth` : 'Sketch2Cloth');
    });
    // The name field takes the keys as it opens, its text selected to be typed over.
    effect(() => {
      const input = this.nameInput()?.nativeElement;
      input?.focus();
      input?.select();
    });
  }

  /** How "Your garments" lists a garment: its name, else "Garment 2 · Dec 25, 14:30". */
  protected label(made: MadeGarment, index: number): string {
    return (
      made.name ?? `Garment ${index + 1} · ${formatDate(made.created, 'MMM d, HH:mm', this.locale)}`
    );
  }

  /** The list's label of the garment on show. */
  protected shownLabel(): string {
    const made = this.store.made();
    const index = made.findIndex((g) => g.id === this.store.garment()?.id);
    return index < 0 ? 'Garment' : this.label(made[index], index);
  }

  protected startRename(): void {
    if (this.store.garment()) this.renaming.set(true);
  }

  /** Keeps the name typed (Enter, or leaving the field); the field closes either way. */
  protected finishRename(name: string): void {
    if (!this.renaming()) return; // closed already (Enter, then the blur of its removal)
    this.renaming.set(false);
    void this.store.rename(name);
  }

  protected cancelRename(): void {
    this.renaming.set(false);
  }

  /** Deletes the garment on show once the person confirms it (it cannot be undone). */
  protected deleteGarment(): void {
    const garment = this.store.garment();
    if (!garment) return;
    const number = this.store.made().findIndex((made) => made.id === garment.id) + 1;
    const named = this.store.name();
    const name = named ? `"${named}"` : number > 0 ? `garment ${number}` : 'this garment';
    const versions = this.store.versions();
    const all = versions > 1 ? `all ${versions} versions` : 'its only version';
    if (globalThis.confirm(`Delete ${name} and ${all} from the server? This cannot be undone.`)) {
      void this.store.deleteGarment();
    }
  }

  protected async open(event: Event): Promise<void> {
    const select = event.target as HTMLSelectElement;
    await this.store.open(select.value);
    // The list names the garment on show, also when the one chosen could not be opened.
    select.value = this.store.garment()?.id ?? '';
  }
}
