import { CameraJson } from './api.models';

/** The two views a garment is drawn from: the front (azimuth 0) and its left side (90). */
export type NamedView = 'front' | 'side';

/** Azimuth (radians, about +y from the front) of each named view, as conventions.md sets it. */
export const VIEW_AZIMUTH: Readonly<Record<NamedView, number>> = { front: 0, side: Math.PI / 2 };

/** The key (on the 3D view) that turns the camera to each named view. */
export const VIEW_KEYS: Readonly<Record<NamedView, string>> = { front: 'Home', side: 'End' };

/** The training front view of conventions.md: the view a person's first sketch is drawn in. */
export const TRAINING_FRONT: Readonly<CameraJson> = {
  position: [0, 0, 2.5],
  target: [0, 0, 0],
  up: [0, 1, 0],
  projection: 'orthographic',
  ortho_height: 2,
  fov_deg: 45,
  image_size: [256, 256],
};

/** Whether `camera` looks at its target from a named view's direction, level (to 1e-6): a
 * capture made from the viewer's Front or Side button, not turned since. */
export function facesView(camera: CameraJson, view: NamedView): boolean {
  const [tx, ty, tz] = camera.target ?? [0, 0, 0];
  const [x, y, z] = [camera.position[0] - tx, camera.position[1] - ty, camera.position[2] - tz];
  const length = Math.hypot(x, y, z);
  if (!(length > 0)) return false;
  const a = VIEW_AZIMUTH[view];
  const along = (x * Math.sin(a) + z * Math.cos(a)) / length;
  return along > 1 - 1e-6 && Math.abs(y) / length < 1e-6;
}
