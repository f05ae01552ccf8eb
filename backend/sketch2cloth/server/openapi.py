"""The OpenAPI 3.1 document of the REST API (conventions.md), served at ``/api/openapi.json``.

The tests validate every real response against it, and fuzz every operation from it, so it is
the API's checked description, not a sketch of one. ``POST /api/garments/{id}/edit`` belongs to
the editing milestone and is not served (nor described) until it exists.
"""

from __future__ import annotations

from typing import Any

from sketch2cloth import __version__
from sketch2cloth.edit.optimize import MAX_EDIT_STEPS
from sketch2cloth.pipeline import (
    EXPORT_FORMATS,
    HELD_VIEW_LIMIT,
    HELD_VIEW_WEIGHT,
    KEEP_INSIDE,
    MAX_RESOLUTION,
)
from sketch2cloth.render.camera import MAX_IMAGE_SIDE, MIN_IMAGE_SIDE, PROJECTIONS
from sketch2cloth.server.config import MAX_HELD_VIEWS, MIN_RESOLUTION
from sketch2cloth.server.store import ID_PATTERN, MAX_NAME_LENGTH

MESH_MEDIA_TYPES = {"obj": "model/obj", "glb": "model/gltf-binary",
                    "ply": "application/octet-stream"}
"""Media type of each mesh download (PLY has no registered one)."""

IMAGE_MEDIA_TYPES = ("image/png", "image/jpeg", "image/webp")


def _ref(name: str) -> dict[str, str]:
    return {"$ref": f"#/components/schemas/{name}"}


def _error(description: str) -> dict[str, Any]:
    return {"description": description,
            "content": {"application/json": {"schema": _ref("Error")}}}


def _json(description: str, schema: dict, headers: dict | None = None) -> dict[str, Any]:
    out: dict[str, Any] = {"description": description,
                           "content": {"application/json": {"schema": schema}}}
    if headers:
        out["headers"] = headers
    return out


_BUSY = {**_error("the server's queue is full, or the request waited too long; retry later"),
         "headers": {"Retry-After": {"description": "seconds to wait before retrying",
                                     "schema": {"type": "integer", "minimum": 1}}}}
_NOT_FOUND = _error("no garment with this id (or no such version)")
_VECTOR3 = {"type": "array", "items": {"type": "number"}, "minItems": 3, "maxItems": 3}
_RESOLUTION = {"type": "integer", "minimum": MIN_RESOLUTION, "maximum": MAX_RESOLUTION,
               "description": "extraction grid cells per axis (default 128)"}

_STEPS = {"type": "integer", "minimum": 1, "maximum": MAX_EDIT_STEPS,
          "description": "gradient steps of the latent optimisation (default 32)"}

_FILES = {"type": "object", "required": list(EXPORT_FORMATS), "additionalProperties": False,
          "properties": {fmt: {"type": "string", "format": "uri-reference"}
                         for fmt in EXPORT_FORMATS},
          "description": "URLs of this version's mesh files"}

_VERSION_PROPERTIES = {
    "version": {"type": "integer", "minimum": 1},
    "created": {"type": "string", "format": "date-time"},
    "source": {"type": "string", "description": "how it was made: 'sketch' for version 1"},
    "resolution": {"type": ["integer", "null"]},
    "stats": _ref("MeshStats"),
    "timings": _ref("Timings"),
    "files": _FILES,
}

_FIT_PROPERTY = {"fit": {**_ref("EditResult"), "description": "present when the garment was "
                         "fitted to its sketch's lines (generate with fit): how it went"}}
_SIDE_PROPERTY = {"side": {**_ref("EditResult"), "description": "present when the garment was "
                           "generated with a side view: how its side contour was fitted to "
                           "it"}}
_READING_PROPERTY = {"reading": {
    "type": "object", "required": ["from", "misfit_px"], "additionalProperties": False,
    "description": "present for a garment generated from a sketch: what the encoder read, the "
                   "sketch as drawn, (when that garment drew the sketch badly) its outline "
                   "alone, or (when the sketch draws two legs, or two sleeves, that the "
                   "encoder missed) a training garment with legs or with sleeves; and how far "
                   "the kept garment's front contour lies from the strokes",
    "properties": {"from": {"enum": ["sketch", "outline", "legs", "arms", "whole"]},
                   "misfit_px": {"type": ["number", "null"], "minimum": 0}}}}
