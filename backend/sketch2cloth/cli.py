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

    g = sub.add_parser("garment", help="make one procedural garment as OBJ + JSON")
    g.add_argument("family", choices=sorted(FAMILIES))
    g.add_argument("--seed", type=int, default=0)
    g.add_argument("-o", "--out", required=True, help="OBJ path to write")
    g.set_defaults(func=_garment)
    return parser


def main(argv: list[str] | None = None) -> int:
    parser = build_parser()
    args = parser.parse_args(argv)
    try:
        return int(args.func(args) or 0)
    except KeyboardInterrupt:
        print("interrupted; run the same command again to resume", file=sys.stderr)
        return 130
    except ValueError as exc:  # our errors are ValueErrors with a message for the user
        print(f"sketch2cloth: error: {exc}", file=sys.stderr)
        return 2


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
