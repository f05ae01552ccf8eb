import { ChangeDetectionStrategy, Component, inject } from '@angular/core';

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
}
