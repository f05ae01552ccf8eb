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

  protected async open(event: Event): Promise<void> {
    const select = event.target as HTMLSelectElement;
    await this.store.open(select.value);
    // The list names the garment on show, also when the one chosen could not be opened.
    select.value = this.store.garment()?.id ?? '';
  }
}
