"""Reading what a client sends: a sketch image (multipart or base64 JSON) and JSON bodies.

The checks that need no decoding happen here, before a request waits for the model: the body's
kind (415), the image's size in bytes (413), its format from its header (415: only PNG, JPEG,
WebP) and its dimensions (413: at most 4096 x 4096). Whether the drawing is usable (blank, a
photo) is the pipeline's to say (422).
"""

from __future__ import annotations

import base64
import binascii
import io
import json
import re
from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

from flask import Request
from PIL import Image, UnidentifiedImageError
from werkzeug.datastructures import MultiDict

from sketch2cloth.server.errors import ApiError
from sketch2cloth.sketch.preprocess import MAX_SIDE

MAX_SKETCH_BYTES = 4 * 1024 * 1024
"""Largest accepted sketch file, bytes (4 MB)."""

MAX_BODY_BYTES = 2 * (MAX_SKETCH_BYTES * 4 // 3) + 64 * 1024
"""Largest accepted request body: a 4 MB sketch and a 4 MB side view in base64 JSON, with room
for the rest."""

ACCEPTED_FORMATS = ("PNG", "JPEG", "WEBP")
_NAMED_OTHERS = ("GIF", "BMP", "TIFF", "ICO")
_DATA_URL = re.compile(r"data:(?P<mime>[^;,]*)(?P<params>(?:;[^;,]*)*),(?P<data>.*)", re.DOTALL)
_IMAGE_MIMES = {"", "image/png", "image/jpeg", "image/jpg", "image/webp"}


@dataclass(frozen=True)
class SketchUpload:
    """A sketch as received: its encoded bytes, format ("PNG", "JPEG", "WEBP") and size."""

    data: bytes
    format: str
    width: int
    height: int


def _too_large(what: str) -> ApiError:
    return ApiError(413, "too_large", f"{what} is larger than {MAX_SKETCH_BYTES} bytes (4 MB)")


def decode_base64_image(text: str, what: str = "the sketch") -> bytes:
    """The bytes of a sketch sent as text: base64, or a data URL ``data:image/png;base64,...``.

    Whitespace (line breaks of wrapped base64) is ignored.

    Raises:
        ApiError: 400 for text that is not base64, 415 for a data URL of another media type,
            413 for more than MAX_SKETCH_BYTES once decoded.
    """
    text = text.strip()
    match = _DATA_URL.fullmatch(text)
    if match:
        mime = match["mime"].strip().lower()
        if mime not in _IMAGE_MIMES:
            raise ApiError(415, "unsupported_media_type",
                           f"the data URL holds {mime!r}; send a PNG, JPEG or WebP image")
        if "base64" not in [p.strip().lower() for p in match["params"].split(";")]:
            raise ApiError(400, "bad_request", f"{what}'s data URL must be base64 "
                           "(data:image/png;base64,...)")
        text = match["data"]
    elif text.startswith("data:"):
        raise ApiError(400, "bad_request", "malformed data URL; expected "
                       "data:image/png;base64,<data>")
    compact = "".join(text.split())
    if len(compact) > MAX_SKETCH_BYTES * 4 // 3 + 4:
        raise _too_large(what)
    try:
        data = base64.b64decode(compact, validate=True)
    except (binascii.Error, ValueError):
        raise ApiError(400, "bad_request", f"{what}'s text is neither base64 nor a base64 "
                       "data URL") from None
    if len(data) > MAX_SKETCH_BYTES:
        raise _too_large(what)
    return data


def inspect_image(data: bytes, what: str = "the sketch") -> SketchUpload:
    """Check an encoded sketch's format and dimensions from its header (no full decode).

    Raises:
        ApiError: 413 over MAX_SKETCH_BYTES or MAX_SIDE pixels a side, 415 not PNG/JPEG/WebP.
    """
    if len(data) > MAX_SKETCH_BYTES:
        raise _too_large(what)
    if not data:
        raise ApiError(415, "unsupported_media_type", f"{what} is empty; send a PNG, JPEG "
                       "or WebP image")
    try:
        with Image.open(io.BytesIO(data), formats=ACCEPTED_FORMATS) as image:
            fmt, (width, height) = image.format, image.size
    except Image.DecompressionBombError as error:
        raise ApiError(413, "too_large", f"the image has too many pixels: {error}") from None
    except (UnidentifiedImageError, OSError, SyntaxError, ValueError):
        raise ApiError(415, "unsupported_media_type", _not_accepted(data, what)) from None
    if max(width, height) > MAX_SIDE:
        raise ApiError(413, "too_large", f"the image is {width}x{height} pixels; at most "
                       f"{MAX_SIDE} per side")
    return SketchUpload(data, fmt, width, height)


def _not_accepted(data: bytes, what: str = "the sketch") -> str:
    """What to tell a client whose sketch is no PNG, JPEG or WebP; names a few formats."""
    try:
        with Image.open(io.BytesIO(data), formats=_NAMED_OTHERS) as image:
            return f"{what} is a {image.format} image; send a PNG, JPEG or WebP image"
    except (UnidentifiedImageError, OSError, SyntaxError, ValueError,
            Image.DecompressionBombError):
        return f"{what} is not a PNG, JPEG or WebP image"


def json_body(request: Request) -> dict[str, Any]:
    """The request's JSON object body.

    Raises:
        ApiError: 415 if the body is not declared JSON, 400 if it is not a JSON object.
    """
    if not request.is_json:
        raise ApiError(415, "unsupported_media_type",
                       f"send a JSON body (Content-Type: application/json), not "
                       f"{request.mimetype or 'no content type'}")
    try:
        body = request.get_json(silent=True)
    except RecursionError:  # a document nested too deep for the parser
        body = None
    if not isinstance(body, dict):
        raise ApiError(400, "bad_request", "the body must be a JSON object")
    return body


def _image_bytes(request: Request, fields: Mapping[str, Any], name: str, what: str,
                 not_text: str) -> bytes | None:
    """The encoded bytes of the image field ``name`` (``what``, in messages): a multipart file
    field or a text field holding base64 / a data URL, or a base64 string of a JSON body; None
    when there is none (or a JSON null).

    Raises:
        ApiError: 400 ``not_text`` (``{type}``: the value's type) for a JSON value that is no
            string, else as ``decode_base64_image``.
    """
    if request.mimetype == "multipart/form-data":
        upload = request.files.get(name)
        if upload is not None:
            return upload.stream.read(MAX_SKETCH_BYTES + 1)
        return decode_base64_image(fields[name], what) if name in fields else None
    value = fields.get(name)
    if value is None:
        return None
    if not isinstance(value, str):
        raise ApiError(400, "bad_request", not_text.format(type=type(value).__name__))
    return decode_base64_image(value, what)


def sketch_and_fields(request: Request) -> tuple[SketchUpload, Mapping[str, Any]]:
    """The request's sketch and its other fields (the JSON body, or the multipart form).

    Multipart: a file field ``sketch`` (or a text field holding base64 / a data URL) and other
    text fields. JSON: ``{"sketch": "<base64 or data URL>", ...}``.
    """
    if request.mimetype == "multipart/form-data":
        fields, missing = request.form, "the multipart body has no field 'sketch'"
    elif request.is_json:
        fields = json_body(request)
        missing = "the JSON body needs 'sketch': a base64 string or a data URL of the image"
    else:
        raise ApiError(415, "unsupported_media_type",
                       "send the sketch as multipart/form-data (file field 'sketch') or as JSON "
                       "{\"sketch\": \"<base64 or data URL>\"}")
    data = _image_bytes(request, fields, "sketch", "the sketch", missing)
    if data is None:
        raise ApiError(400, "bad_request", missing)
    return inspect_image(data), fields


def optional_image(request: Request, fields: Mapping[str, Any], name: str
                   ) -> SketchUpload | None:
    """A second image a request may carry beside its sketch (``side``), read and checked as the
    sketch is (``_image_bytes``, ``inspect_image``); None when the request has no such field
    (or a JSON null).

    Raises:
        ApiError: 400 for a JSON value that is not a string, else as ``inspect_image``.
    """
    what = f"the {name} view"
    data = _image_bytes(request, fields, name, what, f"'{name}' must be a base64 string or a "
                        "data URL of the image, got {type}")
    return None if data is None else inspect_image(data, what)


def json_field(fields: Mapping[str, Any], name: str) -> Any:
    """A field that holds JSON: as sent in a JSON body, or parsed from a multipart text field.

    Raises:
        ApiError: 400 if it is missing or (in a form) not valid JSON.
    """
    if name not in fields:
        raise ApiError(400, "bad_request", f"the request needs the field {name!r}")
    value = fields[name]
    if not isinstance(fields, MultiDict):  # a JSON body: already parsed
        return value
    try:
        return json.loads(value)
    except (ValueError, RecursionError):
        raise ApiError(400, "bad_request", f"the form field {name!r} must hold JSON") from None
