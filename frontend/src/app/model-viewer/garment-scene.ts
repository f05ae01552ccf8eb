import {
  BufferGeometry,
  Color,
  DirectionalLight,
  DoubleSide,
  HemisphereLight,
  MOUSE,
  Mesh,
  MeshStandardMaterial,
  Object3D,
  PerspectiveCamera,
  Scene,
  Sphere,
  Vector3,
  WebGLRenderer,
} from 'three';
import { OrbitControls } from 'three/addons/controls/OrbitControls.js';
import { GLTFLoader } from 'three/addons/loaders/GLTFLoader.js';

import { CameraJson } from '../core/api.models';
import { NamedView, VIEW_KEYS } from '../core/views';
import { captureSize, cameraJson, dolly, frameDistance, orbit, viewPosition } from './camera-math';
import type { ViewerScene } from './viewer-scene';

const FOV_DEG = 35;
const BACKGROUND = new Color(0xeef1f5);
const CLOTH = new Color(0x6a8fd0);
/** Garments lie in [-0.8, 0.8]^3 (conventions.md): the view before any garment is loaded. */
const DEFAULT_SPHERE = new Sphere(new Vector3(), 0.8 * Math.sqrt(3));
const TURN = (10 * Math.PI) / 180;
const ZOOM_STEP = 1.15;
/** The longer side of a PNG image of the view (Save Model's "PNG image"), in pixels. */
export const SNAPSHOT_SIDE = 1600;

/** The one mesh of a parsed GLB, in world coordinates; everything else is disposed. */
function firstGeometry(root: Object3D): BufferGeometry {
  root.updateMatrixWorld(true);
  let geometry: BufferGeometry | null = null;
  root.traverse((node) => {
    if (!(node instanceof Mesh)) return;
    const materials: { dispose(): void }[] = [node.material].flat();
    materials.forEach((material) => material.dispose());
    if (geometry) {
      node.geometry.dispose();
    } else {
      geometry = (node.geometry as BufferGeometry).applyMatrix4(node.matrixWorld);
    }
  });
  if (!geometry) throw new Error('the model file holds no mesh');
  return geometry;
}

/**
 * The Model Viewer's three.js scene: it owns the renderer, the camera, OrbitControls (scroll
 * zooms; left or right drag turns, as in the paper), lights and the garment. It draws on demand
 * (after a change, a resize or a new garment) rather than every frame.
 */
export class GarmentScene implements ViewerScene {
  private readonly renderer: WebGLRenderer;
  private readonly camera = new PerspectiveCamera(FOV_DEG, 1, 0.01, 100);
  private readonly controls: OrbitControls;
  private readonly scene = new Scene();
  private readonly material = new MeshStandardMaterial({
    color: CLOTH,
    roughness: 0.85,
    metalness: 0,
    side: DoubleSide,
  });
  private readonly loader = new GLTFLoader();
  private readonly resizer = new ResizeObserver(() => this.fit());
  private garment: Mesh | null = null;
  private home = DEFAULT_SPHERE;
  private latest = 0;

  constructor(private readonly canvas: HTMLCanvasElement) {
    this.renderer = new WebGLRenderer({
      canvas,
      antialias: true,
      alpha: true, // a picture of the view (snapshot) leaves its background transparent
      preserveDrawingBuffer: true,
    });
    this.renderer.setPixelRatio(Math.min(window.devicePixelRatio, 2));
    this.scene.background = BACKGROUND;
    this.scene.add(new HemisphereLight(0xffffff, 0x3d4350, 0.8));
    // A light that moves with the camera, above and to the left of it: every view is lit.
    const headlight = new DirectionalLight(0xffffff, 2.8);
    headlight.position.set(-2, 2.5, 1);
    this.camera.add(headlight);
    this.scene.add(this.camera);

    this.controls = new OrbitControls(this.camera, canvas);
    this.controls.mouseButtons = { LEFT: MOUSE.ROTATE, MIDDLE: MOUSE.DOLLY, RIGHT: MOUSE.ROTATE };
    this.controls.addEventListener('change', () => this.render());
    this.resizer.observe(canvas);
    this.fit();
    this.view('front');
  }

