import { InjectionToken } from '@angular/core';

import { CameraJson } from '../core/api.models';
import type { NamedView } from '../core/views';
import { GarmentScene } from './garment-scene';

/** What the Model Viewer asks of its 3D scene. */
export interface ViewerScene {
  /** Shows the garment of a GLB file; resolves false if a later call replaced it first. */
  show(glb: ArrayBuffer, frame: boolean): Promise<boolean>;
  /** The camera of what is on screen, in the JSON form of conventions.md. */
  cameraJson(): CameraJson;
  /** Handles a key pressed on the canvas (turn, zoom, Home front view, End side view); false if
   * not one of them. */
  key(key: string): boolean;
  /** Turns the camera to a named view of the garment (the front, or its left side), framed. */
  view(which: NamedView): void;
  /** A PNG of the view on screen as drawn (the garment, lit, on a transparent background),
   * at 1,600 pixels on its longer side or the screen's, whichever is more. */
  snapshot(): Promise<Blob>;
  /** Takes the garment off the screen (it was deleted); a show still loading is dropped. */
  clear(): void;
  dispose(): void;
}

/** Makes the scene that draws on a canvas (a WebGL one in the app; tests provide fakes). */
export const VIEWER_SCENE = new InjectionToken<(canvas: HTMLCanvasElement) => ViewerScene>(
  'VIEWER_SCENE',
  { providedIn: 'root', factory: () => (canvas) => new GarmentScene(canvas) },
);
