"""The built web app, served from the same origin as the API.

``WEB_ROOT`` (default ``frontend/dist/browser``, where ``ng build --output-path dist`` puts it)
holds ``index.html`` and its assets. A path that names a file there gets that file; any other
path outside ``/api`` gets ``index.html``, so the app's own routes survive a reload. Paths are
joined with werkzeug's ``safe_join``: nothing outside ``WEB_ROOT`` is served.
"""

from __future__ import annotations

from pathlib import Path

from flask import Blueprint, Response, current_app, send_from_directory
from werkzeug.routing import PathConverter
from werkzeug.security import safe_join

from sketch2cloth.server.errors import ApiError

bp = Blueprint("web", __name__)


class AppPathConverter(PathConverter):
    """A path that is not under ``api/``: unknown API paths stay 404 (or 405), never the app."""

    regex = r"(?!api(?:/|$))[^/].*?"


bp.record_once(lambda state: state.app.url_map.converters.setdefault("app_path",
                                                                     AppPathConverter))


@bp.get("/", defaults={"path": ""})
@bp.get("/<app_path:path>")
def app_file(path: str) -> Response:
    root = current_app.extensions["sketch2cloth"].settings.web_root
    if not (root / "index.html").is_file():
        raise ApiError(404, "not_found", "the web app is not built on this server; the REST "
                       "API is under /api (see /api/openapi.json)")
    target = safe_join(str(root), path) if path else None
    if target is not None and Path(target).is_file():
        return send_from_directory(root, path)
    response = send_from_directory(root, "index.html")
    response.cache_control.no_cache = True
    return response
