"""The REST API: its OpenAPI document checked against real responses, input checks, the queue,
real server processes (restart, SIGKILL during writes, two workers on one store, a real model
checkpoint) and property-based fuzzing of every operation of the document.

Most tests serve a stand-in pipeline (``FakePipeline``: the sketch is checked exactly as the
real pipeline checks it, the garment is a procedural t-shirt), since a randomly initialised
model gives meshes of no particular shape. ``python tests/test_server.py --port 0 --store DIR``
serves it (the integration tests and ``benchmarks/load_test.py --fake`` use this).
"""

from __future__ import annotations

import argparse
import base64
import functools
import http.client
import io
import json
import os
import signal
import subprocess
import sys
import threading
import time
import urllib.parse
import uuid
from dataclasses import dataclass
from pathlib import Path

import cv2
import numpy as np
import pytest
import trimesh
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from jsonschema import Draft202012Validator
from openapi_spec_validator import validate
from PIL import Image

from sketch2cloth.edit.contour import contour_samples, sketch_ink
from sketch2cloth.edit.optimize import EditResult, EditSettings
from sketch2cloth.extract.field import EmptySurfaceError
from sketch2cloth.garments.generate import generate_garment
from sketch2cloth.pipeline import (
    EXPORT_REVISION,
    HELD_VIEW_LIMIT,
    HELD_VIEW_WEIGHT,
    KEEP_INSIDE,
    Garment3D,
    Pipeline,
)
from sketch2cloth.render.camera import Camera, azimuth_camera
from sketch2cloth.render.contours import render_sketch
from sketch2cloth.server import create_app
from sketch2cloth.server.config import Settings, SettingsError, default_store
from sketch2cloth.server.openapi import openapi_document
from sketch2cloth.server.serve import add_serve_arguments, serve_app
from sketch2cloth.server.serve import main as serve_main
from sketch2cloth.server.store import GarmentStore, is_valid_id
from sketch2cloth.server.uploads import MAX_BODY_BYTES
from sketch2cloth.sketch.opening import FrontOpening
from sketch2cloth.sketch.preprocess import prepare_sketch
from sketch2cloth.warp import GRID, SilhouetteWarp

REPO = Path(__file__).resolve().parents[1]
PYTHON = sys.executable
SERVER_ENV = {**os.environ, "OMP_NUM_THREADS": "1", "PYTHONPATH": str(REPO / "backend")}


# ------------------------------------------------------------------------- the stand-in


@functools.cache
def _tshirt():
    return generate_garment("tshirt", 0)


@functools.cache
def _edited_tshirt():
    return generate_garment("tshirt", 1)


class FakePipeline:
    """The pipeline's interface with a fixed procedural garment instead of a model."""

    info = {"name": "procedural-stand-in", "version": "0",
            "architecture": "generate_garment('tshirt', 0) for every sketch"}
    box = ([1.05, 0.95, 1.0], [0.01, -0.02, 0.0])
    """The stretch every generated garment reports (``Garment3D.box_scale``, ``box_offset``)."""
    reading = ("outline", 9.25)
    """What every generated garment says was read (``Garment3D.reading``, ``misfit_px``)."""
    opening = {"y": [0.4, 0.0, -0.4], "left": [-0.02, -0.03, -0.03], "right": [0.02, 0.03, 0.04]}
    """The front opening every generated garment says its sketch drew (``Garment3D.opening``)."""
    widen = 0.01
    """How far each edit moves the opening's front edges apart, as a redrawn front view can."""
    warp = SilhouetteWarp(np.full((GRID, GRID), 0.5), np.full((GRID, GRID), -0.25))
    """The silhouette warp every generated garment reports (``Garment3D.warp``)."""

    def __init__(self) -> None:
        self.edit_boxes: list = []  # the ``box`` each edit was given
        self.edit_openings: list = []  # and the ``opening``
        self.edit_warps: list = []  # and the ``warp``
        self.edit_holds: list = []  # and the views to hold, with their weight and limit
        self.edit_latents: list = []  # and the code it starts from

    def generate(self, sketch, resolution: int = 128, fit: bool = False,
                 side=None) -> Garment3D:
        """The procedural t-shirt (fitted: the next one, latent 1, with an ``EditResult``;
        with a side view, a second ``EditResult`` in ``side``)."""
        t = time.perf_counter()
        prepare_sketch(sketch)  # SketchError / BlankSketchError, as the real pipeline raises
        if side is not None:
            prepare_sketch(side)
        g = _edited_tshirt() if fit else _tshirt()
        z = np.full(16, float(fit), np.float32)
        garment = Garment3D(g.vertices, g.faces, z, {"prepare": time.perf_counter() - t,
                                                     "total": time.perf_counter() - t})
        if fit:
            garment.edit = EditResult(z, (g.vertices, g.faces), steps=1, fits=[1.0],
                                      start_fit=2.0, fit=1.0, radius=1.0)
            garment.timings["fit"] = 0.0
        if side is not None:
            garment.side = EditResult(z, (g.vertices, g.faces), steps=2, fits=[3.0], start_fit=4.0,
                                      fit=3.0, radius=1.0)
            garment.timings["side"] = 0.0
        garment.box_scale, garment.box_offset = (np.array(x) for x in self.box)
        garment.reading, garment.misfit_px = self.reading
        garment.opening = FrontOpening.from_json(self.opening)
        garment.warp = self.warp
        return garment

    def edit(self, latent, sketch, camera, *, mesh=None, settings=None,
             resolution: int = 128, box=None, opening=None, warp=None, hold=()) -> Garment3D:
        """The checks of Pipeline.edit, then the next procedural t-shirt, latent + 1."""
        t = time.perf_counter()
        self.edit_boxes.append(box)
        self.edit_latents.append(np.asarray(latent, np.float32).copy())
        self.edit_openings.append(opening)
        self.edit_warps.append(warp)
        self.edit_holds.append((tuple(hold), settings and settings.hold_weight,
                                settings and settings.hold_limit,
                                settings and settings.keep_inside))
        sketch_ink(sketch, camera)  # SketchError / BlankSketchError
        contour_samples(*(mesh or (_tshirt().vertices, _tshirt().faces)), camera)
        g = _edited_tshirt()
        z = np.asarray(latent, np.float32) + 1
        result = EditResult(z, (g.vertices, g.faces), steps=1, fits=[1.0], start_fit=2.0,
                            fit=1.0, seconds=time.perf_counter() - t, radius=1.0,
                            held_px=1.25 if hold else None, held_limited=bool(hold))
        moved = None  # a front view redrawn with the front edges apart moves the opening
        if opening is not None:
            o = FrontOpening.from_json(opening)
            moved = FrontOpening(o.y, o.left - self.widen, o.right + self.widen, o.closed)
        return Garment3D(g.vertices, g.faces, z, {"edit": result.seconds,
                                                  "total": time.perf_counter() - t},
                         edit=result, opening=moved)


def _serve_fake(argv: list[str]) -> None:
    parser = argparse.ArgumentParser(description="Serve the API with the stand-in pipeline.")
    add_serve_arguments(parser)
    parser.add_argument("--capture-max-side", type=int)
    args = parser.parse_args(argv)
    app = create_app({"PIPELINE": FakePipeline(), "STORE": args.store,
                      "QUEUE_LIMIT": args.queue_limit, "CAPTURE_MAX_SIDE": args.capture_max_side})
    serve_app(app, args.host, args.port)


# ------------------------------------------------------------------------- images


def _encode(image: np.ndarray, ext: str = ".png") -> bytes:
    ok, data = cv2.imencode(ext, image)
    assert ok
    return data.tobytes()


@functools.cache
def _sketch_gray() -> np.ndarray:
    g = generate_garment("skirt", 3)
    return render_sketch(g.vertices, g.faces, azimuth_camera(0))


def sketch_png() -> bytes:
    return _encode(_sketch_gray())


def blank_png() -> bytes:
    return _encode(np.full((120, 90), 255, np.uint8))


def gif_bytes() -> bytes:
    buffer = io.BytesIO()
    Image.fromarray(_sketch_gray()).save(buffer, format="GIF")
    return buffer.getvalue()


def wide_png() -> bytes:
    """4097 x 16 pixels: small in bytes, too wide."""
    return _encode(np.full((16, 4097), 255, np.uint8))


@functools.cache
def heavy_png() -> bytes:
    """A valid PNG just over 4 MB (incompressible noise)."""
    noise = np.random.default_rng(0).integers(0, 256, (1200, 1200, 3), dtype=np.uint8)
    data = _encode(noise)
    assert 4 * 2**20 < len(data) < 5 * 2**20
    return data


