import { PerspectiveCamera, Vector3 } from 'three';

import {
  cameraJson,
  captureSize,
  dolly,
  effectiveFov,
  frameDistance,
  orbit,
  viewPosition,
} from './camera-math';

describe('captureSize', () => {
  it('keeps the view aspect with the longer side at 512', () => {
    expect(captureSize(620, 600)).toEqual([512, 495]);
    expect(captureSize(300, 900)).toEqual([171, 512]);
    expect(captureSize(5000, 10)).toEqual([512, 16]);
    expect(captureSize(0, 0)).toEqual([512, 512]);
  });
});

describe('cameraJson', () => {
  it('sends what a perspective camera shows, in the JSON of conventions.md', () => {
    const camera = new PerspectiveCamera(35, 4 / 3);
    camera.position.set(1, 0.5, 2);
    const json = cameraJson(camera, new Vector3(0, 0.1, 0), [512, 384]);
    expect(json).toMatchObject({
      position: [1, 0.5, 2],
      target: [0, 0.1, 0],
      up: [0, 1, 0],
      projection: 'perspective',
      image_size: [512, 384],
    });
    expect(json.fov_deg).toBeCloseTo(35, 10);
    const distance = Math.hypot(1, 0.4, 2);
    expect(json.ortho_height).toBeCloseTo(2 * distance * Math.tan((17.5 * Math.PI) / 180), 10);
  });

  it('folds the zoom into the field of view', () => {
    const camera = new PerspectiveCamera(60);
    camera.zoom = 2;
    const expected = (2 * Math.atan(Math.tan(Math.PI / 6) / 2) * 180) / Math.PI;
    expect(effectiveFov(camera)).toBeCloseTo(expected, 10);
  });
});

describe('frameDistance', () => {
  it('fits the sphere in the narrower of the two fields of view', () => {
    const tall = frameDistance(1, 35, 1, 1);
    expect(tall).toBeCloseTo(1 / Math.sin((17.5 * Math.PI) / 180), 10);
    expect(frameDistance(1, 35, 2, 1)).toBeCloseTo(tall, 10);
    expect(frameDistance(1, 35, 0.5, 1)).toBeGreaterThan(tall);
    expect(frameDistance(2, 35, 1, 1)).toBeCloseTo(2 * tall, 10);
  });
});

describe('orbit and dolly', () => {
  const target = new Vector3(0, 0.2, 0);

  it('turns the front view toward +x about the target', () => {
    const side = orbit(new Vector3(0, 0.2, 2), target, Math.PI / 2, 0);
    expect(side.x).toBeCloseTo(2, 10);
    expect(side.y).toBeCloseTo(0.2, 10);
    expect(side.z).toBeCloseTo(0, 10);
  });

  it('raises the camera without passing over the pole', () => {
    const high = orbit(new Vector3(0, 0.2, 2), target, 0, Math.PI);
    expect(high.distanceTo(target)).toBeCloseTo(2, 10);
    expect(high.y).toBeLessThan(2.2);
    expect(high.z).toBeGreaterThan(0);
  });

  it('moves along the line of sight', () => {
    const near = dolly(new Vector3(0, 0.2, 2), target, 0.5);
    expect(near.toArray()).toEqual([0, 0.2, 1]);
  });
});

describe('viewPosition', () => {
  it('puts the front camera on +z and the side camera on +x, level with the centre', () => {
    const center = new Vector3(0.1, 0.2, -0.05);
    const front = viewPosition(center, 3, 'front');
    expect(front.x).toBeCloseTo(0.1, 12);
    expect(front.y).toBeCloseTo(0.2, 12);
    expect(front.z).toBeCloseTo(2.95, 12);
    const side = viewPosition(center, 3, 'side');
    expect(side.x).toBeCloseTo(3.1, 12);
    expect(side.y).toBeCloseTo(0.2, 12);
    expect(side.z).toBeCloseTo(-0.05, 12);
  });
});