  async show(glb: ArrayBuffer, frame: boolean): Promise<boolean> {
    const request = ++this.latest;
    const geometry = firstGeometry((await this.loader.parseAsync(glb, '')).scene);
    if (request !== this.latest) {
      geometry.dispose();
      return false;
    }
    if (!geometry.getAttribute('normal')) geometry.computeVertexNormals();
    geometry.computeBoundingSphere();
    if (this.garment) {
      this.scene.remove(this.garment);
      this.garment.geometry.dispose();
    }
    this.garment = new Mesh(geometry, this.material);
    this.scene.add(this.garment);
    if (frame && geometry.boundingSphere) {
      this.home = geometry.boundingSphere.clone();
      this.view('front');
    }
    this.render();
    return true;
  }

  cameraJson(): CameraJson {
    const size = captureSize(this.canvas.clientWidth, this.canvas.clientHeight);
    return cameraJson(this.camera, this.controls.target, size);
  }

  key(key: string): boolean {
    const target = this.controls.target;
    const turns: Record<string, [number, number]> = {
      ArrowLeft: [-TURN, 0],
      ArrowRight: [TURN, 0],
      ArrowUp: [0, TURN],
      ArrowDown: [0, -TURN],
    };
    if (key in turns) {
      this.camera.position.copy(orbit(this.camera.position, target, ...turns[key]));
    } else if (key === '+' || key === '=' || key === '-') {
      const factor = key === '-' ? ZOOM_STEP : 1 / ZOOM_STEP;
      this.camera.position.copy(dolly(this.camera.position, target, factor));
    } else if (key === VIEW_KEYS.front || key === VIEW_KEYS.side) {
      this.view(key === VIEW_KEYS.front ? 'front' : 'side');
    } else {
      return false;
    }
    this.controls.update();
    return true;
  }

  snapshot(): Promise<Blob> {
    // Drawn afresh at SNAPSHOT_SIDE pixels on its longer side (a picture to share, not the
    // screen's size), then the screen's buffer is drawn again; toBlob copies the pixels as
    // they are when it is called.
    // The garment alone, on a transparent background, to place on any page.
    const ratio = this.renderer.getPixelRatio();
    const side = Math.max(this.canvas.clientWidth, this.canvas.clientHeight, 1);
    this.scene.background = null;
    this.renderer.setPixelRatio(Math.max(ratio, SNAPSHOT_SIDE / side));
    this.fit();
    const picture = new Promise<Blob>((resolve, reject) =>
      this.canvas.toBlob(
        (png) => (png ? resolve(png) : reject(new Error('the view could not be drawn as PNG'))),
        'image/png',
      ),
    );
    this.scene.background = BACKGROUND;
    this.renderer.setPixelRatio(ratio);
    this.fit();
    return picture;
  }

  clear(): void {
    this.latest++;
    if (this.garment) {
      this.scene.remove(this.garment);
      this.garment.geometry.dispose();
      this.garment = null;
    }
    this.render();
  }

  dispose(): void {
    this.latest++;
    this.resizer.disconnect();
    this.controls.dispose();
    this.garment?.geometry.dispose();
    this.material.dispose();
    this.renderer.dispose();
  }

  /** The named view (front: camera on +z looking toward -z; side: on +x) that frames the garment. */
  view(which: NamedView): void {
    const { center, radius } = this.home;
    const distance = frameDistance(radius, FOV_DEG, this.camera.aspect);
    this.camera.near = distance / 100;
    this.camera.far = distance * 100;
    this.camera.updateProjectionMatrix();
    this.camera.position.copy(viewPosition(center, distance, which));
    this.controls.target.copy(center);
    this.controls.minDistance = radius * 0.6;
    this.controls.maxDistance = distance * 6;
    this.controls.update();
    this.render();
  }

  private fit(): void {
    const width = this.canvas.clientWidth;
    const height = this.canvas.clientHeight;
    if (width === 0 || height === 0) return;
    this.renderer.setSize(width, height, false);
    this.camera.aspect = width / height;
    this.camera.updateProjectionMatrix();
    this.render();
  }

  private render(): void {
    this.renderer.render(this.scene, this.camera);
  }
}