def multipart(fields: dict[str, tuple[str, bytes, str] | str]) -> tuple[bytes, str]:
    """Encode form fields (files as (filename, bytes, content type)); returns body, type."""
    boundary = uuid.uuid4().hex
    parts = []
    for name, value in fields.items():
        if isinstance(value, tuple):
            filename, data, ctype = value
            head = (f'Content-Disposition: form-data; name="{name}"; filename="{filename}"\r\n'
                    f"Content-Type: {ctype}\r\n\r\n")
        else:
            head, data = f'Content-Disposition: form-data; name="{name}"\r\n\r\n', value.encode()
        parts.append(f"--{boundary}\r\n".encode() + head.encode() + data + b"\r\n")
    body = b"".join(parts) + f"--{boundary}--\r\n".encode()
    return body, f"multipart/form-data; boundary={boundary}"


# ------------------------------------------------------------------------- the document


def conforms(doc: dict, method: str, template: str, status: int, headers, body: bytes) -> None:
    """Assert that a response is one the OpenAPI document describes for this operation."""
    operation = doc["paths"][template][method.lower()]
    assert str(status) in operation["responses"], (
        f"{method} {template} answered {status}, which its document does not list: {body[:300]}")
    spec = operation["responses"][str(status)]
    for name in spec.get("headers", {}):
        assert headers.get(name), f"{method} {template} {status} lacks header {name}"
    content = spec.get("content")
    if not content:
        assert body == b""
        return
    media = (headers.get("Content-Type") or "").split(";")[0].strip()
    assert media in content, f"{method} {template} {status} answered {media!r}"
    if media == "application/json":
        schema = {"components": doc["components"], **content[media]["schema"]}
        Draft202012Validator(schema, format_checker=Draft202012Validator.FORMAT_CHECKER
                             ).validate(json.loads(body))
    elif media == "image/png":
        assert body.startswith(b"\x89PNG\r\n\x1a\n")
    else:
        assert len(body) > 0


def _template(path: str) -> str:
    """The document's path template of a request path."""
    parts = urllib.parse.urlsplit(path).path.split("/")
    if len(parts) >= 4 and parts[2] == "garments":
        parts[3] = "{id}"
    return "/".join(parts)


class ApiClient:
    """Requests against a Flask test client or a real server, each checked against the doc."""

    def __init__(self, send, doc: dict | None = None) -> None:
        self._send = send
        self.doc = doc

    def __call__(self, method: str, path: str, body: bytes | None = None,
                 content_type: str | None = None, headers: dict | None = None,
                 check: bool = True):
        status, response_headers, data = self._send(method, path, body, content_type,
                                                    headers or {})
        if check:
            conforms(self.doc, method, _template(path), status, response_headers, data)
        return Response(status, response_headers, data)

    def json(self, method: str, path: str, value) -> Response:
        return self(method, path, json.dumps(value).encode(), "application/json")

    def upload(self, data: bytes, ctype: str = "image/png", **fields) -> Response:
        body, content_type = multipart({"sketch": ("sketch", data, ctype), **fields})
        return self("POST", "/api/garments", body, content_type)


class Response:
    def __init__(self, status: int, headers, data: bytes) -> None:
        self.status, self.headers, self.data = status, headers, data

    @property
    def json(self):
        return json.loads(self.data)

    @property
    def error_code(self) -> str:
        return self.json["error"]["code"]


def _flask_sender(client):
    def send(method, path, body, content_type, headers):
        response = client.open(path, method=method, data=body, content_type=content_type,
                               headers=headers)
        return response.status_code, response.headers, response.get_data()
    return send


def _http_sender(base: str, timeout: float = 60.0):
    host, port = urllib.parse.urlsplit(base).netloc.split(":")

    def send(method, path, body, content_type, headers):
        connection = http.client.HTTPConnection(host, int(port), timeout=timeout)
        try:
            all_headers = dict(headers)
            if content_type:
                all_headers["Content-Type"] = content_type
            connection.request(method, path, body=body, headers=all_headers)
            response = connection.getresponse()
            return response.status, response.headers, response.read()
        finally:
            connection.close()
    return send


# ------------------------------------------------------------------------- fixtures


@pytest.fixture(scope="module")
def doc(tmp_path_factory):
    app = create_app({"PIPELINE": FakePipeline(), "STORE": tmp_path_factory.mktemp("doc")})
    return app.test_client().get("/api/openapi.json").get_json()


def _app(tmp_path, **config):
    return create_app({"PIPELINE": FakePipeline(), "STORE": tmp_path / "store", "TESTING": True,
                       **config})


@pytest.fixture
def app(tmp_path):
    return _app(tmp_path)


@pytest.fixture
def api(app, doc):
    return ApiClient(_flask_sender(app.test_client()), doc)


class Server:
    """A real server process on 127.0.0.1 (port chosen by the OS); ``ready()`` waits for it."""

    def __init__(self, command: list[str], log: Path) -> None:
        self.log = log
        self.url = ""
        self.process = subprocess.Popen(command, stdout=subprocess.PIPE,
                                        stderr=open(log, "wb"), env=SERVER_ENV, cwd=REPO,
                                        text=True)

    def ready(self) -> Server:
        line = self.process.stdout.readline()
        if not line.startswith("serving on "):
            self.process.kill()
            raise RuntimeError(f"no server: {line!r} {self.log.read_text()[-2000:]}")
        self.url = line.split()[-1]
        return self

    def stop(self) -> None:
        if self.process.poll() is None:
            self.process.send_signal(signal.SIGTERM)
            self.process.wait(20)

    def kill(self) -> None:
        os.kill(self.process.pid, signal.SIGKILL)
        self.process.wait(20)


def fake_server(store: Path, log: Path, *extra: str) -> Server:
    return Server([PYTHON, str(Path(__file__).resolve()), "--port", "0", "--store", str(store),
                   *extra], log)


@dataclass
class Live:
    """Two real workers with the stand-in pipeline on one store; ``api`` talks to the first."""

    server: Server
    second: Server
    store: Path
    api: ApiClient


@pytest.fixture(scope="module")
def live(tmp_path_factory, doc):
    folder = tmp_path_factory.mktemp("live")
    # Started together: each takes seconds to import torch.
    server = fake_server(folder / "store", folder / "server.log", "--capture-max-side", "512")
    second = fake_server(folder / "store", folder / "second.log")
    server.ready(), second.ready()
    yield Live(server, second, folder / "store", ApiClient(_http_sender(server.url), doc))
    server.stop()
    second.stop()


# ------------------------------------------------------------------------- the document


def test_the_document_is_valid_openapi_and_lists_exactly_the_served_routes(app, doc):
    validate(doc)
    served = set()
    for rule in app.url_map.iter_rules():
        if rule.rule.startswith("/api/"):
            path = rule.rule.replace("<garment_id>", "{id}")
            served |= {(path, m.lower()) for m in rule.methods - {"HEAD", "OPTIONS"}}
    documented = {(path, m) for path, item in doc["paths"].items() for m in item}
    assert served == documented


# ------------------------------------------------------------------------- the garment lifecycle


def _lifecycle(api: ApiClient) -> None:
    created = api.upload(sketch_png(), resolution="64")
    assert created.status == 201
    body = created.json
    gid = body["id"]
    assert is_valid_id(gid) and body["version"] == 1 and body["resolution"] == 64
    assert body["stats"]["faces"] == len(_tshirt().faces)
    assert body["timings"]["total"] > 0
    assert created.headers["Location"].endswith(f"/api/garments/{gid}")

    garment = api("GET", f"/api/garments/{gid}").json
    assert garment["current_version"] == 1 and [v["version"] for v in garment["versions"]] == [1]
    assert garment["name"] is None and body["name"] is None  # none was given

    for fmt, url in body["files"].items():
        mesh = api("GET", url)
        assert mesh.status == 200
        assert f"garment-{gid}-v1.{fmt}" in mesh.headers["Content-Disposition"]
        loaded = trimesh.load(io.BytesIO(mesh.data), file_type=fmt, force="mesh", process=False)
        assert len(loaded.faces) == body["stats"]["faces"]
        np.testing.assert_allclose(loaded.bounds, trimesh.Trimesh(
            _tshirt().vertices, _tshirt().faces, process=False).bounds, atol=1e-5)
        current = api("GET", garment["files"][fmt])
        assert current.data == mesh.data and "no-cache" in current.headers["Cache-Control"]
        again = api("GET", url, headers={"If-None-Match": mesh.headers["ETag"]})
        assert again.status == 304

    camera = {"position": [2.5, 0.3, 0.0], "projection": "perspective", "fov_deg": 50,
              "image_size": [200, 150]}
    shot = api.json("POST", f"/api/garments/{gid}/capture", {"camera": camera})
    assert shot.status == 200
    image = cv2.imdecode(np.frombuffer(shot.data, np.uint8), cv2.IMREAD_GRAYSCALE)
    expected = render_sketch(_tshirt().vertices, _tshirt().faces, Camera.from_json(camera))
    assert image.shape == (150, 200) and (image < 128).sum() > 100
    np.testing.assert_array_equal(image, expected)

    # Edit with the captured view (redrawn: the lower quarter erased), as the web app does.
    redrawn = image.copy()
    redrawn[110:] = 255
    edited = api.json("POST", f"/api/garments/{gid}/edit", {
        "sketch": "data:image/png;base64," + base64.b64encode(_encode(redrawn)).decode(),
        "camera": camera, "steps": 3})
    assert edited.status == 200
    assert edited.json["version"] == 2 and edited.json["source"] == "edit"
    assert edited.json["edit"]["changed"] and edited.json["stats"]["faces"] == len(
        _edited_tshirt().faces)
    body, ctype = multipart({"sketch": ("v.png", _encode(redrawn), "image/png"),
                             "camera": json.dumps(camera)})
    assert api("POST", f"/api/garments/{gid}/edit", body, ctype).json["version"] == 3
    garment = api("GET", f"/api/garments/{gid}").json
    assert garment["current_version"] == 3
    assert [v["source"] for v in garment["versions"]] == ["sketch", "edit", "edit"]
    v1 = api("GET", f"/api/garments/{gid}/mesh.obj?version=1").data
    assert api("GET", f"/api/garments/{gid}/mesh.obj").data != v1

    reset = api("POST", f"/api/garments/{gid}/reset")
    assert reset.status == 200 and reset.json["version"] == 1 and reset.json["id"] == gid
    garment = api("GET", f"/api/garments/{gid}").json
    assert garment["current_version"] == 1 and len(garment["versions"]) == 3  # history stays
    assert api("GET", garment["files"]["obj"]).data == v1

    assert api("DELETE", f"/api/garments/{gid}").status == 204
    for method, path in [("GET", ""), ("GET", "/mesh.obj"), ("POST", "/reset"),
                         ("POST", "/edit"), ("DELETE", "")]:
        gone = api(method, f"/api/garments/{gid}{path}")
        assert gone.status == 404 and gone.error_code == "not_found"
    gone = api.json("POST", f"/api/garments/{gid}/capture", {"camera": {}})
    assert gone.status == 404