_NUMBERS = {"type": "array", "items": {"type": "number"}, "minItems": 2}
_OPENING_PROPERTY = {"opening": {
    "type": "object", "required": ["y", "left", "right"], "additionalProperties": False,
    "description": "present for a jacket whose sketch draws an open front: the strip between "
                   "its two front edges in garment units (heights y from the top down, the "
                   "edges' x at each), cut into the mesh and into every edit of it; for a top "
                   "whose sketch draws its neck opening, that opening (closed: true), cut alike "
                   "where the decoder left cloth in it",
    "properties": {"y": _NUMBERS, "left": _NUMBERS, "right": _NUMBERS,
                   "closed": {"type": "boolean", "description": "a drawn neckline: the strip "
                              "ends at its last height (a jacket's front runs on past the "
                              "hem)"}}}}
_PARENT_PROPERTY = {"parent": {
    "type": "integer", "minimum": 1,
    "description": "present for an edit: the version it was made from (the current one when "
                   "it was made; a reset to a version makes edits branch from it)"}}
_NAME = {"type": ["string", "null"], "maxLength": MAX_NAME_LENGTH,
         "description": "what the person calls the garment (null: no name): runs of spaces "
                        "made one, the ends trimmed; it names its downloads"}
_NAME_FIELD = {"type": ["string", "null"], "maxLength": MAX_NAME_LENGTH,
               "description": "optional: a name for the garment (at most "
                              f"{MAX_NAME_LENGTH} characters, no control characters); "
                              "PATCH /api/garments/{id} changes it later"}
_VERSION_ALL = {**_VERSION_PROPERTIES, **_PARENT_PROPERTY, **_READING_PROPERTY,
                **_FIT_PROPERTY, **_SIDE_PROPERTY, **_OPENING_PROPERTY}

_FIT_FLAG = ("then fit the garment to the sketch's lines: the latent is optimised, as an edit "
             "from the front view does, so the mesh follows the drawing more closely (a few "
             "seconds more; default false)")
_HOLD_FIELD = ("optional: views whose contour should stay as the current garment draws them "
               f"while the edited one is fitted (1 to {MAX_HELD_VIEWS} cameras, weighed "
               f"{HELD_VIEW_WEIGHT}, moved at most {HELD_VIEW_LIMIT} px on average): a side view "
               "redrawn to a garment drawn from the front, with the front held. The lines the "
               "garment draws inside its outline that the redrawn view leaves out (more than "
               f"{KEEP_INSIDE:.0%} of the image's longer side from every stroke: a sleeve over "
               "the body) are kept as they are")
_SIDE_FIELD = ("optional: a drawing of the garment's left side (PNG, JPEG or WebP, any size: it "
               "is scaled to the garment's height and centred on it); the garment is then "
               "edited so its side contour follows it, setting the depth a front sketch cannot "
               "show (seconds more)")

