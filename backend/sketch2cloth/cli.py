"""The ``sketch2cloth`` command line.

Each stage of the pipeline is a subcommand; ``sketch2cloth <stage> --help`` says what it takes.
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path


def _dataset_build(args: argparse.Namespace) -> int:
    from sketch2cloth.dataset.build import build_dataset, parse_shard
    from sketch2cloth.dataset.samples import SampleSpec

    if args.rim_band < 0:
        print("sketch2cloth: error: --rim-band must be >= 0", file=sys.stderr)
        return 2
    report = build_dataset(
        args.out, count=args.count, seed=args.seed, workers=args.workers,
        shard=parse_shard(args.shard), meshes=args.meshes, up=args.up,
        spec=SampleSpec(rim=args.rim_band), progress=not args.quiet,
        generator=args.generator,
    )
    n_done = report.made + report.skipped
    rate = report.made / report.seconds if report.seconds > 0 and report.made else 0.0
    print(json.dumps({
        "out": str(args.out), "made": report.made, "already_done": report.skipped,
        "failed": len(report.failed), "seconds": round(report.seconds, 2),
        "garments_per_second": round(rate, 3), "train": len(report.split["train"]),
        "test": len(report.split["test"]),
    }))
    for gid, reason in report.failed:
        print(f"skipped {gid}: {reason}", file=sys.stderr)
    # Bad mesh files are reported, not fatal; a build that made nothing at all is an error.
    return 0 if n_done > 0 else 1


def _dataset_upgrade(args: argparse.Namespace) -> int:
    from sketch2cloth.dataset.build import upgrade_dataset

    report = upgrade_dataset(args.data, workers=args.workers, progress=not args.quiet)
    print(json.dumps({
        "data": str(args.data), "from_generator": report.from_version,
        "to_generator": report.to_version, "families": report.families,
        "rebuilt": report.rebuilt, "kept": report.kept, "failed": len(report.failed),
        "seconds": round(report.seconds, 2), "train": len(report.split["train"]),
        "test": len(report.split["test"]),
    }))
    for gid, reason in report.failed:
        print(f"skipped {gid}: {reason}", file=sys.stderr)
    return 0


def _dataset_preview(args: argparse.Namespace) -> int:
    from sketch2cloth.dataset.preview import write_preview

    path = write_preview(Path(args.dataset), Path(args.out), limit=args.limit)
    print(path)
    return 0


def _garment(args: argparse.Namespace) -> int:
    from sketch2cloth.garments.generate import generate_garment

    g = generate_garment(args.family, args.seed)
    obj, meta = g.save(Path(args.out).parent, Path(args.out).stem)
    print(json.dumps({"mesh": str(obj), "meta": str(meta), "faces": len(g.faces)}))
    return 0


def _open_store(folder: Path | None):
    """The garment store at ``folder``, else where ``serve`` keeps it (SKETCH2CLOTH_STORE, else
    the user's data folder); a folder that is no store is an error, not a new store."""
    from sketch2cloth.server.config import Settings
    from sketch2cloth.server.store import GarmentStore

    root = Settings.from_mapping({} if folder is None else {"STORE": str(folder)}).store
    if not (root / "garments").is_dir():
        raise ValueError(f"no garment store at {root} (serve makes one; --store names another)")
    return GarmentStore(root)


def _store_list(args: argparse.Namespace) -> int:
    from sketch2cloth.server.store import StoreError

    try:
        records = _open_store(args.store).records()
    except StoreError as error:  # a record this version cannot read
        raise ValueError(str(error)) from None
    for record in records:
        print(json.dumps({"id": record.id, "name": record.name, "created": record.created,
                          "versions": len(record.versions),
                          "current_version": record.current}))
    return 0


def _store_export(args: argparse.Namespace) -> int:
    from sketch2cloth.pipeline import EXPORT_FORMATS, export_bytes
    from sketch2cloth.server.store import GarmentNotFoundError

    fmt = args.out.suffix.lstrip(".").lower()
    if fmt not in EXPORT_FORMATS:
        raise ValueError(f"the output must end in one of {', '.join(EXPORT_FORMATS)}, got "
                         f"{args.out.name!r}")
    try:
        version, mesh = _open_store(args.store).mesh(args.id, args.version)
    except GarmentNotFoundError as error:
        raise ValueError(str(error)) from None
    args.out.parent.mkdir(parents=True, exist_ok=True)
    args.out.write_bytes(export_bytes(mesh.vertices, mesh.faces, fmt))
    print(json.dumps({"id": args.id, "version": version.number, "output": str(args.out),
                      "faces": len(mesh.faces)}))
    return 0


def _combine_encoders(args: argparse.Namespace) -> int:
    from sketch2cloth.model.checkpoint import combine_encoders, load_model

    out = combine_encoders(args.models, args.out, float16=not args.float32,
                           decoder_from=args.decoder_from)
    _, info = load_model(out)
    print(json.dumps({"model": str(out), "encoders": info["config"].get("encoders", 1),
                      "architecture": info["architecture"], "bytes": out.stat().st_size}))
    return 0


def _generate(args: argparse.Namespace) -> int:
    import time

    from sketch2cloth.pipeline import Pipeline

    if args.out and len(args.sketches) > 1:
        print("sketch2cloth: error: -o takes one sketch; use --out-dir for several",
              file=sys.stderr)
        return 2
    if args.side is not None and len(args.side) != len(args.sketches):
        print(f"sketch2cloth: error: --side takes one side view per sketch, in order: "
              f"{len(args.sketches)} sketch(es), {len(args.side)} side view(s)", file=sys.stderr)
        return 2
    t = time.perf_counter()
    pipe = Pipeline.load(args.checkpoint)
    load_s = time.perf_counter() - t
    failed = 0
    for k, sketch in enumerate(args.sketches):
        src = Path(sketch)
        out = Path(args.out) if args.out else Path(args.out_dir) / f"{src.stem}.{args.format}"
        try:
            side = None if args.side is None else Path(args.side[k])
            garment = pipe.generate(src, resolution=args.resolution, fit=args.fit, side=side)
            t = time.perf_counter()
            suffix = out.suffix.lstrip(".").lower()
            garment.export(out, suffix if suffix in ("obj", "glb", "ply") else args.format)
            timings = {**garment.timings, "export": time.perf_counter() - t}
        except (ValueError, OSError) as exc:  # reported, the others still run
            failed += 1
            print(f"{sketch}: {exc}", file=sys.stderr)
            continue
        if k == 0:
            timings["load_model"] = load_s
        extra = {}
        if args.save_latent:
            extra["latent"] = str(_save_latent(out, garment.latent))
            box = _save_box(out, garment)
            if box is not None:
                extra["box"] = str(box)
        if garment.reading is not None:
            extra["reading"] = garment.reading_json()
        if garment.edit is not None:
            extra["fit"] = garment.edit.to_json()
        if garment.side is not None:
            extra["side"] = {"view": args.side[k], **garment.side.to_json()}
        print(json.dumps({"sketch": str(src), "output": str(out), **extra, **garment.stats(),
                          "timings": {k2: round(v, 4) for k2, v in timings.items()}}),
              flush=True)
    return 1 if failed else 0


def _latent_path(mesh: Path) -> Path:
    """Where a mesh's latent code is kept beside it: ``tshirt.obj`` -> ``tshirt.latent.npy``."""
    return mesh.with_name(f"{mesh.stem}.latent.npy")


def _save_latent(mesh: Path, latent) -> Path:
    import numpy as np

    path = _latent_path(mesh)
    np.save(path, np.asarray(latent, dtype=np.float32))
    return path


def _box_path(latent: Path) -> Path:
    """The stretch kept beside a latent file: ``tshirt.latent.npy`` -> ``tshirt.box.json``."""
    name = latent.name
    stem = name[: -len(".latent.npy")] if name.endswith(".latent.npy") else latent.stem
    return latent.with_name(f"{stem}.box.json")


def _save_box(mesh: Path, garment) -> Path | None:
    """Write how a garment's exported mesh comes from its latent's mesh, beside its latent.

    A generated garment is stretched to its sketch's box while its latent decodes the
    unstretched mesh, and an open jacket has its front opening cut; ``edit`` needs both to fit
    the mesh that was exported (and captured) and to keep the jacket open. The file holds
    ``scale`` and ``offset`` (the stretch) and, for such a jacket, ``opening``. A stale file
    from an earlier garment of the same name is removed when the garment has neither.
    """
    path = _box_path(_latent_path(mesh))
    if garment.box_scale is None and garment.opening is None and garment.warp is None:
        path.unlink(missing_ok=True)
        return None
    data = {}
    if garment.box_scale is not None:
        data = {"scale": [float(v) for v in garment.box_scale],
                "offset": [float(v) for v in garment.box_offset]}
    if garment.opening is not None:
        data["opening"] = garment.opening.to_json()
    if garment.warp is not None:
        data["warp"] = garment.warp.to_json()
    path.write_text(json.dumps(data))
    return path


def _load_box(path: Path) -> tuple[tuple[list, list] | None, dict | None, dict | None]:
    """(scale, offset) or None, the opening or None and the silhouette warp or None, from a
    box file (``_save_box``).

    The pipeline checks the numbers."""
    try:
        data = json.loads(path.read_text())
        box = (data["scale"], data["offset"]) if "scale" in data or "offset" in data else None
        return box, data.get("opening"), data.get("warp")
    except (OSError, ValueError, KeyError, TypeError, AttributeError) as exc:
        raise ValueError(f"cannot read the stretch from {path} (JSON with 'scale' and "
                         f"'offset', as generate --save-latent writes): {exc}") from None


def _load_latent(path: Path):
    """A latent code from ``.npy`` (as ``generate --save-latent`` writes) or a store ``.npz``."""
    import numpy as np

    try:
        data = np.load(path, allow_pickle=False)
    except (OSError, ValueError) as exc:
        raise ValueError(f"cannot read a latent code from {path}: {exc}") from None
    if isinstance(data, np.lib.npyio.NpzFile):
        with data:
            if "latent" not in data:
                raise ValueError(f"{path} holds no 'latent' array")
            data = data["latent"]
    return np.asarray(data, dtype=np.float32).reshape(-1)


def _read_camera(text: str):
    """A camera from a JSON file or from JSON text on the command line."""
    from sketch2cloth.render.camera import Camera, CameraError

    source = text if text.lstrip().startswith("{") else None
    if source is None:
        try:
            source = Path(text).read_text()
        except OSError as exc:
            raise ValueError(f"cannot read the camera file {text}: {exc}") from None
    try:
        return Camera.from_json(json.loads(source))
    except json.JSONDecodeError as exc:
        raise CameraError(f"the camera is not valid JSON: {exc}") from None


def _capture(args: argparse.Namespace) -> int:
    import cv2
    import trimesh

    from sketch2cloth.render.contours import render_sketch

    camera = _read_camera(args.camera)
    try:
        mesh = trimesh.load(args.mesh, force="mesh", process=False)
    except Exception as exc:  # trimesh raises many types for a bad file
        raise ValueError(f"cannot read the mesh {args.mesh}: {exc}") from None
    image = render_sketch(mesh.vertices, mesh.faces, camera)
    out = Path(args.out)
    out.parent.mkdir(parents=True, exist_ok=True)
    if not cv2.imwrite(str(out), image):
        raise ValueError(f"cannot write {out} (use a .png, .jpg or .webp name)")
    print(json.dumps({"mesh": str(args.mesh), "output": str(out),
                      "ink_pixels": int((image < 128).sum())}))
    return 0


def _edit(args: argparse.Namespace) -> int:
    import time

    from sketch2cloth.edit.optimize import EditSettings
    from sketch2cloth.pipeline import Pipeline

    latent = _load_latent(Path(args.latent))
    box_in = None if args.no_box else Path(args.box) if args.box else _box_path(Path(args.latent))
    if args.box and not box_in.exists():
        raise ValueError(f"no stretch file {box_in}")
    box, opening, warp = (_load_box(box_in) if box_in is not None and box_in.exists()
                          else (None, None, None))
    camera = _read_camera(args.camera)
    settings = EditSettings.for_steps(args.steps)
    t = time.perf_counter()
    pipe = Pipeline.load(args.checkpoint)
    load_s = time.perf_counter() - t
    garment = pipe.edit(latent, Path(args.sketch), camera, settings=settings,
                        resolution=args.resolution, box=box, opening=opening, warp=warp)
    out = Path(args.out)
    garment.export(out)
    latent_out = _save_latent(out, garment.latent)
    box_out = _save_box(out, garment)
    print(json.dumps({"sketch": str(args.sketch), "output": str(out), "latent": str(latent_out),
                      "box": str(box_out) if box_out else None,
                      "box_from": str(box_in) if box is not None or opening is not None
                      or warp is not None else None,
                      **garment.stats(), "edit": garment.edit.to_json(),
                      "timings": {"load_model": round(load_s, 4),
                                  **{k: round(v, 4) for k, v in garment.timings.items()}}}))
    return 0


def _evaluate(args: argparse.Namespace) -> int:
    from sketch2cloth.evaluation.run import evaluate

    result = evaluate(args.data, args.out, checkpoint=args.checkpoint, real=args.real,
                      limit=args.limit, resolution=args.resolution, seed=args.seed,
                      progress=not args.quiet, fit=args.fit)
    for path in result["files"]:
        if path.endswith(".md"):
            print(Path(path).read_text())
    if not result["pool"]["like_for_like"]:
        print(f"warning: {result['pool']['note']}", file=sys.stderr)
    print(json.dumps({"files": result["files"], "retrieval_pool": result["pool"]}))
    return 0


# Commands whose modules load torch: their options are parsed only when they run, so every
# other command starts at once. Each module has add_<name>_arguments(parser) and run_<name>(args).
LAZY_COMMANDS = {
    "train": ("sketch2cloth.train.trainer", "train the sketch encoder and UDF decoder "
              "(staged, resumable; also under torchrun --nproc_per_node N -m "
              "sketch2cloth.train.trainer)"),
    "serve": ("sketch2cloth.server.serve", "serve the REST API and the web app (one machine; "
              "gunicorn for production, see the README)"),
}


def _run_lazy(command: str, rest: list[str]) -> int:
    import importlib

    module_name, description = LAZY_COMMANDS[command]
    module = importlib.import_module(module_name)
    parser = argparse.ArgumentParser(prog=f"sketch2cloth {command}", description=description)
    getattr(module, f"add_{command}_arguments")(parser)
    return int(getattr(module, f"run_{command}")(parser.parse_args(rest)) or 0)


def build_parser() -> argparse.ArgumentParser:
    from sketch2cloth import __version__
    from sketch2cloth.garments.families import FAMILIES
    from sketch2cloth.garments.versions import GENERATOR_VERSION, GENERATOR_VERSIONS

    parser = argparse.ArgumentParser(
        prog="sketch2cloth",
        description="Sketch-based 3D garment generation with unsigned distance fields.",
    )
    parser.add_argument("--version", action="version", version=f"sketch2cloth {__version__}")
    sub = parser.add_subparsers(dest="command", required=True, metavar="COMMAND")

    ds = sub.add_parser("dataset", help="build and inspect training data sets")
    ds_sub = ds.add_subparsers(dest="dataset_command", required=True, metavar="ACTION")
    b = ds_sub.add_parser(
        "build", help="make procedural garments and/or ingest meshes, with UDF samples and "
        "36 contour sketches each (resumable, parallel, shardable)")
    b.add_argument("--out", required=True, type=Path, help="data set folder")
    b.add_argument("--count", type=int, default=0, help="procedural garments to make")
    b.add_argument("--seed", type=int, default=0, help="build seed (default 0)")
    b.add_argument("--workers", type=int, default=1, help="worker processes (default 1)")
    b.add_argument("--shard", default="0/1", help="i/n: this job's share of an array job")
    b.add_argument("--meshes", type=Path, help="folder of OBJ/PLY garments to ingest")
    b.add_argument("--up", choices=("y", "z"), default="y", help="up axis of --meshes files")
    b.add_argument("--rim-band", type=int, default=0, metavar="N",
                   help="also store N points past the open rims in the cloth's plane per "
                        "garment (training reads them with the boundary band; default 0). "
                        "Session 19: 16000 taught the decoder V necklines, and opened "
                        "jackets' fronts too wide (models/MODEL_CARD.md)")
    b.add_argument("--generator", type=int, default=GENERATOR_VERSION, metavar="V",
                   help=f"garment generator version, one of {GENERATOR_VERSIONS} (default "
                        f"{GENERATOR_VERSION}; the shipped model's decoder learned version 6's "
                        f"garments, its encoders version 3's sketches)")
    b.add_argument("--quiet", action="store_true", help="no progress bar")
    b.set_defaults(func=_dataset_build)

    up = ds_sub.add_parser(
        "upgrade", help="bring a data set built by an older garment generator to this one's "
        "version: only the garments it makes otherwise are built again (resumable)")
    up.add_argument("data", type=Path, help="data set folder")
    up.add_argument("--workers", type=int, default=1, help="worker processes (default 1)")
    up.add_argument("--quiet", action="store_true", help="no progress bar")
    up.set_defaults(func=_dataset_upgrade)

    pv = ds_sub.add_parser("preview", help="contact sheet of a data set's garments and sketches")
    pv.add_argument("dataset", help="data set folder")
    pv.add_argument("--out", required=True, help="PNG to write")
    pv.add_argument("--limit", type=int, default=16, help="garments to show (default 16)")
    pv.set_defaults(func=_dataset_preview)

    gen = sub.add_parser("generate", help="sketch(es) -> 3D garment mesh(es), one model load")
    gen.add_argument("sketches", nargs="+", metavar="SKETCH", help="PNG, JPEG or WebP sketches")
    where = gen.add_mutually_exclusive_group(required=True)
    where.add_argument("-o", "--out", help="output mesh for a single sketch (suffix = format)")
    where.add_argument("--out-dir", help="folder for DIR/<sketch stem>.<format>")
    gen.add_argument("--format", choices=("obj", "glb", "ply"), default="obj",
                     help="mesh format (default obj; -o takes it from its suffix)")
    gen.add_argument("--resolution", type=int, default=128, help="grid cells per axis (128)")
    gen.add_argument("--checkpoint", help="model checkpoint (default: the shipped model)")
    gen.add_argument("--save-latent", action="store_true",
                     help="also write each garment's latent code as <mesh stem>.latent.npy "
                          "and its stretch to the sketch's box as <mesh stem>.box.json (what "
                          "`edit` takes)")
    gen.add_argument("--fit", action="store_true",
                     help="then fit each garment to its sketch's lines (a few seconds more a "
                          "sketch; closer garments)")
    gen.add_argument("--side", nargs="+", metavar="SIDE",
                     help="a drawing of each garment's left side, one per SKETCH in order (any "
                          "size: it is scaled to the garment's height): sets the depth a front "
                          "sketch cannot show (seconds more a sketch). Draw it upright and in "
                          "proportion: the garment follows its depth over height and its lean")
    gen.set_defaults(func=_generate)

    cap = sub.add_parser("capture", help="a mesh's contour sketch seen from a camera (the view "
                         "to redraw for `edit`)")
    cap.add_argument("mesh", help="OBJ, GLB or PLY mesh")
    cap.add_argument("--camera", required=True,
                     help="camera JSON (conventions.md): a file, or the JSON text itself")
    cap.add_argument("-o", "--out", required=True, help="PNG to write")
    cap.set_defaults(func=_capture)

    ed = sub.add_parser("edit", help="optimise a garment's latent so its contour seen from a "
                        "camera follows a redrawn sketch")
    ed.add_argument("--latent", required=True,
                    help="the garment's latent code: .npy (generate --save-latent) or a store "
                         "version's .npz")
    ed.add_argument("--sketch", required=True, help="the redrawn view (PNG, JPEG or WebP) in "
                    "the camera's aspect")
    ed.add_argument("--camera", required=True,
                    help="camera JSON of the view (a file, or the JSON text itself)")
    ed.add_argument("-o", "--out", required=True,
                    help="edited mesh (suffix = format: obj, glb, ply); its latent goes beside "
                         "it as <stem>.latent.npy, its stretch as <stem>.box.json")
    stretch = ed.add_mutually_exclusive_group()
    stretch.add_argument("--box", help="the garment's stretch and front opening (generate "
                         "--save-latent's <stem>.box.json; default: that file beside --latent, "
                         "if there)")
    stretch.add_argument("--no-box", action="store_true",
                         help="edit the latent's own mesh, unstretched, even if a box file is "
                              "beside it")
    ed.add_argument("--steps", type=int, help="gradient steps (default 32)")
    ed.add_argument("--resolution", type=int, default=128, help="grid cells per axis (128)")
    ed.add_argument("--checkpoint", help="model checkpoint (default: the shipped model)")
    ed.set_defaults(func=_edit)

    ev = sub.add_parser("evaluate", help="the model beside the retrieval and inflation "
                        "baselines on a data set's test split (and real meshes)")
    ev.add_argument("--data", required=True, help="data set folder (its test split is used)")
    ev.add_argument("--checkpoint", help="model checkpoint (default: the shipped model)")
    ev.add_argument("--real", help="folder of real garment meshes to evaluate on as well")
    ev.add_argument("--out", default="runs/evaluate", help="report folder (runs/evaluate)")
    ev.add_argument("--limit", type=int, help="at most this many test garments")
    ev.add_argument("--resolution", type=int, default=128)
    ev.add_argument("--seed", type=int, default=0, help="seed of the metric samplings")
    ev.add_argument("--fit", action="store_true",
                    help="also score the garments fitted to their sketches (ours+fit; a few "
                         "seconds a garment more)")
    ev.add_argument("--quiet", action="store_true", help="no progress bars")
    ev.set_defaults(func=_evaluate)

    for command, (_module, description) in LAZY_COMMANDS.items():
        sub.add_parser(command, add_help=False, help=description)

    ce = sub.add_parser("combine-encoders",
                        help="one model whose code is the mean of several models' encoders")
    ce.add_argument("models", nargs="+", metavar="MODEL",
                    help="two or more model files with one decoder and one set of codes "
                         "(encoder runs grown from one model with train --init-from)")
    ce.add_argument("-o", "--out", required=True, type=Path, help="model file to write")
    ce.add_argument("--float32", action="store_true",
                    help="store the encoders as float32 (default float16: half the size, the "
                         "code within 1e-3 of its length)")
    ce.add_argument("--decoder-from", metavar="MODEL",
                    help="take the decoder of this model, trained further with the codes kept "
                         "(train --stage decoder --init-from M --freeze-codes)")
    ce.set_defaults(func=_combine_encoders)

    st = sub.add_parser("store", help="the garments a server keeps: list them, export one")
    st_sub = st.add_subparsers(dest="store_command", required=True)
    store_help = ("garment store folder (default: $SKETCH2CLOTH_STORE, else "
                  "~/.local/share/sketch2cloth/store, as serve)")
    ls = st_sub.add_parser("list", help="one JSON line per garment, oldest first: id, name, "
                           "created, versions, current version")
    ls.add_argument("--store", type=Path, help=store_help)
    ls.set_defaults(func=_store_list)
    ex = st_sub.add_parser("export", help="write a garment's mesh (its current version, or "
                           "--version N) as OBJ, GLB or PLY")
    ex.add_argument("id", help="the garment's id (store list shows them)")
    ex.add_argument("-o", "--out", required=True, type=Path,
                    help="file to write; its suffix (.obj, .glb, .ply) is the format")
    ex.add_argument("--version", type=int, help="the version (default: the current one)")
    ex.add_argument("--store", type=Path, help=store_help)
    ex.set_defaults(func=_store_export)

    g = sub.add_parser("garment", help="make one procedural garment as OBJ + JSON")
    g.add_argument("family", choices=sorted(FAMILIES))
    g.add_argument("--seed", type=int, default=0)
    g.add_argument("-o", "--out", required=True, help="OBJ path to write")
    g.set_defaults(func=_garment)
    return parser


def main(argv: list[str] | None = None) -> int:
    parser = build_parser()
    args, rest = parser.parse_known_args(argv)
    try:
        if args.command in LAZY_COMMANDS:
            return _run_lazy(args.command, rest)
        if rest:
            parser.error(f"unrecognized arguments: {' '.join(rest)}")
        return int(args.func(args) or 0)
    except KeyboardInterrupt:
        hint = "with --resume" if args.command == "train" else "again"
        print(f"interrupted; run the same command {hint} to resume", file=sys.stderr)
        return 130
    except ValueError as exc:  # our errors are ValueErrors with a message for the user
        print(f"sketch2cloth: error: {exc}", file=sys.stderr)
        return 2


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