def test_reset_to_a_named_version_and_edit_from_it(tmp_path, doc):
    """A garment's history can be walked: reset with a version makes that one current (its
    mesh is served and the next edit starts from its code, stored as a new version, the
    history kept); no version, or no JSON body, is version 1 as before; a version that is no
    positive integer is a 400 and one the garment lacks a 404, the current version kept."""
    fake = FakePipeline()
    app = _app(tmp_path, PIPELINE=fake)
    api = ApiClient(_flask_sender(app.test_client()), doc)
    gid = api.upload(sketch_png()).json["id"]
    front, shot = _front_view_sketch(api, gid)
    for _ in range(2):
        assert api.json("POST", f"/api/garments/{gid}/edit",
                        {"sketch": shot, "camera": front, "steps": 3}).status == 200
    v2 = api("GET", f"/api/garments/{gid}/mesh.obj?version=2").data

    back = api.json("POST", f"/api/garments/{gid}/reset", {"version": 2})
    assert back.status == 200 and back.json["version"] == 2 and back.json["source"] == "edit"
    garment = api("GET", f"/api/garments/{gid}").json
    assert garment["current_version"] == 2 and len(garment["versions"]) == 3
    assert api("GET", f"/api/garments/{gid}/mesh.obj").data == v2

    edited = api.json("POST", f"/api/garments/{gid}/edit",
                      {"sketch": shot, "camera": front, "steps": 3})
    assert edited.status == 200 and edited.json["version"] == 4
    np.testing.assert_array_equal(fake.edit_latents[-1], np.full(16, 1.0))  # version 2's code
    versions = api("GET", f"/api/garments/{gid}").json["versions"]
    assert [v["version"] for v in versions] == [1, 2, 3, 4]
    assert [v.get("parent") for v in versions] == [None, 1, 2, 2]  # 4 branches from 2
    assert edited.json["parent"] == 2

    for body in [{"version": 0}, {"version": -1}, {"version": "2"}, {"version": True},
                 {"version": 1.5}, {"version": None}]:
        bad = api.json("POST", f"/api/garments/{gid}/reset", body)
        assert bad.status == 400 and bad.error_code == "bad_request", body
        assert "positive integer" in bad.json["error"]["message"]
    assert api("POST", f"/api/garments/{gid}/reset", b"[2]", "application/json").status == 400
    missing = api.json("POST", f"/api/garments/{gid}/reset", {"version": 9})
    assert missing.status == 404 and "no version 9" in missing.json["error"]["message"]
    assert api("GET", f"/api/garments/{gid}").json["current_version"] == 4

    for body, ctype in [(None, None), (b"", "application/json"), (b"{}", "application/json"),
                        (b"version=3", "application/x-www-form-urlencoded")]:
        assert api.json("POST", f"/api/garments/{gid}/reset", {"version": 4}).status == 200
        first = api("POST", f"/api/garments/{gid}/reset", body, ctype)
        assert first.status == 200 and first.json["version"] == 1, (body, ctype)


def test_a_garment_is_named_when_made_or_later_and_its_downloads_carry_the_name(api):
    """A name given with the sketch (a form field or JSON) or later (PATCH) is kept, tidied,
    in every answer about the garment and in its downloads' file names; null removes it; a
    name that is no text, empty, too long or holds control characters is a 400 that changes
    nothing."""
    made = api.upload(sketch_png(), name="  Summer   dress ")
    assert made.status == 201 and made.json["name"] == "Summer dress"
    gid = made.json["id"]
    assert api("GET", f"/api/garments/{gid}").json["name"] == "Summer dress"
    obj = api("GET", made.json["files"]["obj"]).headers["Content-Disposition"]
    assert obj == 'attachment; filename="Summer dress-v1.obj"'
    plain = api.json("POST", "/api/garments",
                     {"sketch": base64.b64encode(sketch_png()).decode(), "name": None})
    assert plain.status == 201 and plain.json["name"] is None
    assert api.upload(sketch_png(), name="").json["name"] is None  # a form's empty field

    renamed = api.json("PATCH", f"/api/garments/{gid}", {"name": "Robe d'été: 2/3"})
    assert renamed.status == 200 and renamed.json["name"] == "Robe d'été: 2/3"
    assert renamed.json["current_version"] == 1 and len(renamed.json["versions"]) == 1
    glb = api("GET", f"/api/garments/{gid}/mesh.glb?version=1").headers["Content-Disposition"]
    assert glb == ("attachment; filename=\"Robe d'ete- 2-3-v1.glb\"; "
                   "filename*=UTF-8''Robe%20d%27%C3%A9t%C3%A9-%202-3-v1.glb")
    front, shot = _front_view_sketch(api, gid)
    edited = api.json("POST", f"/api/garments/{gid}/edit",
                      {"sketch": shot, "camera": front, "steps": 3})
    assert edited.json["name"] == "Robe d'été: 2/3"
    assert api("POST", f"/api/garments/{gid}/reset").json["name"] == "Robe d'été: 2/3"

    for body, message in [({"name": 3}, "text"), ({"name": " "}, "empty"),
                          ({"name": "x" * 81}, "at most 80"), ({"name": "a\nb\x07"}, "control"),
                          ({}, "needs 'name'"), ({"name": "x", "id": "y"}, "only the name")]:
        bad = api.json("PATCH", f"/api/garments/{gid}", body)
        assert bad.status == 400 and message in bad.json["error"]["message"], body
    assert api("PATCH", f"/api/garments/{gid}", b"name=x", "text/plain").status == 415
    assert api("PATCH", f"/api/garments/{gid}", b"[1]", "application/json").status == 400
    assert api.json("PATCH", f"/api/garments/{'A' * 22}", {"name": "x"}).status == 404
    refused = api.upload(sketch_png(), name="\u202egpj.obj")
    assert refused.status == 400 and "control" in refused.json["error"]["message"]
    assert api("GET", f"/api/garments/{gid}").json["name"] == "Robe d'été: 2/3"

    cleared = api.json("PATCH", f"/api/garments/{gid}", {"name": None})
    assert cleared.status == 200 and cleared.json["name"] is None
    ply = api("GET", f"/api/garments/{gid}/mesh.ply").headers["Content-Disposition"]
    assert ply == f'attachment; filename="garment-{gid}-v1.ply"'


def _front_view_sketch(api: ApiClient, gid: str) -> tuple[dict, str]:
    """The front camera and the garment's view from it, captured, as an edit's sketch."""
    front = azimuth_camera(0).to_json()
    shot = api.json("POST", f"/api/garments/{gid}/capture", {"camera": front}).data
    return front, "data:image/png;base64," + base64.b64encode(shot).decode()