SCHEMAS: dict[str, Any] = {
    "Error": {
        "type": "object", "required": ["error"], "additionalProperties": False,
        "properties": {"error": {
            "type": "object", "required": ["code", "message"], "additionalProperties": False,
            "properties": {"code": {"type": "string", "pattern": "^[a-z0-9_]+$"},
                           "message": {"type": "string", "minLength": 1}}}},
    },
    "Health": {
        "type": "object", "required": ["status", "api_version", "model", "queue"],
        "additionalProperties": False,
        "properties": {
            "status": {"const": "ok"},
            "api_version": {"type": "string"},
            "model": {"type": "object", "required": ["name", "version", "architecture"],
                      "additionalProperties": False,
                      "properties": {k: {"type": "string"}
                                     for k in ("name", "version", "architecture")}},
            "queue": {"type": "object", "required": ["limit", "in_flight"],
                      "additionalProperties": False,
                      "properties": {"limit": {"type": "integer", "minimum": 1},
                                     "in_flight": {"type": "integer", "minimum": 0}}},
        },
    },
    "MeshStats": {
        "type": "object", "additionalProperties": False,
        "required": ["vertices", "faces", "components", "boundary_loops", "non_manifold_edges",
                     "non_manifold_vertices", "oriented", "area"],
        "properties": {
            **{k: {"type": "integer", "minimum": 0}
               for k in ("vertices", "faces", "components", "boundary_loops",
                         "non_manifold_edges", "non_manifold_vertices")},
            "oriented": {"type": "boolean"},
            "area": {"type": "number", "minimum": 0},
        },
    },
    "Timings": {"type": "object", "additionalProperties": {"type": "number", "minimum": 0},
                "description": "seconds per stage: queue, then prepare, encode, extract, "
                               "smooth, reading, box_fit, warp and opening (generate; fit when "
                               "fitted, side with a side view) or edit (edit), total, store, "
                               "request"},
    "Version": {"type": "object", "required": list(_VERSION_PROPERTIES),
                "additionalProperties": False, "properties": _VERSION_ALL},
    "GarmentVersion": {
        "type": "object", "required": ["id", "name", *_VERSION_PROPERTIES],
        "additionalProperties": False,
        "properties": {"id": _ref("GarmentId"), "name": _NAME, **_VERSION_ALL},
        "description": "one version of a garment, with the garment's id",
    },
    "Garment": {
        "type": "object", "additionalProperties": False,
        "required": ["id", "name", "created", "current_version", "versions", "files"],
        "properties": {
            "id": _ref("GarmentId"),
            "name": _NAME,
            "created": {"type": "string", "format": "date-time"},
            "current_version": {"type": "integer", "minimum": 1},
            "versions": {"type": "array", "items": _ref("Version"), "minItems": 1},
            "files": {**_FILES, "description": "URLs of the current version's mesh files"},
        },
    },
    "GarmentId": {"type": "string", "pattern": f"^{ID_PATTERN.pattern}$"},
    "Camera": {
        "type": "object", "additionalProperties": False,
        "description": "conventions.md's camera; missing fields take the training front view",
        "properties": {
            "position": _VECTOR3, "target": _VECTOR3, "up": _VECTOR3,
            "projection": {"enum": list(PROJECTIONS)},
            "ortho_height": {"type": "number", "exclusiveMinimum": 0},
            "fov_deg": {"type": "number", "exclusiveMinimum": 0, "exclusiveMaximum": 179},
            "image_size": {"type": "array", "minItems": 2, "maxItems": 2,
                           "items": {"type": "integer", "minimum": MIN_IMAGE_SIDE,
                                     "maximum": MAX_IMAGE_SIDE}},
        },
    },
    "EditResult": {
        "type": "object", "additionalProperties": False,
        "required": ["steps", "changed", "chamfer_2d_px", "seconds", "latent_radius"],
        "description": "how the latent was optimised",
        "properties": {
            "steps": {"type": "integer", "minimum": 0},
            "changed": {"type": "boolean", "description": "false: nothing fitted the sketch "
                        "better than the current garment, which was kept"},
            "chamfer_2d_px": {
                "type": "object", "additionalProperties": False,
                "required": ["before", "after", "rounds"],
                "description": "2D chamfer (pixels) between the sketch and the contour",
                "properties": {"before": {"type": "number"}, "after": {"type": "number"},
                               "rounds": {"type": "array", "items": {"type": "number"}}}},
            "seconds": {"type": "number", "minimum": 0},
            "latent_radius": {"type": "number", "minimum": 0},
            "held": {
                "type": "object", "additionalProperties": False,
                "required": ["moved_px", "limited"],
                "description": "only when views were held (an edit's hold, a generated "
                               "garment's side view): how far they moved",
                "properties": {
                    "moved_px": {"type": "number", "minimum": 0,
                                 "description": "the largest 2D chamfer (pixels) between a "
                                                "held view's contour before and after"},
                    "limited": {"type": "boolean",
                                "description": "true: a closer fit to the sketch was passed "
                                               "over because it moved a held view more than "
                                               f"{HELD_VIEW_LIMIT} px, so the sketch was "
                                               "followed only part of the way"}}},
        },
    },
    "EditedVersion": {
        "type": "object", "required": ["id", "name", *_VERSION_PROPERTIES, "edit"],
        "additionalProperties": False,
        "properties": {"id": _ref("GarmentId"), "name": _NAME, **_VERSION_ALL,
                       "edit": _ref("EditResult")},
        "description": "the new version an edit made, now current",
    },
    "RenameRequest": {
        "type": "object", "required": ["name"], "additionalProperties": False,
        "properties": {"name": {**_NAME, "description": "the garment's new name (at most "
                                f"{MAX_NAME_LENGTH} characters once its spaces are tidied, "
                                "no control characters), or null to remove it"}},
    },
    "ResetRequest": {
        "type": "object",
        "properties": {"version": {
            "type": "integer", "minimum": 1, "default": 1,
            "description": "the version to make current (GET /api/garments/{id} lists them); "
                           "every version stays, and an edit of it is stored as a new one"}},
    },
    "EditJson": {
        "type": "object", "required": ["sketch", "camera"],
        "properties": {
            "sketch": {"type": "string", "description": "the redrawn view in base64, or a "
                       "data URL; the camera's image_size or any size of its aspect"},
            "camera": _ref("Camera"),
            "hold": {"type": "array", "items": _ref("Camera"), "minItems": 1,
                     "maxItems": MAX_HELD_VIEWS,
                     "description": _HOLD_FIELD},
            "steps": _STEPS,
            "resolution": _RESOLUTION,
        },
    },
    "EditMultipart": {
        "type": "object", "required": ["sketch", "camera"],
        "properties": {
            "sketch": {"type": "string", "contentMediaType": "image/png",
                       "description": "the redrawn view (PNG, JPEG or WebP)"},
            "camera": {"type": "string", "contentMediaType": "application/json",
                       "description": "the camera as JSON text"},
            "hold": {"type": "string", "contentMediaType": "application/json",
                     "description": "a JSON list of cameras: " + _HOLD_FIELD},
            "steps": _STEPS,
            "resolution": _RESOLUTION,
        },
    },
    "CaptureRequest": {"type": "object", "required": ["camera"],
                       "properties": {"camera": _ref("Camera")}},
    "GenerateJson": {
        "type": "object", "required": ["sketch"],
        "properties": {"sketch": {"type": "string", "description": "the image in base64, or a "
                                  "data URL data:image/png;base64,..."},
                       "resolution": _RESOLUTION,
                       "fit": {"type": "boolean", "default": False, "description": _FIT_FLAG},
                       "side": {"type": ["string", "null"], "description": "in base64 or a "
                                "data URL, " + _SIDE_FIELD},
                       "name": _NAME_FIELD},
    },
    "GenerateMultipart": {
        "type": "object", "required": ["sketch"],
        "properties": {"sketch": {"type": "string", "contentMediaType": "image/png",
                                  "description": "the image file (PNG, JPEG or WebP)"},
                       "resolution": _RESOLUTION,
                       "fit": {"enum": ["true", "false", "1", "0"], "default": "false",
                               "description": _FIT_FLAG},
                       "side": {"type": "string", "contentMediaType": "image/png",
                                "description": "the image file, " + _SIDE_FIELD},
                       "name": {**_NAME_FIELD, "type": "string"}},
    },
}

