"""The REST API of conventions.md, under ``/api`` (its OpenAPI document: ``openapi.py``).

Each view checks its input, runs the heavy part (the model, the renderer) behind the process's
``InferenceGate`` and keeps every result in the ``GarmentStore``; a worker keeps no state of its
own, so any number of them can serve one store.
"""

from __future__ import annotations

import json
import re
import time
import unicodedata
import urllib.parse
from collections.abc import Iterator
from contextlib import contextmanager
from typing import Any

import cv2
from flask import Blueprint, Request, Response, current_app, jsonify, request, url_for

from sketch2cloth import __version__
from sketch2cloth.edit.contour import EditInputError
from sketch2cloth.edit.optimize import MAX_EDIT_STEPS, EditSettings
from sketch2cloth.extract.field import EmptySurfaceError
from sketch2cloth.pipeline import (
    EXPORT_FORMATS,
    EXPORT_REVISION,
    KEEP_INSIDE,
    MAX_RESOLUTION,
    PipelineError,
    export_bytes,
    held_settings,
)
from sketch2cloth.render.camera import Camera, CameraError, RenderError
from sketch2cloth.render.contours import render_sketch
from sketch2cloth.server.config import MAX_HELD_VIEWS, MIN_RESOLUTION
from sketch2cloth.server.errors import ApiError
from sketch2cloth.server.gate import GateBusyError
from sketch2cloth.server.openapi import MESH_MEDIA_TYPES, openapi_document
from sketch2cloth.server.store import (
    GarmentNotFoundError,
    GarmentRecord,
    StoreValueError,
    VersionRecord,
    clean_name,
)
from sketch2cloth.server.uploads import (
    json_body,
    json_field,
    optional_image,
    sketch_and_fields,
)
from sketch2cloth.sketch.preprocess import BlankSketchError, SketchError

bp = Blueprint("api", __name__, url_prefix="/api")


def _services():
    return current_app.extensions["sketch2cloth"]


def _not_found(error: GarmentNotFoundError) -> ApiError:
    return ApiError(404, "not_found", str(error))


def _busy(error: GateBusyError) -> ApiError:
    return ApiError(503, "busy", str(error), {"Retry-After": str(error.retry_after)})


def _resolution(raw: Any) -> int:
    """The requested extraction resolution (the server's default if not given)."""
    if raw is None or raw == "":
        return _services().settings.default_resolution
    if isinstance(raw, str) and raw.strip().isascii() and raw.strip().isdigit():
        value = int(raw)
    elif isinstance(raw, int) and not isinstance(raw, bool):
        value = raw
    else:
        raise ApiError(400, "bad_request", f"resolution must be an integer, got {raw!r}")
    if not MIN_RESOLUTION <= value <= MAX_RESOLUTION:
        raise ApiError(400, "bad_request", f"resolution must lie in [{MIN_RESOLUTION}, "
                       f"{MAX_RESOLUTION}], got {value}")
    return value


def _flag(raw: Any, name: str) -> bool:
    """A yes/no field: JSON true/false, or a form's "true"/"false"/"1"/"0" (absent: no)."""
    if raw is None or raw == "":
        return False
    if isinstance(raw, bool):
        return raw
    if isinstance(raw, str) and raw.strip().lower() in ("true", "1", "false", "0"):
        return raw.strip().lower() in ("true", "1")
    raise ApiError(400, "bad_request", f"{name} must be true or false, got {raw!r}")


def _name(raw: Any) -> str | None:
    """A garment's name as sent (text; None or absent: no name), tidied as the store keeps it."""
    try:
        return clean_name(raw)
    except StoreValueError as error:
        raise ApiError(400, "bad_request", str(error)) from None


def _version_number(raw: str | None) -> int | None:
    if raw is None:
        return None
    if not raw.isascii() or not raw.isdigit() or int(raw) < 1:
        raise ApiError(400, "bad_request", f"version must be a positive integer, got {raw!r}")
    return int(raw)


def _files(garment_id: str, number: int | None) -> dict[str, str]:
    args = {} if number is None else {"version": number}
    return {fmt: url_for(f"api.mesh_{fmt}", garment_id=garment_id, **args)
            for fmt in EXPORT_FORMATS}


def _version_json(garment_id: str, version: VersionRecord) -> dict[str, Any]:
    info = version.info
    return {"version": version.number, "created": version.created, "source": version.source,
            "resolution": info.get("resolution"), "stats": info["stats"],
            "timings": info.get("timings", {}), "files": _files(garment_id, version.number),
            **{key: info[key] for key in ("parent", "reading", "fit", "side", "opening")
               if key in info}}


