/** The shapes of the REST API (docs/conventions.md; the OpenAPI document at /api/openapi.json). */

/** A camera in the JSON form of conventions.md, as capture and edit take it. */
export interface CameraJson {
  position: [number, number, number];
  target: [number, number, number];
  up: [number, number, number];
  projection: 'orthographic' | 'perspective';
  /** World height that the image spans (orthographic). */
  ortho_height: number;
  /** Vertical field of view in degrees (perspective). */
  fov_deg: number;
  /** [width, height] in pixels. */
  image_size: [number, number];
}

export type MeshFormat = 'obj' | 'glb' | 'ply';

export interface MeshStats {
  vertices: number;
  faces: number;
  boundary_loops: number;
  components: number;
  area: number;
}

/** How an edit went: the 2D chamfer (pixels) between the sketch and the garment's contour. */
export interface EditReport {
  /** False when nothing fitted the new lines better: the garment was kept as it was. */
  changed: boolean;
  steps: number;
  chamfer_2d_px: { before: number; after: number; rounds: number[] };
  seconds: number;
  /** Only when views were held (a side view's edit holds the front): how far they moved, and
   * whether a closer fit was passed over because it would have moved them too far. */
  held?: { moved_px: number; limited: boolean };
}

/** One version of a garment, as create, edit and reset return it. */
export interface GarmentVersion {
  id: string;
  /** What the person calls the garment (null: no name). */
  name: string | null;
  version: number;
  created: string;
  /** How it was made: 'sketch' for version 1. */
  source: string;
  /** Only for an edit: the version it was made from. */
  parent?: number;
  resolution: number | null;
  stats: MeshStats;
  timings: Record<string, number>;
  /** URLs of this version's mesh files. */
  files: Record<MeshFormat, string>;
  /** Only in an edit's answer. */
  edit?: EditReport;
}

/** A version as the list of a garment's versions shows it: its number and how it was made. */
export type VersionEntry = Pick<GarmentVersion, 'version' | 'source' | 'parent'>;

/** A garment and every version it has, as `GET /api/garments/{id}` returns it. */
export interface GarmentInfo {
  id: string;
  /** What the person calls it (null: no name). */
  name: string | null;
  created: string;
  /** The version the next edit starts from. */
  current_version: number;
  /** Every version, oldest first; each as a `GarmentVersion` without its `id` and `name`. */
  versions: Omit<GarmentVersion, 'id' | 'name'>[];
}

/** The longest name a garment may have (the server's limit). */
export const MAX_NAME_LENGTH = 80;