def test_edits_fit_the_stretched_garment_and_keep_its_stretch_and_opening(tmp_path, doc):
    """generate stretches a garment to its sketch's box, and its code decodes the unstretched
    mesh: every edit, of the garment or of an edit of it, is told the stretch to fit and keep,
    and the jacket's front opening to cut again (and stores the opening the edit made, which a
    front view can move); both survive a restart and show in the API."""
    fake = FakePipeline()
    app = _app(tmp_path, PIPELINE=fake)
    api = ApiClient(_flask_sender(app.test_client()), doc)
    gid = api.upload(sketch_png()).json["id"]
    front, sketch = _front_view_sketch(api, gid)
    for version in (2, 3):
        edited = api.json("POST", f"/api/garments/{gid}/edit", {"sketch": sketch,
                                                                 "camera": front})
        assert edited.status == 200 and edited.json["version"] == version
    assert [tuple(map(list, b)) for b in fake.edit_boxes] == [fake.box, fake.box]
    record = app.extensions["sketch2cloth"].store.get(gid)  # what a restart reads back
    assert [v.info["box"] for v in record.versions] == [
        {"scale": fake.box[0], "offset": fake.box[1]}] * 3
    # And the silhouette warp that came after the stretch, exactly as it was.
    assert fake.edit_warps == [fake.warp.to_json()] * 2
    assert [v.info["warp"] for v in record.versions] == [fake.warp.to_json()] * 3
    stored = SilhouetteWarp.from_json(record.versions[2].info["warp"])
    np.testing.assert_array_equal(stored.dx, fake.warp.dx)
    np.testing.assert_array_equal(stored.dy, fake.warp.dy)
    # Each edit is given its version's opening and the edited garment's is stored.
    o = FrontOpening.from_json(fake.opening)
    openings = [FrontOpening(o.y, o.left - k * fake.widen, o.right + k * fake.widen).to_json()
                for k in range(3)]
    assert fake.edit_openings == openings[:2]
    assert [v.info["opening"] for v in record.versions] == openings
    versions = api("GET", f"/api/garments/{gid}").json["versions"]
    assert [v["opening"] for v in versions] == openings


def test_an_edit_holds_the_views_it_names_and_refuses_bad_ones(tmp_path, doc):
    """``hold``: the cameras go to the pipeline's edit with the person's weight and limit
    (``HELD_VIEW_WEIGHT``, ``HELD_VIEW_LIMIT``), the lines the redraw leaves out inside the
    outline kept (``KEEP_INSIDE``), and are kept with the version; without it nothing is held,
    at the edit's own weight, no limit and the sketch as drawn; a hold that is no list of 1-4
    cameras is a 400."""
    fake = FakePipeline()
    app = _app(tmp_path, PIPELINE=fake)
    api = ApiClient(_flask_sender(app.test_client()), doc)
    gid = api.upload(sketch_png()).json["id"]
    front, sketch = _front_view_sketch(api, gid)
    side = azimuth_camera(90).to_json()
    held = api.json("POST", f"/api/garments/{gid}/edit",
                    {"sketch": sketch, "camera": side, "hold": [front]})
    assert held.status == 200 and held.json["edit"]["held"] == {"moved_px": 1.25,
                                                                  "limited": True}
    assert fake.edit_holds[-1] == ((Camera.from_json(front),), HELD_VIEW_WEIGHT, HELD_VIEW_LIMIT,
                                   KEEP_INSIDE)
    record = app.extensions["sketch2cloth"].store.get(gid)
    assert record.versions[-1].info["hold"] == [Camera.from_json(front).to_json()]
    body, ctype = multipart({"sketch": ("sketch", base64.b64decode(sketch.split(",")[1]),
                                        "image/png"),
                             "camera": json.dumps(side), "hold": json.dumps([front])})
    assert api("POST", f"/api/garments/{gid}/edit", body, ctype).status == 200
    assert fake.edit_holds[-1][1:] == (HELD_VIEW_WEIGHT, HELD_VIEW_LIMIT, KEEP_INSIDE)
    plain = api.json("POST", f"/api/garments/{gid}/edit", {"sketch": sketch, "camera": side})
    assert plain.status == 200 and fake.edit_holds[-1] == ((), EditSettings().hold_weight, None,
                                                           None)
    assert "held" not in plain.json["edit"]
    assert "hold" not in app.extensions["sketch2cloth"].store.get(gid).versions[-1].info
    for hold, code in (("front", "bad_request"), ([], "bad_request"), ([front] * 5, "bad_request"),
                       ([{"position": "up"}], "invalid_camera")):
        bad = api.json("POST", f"/api/garments/{gid}/edit",
                       {"sketch": sketch, "camera": side, "hold": hold})
        assert (bad.status, bad.error_code) == (400, code), hold
    assert len(fake.edit_holds) == 3  # the refused ones never reached the pipeline


def test_a_top_s_drawn_neckline_is_stored_shown_and_given_to_its_edits(tmp_path, doc):
    """A top's neck opening (a closed opening) is kept with its version, shown in the API as
    the schema says, and handed to every edit of it, which cuts it again."""
    fake = FakePipeline()
    fake.opening = {"y": [0.5, 0.3], "left": [-0.1, 0.0], "right": [0.1, 0.0], "closed": True}
    fake.widen = 0.0
    app = _app(tmp_path, PIPELINE=fake)
    api = ApiClient(_flask_sender(app.test_client()), doc)
    gid = api.upload(sketch_png()).json["id"]
    front, sketch = _front_view_sketch(api, gid)
    assert api.json("POST", f"/api/garments/{gid}/edit",
                    {"sketch": sketch, "camera": front}).status == 200
    assert fake.edit_openings == [fake.opening]
    versions = api("GET", f"/api/garments/{gid}").json["versions"]
    assert [v["opening"] for v in versions] == [fake.opening] * 2


def test_bad_edits_get_clear_errors_and_leave_the_garment_as_it_was(api):
    gid = api.upload(sketch_png()).json["id"]
    front = azimuth_camera(0).to_json()
    shot = api.json("POST", f"/api/garments/{gid}/capture", {"camera": front}).data

    def edit(**fields):
        return api.json("POST", f"/api/garments/{gid}/edit", fields)

    def b64(data):
        return base64.b64encode(data).decode()

    away = {**front, "position": [0, 0, 2.5], "target": [0, 0, 5]}  # looks away from it
    nan_camera = json.dumps({"sketch": b64(shot), "camera": {**front, "fov_deg": 45}}
                            ).replace("45", "NaN").encode()
    cases = [
        (edit(sketch=b64(blank_png()), camera=front), 422, "blank_sketch"),
        (edit(sketch=b64(shot), camera=away), 422, "camera_sees_nothing"),
        (api("POST", f"/api/garments/{gid}/edit", nan_camera, "application/json"), 400,
         "invalid_camera"),
        (edit(sketch=b64(shot), camera={**front, "position": [0, 0, 0]}), 400,
         "invalid_camera"),
        (edit(sketch=b64(shot)), 400, "bad_request"),
        (edit(sketch=b64(shot), camera={**front, "image_size": [512, 256]}), 422,
         "unusable_sketch"),
        (edit(sketch=b64(shot), camera=front, steps=0), 400, "bad_request"),
        (edit(sketch=b64(gif_bytes()), camera=front), 415, "unsupported_media_type"),
    ]
    for response, status, code in cases:
        assert (response.status, response.error_code) == (status, code), response.json
        assert response.json["error"]["message"]
    garment = api("GET", f"/api/garments/{gid}").json
    assert garment["current_version"] == 1 and len(garment["versions"]) == 1


def test_a_garment_fitted_to_its_sketch_says_how_the_fit_went(api, doc):
    """``fit``: the body and the garment's version 1 carry the fit's report; without it, or
    with a false value, there is none; a value that is not a yes or no is a 400."""
    b64 = base64.b64encode(sketch_png()).decode()
    fitted = api.json("POST", "/api/garments", {"sketch": b64, "fit": True})
    assert fitted.status == 201
    assert fitted.json["fit"]["steps"] == 1 and fitted.json["fit"]["changed"] is True
    assert "fit" in fitted.json["timings"]
    version = api("GET", f"/api/garments/{fitted.json['id']}").json["versions"][0]
    assert version["fit"] == fitted.json["fit"]
    as_form = api.upload(sketch_png(), fit="1")
    assert as_form.status == 201 and as_form.json["fit"]["changed"] is True
    for plain in (api.json("POST", "/api/garments", {"sketch": b64}),
                  api.json("POST", "/api/garments", {"sketch": b64, "fit": False}),
                  api.upload(sketch_png(), fit="false")):
        assert plain.status == 201 and "fit" not in plain.json
    fitted_mesh = api("GET", fitted.json["files"]["obj"]).data
    plain_mesh = api("GET", plain.json["files"]["obj"]).data
    assert fitted_mesh != plain_mesh
    for bad in (api.json("POST", "/api/garments", {"sketch": b64, "fit": "yes"}),
                api.json("POST", "/api/garments", {"sketch": b64, "fit": 1}),
                api.upload(sketch_png(), fit="maybe")):
        assert (bad.status, bad.error_code) == (400, "bad_request")
        assert "fit" in bad.json["error"]["message"]