def _garment_version_json(record: GarmentRecord, number: int | None = None) -> dict[str, Any]:
    return {"id": record.id, "name": record.name,
            **_version_json(record.id, record.version(number))}


def _garment_json(record: GarmentRecord) -> dict[str, Any]:
    return {"id": record.id, "name": record.name, "created": record.created,
            "current_version": record.current,
            "versions": [_version_json(record.id, v) for v in record.versions],
            "files": _files(record.id, None)}


def _attachment(record: GarmentRecord, number: int, fmt: str) -> str:
    """The Content-Disposition of a mesh download: the garment's name (characters a file name
    cannot hold made dashes) and the version, or its id for a garment with no name. A name
    beyond ASCII is sent as RFC 6266's ``filename*`` beside an ASCII ``filename``."""
    stem = f"garment-{record.id}" if record.name is None else (
        re.sub(r'[\\/:*?"<>|%;]+', "-", record.name).strip(" .-") or "garment")
    full = f"{stem}-v{number}.{fmt}"
    simple = unicodedata.normalize("NFKD", full).encode("ascii", "ignore").decode()
    simple = re.sub(r"[^A-Za-z0-9._ '()+,!&-]+", "_", simple)
    header = f'attachment; filename="{simple}"'
    if simple != full:
        header += f"; filename*=UTF-8''{urllib.parse.quote(full, safe='')}"
    return header


@contextmanager
def _model_errors(no_surface: str) -> Iterator[None]:
    """The pipeline's errors as API errors: each says what in the input is wrong (4xx).

    ``no_surface`` is the message for an extraction that found no surface, with ``{}`` for
    the extractor's reason.
    """
    try:
        yield
    except GarmentNotFoundError as error:
        raise _not_found(error) from None
    except GateBusyError as error:
        raise _busy(error) from None
    except BlankSketchError as error:
        raise ApiError(422, "blank_sketch", str(error)) from None
    except SketchError as error:
        raise ApiError(422, "unusable_sketch", str(error)) from None
    except EditInputError as error:
        raise ApiError(422, "camera_sees_nothing", str(error)) from None
    except RenderError as error:
        raise ApiError(422, "unrenderable", f"the mesh cannot be rendered: {error}") from None
    except EmptySurfaceError as error:
        raise ApiError(422, "no_surface", no_surface.format(error)) from None
    except PipelineError as error:
        raise ApiError(400, "bad_request", str(error)) from None


def _camera(raw: Any) -> Camera:
    """The camera of a capture or edit request, within what this server renders."""
    try:
        camera = Camera.from_json(raw)
    except CameraError as error:
        raise ApiError(400, "invalid_camera", str(error)) from None
    limit = _services().settings.capture_max_side
    if max(camera.image_size) > limit:
        raise ApiError(422, "too_large", f"camera image_size {list(camera.image_size)} is "
                       f"larger than this server renders: at most {limit} per side")
    return camera


def _held_views(fields: Any) -> tuple[Camera, ...]:
    """The cameras an edit request asks to hold (``hold``: a list of cameras; none if absent)."""
    if fields.get("hold") in (None, ""):
        return ()
    raw = json_field(fields, "hold")
    if not isinstance(raw, list) or not 1 <= len(raw) <= MAX_HELD_VIEWS:
        raise ApiError(400, "bad_request", f"hold must be a list of 1 to {MAX_HELD_VIEWS} "
                       f"cameras, got {raw!r:.80}")
    return tuple(_camera(camera) for camera in raw)


def _steps(raw: Any) -> int | None:
    """The requested number of edit steps (None: the default)."""
    if raw is None or raw == "":
        return None
    if isinstance(raw, str) and raw.strip().isascii() and raw.strip().isdigit():
        raw = int(raw)
    if isinstance(raw, bool) or not isinstance(raw, int) or not 1 <= raw <= MAX_EDIT_STEPS:
        raise ApiError(400, "bad_request", f"steps must be an integer in [1, {MAX_EDIT_STEPS}]"
                       f", got {raw!r}")
    return raw


# ---------------------------------------------------------------------------- service


@bp.get("/health")
def health() -> Response:
    services = _services()
    info = services.pipeline.info
    return jsonify({
        "status": "ok", "api_version": __version__,
        "model": {k: str(info.get(k, "")) for k in ("name", "version", "architecture")},
        "queue": {"limit": services.gate.limit, "in_flight": services.gate.in_flight},
    })