_ID = {"name": "id", "in": "path", "required": True, "schema": _ref("GarmentId")}
_VERSION_QUERY = {"name": "version", "in": "query", "required": False,
                  "schema": {"type": "integer", "minimum": 1},
                  "description": "a version number (default: the current version)"}


def _mesh_path(fmt: str) -> dict[str, Any]:
    return {"get": {
        "operationId": f"getMesh{fmt.upper()}", "tags": ["garments"],
        "summary": f"the {fmt.upper()} file of the current version (or ?version=N)",
        "parameters": [_ID, _VERSION_QUERY],
        "responses": {
            "200": {"description": f"the mesh as {fmt.upper()}", "content": {
                MESH_MEDIA_TYPES[fmt]: {"schema": {"type": "string",
                                                   "contentMediaType": MESH_MEDIA_TYPES[fmt]}}}},
            "304": {"description": "not modified (If-None-Match matched the ETag)"},
            "400": _error("version is not a positive integer"),
            "404": _NOT_FOUND,
        },
    }}


def openapi_document() -> dict[str, Any]:
    """The API's OpenAPI 3.1 document as a JSON-able dict."""
    paths: dict[str, Any] = {
        "/api/health": {"get": {
            "operationId": "getHealth", "tags": ["service"],
            "summary": "status and the loaded model's name, version and architecture",
            "responses": {"200": _json("the server is up", _ref("Health"))},
        }},
        "/api/openapi.json": {"get": {
            "operationId": "getOpenApi", "tags": ["service"], "summary": "this document",
            "responses": {"200": _json("the OpenAPI document", {"type": "object"})},
        }},
        "/api/garments": {"post": {
            "operationId": "createGarment", "tags": ["garments"],
            "summary": "generate a garment from a sketch",
            "requestBody": {"required": True, "content": {
                "multipart/form-data": {
                    "schema": _ref("GenerateMultipart"),
                    "encoding": {"sketch": {"contentType": ", ".join(IMAGE_MEDIA_TYPES)},
                                 "side": {"contentType": ", ".join(IMAGE_MEDIA_TYPES)}}},
                "application/json": {"schema": _ref("GenerateJson")},
            }},
            "responses": {
                "201": _json("the garment was made and stored; this is its version 1",
                             _ref("GarmentVersion"),
                             {"Location": {"description": "the garment's URL",
                                           "schema": {"type": "string"}}}),
                "400": _error("malformed request: no sketch, bad base64, bad resolution, "
                              "fit, side or name"),
                "413": _error("the body, the sketch or the side view is over 4 MB, or over "
                              "4096 pixels a side"),
                "415": _error("not multipart or JSON, or the sketch is not PNG, JPEG or WebP"),
                "422": _error("a valid image that cannot be used: blank, a photo, or no "
                              "surface found"),
                "503": _BUSY,
            },
        }},
        "/api/garments/{id}": {
            "get": {
                "operationId": "getGarment", "tags": ["garments"],
                "summary": "the garment's metadata and its versions", "parameters": [_ID],
                "responses": {"200": _json("the garment", _ref("Garment")), "404": _NOT_FOUND},
            },
            "patch": {
                "operationId": "renameGarment", "tags": ["garments"],
                "summary": "name the garment (or remove its name)", "parameters": [_ID],
                "requestBody": {"required": True, "content": {
                    "application/json": {"schema": _ref("RenameRequest")}}},
                "responses": {
                    "200": _json("the garment, with its new name", _ref("Garment")),
                    "400": _error("the body is not a JSON object with only 'name', or the name "
                                  "is not text or null, empty, too long or holds control "
                                  "characters"),
                    "404": _NOT_FOUND,
                    "413": _error("the body is too large"),
                    "415": _error("the body is not JSON"),
                },
            },
            "delete": {
                "operationId": "deleteGarment", "tags": ["garments"],
                "summary": "remove the garment", "parameters": [_ID],
                "responses": {"204": {"description": "removed"}, "404": _NOT_FOUND},
            },
        },
        **{f"/api/garments/{{id}}/mesh.{fmt}": _mesh_path(fmt) for fmt in EXPORT_FORMATS},
        "/api/garments/{id}/capture": {"post": {
            "operationId": "captureSketch", "tags": ["garments"],
            "summary": "the contour sketch of the current mesh seen from a camera",
            "parameters": [_ID],
            "requestBody": {"required": True, "content": {
                "application/json": {"schema": _ref("CaptureRequest")}}},
            "responses": {
                "200": {"description": "dark strokes on white, image_size pixels",
                        "content": {"image/png": {"schema": {
                            "type": "string", "contentMediaType": "image/png"}}}},
                "400": _error("the body is not a JSON object with a valid camera"),
                "404": _NOT_FOUND,
                "413": _error("the body is too large"),
                "415": _error("the body is not JSON"),
                "422": _error("image_size is larger than this server renders"),
                "503": _BUSY,
            },
        }},
        "/api/garments/{id}/edit": {"post": {
            "operationId": "editGarment", "tags": ["garments"],
            "summary": "optimise the latent so the contour seen from a camera follows a "
                       "redrawn sketch; makes a new version",
            "parameters": [_ID],
            "requestBody": {"required": True, "content": {
                "multipart/form-data": {
                    "schema": _ref("EditMultipart"),
                    "encoding": {"sketch": {"contentType": ", ".join(IMAGE_MEDIA_TYPES)}}},
                "application/json": {"schema": _ref("EditJson")},
            }},
            "responses": {
                "200": _json("the edited garment, stored as a new current version",
                             _ref("EditedVersion")),
                "400": _error("malformed request: no sketch or camera, a bad camera, hold, "
                              "steps or resolution"),
                "404": _NOT_FOUND,
                "413": _error("the body or the sketch is over 4 MB, or over 4096 pixels a "
                              "side"),
                "415": _error("not multipart or JSON, or the sketch is not PNG, JPEG or WebP"),
                "422": _error("a sketch that cannot be used (blank, another aspect than the "
                              "camera's), a camera that sees none of the garment"),
                "503": _BUSY,
            },
        }},
        "/api/garments/{id}/reset": {"post": {
            "operationId": "resetGarment", "tags": ["garments"],
            "summary": "make the version generated from the first sketch current again, or "
                       "another version: the next edit starts from it",
            "parameters": [_ID],
            "requestBody": {"required": False, "content": {
                "application/json": {"schema": _ref("ResetRequest")}}},
            "responses": {"200": _json("that version, now current", _ref("GarmentVersion")),
                          "400": _error("version is not a positive integer, or a JSON body "
                                        "that is not an object"),
                          "404": _NOT_FOUND},
        }},
    }
    return {
        "openapi": "3.1.0",
        "info": {
            "title": "Sketch2Cloth REST API", "version": __version__,
            "description": "Sketch -> 3D garment. Every error is "
                           "{\"error\": {\"code\": ..., \"message\": ...}} with a 4xx status "
                           "(503 with Retry-After when the queue is full); a 5xx is a bug.",
        },
        "tags": [{"name": "service"}, {"name": "garments"}],
        "paths": paths,
        "components": {"schemas": SCHEMAS},
    }
