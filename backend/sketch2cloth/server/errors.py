"""Every error the server answers is ``{"error": {"code": ..., "message": ...}}`` (conventions.md).

Views raise ``ApiError`` (or let a werkzeug ``HTTPException`` through: 404 for an unknown route,
405, 413 for a body over MAX_CONTENT_LENGTH); the handlers registered here turn each into that
JSON with its status. Anything else is a bug: it is logged and answered with a JSON 500, so even
a bug does not leak an HTML page or a traceback to the client.
"""

from __future__ import annotations

import re

from flask import Flask, Response, jsonify, request
from werkzeug.exceptions import HTTPException


class ApiError(Exception):
    """An error answer: HTTP ``status``, a machine-readable ``code``, a sentence for people.

    Args:
        status: 4xx (or 503 for a full queue).
        code: snake_case name of the error, e.g. ``blank_sketch``.
        message: what is wrong, for the person who sent the request.
        headers: extra response headers (``Retry-After``).
    """

    def __init__(self, status: int, code: str, message: str,
                 headers: dict[str, str] | None = None) -> None:
        super().__init__(message)
        self.status = status
        self.code = code
        self.message = message
        self.headers = headers or {}


def error_response(status: int, code: str, message: str,
                   headers: dict[str, str] | None = None) -> Response:
    """The JSON error response of conventions.md."""
    response = jsonify({"error": {"code": code, "message": message}})
    response.status_code = status
    response.headers.update(headers or {})
    return response


_HTTP_CODES = {413: "too_large", 415: "unsupported_media_type"}


def _http_code(error: HTTPException) -> str:
    """``Not Found`` -> ``not_found``; a few get the names the API uses elsewhere."""
    return _HTTP_CODES.get(error.code or 0) or re.sub(r"[^a-z0-9]+", "_",
                                                      (error.name or "error").lower()).strip("_")


def register_error_handlers(app: Flask) -> None:
    """Answer ApiError, HTTPException and any other exception as JSON errors."""

    @app.errorhandler(ApiError)
    def _api_error(error: ApiError) -> Response:
        return error_response(error.status, error.code, error.message, error.headers)

    @app.errorhandler(HTTPException)
    def _http_error(error: HTTPException) -> Response | HTTPException:
        if error.code is None or error.code < 400:  # redirects are not errors
            return error
        message = error.description or error.name
        if error.code == 413:
            message = (f"the request body is larger than {app.config['MAX_CONTENT_LENGTH']} "
                       f"bytes, the most this server takes")
        elif error.code == 404:  # werkzeug's text speaks of URLs typed by hand
            message = (f"there is no {request.path} on this server; the API's routes are listed "
                       f"in /api/openapi.json")
        elif error.code == 405:
            message = f"{request.method} is not allowed on {request.path}"
        headers = {k: v for k, v in error.get_headers() if k.lower() in ("allow", "retry-after")}
        return error_response(error.code, _http_code(error), message, headers)

    @app.errorhandler(Exception)
    def _bug(error: Exception) -> Response:
        app.logger.exception("unhandled error", exc_info=error)
        return error_response(500, "internal_error",
                              "the server failed on this request; this is a bug, please report it")