@bp.get("/openapi.json")
def openapi() -> Response:
    return jsonify(openapi_document())


# ---------------------------------------------------------------------------- garments


@bp.post("/garments")
def create_garment() -> tuple[Response, int, dict[str, str]]:
    services = _services()
    start = time.perf_counter()
    upload, fields = sketch_and_fields(request)
    side = optional_image(request, fields, "side")
    resolution = _resolution(fields.get("resolution"))
    fit = _flag(fields.get("fit"), "fit")
    name = fields.get("name")
    name = None if name == "" else _name(name)  # a form's empty field: no name
    with _model_errors("no garment surface could be extracted from this sketch ({}); try a "
                       "clearer drawing"), services.gate.turn() as waited:
        views = {} if side is None else {"side": side.data}  # plain requests pass none
        garment = services.pipeline.generate(upload.data, resolution=resolution, fit=fit,
                                             **views)
    t = time.perf_counter()
    timings = {"queue": waited, **garment.timings}
    info = {"resolution": resolution, "stats": garment.stats(), "timings": timings}
    if garment.reading is not None:
        info["reading"] = garment.reading_json()
    if garment.edit is not None:
        info["fit"] = garment.edit.to_json()
    if garment.side is not None:
        info["side"] = garment.side.to_json()
    if garment.box_scale is not None:  # edits fit the stretched garment and keep the stretch
        info["box"] = {"scale": garment.box_scale.tolist(),
                       "offset": garment.box_offset.tolist()}
    if garment.opening is not None:  # edits cut it again into every mesh they make
        info["opening"] = garment.opening.to_json()
    if garment.warp is not None:  # edits fit the warped garment and keep the warp
        info["warp"] = garment.warp.to_json()
    record = services.store.create(garment.vertices, garment.faces, garment.latent,
                                   sketch=upload.data, sketch_format=upload.format, info=info,
                                   side=None if side is None else side.data,
                                   side_format=None if side is None else side.format,
                                   name=name)
    body = _garment_version_json(record)
    body["timings"] = {**timings, "store": time.perf_counter() - t,
                       "request": time.perf_counter() - start}
    return jsonify(body), 201, {"Location": url_for("api.get_garment", garment_id=record.id)}


@bp.get("/garments/<garment_id>")
def get_garment(garment_id: str) -> Response:
    try:
        record = _services().store.get(garment_id)
    except GarmentNotFoundError as error:
        raise _not_found(error) from None
    return jsonify(_garment_json(record))


@bp.patch("/garments/<garment_id>")
def rename_garment(garment_id: str) -> Response:
    store = _services().store
    try:
        store.get(garment_id)
    except GarmentNotFoundError as error:
        raise _not_found(error) from None
    body = json_body(request)
    if "name" not in body:
        raise ApiError(400, "bad_request", "the JSON body needs 'name': the garment's new "
                       "name, or null to remove it")
    others = sorted(set(body) - {"name"})
    if others:
        raise ApiError(400, "bad_request", f"only the name can be changed, not "
                       f"{', '.join(repr(k) for k in others)}")
    name = _name(body["name"])
    try:
        record = store.rename(garment_id, name)
    except GarmentNotFoundError as error:  # deleted meanwhile
        raise _not_found(error) from None
    return jsonify(_garment_json(record))


@bp.delete("/garments/<garment_id>")
def delete_garment(garment_id: str) -> tuple[str, int]:
    try:
        _services().store.delete(garment_id)
    except GarmentNotFoundError as error:
        raise _not_found(error) from None
    return "", 204


def _mesh(garment_id: str, fmt: str) -> Response:
    number = _version_number(request.args.get("version"))
    store = _services().store
    try:
        version, data = store.mesh_file(garment_id, fmt, number, export_bytes,
                                        EXPORT_REVISION)
        record = store.get(garment_id)
    except GarmentNotFoundError as error:
        raise _not_found(error) from None
    response = Response(data, mimetype=MESH_MEDIA_TYPES[fmt])
    response.headers["Content-Disposition"] = _attachment(record, version.number, fmt)
    # A version never changes: pinned URLs may be cached for good, the current one revalidated.
    response.set_etag(f"{garment_id}-v{version.number}-r{EXPORT_REVISION}-{fmt}")
    response.cache_control.no_cache = number is None
    if number is not None:
        response.cache_control.max_age = 31536000
        response.cache_control.immutable = True
    return response.make_conditional(request)


