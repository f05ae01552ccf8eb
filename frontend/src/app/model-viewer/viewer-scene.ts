import { InjectionToken } from '@angular/core';

import { CameraJson } from '../core/api.models';
import { GarmentScene } from './garment-scene';

/** What the Model Viewer asks of its 3D scene. */
export interface ViewerScene {
  /** Shows the garment of a GLB file; resolves false if a later call replaced it first. */
  show(glb: ArrayBuffer, frame: boolean): Promise<boolean>;
  /** The camera of what is on screen, in the JSON form of conventions.md. */
  cameraJson(): CameraJson;
  /** Handles a key pressed on the canvas (turn, zoom, front view); false if not one of them. */
  key(key: string): boolean;
  dispose(): void;
}

/** Makes the scene that draws on a canvas (a WebGL one in the app; tests provide fakes). */
export const VIEWER_SCENE = new InjectionToken<(canvas: HTMLCanvasElement) => ViewerScene>(
  'VIEWER_SCENE',
  { providedIn: 'root', factory: () => (canvas) => new GarmentScene(canvas) },
);