def test_a_side_view_sent_with_the_sketch_is_fitted_and_kept(api, tmp_path, doc):
    """``side``: the body and version 1 report the side fit, the store keeps the side view as
    uploaded (JSON base64 or a multipart file) beside the sketch; without it there is none; a
    bad side view is refused as a bad sketch is, naming the side view."""
    side_view = render_sketch(_tshirt().vertices, _tshirt().faces, azimuth_camera(90))
    side_png = _encode(side_view)
    b64 = base64.b64encode(sketch_png()).decode()
    made = api.json("POST", "/api/garments", {"sketch": b64,
                                              "side": base64.b64encode(side_png).decode()})
    assert made.status == 201 and made.json["side"]["steps"] == 2 and "side" in made.json["timings"]
    assert api("GET", f"/api/garments/{made.json['id']}").json["versions"][0]["side"] == \
        made.json["side"]
    garments = tmp_path / "store" / "garments"  # the app fixture's store
    folder = garments / made.json["id"]
    assert (folder / "v1-side.png").read_bytes() == side_png
    body, ctype = multipart({"sketch": ("sketch", sketch_png(), "image/png"),
                             "side": ("side", _encode(side_view, ".jpg"), "image/jpeg")})
    as_form = api("POST", "/api/garments", body, ctype)
    assert as_form.status == 201 and as_form.json["side"]["steps"] == 2
    assert (garments / as_form.json["id"] / "v1-side.jpg").is_file()
    plain = api.json("POST", "/api/garments", {"sketch": b64, "side": None})
    assert plain.status == 201 and "side" not in plain.json
    assert not list((garments / plain.json["id"]).glob("*side*"))
    for request, (status, code) in (
            ({"sketch": b64, "side": base64.b64encode(blank_png()).decode()},
             (422, "blank_sketch")),
            ({"sketch": b64, "side": base64.b64encode(gif_bytes()).decode()},
             (415, "unsupported_media_type")),
            ({"sketch": b64, "side": "not base64!"}, (400, "bad_request")),
            ({"sketch": b64, "side": 7}, (400, "bad_request"))):
        bad = api.json("POST", "/api/garments", request)
        assert (bad.status, bad.error_code) == (status, code), request.get("side")
        if status != 422:
            assert "side" in bad.json["error"]["message"]


def test_a_generated_garment_says_what_the_encoder_read(api, doc):
    """The body and the stored version 1 report the reading the pipeline kept; an edit made
    no reading and reports none."""
    made = api.upload(sketch_png())
    assert made.status == 201
    assert made.json["reading"] == {"from": "outline", "misfit_px": 9.25}
    gid = made.json["id"]
    front = azimuth_camera(0).to_json()
    shot = api.json("POST", f"/api/garments/{gid}/capture", {"camera": front}).data
    edited = api.json("POST", f"/api/garments/{gid}/edit", {
        "sketch": "data:image/png;base64," + base64.b64encode(shot).decode(), "camera": front})
    assert edited.status == 200 and "reading" not in edited.json
    versions = api("GET", f"/api/garments/{gid}").json["versions"]
    assert versions[0]["reading"] == made.json["reading"] and "reading" not in versions[1]


@pytest.mark.parametrize("reading", ["legs", "arms"])
def test_a_garment_read_as_legs_or_arms_says_so(api, monkeypatch, reading):
    """A sketch that draws legs or sleeves the encoder missed reads as "legs" or "arms"
    (``Pipeline._read_legs``, ``Pipeline._read_arms``); every response is checked against the
    OpenAPI document, whose enum must allow it."""
    monkeypatch.setattr(FakePipeline, "reading", (reading, 3.5))
    made = api.upload(sketch_png())
    assert made.status == 201 and made.json["reading"] == {"from": reading, "misfit_px": 3.5}
    stored = api("GET", f"/api/garments/{made.json['id']}").json["versions"][0]
    assert stored["reading"] == made.json["reading"]


def test_lifecycle_in_process(api):
    _lifecycle(api)


def test_lifecycle_against_a_real_server(live):
    api = live.api
    health = api("GET", "/api/health").json
    assert health["model"]["name"] == "procedural-stand-in" and health["queue"]["limit"] == 64
    _lifecycle(api)


@pytest.mark.parametrize("encoding", ["base64", "data-url", "wrapped", "jpeg", "webp", "field"])
def test_other_ways_to_send_a_sketch(api, encoding):
    png = sketch_png()
    if encoding == "base64":
        response = api.json("POST", "/api/garments", {"sketch": base64.b64encode(png).decode()})
    elif encoding == "data-url":
        text = "data:image/png;base64," + base64.b64encode(png).decode()
        response = api.json("POST", "/api/garments", {"sketch": text, "resolution": 40})
    elif encoding == "wrapped":  # base64 as the `base64` tool writes it, 76 columns
        text = base64.encodebytes(png).decode()
        response = api.json("POST", "/api/garments", {"sketch": text})
    elif encoding == "field":
        body, ctype = multipart({"sketch": base64.b64encode(png).decode()})
        response = api("POST", "/api/garments", body, ctype)
    else:
        ext = {"jpeg": ".jpg", "webp": ".webp"}[encoding]
        response = api.upload(_encode(_sketch_gray(), ext), f"image/{encoding}")
    assert response.status == 201
    assert response.json["resolution"] == (40 if encoding == "data-url" else 128)


# ------------------------------------------------------------------------- input checks


def _raw(body: bytes, ctype: str):
    return lambda api: api("POST", "/api/garments", body, ctype)


def _cut_multipart(api):
    body, ctype = multipart({"sketch": ("s.png", sketch_png(), "image/png")})
    return api("POST", "/api/garments", body[:500], ctype)


BAD_GENERATE = {
    "gif": (lambda api: api.upload(gif_bytes(), "image/gif"), 415, "unsupported_media_type",
            "GIF"),
    "text file": (lambda api: api.upload(b"hello, world", "text/plain"), 415,
                  "unsupported_media_type", "PNG, JPEG or WebP"),
    "empty file": (lambda api: api.upload(b""), 415, "unsupported_media_type", "empty"),
    "raw image body": (_raw(b"\x89PNG\r\n\x1a\n", "image/png"), 415, "unsupported_media_type",
                       "multipart"),
    "too wide": (lambda api: api.upload(wide_png()), 413, "too_large", "4097x16"),
    "over 4 MB": (lambda api: api.upload(heavy_png()), 413, "too_large", "4 MB"),
    "over 4 MB as base64": (
        lambda api: api.json("POST", "/api/garments",
                             {"sketch": base64.b64encode(heavy_png()).decode()}),
        413, "too_large", "larger than"),
    "blank": (lambda api: api.upload(blank_png()), 422, "blank_sketch", "blank"),
    "filled page": (lambda api: api.upload(_encode(np.pad(np.zeros((56, 56), np.uint8), 4,
                                                          constant_values=255))),
                    422, "unusable_sketch", "of the image is ink"),
    "truncated png": (lambda api: api.upload(sketch_png()[:300]), 422, "unusable_sketch",
                      "decode"),
    "no sketch field": (lambda api: api("POST", "/api/garments", *multipart({"x": "1"})), 400,
                        "bad_request", "'sketch'"),
    "cut multipart": (_cut_multipart, 400, "bad_request", "'sketch'"),
    "bad base64": (lambda api: api.json("POST", "/api/garments", {"sketch": "not base64!"}),
                   400, "bad_request", "base64"),
    "data URL of text": (lambda api: api.json("POST", "/api/garments",
                                              {"sketch": "data:text/plain;base64,aGk="}),
                         415, "unsupported_media_type", "text/plain"),
    "sketch not a string": (lambda api: api.json("POST", "/api/garments", {"sketch": 5}), 400,
                            "bad_request", "sketch"),
    "JSON not an object": (lambda api: api.json("POST", "/api/garments", [1, 2]), 400,
                           "bad_request", "object"),
    "broken JSON": (_raw(b'{"sketch": ', "application/json"), 400, "bad_request", "object"),
    "JSON nested too deep": (_raw(b"[" * 50000, "application/json"), 400, "bad_request",
                             "object"),
    "resolution text": (lambda api: api.upload(sketch_png(), resolution="high"), 400,
                        "bad_request", "integer"),
    "resolution too fine": (lambda api: api.json(
        "POST", "/api/garments", {"sketch": base64.b64encode(sketch_png()).decode(),
                                  "resolution": 4096}), 400, "bad_request", "[32, 256]"),
    "resolution superscript": (lambda api: api.upload(sketch_png(), resolution="\u00b2"), 400,
                               "bad_request", "integer"),
    "resolution boolean": (lambda api: api.json(
        "POST", "/api/garments", {"sketch": base64.b64encode(sketch_png()).decode(),
                                  "resolution": True}), 400, "bad_request", "integer"),
}


