import { PerspectiveCamera, Spherical, Vector3 } from 'three';

import { CameraJson } from '../core/api.models';
import { NamedView, VIEW_AZIMUTH } from '../core/views';

/** Longer side of the image a Capture asks for; the shorter follows the viewer's aspect. */
export const CAPTURE_LONG_SIDE = 512;
const MIN_SIDE = 16;
/** Keeps the camera off the poles, where "up" would be ambiguous. */
const POLE_MARGIN = 0.01;

/** [width, height] of a capture of a `width` x `height` view: same aspect, longer side fixed. */
export function captureSize(
  width: number,
  height: number,
  longSide = CAPTURE_LONG_SIDE,
): [number, number] {
  if (!(width > 0 && height > 0)) return [longSide, longSide];
  const scale = longSide / Math.max(width, height);
  return [
    Math.max(MIN_SIDE, Math.round(width * scale)),
    Math.max(MIN_SIDE, Math.round(height * scale)),
  ];
}

/** The vertical field of view that `camera` shows, zoom included, in degrees. */
export function effectiveFov(camera: PerspectiveCamera): number {
  const half = Math.atan(Math.tan((camera.fov * Math.PI) / 360) / camera.zoom);
  return (half * 360) / Math.PI;
}

/** The camera JSON of conventions.md for what `camera`, looking at `target`, shows. */
export function cameraJson(
  camera: PerspectiveCamera,
  target: Vector3,
  imageSize: [number, number],
): CameraJson {
  const fov = effectiveFov(camera);
  const distance = camera.position.distanceTo(target);
  return {
    position: camera.position.toArray(),
    target: target.toArray(),
    up: camera.up.toArray(),
    projection: 'perspective',
    // The orthographic camera that shows the target's plane at the same size.
    ortho_height: 2 * distance * Math.tan((fov * Math.PI) / 360),
    fov_deg: fov,
    image_size: imageSize,
  };
}

/** Distance at which a sphere of `radius` fills a view of `fovDeg` (vertical) and `aspect`. */
export function frameDistance(
  radius: number,
  fovDeg: number,
  aspect: number,
  margin = 1.08,
): number {
  const halfV = (fovDeg * Math.PI) / 360;
  const halfH = Math.atan(Math.tan(halfV) * Math.min(aspect, 1));
  return (margin * radius) / Math.sin(Math.min(halfV, halfH));
}

/**
 * Where the camera of a named view sits: `distance` from `center` at the view's azimuth, level
 * with it (front: on +z looking toward -z; side: on +x looking toward -x, the training side view).
 */
export function viewPosition(center: Vector3, distance: number, view: NamedView): Vector3 {
  const azimuth = VIEW_AZIMUTH[view];
  return new Vector3(
    center.x + distance * Math.sin(azimuth),
    center.y,
    center.z + distance * Math.cos(azimuth),
  );
}

/**
 * `position` turned about `target` by `azimuth` (about +y; positive turns the camera toward +x
 * from the front) and tilted by `elevation` (positive raises it), both in radians.
 */
export function orbit(
  position: Vector3,
  target: Vector3,
  azimuth: number,
  elevation: number,
): Vector3 {
  const spherical = new Spherical().setFromVector3(position.clone().sub(target));
  spherical.theta += azimuth;
  spherical.phi = Math.min(Math.PI - POLE_MARGIN, Math.max(POLE_MARGIN, spherical.phi - elevation));
  return new Vector3().setFromSpherical(spherical).add(target);
}

/** `position` moved toward `target` so that its distance is scaled by `factor`. */
export function dolly(position: Vector3, target: Vector3, factor: number): Vector3 {
  return position.clone().sub(target).multiplyScalar(factor).add(target);
}