def _register_mesh_views() -> None:
    for fmt in EXPORT_FORMATS:
        def view(garment_id: str, fmt: str = fmt) -> Response:
            return _mesh(garment_id, fmt)
        bp.add_url_rule(f"/garments/<garment_id>/mesh.{fmt}", f"mesh_{fmt}", view,
                        methods=["GET"])


_register_mesh_views()


@bp.post("/garments/<garment_id>/capture")
def capture(garment_id: str) -> Response:
    services = _services()
    try:
        services.store.get(garment_id)
    except GarmentNotFoundError as error:
        raise _not_found(error) from None
    body = json_body(request)
    if "camera" not in body:
        raise ApiError(400, "bad_request", "the JSON body needs 'camera' (conventions.md)")
    camera = _camera(body["camera"])
    with _model_errors("the mesh has no surface ({})"):
        _, mesh = services.store.mesh(garment_id)
        with services.gate.turn():
            image = render_sketch(mesh.vertices, mesh.faces, camera)
    ok, png = cv2.imencode(".png", image)
    if not ok:
        raise RuntimeError("OpenCV could not encode the captured sketch as PNG")
    return Response(png.tobytes(), mimetype="image/png")


@bp.post("/garments/<garment_id>/edit")
def edit(garment_id: str) -> Response:
    services = _services()
    start = time.perf_counter()
    try:
        record = services.store.get(garment_id)
    except GarmentNotFoundError as error:
        raise _not_found(error) from None
    upload, fields = sketch_and_fields(request)
    camera = _camera(json_field(fields, "camera"))
    hold = _held_views(fields)
    steps = _steps(fields.get("steps"))
    resolution = _resolution(fields.get("resolution",
                                        record.version().info.get("resolution")))
    settings = EditSettings.for_steps(steps)
    held = {}
    if hold:  # the person's views, held as generate holds the front while it fits a side; the
        # view was redrawn over its capture, so the lines inside it that it leaves out stay
        settings = held_settings(settings, KEEP_INSIDE)
        held = {"hold": hold}
    with _model_errors("the edited garment has no surface ({})"):
        version, mesh = services.store.mesh(garment_id)
        box, opening = version.info.get("box"), version.info.get("opening")
        warp = version.info.get("warp")
        with services.gate.turn() as waited:
            garment = services.pipeline.edit(
                mesh.latent, upload.data, camera, mesh=(mesh.vertices, mesh.faces),
                settings=settings, resolution=resolution,
                box=None if box is None else (box["scale"], box["offset"]), opening=opening,
                warp=warp, **held)
    t = time.perf_counter()
    timings = {"queue": waited, **garment.timings}
    info = {"resolution": resolution, "stats": garment.stats(), "timings": timings,
            "parent": version.number, "camera": camera.to_json(), "edit": garment.edit.to_json()}
    if hold:
        info["hold"] = [held_camera.to_json() for held_camera in hold]
    if box is not None:
        info["box"] = box
    if warp is not None:
        info["warp"] = warp
    if garment.opening is not None:  # the stored one, or the one the front view redrew
        info["opening"] = garment.opening.to_json()
    try:
        record = services.store.add_version(garment_id, garment.vertices, garment.faces,
                                            garment.latent, source="edit", sketch=upload.data,
                                            sketch_format=upload.format, info=info)
    except GarmentNotFoundError as error:  # deleted while it was being edited
        raise _not_found(error) from None
    body = _garment_version_json(record)
    body["edit"] = info["edit"]
    body["timings"] = {**timings, "store": time.perf_counter() - t,
                       "request": time.perf_counter() - start}
    return jsonify(body)


def _reset_version(request: Request) -> int:
    """The version a reset makes current: 1, or a JSON body's ``version``."""
    if not request.is_json or not request.get_data(cache=True):
        return 1  # no body (curl -X POST), as before a version could be named
    number = json_body(request).get("version", 1)
    if isinstance(number, bool) or not isinstance(number, int) or number < 1:
        raise ApiError(400, "bad_request",
                       f"version must be a positive integer, got {json.dumps(number)}")
    return number


@bp.post("/garments/<garment_id>/reset")
def reset(garment_id: str) -> Response:
    number = _reset_version(request)
    try:
        record = _services().store.set_current(garment_id, number)
    except GarmentNotFoundError as error:
        raise _not_found(error) from None
    return jsonify(_garment_version_json(record))