@pytest.mark.parametrize("case", list(BAD_GENERATE))
def test_bad_sketches_get_the_documented_error(api, case):
    send, status, code, words = BAD_GENERATE[case]
    response = send(api)
    assert (response.status, response.error_code) == (status, code)
    assert words in response.json["error"]["message"]


def test_a_body_over_the_limit_is_a_json_413_on_a_real_server(live):
    response = live.api("POST", "/api/garments", b"{" + b" " * MAX_BODY_BYTES + b"}",
                   "application/json")
    assert response.status == 413 and response.error_code == "too_large"


BAD_CAMERAS = {
    "not an object": ([0, 0, 2.5], "JSON object"),
    "unknown field": ({"zoom": 2}, "unknown camera field"),
    "short vector": ({"position": [0, 2.5]}, "3 components"),
    "string number": ({"fov_deg": "45"}, "numeric"),
    "bad projection": ({"projection": "fisheye"}, "projection"),
    "position at target": ({"position": [0, 0, 0]}, "differ"),
    "up along the view": ({"up": [0, 0, 1]}, "parallel"),
    "tiny image": ({"image_size": [4, 4]}, "image_size"),
    "float image size": ({"image_size": [256.5, 256]}, "integers"),
}


@pytest.mark.parametrize("case", list(BAD_CAMERAS))
def test_malformed_cameras_are_400(api, case):
    gid = api.upload(sketch_png()).json["id"]
    camera, words = BAD_CAMERAS[case]
    response = api.json("POST", f"/api/garments/{gid}/capture", {"camera": camera})
    assert (response.status, response.error_code) == (400, "invalid_camera")
    assert words in response.json["error"]["message"]


@pytest.mark.parametrize("literal", ["NaN", "Infinity", "-Infinity", "1e999", "9" * 400])
def test_non_finite_cameras_are_400(api, literal):
    gid = api.upload(sketch_png()).json["id"]
    body = f'{{"camera": {{"position": [0, {literal}, 2.5]}}}}'.encode()
    response = api("POST", f"/api/garments/{gid}/capture", body, "application/json")
    assert (response.status, response.error_code) == (400, "invalid_camera")
    assert "finite" in response.json["error"]["message"]


def test_capture_needs_a_json_body_with_a_camera_and_a_size_the_server_renders(tmp_path, doc):
    api = ApiClient(_flask_sender(_app(tmp_path, CAPTURE_MAX_SIDE=300).test_client()), doc)
    gid = api.upload(sketch_png()).json["id"]
    path = f"/api/garments/{gid}/capture"
    assert api.json("POST", path, {}).error_code == "bad_request"
    assert api("POST", path, b"camera", "text/plain").status == 415
    big = api.json("POST", path, {"camera": {"image_size": [301, 200]}})
    assert (big.status, big.error_code) == (422, "too_large")
    assert api.json("POST", path, {"camera": {"image_size": [300, 200]}}).status == 200


def test_unknown_and_malformed_ids_are_404(api):
    for gid in ["A" * 22, "nope", "..", "%2E%2E", "%00" * 3, "a" * 200, "%C3%A9" * 22]:
        for method, suffix in [("GET", ""), ("GET", "/mesh.glb"), ("DELETE", ""),
                               ("POST", "/reset")]:
            response = api(method, f"/api/garments/{gid}{suffix}", check=False)
            assert response.status == 404 and response.error_code == "not_found"
    # A decoded slash makes it another route (the web app's, which only answers GET).
    for method in ("GET", "DELETE"):
        response = api(method, "/api/garments/..%2F..%2Fstore", check=False)
        assert response.status in (404, 405) and response.json["error"]["message"]
    # Empty ids and ids of slashes are 404 too, not a redirect to a merged path (the fuzzing
    # found GET /api/garments/%2F/mesh.ply answering 308).
    for path in ["/api/garments/%2F/mesh.ply", "/api/garments//mesh.glb", "/api/garments//",
                 "/api/garments/%2F%2F/reset"]:
        method = "POST" if path.endswith("reset") else "GET"
        response = api(method, path, check=False)
        assert response.status == 404 and response.error_code == "not_found", path


def test_bad_version_numbers(api):
    gid = api.upload(sketch_png()).json["id"]
    for raw, status in [("0", 400), ("-1", 400), ("x", 400), ("1.0", 400), ("2", 404),
                        ("1", 200)]:
        assert api("GET", f"/api/garments/{gid}/mesh.ply?version={raw}").status == status


def test_unknown_routes_and_methods_are_json_errors(api):
    for method, path, status in [("GET", "/api/nothing", 404), ("PUT", "/api/health", 405),
                                 ("PATCH", "/api/garments", 405), ("GET", "/api", 404),
                                 ("POST", "/api/garments/x/edit", 404)]:
        response = api(method, path, check=False)
        assert response.status == status and response.json["error"]["message"]
    assert "POST" in api("PUT", "/api/garments", check=False).headers["Allow"]
    assert "/api/openapi.json" in api("GET", "/api/nothing", check=False).json["error"]["message"]
    assert api("PUT", "/api/health", check=False).json["error"]["message"] == (
        "PUT is not allowed on /api/health")


def test_a_surface_the_extractor_cannot_find_is_422(tmp_path, doc):
    class NoSurface(FakePipeline):
        def generate(self, sketch, resolution=128, fit=False):
            prepare_sketch(sketch)
            raise EmptySurfaceError("the field has no zero level set inside the grid")

    api = ApiClient(_flask_sender(_app(tmp_path, PIPELINE=NoSurface()).test_client()), doc)
    response = api.upload(sketch_png())
    assert (response.status, response.error_code) == (422, "no_surface")
    assert "clearer drawing" in response.json["error"]["message"]


def test_a_bug_is_a_json_500_not_a_traceback(tmp_path, doc):
    class Broken(FakePipeline):
        def generate(self, sketch, resolution=128, fit=False):
            raise ZeroDivisionError("a bug")

    client = _app(tmp_path, PIPELINE=Broken()).test_client()
    response = client.post("/api/garments",
                           json={"sketch": base64.b64encode(sketch_png()).decode()})
    assert response.status_code == 500 and response.json["error"]["code"] == "internal_error"
    assert "ZeroDivision" not in response.get_data(as_text=True)
    Draft202012Validator({"components": doc["components"], "$ref": "#/components/schemas/Error"}
                         ).validate(response.json)


# ------------------------------------------------------------------------- the model and the queue


class SlowPipeline(FakePipeline):
    """Holds every generate call until ``release`` is set."""

    def __init__(self) -> None:
        self.entered = threading.Event()
        self.release = threading.Event()

    def generate(self, sketch, resolution=128, fit=False):
        self.entered.set()
        assert self.release.wait(20)
        return super().generate(sketch, resolution, fit)


def test_a_full_queue_is_503_with_retry_after(tmp_path, doc):
    body = json.dumps({"sketch": base64.b64encode(sketch_png()).decode()}).encode()

    def start(app, results: list[int]) -> threading.Thread:
        def post() -> None:
            api = ApiClient(_flask_sender(app.test_client()), doc)
            results.append(api("POST", "/api/garments", body, "application/json").status)
        thread = threading.Thread(target=post)
        thread.start()
        return thread

    # A request that does not get its turn within QUEUE_TIMEOUT gives up.
    slow, results = SlowPipeline(), []
    app = _app(tmp_path, PIPELINE=slow, QUEUE_LIMIT=2, QUEUE_TIMEOUT=0.3)
    api = ApiClient(_flask_sender(app.test_client()), doc)
    first = start(app, results)
    assert slow.entered.wait(10)
    timed_out = api("POST", "/api/garments", body, "application/json")
    assert timed_out.status == 503 and int(timed_out.headers["Retry-After"]) >= 1
    assert "no turn within" in timed_out.json["error"]["message"]
    slow.release.set()
    first.join()

    # With QUEUE_LIMIT requests running or waiting, the next is refused at once.
    slow, results = SlowPipeline(), []
    app = _app(tmp_path, PIPELINE=slow, QUEUE_LIMIT=2, QUEUE_TIMEOUT=20)
    api = ApiClient(_flask_sender(app.test_client()), doc)
    threads = [start(app, results)]
    assert slow.entered.wait(10)
    threads.append(start(app, results))
    deadline = time.monotonic() + 10
    while app.extensions["sketch2cloth"].gate.in_flight < 2 and time.monotonic() < deadline:
        time.sleep(0.01)
    t = time.perf_counter()
    refused = api("POST", "/api/garments", body, "application/json")
    assert refused.status == 503 and time.perf_counter() - t < 2
    assert "at most 2" in refused.json["error"]["message"]
    assert api("GET", "/api/health").json["queue"] == {"limit": 2, "in_flight": 2}
    slow.release.set()
    for thread in threads:
        thread.join()
    assert results == [201, 201]  # the one that waited got its turn


