import { DatePipe } from '@angular/common';
import { ChangeDetectionStrategy, Component, inject } from '@angular/core';

import { GarmentStore } from './garment/garment.store';
import { ModelViewer } from './model-viewer/model-viewer';
import { SketchPad } from './sketch-pad/sketch-pad';

/** The paper's interface: the Sketch Pad on the left, the Model Viewer on the right. */
@Component({
  selector: 'app-root',
  imports: [DatePipe, SketchPad, ModelViewer],
  template: `
    <header class="app-head">
      <h1>Sketch2Cloth</h1>
      <p>Draw a garment, see it in 3D, turn it, capture a view and redraw it to edit.</p>
      @if (store.made().length > 0) {
        <label class="made">
          Your garments
          <select [disabled]="store.busy()" (change)="open($event)">
            @for (made of store.made(); track made.id; let i = $index) {
              <option [value]="made.id" [selected]="made.id === store.garment()?.id">
                Garment {{ i + 1 }} · {{ made.created | date: 'MMM d, HH:mm' }}
              </option>
            }
          </select>
        </label>
        <button
          type="button"
          class="delete"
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
        [versions]="store.versions()"
        (capture)="store.capture($event)"
        (reset)="store.reset()"
        (previous)="store.previous()"
        (next)="store.next()"
        (saveModel)="store.download($event)"
      />
    </main>
  `,
  styleUrl: './app.css',
  changeDetection: ChangeDetectionStrategy.OnPush,
})
export class App {
  protected readonly store = inject(GarmentStore);

  constructor() {
    // A reload shows the garment the page showed (the server keeps every garment).
    void this.store.restore();
  }

  /** Deletes the garment on show once the person confirms it (it cannot be undone). */
  protected deleteGarment(): void {
    const garment = this.store.garment();
    if (!garment) return;
    const number = this.store.made().findIndex((made) => made.id === garment.id) + 1;
    const name = number > 0 ? `garment ${number}` : 'this garment';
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
