"""The Sketch2Cloth server: the REST API of conventions.md and the web app, from one origin.

    from sketch2cloth.server import create_app
    app = create_app({"STORE": "/var/lib/sketch2cloth"})   # loads the shipped model once

Production: ``gunicorn 'sketch2cloth.server:create_app()'`` (see ``serve.py``); one machine:
``sketch2cloth serve``. Modules: ``api.py`` (the endpoints), ``store.py`` (garments on disk),
``gate.py`` (bounded access to the model), ``uploads.py`` (reading sketches and JSON bodies),
``errors.py`` (the error JSON), ``openapi.py`` (the API's document), ``web.py`` (the built web
app), ``config.py`` (settings), ``serve.py`` (the ``serve`` command).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, Protocol

from flask import Flask
from flask_cors import CORS

from sketch2cloth.pipeline import Pipeline
from sketch2cloth.server import api, web
from sketch2cloth.server.config import Settings
from sketch2cloth.server.errors import register_error_handlers
from sketch2cloth.server.gate import InferenceGate
from sketch2cloth.server.store import GarmentStore
from sketch2cloth.server.uploads import MAX_BODY_BYTES


class SketchPipeline(Protocol):
    """What the server needs of a pipeline (``sketch2cloth.pipeline.Pipeline`` is one).

    ``info``: a dict with at least ``name``, ``version`` and ``architecture``.
    ``generate(sketch_bytes, resolution)``: a ``Garment3D`` (vertices, faces, latent, timings,
    ``stats()``); raises SketchError / BlankSketchError, EmptySurfaceError or PipelineError.
    """

    info: dict

    def generate(self, sketch: Any, resolution: int = 128) -> Any: ...


@dataclass(frozen=True)
class Services:
    """What the views share, kept in ``app.extensions["sketch2cloth"]``."""

    settings: Settings
    pipeline: SketchPipeline
    store: GarmentStore
    gate: InferenceGate


def create_app(config: dict[str, Any] | None = None) -> Flask:
    """Build the Flask application.

    Args:
        config: settings (keys of ``config.Settings``: STORE, CHECKPOINT, QUEUE_LIMIT, ...;
            any not given come from ``SKETCH2CLOTH_*`` environment variables or defaults),
            Flask's own keys (TESTING, ...), and optionally PIPELINE: a ready pipeline object
            to use instead of loading CHECKPOINT (tests pass a stand-in here).

    Returns:
        the app, with the model loaded (once, here) and the store opened (and recovered).

    Raises:
        SettingsError: a setting with an unusable value.
        CheckpointError: the model cannot be loaded.
    """
    config = dict(config or {})
    pipeline = config.pop("PIPELINE", None)
    settings = Settings.from_mapping(config)
    app = Flask(__name__, static_folder=None)
    # Werkzeug would answer a path with doubled slashes (an empty id, or "%2F") with a 308 to the
    # merged path, another resource; an unknown garment is a 404 whatever its id looks like.
    app.url_map.merge_slashes = False
    app.config.update({k: v for k, v in config.items() if k not in Settings.keys()})
    app.config["MAX_CONTENT_LENGTH"] = MAX_BODY_BYTES
    app.config["MAX_FORM_MEMORY_SIZE"] = MAX_BODY_BYTES

    if pipeline is None:
        pipeline = Pipeline.load(settings.checkpoint, threads=settings.threads)
    app.extensions["sketch2cloth"] = Services(
        settings, pipeline, GarmentStore(settings.store),
        InferenceGate(settings.queue_limit, settings.queue_timeout))

    CORS(app, resources={r"/api/*": {"origins": list(settings.cors_origins)}},
         expose_headers=["Location", "Retry-After", "Content-Disposition", "ETag"])
    register_error_handlers(app)
    app.register_blueprint(api.bp)
    app.register_blueprint(web.bp)
    return app