def test_inference_is_serialised(tmp_path, doc):
    active, peak = [0], [0]
    lock = threading.Lock()

    class Counting(FakePipeline):
        def generate(self, sketch, resolution=128, fit=False):
            with lock:
                active[0] += 1
                peak[0] = max(peak[0], active[0])
            time.sleep(0.02)
            with lock:
                active[0] -= 1
            return super().generate(sketch, resolution, fit)

    app = _app(tmp_path, PIPELINE=Counting())
    body = json.dumps({"sketch": base64.b64encode(sketch_png()).decode()}).encode()
    statuses: list[int] = []

    def post() -> None:
        statuses.append(app.test_client().post("/api/garments", data=body,
                                               content_type="application/json").status_code)

    threads = [threading.Thread(target=post) for _ in range(8)]
    for t in threads:
        t.start()
    for t in threads:
        t.join()
    assert statuses == [201] * 8 and peak[0] == 1


@pytest.fixture(scope="module")
def random_checkpoint(tmp_path_factory):
    import torch

    from sketch2cloth.model import ModelConfig, Sketch2ClothModel
    from sketch2cloth.model.checkpoint import save_checkpoint

    torch.manual_seed(0)
    config = ModelConfig(latent_dim=32, grid_channels=(32, 16, 16, 8),
                         encoder_widths=(8, 16, 16, 32))
    path = tmp_path_factory.mktemp("model") / "random.pt"
    save_checkpoint(path, Sketch2ClothModel(config), name="random-test-model", version="9.9")
    return path


def test_the_model_loads_once_per_app(tmp_path, random_checkpoint, monkeypatch, doc):
    loads = []
    original = Pipeline.load.__func__

    def counting(cls, checkpoint=None, threads=None):
        loads.append(checkpoint)
        return original(cls, checkpoint, threads)

    monkeypatch.setattr(Pipeline, "load", classmethod(counting))
    app = create_app({"CHECKPOINT": random_checkpoint, "STORE": tmp_path / "s"})
    api = ApiClient(_flask_sender(app.test_client()), doc)
    response = api.upload(sketch_png(), resolution="32")
    assert response.status in (201, 422)  # a random field may have no surface
    assert api.upload(blank_png()).status == 422
    assert api("GET", "/api/health").json["model"]["name"] == "random-test-model"
    assert loads == [random_checkpoint]


def test_a_real_model_served_by_the_serve_command(tmp_path, random_checkpoint, doc):
    server = Server([PYTHON, "-m", "sketch2cloth.server.serve", "--port", "0", "--store",
                     str(tmp_path / "store"), "--checkpoint", str(random_checkpoint)],
                    tmp_path / "server.log").ready()
    try:
        api = ApiClient(_http_sender(server.url), doc)
        model = api("GET", "/api/health").json["model"]
        assert model["name"] == "random-test-model" and model["version"] == "9.9"
        assert "ResNet encoder" in model["architecture"]
        response = api.upload(sketch_png(), resolution="32")
        assert response.status in (201, 422)
        if response.status == 201:
            assert response.json["stats"]["faces"] > 0
            assert {"encode", "extract"} <= set(response.json["timings"])
        else:
            assert response.error_code == "no_surface"
        assert api.upload(blank_png()).error_code == "blank_sketch"
    finally:
        server.stop()
    assert server.process.returncode == 0  # SIGTERM is a clean stop


def test_the_serve_command_reports_a_missing_model(tmp_path, capsys):
    code = serve_main(["--store", str(tmp_path / "s"), "--checkpoint", str(tmp_path / "no.pt")])
    assert code == 2 and "no checkpoint at" in capsys.readouterr().err


# ------------------------------------------------------------------------- persistence


def _check_store(root: Path) -> set[str]:
    """Assert that every garment in a store is whole; returns their ids."""
    store = GarmentStore(root)
    ids = set()
    for folder in store.garments.iterdir():
        record = store.get(folder.name)
        names = {"meta.json"}
        for version in record.versions:
            _, mesh = store.mesh(record.id, version.number)
            made = _edited_tshirt() if version.source == "edit" else _tshirt()
            assert mesh.faces.shape == made.faces.shape
            names |= {f"v{version.number}.npz", version.sketch}
            names |= {f"v{version.number}-r{EXPORT_REVISION}.{f}" for f in ("obj", "glb", "ply")
                      if (folder / f"v{version.number}-r{EXPORT_REVISION}.{f}").exists()}
            with Image.open(io.BytesIO(store.sketch(record.id, version.number))) as image:
                image.load()
        # A killed edit may leave the complete files of the version it was adding, unreferenced
        # (the garment's next edit removes them); nothing else.
        last = max(v.number for v in record.versions)
        extra = {p.name for p in folder.iterdir()} - names
        assert all(name.startswith((f"v{last + 1}.", f"v{last + 1}-")) for name in extra), extra
        ids.add(record.id)
    return ids


def test_sigkill_during_writes_loses_no_acknowledged_garment(live, tmp_path, doc):
    """The second worker is killed while garments are being written; after a restart, and
    from the first worker, every acknowledged garment is whole."""
    store, first_api, victim = live.store, live.api, live.second
    before = _check_store(store)
    send = _http_sender(victim.url, timeout=20)
    body, ctype = multipart({"sketch": ("s.png", sketch_png(), "image/png")})
    acknowledged: list[str] = []
    edited: list[tuple[str, int]] = []
    stop = threading.Event()
    target = json.loads(send("POST", "/api/garments", body, ctype, {})[2])["id"]
    front = azimuth_camera(0).to_json()
    view = first_api.json("POST", f"/api/garments/{target}/capture", {"camera": front}).data
    edit_body = json.dumps({"sketch": base64.b64encode(view).decode(), "camera": front}).encode()

    def client() -> None:
        while not stop.is_set():
            try:
                status, _, data = send("POST", "/api/garments", body, ctype, {})
            except (OSError, http.client.HTTPException):  # the server died under us, maybe
                return  # half way through an answer: not acknowledged
            if status == 201:
                acknowledged.append(json.loads(data)["id"])

    def editor() -> None:
        while not stop.is_set():
            try:
                status, _, data = send("POST", f"/api/garments/{target}/edit", edit_body,
                                       "application/json", {})
            except (OSError, http.client.HTTPException):
                return
            if status == 200:
                edited.append((target, json.loads(data)["version"]))

    threads = [threading.Thread(target=client) for _ in range(4)]
    threads += [threading.Thread(target=editor) for _ in range(2)]
    for t in threads:
        t.start()
    staging = store / "staging"
    deadline = time.monotonic() + 30
    caught = False
    while time.monotonic() < deadline:
        if len(acknowledged) >= 5 and len(edited) >= 3 and any(
                p.is_dir() for p in staging.iterdir()):
            victim.kill()  # in the middle of a write
            caught = True
            break
    stop.set()
    for t in threads:
        t.join()
    assert caught and len(acknowledged) >= 5 and len(edited) >= 3
    assert any(staging.iterdir())  # the dead writer's leftovers

    restarted = fake_server(store, tmp_path / "restarted.log").ready()
    try:
        assert list(staging.iterdir()) == []  # swept when the restarted worker opened the store
        ids = _check_store(store)
        assert set(acknowledged) <= ids and before <= ids
        assert all(GarmentStore(store).sketch(gid) == sketch_png() for gid in acknowledged)
        other_api = ApiClient(_http_sender(restarted.url), doc)
        for gid in acknowledged:
            for api in (first_api, other_api):
                assert api("GET", f"/api/garments/{gid}").json["current_version"] == 1
        versions = {v["version"] for v in first_api("GET", f"/api/garments/{target}").json[
            "versions"]}
        assert {number for _, number in edited} <= versions
        for _, number in edited:  # every acknowledged edit is there, whole
            mesh = other_api("GET", f"/api/garments/{target}/mesh.ply?version={number}")
            assert mesh.status == 200 and len(mesh.data) > 1000
        # The next edit sweeps what a killed edit of this garment may have left.
        assert other_api("POST", f"/api/garments/{target}/edit", edit_body,
                         "application/json").status == 200
        _check_store(store)
        # The workers share everything: one deletes what the other made.
        gid = acknowledged[0]
        assert other_api("DELETE", f"/api/garments/{gid}").status == 204
        assert first_api("GET", f"/api/garments/{gid}").status == 404
    finally:
        restarted.stop()


# ------------------------------------------------------------------------- settings and the web app


