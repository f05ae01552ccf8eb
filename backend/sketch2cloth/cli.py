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

    report = build_dataset(
        args.out, count=args.count, seed=args.seed, workers=args.workers,
        shard=parse_shard(args.shard), meshes=args.meshes, up=args.up,
        progress=not args.quiet,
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


def _generate(args: argparse.Namespace) -> int:
    import time

    from sketch2cloth.pipeline import Pipeline

    if args.out and len(args.sketches) > 1:
        print("sketch2cloth: error: -o takes one sketch; use --out-dir for several",
              file=sys.stderr)
        return 2
    t = time.perf_counter()
    pipe = Pipeline.load(args.checkpoint)
    load_s = time.perf_counter() - t
    failed = 0
    for k, sketch in enumerate(args.sketches):
        src = Path(sketch)
        out = Path(args.out) if args.out else Path(args.out_dir) / f"{src.stem}.{args.format}"
        try:
            garment = pipe.generate(src, resolution=args.resolution)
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
        print(json.dumps({"sketch": str(src), "output": str(out), **garment.stats(),
                          "timings": {k2: round(v, 4) for k2, v in timings.items()}}),
              flush=True)
    return 1 if failed else 0


def _evaluate(args: argparse.Namespace) -> int:
    from sketch2cloth.evaluation.run import evaluate

    result = evaluate(args.data, args.out, checkpoint=args.checkpoint, real=args.real,
                      limit=args.limit, resolution=args.resolution, seed=args.seed,
                      progress=not args.quiet)
    for path in result["files"]:
        if path.endswith(".md"):
            print(Path(path).read_text())
    print(json.dumps({"files": result["files"]}))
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
    b.add_argument("--quiet", action="store_true", help="no progress bar")
    b.set_defaults(func=_dataset_build)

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
    gen.set_defaults(func=_generate)

    ev = sub.add_parser("evaluate", help="the model beside the retrieval and inflation "
                        "baselines on a data set's test split (and real meshes)")
    ev.add_argument("--data", required=True, help="data set folder (its test split is used)")
    ev.add_argument("--checkpoint", help="model checkpoint (default: the shipped model)")
    ev.add_argument("--real", help="folder of real garment meshes to evaluate on as well")
    ev.add_argument("--out", default="runs/evaluate", help="report folder (runs/evaluate)")
    ev.add_argument("--limit", type=int, help="at most this many test garments")
    ev.add_argument("--resolution", type=int, default=128)
    ev.add_argument("--seed", type=int, default=0, help="seed of the metric samplings")
    ev.add_argument("--quiet", action="store_true", help="no progress bars")
    ev.set_defaults(func=_evaluate)

    for command, (_module, description) in LAZY_COMMANDS.items():
        sub.add_parser(command, add_help=False, help=description)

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