def test_settings_come_from_config_then_environment(tmp_path, monkeypatch):
    env = {"SKETCH2CLOTH_STORE": str(tmp_path / "env"), "SKETCH2CLOTH_QUEUE_LIMIT": "7",
           "SKETCH2CLOTH_CORS_ORIGINS": "http://a.test, http://b.test"}
    s = Settings.from_mapping({"QUEUE_LIMIT": 3}, env)
    assert s.store == tmp_path / "env" and s.queue_limit == 3
    assert s.cors_origins == ("http://a.test", "http://b.test")
    monkeypatch.setenv("XDG_DATA_HOME", str(tmp_path / "xdg"))
    assert Settings.from_mapping({}, {}).store == default_store() == (
        tmp_path / "xdg" / "sketch2cloth" / "store")
    for bad in [{"QUEUE_LIMIT": 0}, {"QUEUE_LIMIT": "many"}, {"DEFAULT_RESOLUTION": 8},
                {"QUEUE_TIMEOUT": -1}, {"THREADS": 2.5}]:
        with pytest.raises(SettingsError):
            Settings.from_mapping(bad, {})


def test_cors_for_the_api(api):
    response = api("GET", "/api/health", headers={"Origin": "http://localhost:4200"})
    assert response.headers["Access-Control-Allow-Origin"] in ("*", "http://localhost:4200")


def test_the_built_web_app_is_served_beside_the_api(tmp_path, doc):
    web = tmp_path / "web"
    (web / "assets").mkdir(parents=True)
    (web / "index.html").write_text("<html>app</html>")
    (web / "assets" / "main.js").write_text("console.log(1)")
    (tmp_path / "secret.txt").write_text("secret")
    client = _app(tmp_path, WEB_ROOT=web).test_client()
    assert client.get("/").get_data(as_text=True) == "<html>app</html>"
    assert client.get("/garments/abc").get_data(as_text=True) == "<html>app</html>"
    assert client.get("/assets/main.js").get_data(as_text=True) == "console.log(1)"
    for path in ["/../secret.txt", "/%2e%2e/secret.txt", "/assets/../../secret.txt"]:
        assert "secret" not in client.get(path).get_data(as_text=True)
    assert client.get("/api/nothing").get_json()["error"]["code"] == "not_found"
    assert client.get("/api/health").status_code == 200


# ------------------------------------------------------------------------- fuzzing


def _from_schema(schema: dict, components: dict) -> st.SearchStrategy:
    """Values of a JSON schema (the subset the document uses), mostly valid."""
    if "$ref" in schema:
        return _from_schema(components["schemas"][schema["$ref"].rsplit("/", 1)[-1]], components)
    if "const" in schema:
        return st.just(schema["const"])
    if "enum" in schema:
        return st.sampled_from(schema["enum"])
    kind = schema.get("type")
    if kind == "object":
        props = {k: _from_schema(v, components) for k, v in schema.get("properties", {}).items()}
        required = set(schema.get("required", []))
        return st.fixed_dictionaries({k: v for k, v in props.items() if k in required},
                                     optional={k: v for k, v in props.items()
                                               if k not in required})
    if kind == "array":
        return st.lists(_from_schema(schema.get("items", {}), components),
                        min_size=schema.get("minItems", 0), max_size=schema.get("maxItems", 4))
    if kind == "integer":
        return st.integers(schema.get("minimum"), schema.get("maximum"))
    if kind == "number":
        return st.floats(allow_nan=False, allow_infinity=False, min_value=-1e6, max_value=1e6)
    if kind == "boolean":
        return st.booleans()
    if kind == "string":
        return st.text(max_size=30)
    return JSON_VALUES


def _json_containers(inner: st.SearchStrategy) -> st.SearchStrategy:
    return st.lists(inner, max_size=3) | st.dictionaries(st.text(max_size=8), inner, max_size=3)


JSON_VALUES = st.recursive(
    st.none() | st.booleans() | st.integers() | st.floats() | st.text(max_size=20),
    _json_containers, max_leaves=8)

SAMPLE_IMAGES = st.sampled_from([sketch_png, sketch_png, blank_png, gif_bytes, wide_png,
                                 lambda: sketch_png()[:500]]).map(lambda make: make())
IMAGE_BYTES = SAMPLE_IMAGES | SAMPLE_IMAGES | st.binary(max_size=300)
SKETCH_TEXT = (IMAGE_BYTES.map(lambda b: base64.b64encode(b).decode())
               | IMAGE_BYTES.map(lambda b: "data:image/png;base64," + base64.b64encode(b).decode())
               | st.text(max_size=40))


def _json_body(schema: dict, components: dict) -> st.SearchStrategy:
    valid = _from_schema(schema, components)
    if schema == {"$ref": "#/components/schemas/GenerateJson"}:
        valid = st.fixed_dictionaries({"sketch": SKETCH_TEXT},
                                      optional={"resolution": st.integers(0, 300) | JSON_VALUES})
    if schema == {"$ref": "#/components/schemas/EditJson"}:
        camera = _from_schema({"$ref": "#/components/schemas/Camera"}, components)
        valid = st.fixed_dictionaries(
            {"sketch": SKETCH_TEXT, "camera": camera | JSON_VALUES},
            optional={"steps": st.integers(-1, 300) | JSON_VALUES,
                      "resolution": st.integers(0, 300)})
    return st.one_of(valid, valid, JSON_VALUES).map(lambda v: json.dumps(v).encode())


def _request(doc: dict, template: str, method: str) -> st.SearchStrategy:
    """Requests for one operation: path id, query, body (valid, nearly valid or junk)."""
    operation = doc["paths"][template][method]
    # Branches of one_of are drawn about equally often: repeats weight the likely-valid ones.
    ids = st.one_of(st.just("EXISTING"), st.just("EXISTING"),
                    st.from_regex(r"\A[A-Za-z0-9_-]{22}\Z"), st.text(min_size=1, max_size=30))
    path_id = ids.map(lambda s: urllib.parse.quote(s, safe=""))
    versions = st.integers(-2, 4).map(str) | st.text(max_size=5)
    query = st.one_of(st.just(""), st.just(""),
                      versions.map(lambda v: "?" + urllib.parse.urlencode({"version": v})))
    bodies: list[st.SearchStrategy] = []
    for media, content in operation.get("requestBody", {}).get("content", {}).items():
        if media == "application/json":
            valid = st.tuples(_json_body(content["schema"], doc["components"]), st.just(media))
        else:
            optional = {"resolution": st.integers(0, 300).map(str) | st.text(max_size=5)}
            if template.endswith("/edit"):
                camera = _from_schema({"$ref": "#/components/schemas/Camera"}, doc["components"])
                optional["camera"] = camera.map(json.dumps) | st.text(max_size=20)
                optional["steps"] = st.integers(-1, 300).map(str) | st.text(max_size=5)
            fields = st.fixed_dictionaries(
                {"sketch": st.tuples(st.just("s.png"), IMAGE_BYTES, st.just("image/png"))},
                optional=optional)
            valid = fields.map(multipart)
        bodies += [valid, valid]
    bodies += [st.tuples(st.none(), st.none()),
               st.tuples(st.binary(max_size=200),
                         st.sampled_from(["application/json", "text/plain", "image/png"]))]
    return st.tuples(path_id, query, st.one_of(bodies))


def _operations() -> list[tuple[str, str]]:
    return [(t, m) for t, item in openapi_document()["paths"].items() for m in item]


FUZZ_EXAMPLES = {("/api/health", "get"): 4, ("/api/openapi.json", "get"): 2,
                 ("/api/garments", "post"): 24, ("/api/garments/{id}/capture", "post"): 20,
                 ("/api/garments/{id}/edit", "post"): 24}
"""Examples per operation (others: 8); about 100 in all."""

FUZZ_RANDOM = os.environ.get("SKETCH2CLOTH_FUZZ_RANDOM") == "1"
"""Fresh random examples on every run (SKETCH2CLOTH_FUZZ_RANDOM=1, to hunt for bugs); by
default the examples are derived from the test itself, so a run is reproducible."""


@pytest.mark.parametrize("template, method", _operations())
def test_fuzz_every_operation_of_the_document(live, doc, template, method):
    """No input gives a 5xx, every answer is one the document describes, none hangs."""
    api = live.api
    store = GarmentStore(live.store)  # one more writer on the live server's store

    @settings(max_examples=FUZZ_EXAMPLES.get((template, method), 8), deadline=None,
              database=None, derandomize=not FUZZ_RANDOM,
              suppress_health_check=[HealthCheck.too_slow, HealthCheck.data_too_large,
                                     HealthCheck.function_scoped_fixture])
    @given(request=_request(doc, template, method))
    def run(request) -> None:
        path_id, query, (body, ctype) = request
        if path_id == "EXISTING" and "{id}" in template:
            garment = FakePipeline().generate(sketch_png())
            path_id = store.create(garment.vertices, garment.faces, garment.latent,
                                   sketch=sketch_png(), sketch_format="PNG",
                                   info={"resolution": 128, "stats": garment.stats()}).id
        path = template.replace("{id}", path_id) + query
        t = time.perf_counter()
        response = api(method.upper(), path, body, ctype)  # checks against the document
        assert response.status < 500
        assert time.perf_counter() - t < 30

    run()


if __name__ == "__main__":
    _serve_fake(sys.argv[1:])
