"""Two or more model files on the same garments, in one run: which one makes better meshes.

    .venv/bin/python benchmarks/compare_models.py --checkpoint A --checkpoint B [...]
        [--data DATA] [--limit 116] [--doodle] [--real ../shared/data/real-dev] [--fresh 0]
        [--threads 2] [--json rows.json]

The first ``--checkpoint`` is the baseline (``shipped`` names the model in ``models/``). Every
sketch goes through each model's ``Pipeline.generate`` (plain path, as the web app's first
garment), and each mesh is scored against the truth by ``evaluate_pair`` with the same
sampling seed per garment (0): chamfer x1e-3 (Sketch2Mesh protocol), EMD x1e-2, F@0.01,
boundary loops against the garment's count and one component. The sets are those of
``benchmarks/silhouette_warp.py`` (``--data`` test garments from their stored front sketch,
``--doodle`` the same redrawn doodle-style, ``--real`` meshes from the renderer's front
contour sketch, ``--fresh N`` garments no data set holds).

Printed per set and model: the means (chamfer's median in brackets), on how many garments its
chamfer is lower than the baseline's, the means per family, and for sets of at most 16
garments each garment's chamfer. This is how a retrained model is screened before it may
replace the shipped one (the model card's "ship only if better on every figure"); the
hand-drawn doodles are ``benchmarks/doodles.py --checkpoint C``, run once per model.
"""

from __future__ import annotations

import argparse
import json
import statistics
import sys
import time
from pathlib import Path

import numpy as np
import torch

sys.path.insert(0, str(Path(__file__).resolve().parent))

from silhouette_warp import _line, add_set_arguments, by_family, case_sets_of  # noqa: E402

from sketch2cloth.evaluation.metrics import evaluate_pair  # noqa: E402
from sketch2cloth.pipeline import Pipeline  # noqa: E402

PER_GARMENT_UP_TO = 16
"""Sets of at most this many garments (real-dev's 8) are also printed garment by garment."""


def score(pipes: dict[str, Pipeline], case) -> dict:
    """The case's row: every metric of each model's plain garment, and its time."""
    name, family, sketch, truth, loops = case
    row: dict = {"id": name, "family": family}
    for label, pipe in pipes.items():
        t = time.perf_counter()
        garment = pipe.generate(sketch)
        seconds = time.perf_counter() - t
        row[label] = {**evaluate_pair((garment.vertices, garment.faces), truth,
                                      np.random.default_rng(0), expected_loops=loops),
                      "seconds": seconds}
    return row


def report(title: str, rows: list[dict], labels: list[str]) -> None:
    base = labels[0]
    print(f"\n{title}: {len(rows)} garments (baseline: {base})")
    for label in labels:
        text = f"  {label:12s} {_line(rows, label)}"
        if label != base:
            lower = sum(r[label]["chamfer"] < r[base]["chamfer"] for r in rows)
            text += f"  (chamfer lower on {lower} of {len(rows)})"
        print(text)
    groups = by_family(rows)
    if len(groups) > 1:
        for family, group in groups.items():
            means = "  ".join(
                f"{label} {statistics.fmean(r[label]['chamfer'] for r in group) * 1e3:.3f}"
                for label in labels)
            print(f"    {family:10s} n {len(group):3d}  {means}")
    if len(rows) <= PER_GARMENT_UP_TO:
        for r in rows:
            cells = "  ".join(f"{label} {r[label]['chamfer'] * 1e3:6.3f} "
                              f"(EMD {r[label]['emd'] * 1e2:5.2f}, loops "
                              f"{r[label]['boundary_loops']})" for label in labels)
            print(f"    {r['id']:28s} {cells}")


def _labels(paths: list[str]) -> list[str]:
    """Short, distinct names for the model files: their stems, or the folder for run folders'
    ``*.pt`` files (``runs/v4dec/checkpoint.pt`` -> ``v4dec``)."""
    labels = []
    for path in paths:
        p = Path(path)
        label = "shipped" if path == "shipped" else (p.parent.name if p.stem in (
            "checkpoint", "final", "model", "last") else p.stem)
        while label in labels:
            label += "'"
        labels.append(label)
    return labels


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--checkpoint", action="append", required=True,
                    help="model file; give two or more, the first is the baseline "
                         "('shipped': the model in models/)")
    add_set_arguments(ap)
    ap.add_argument("--threads", type=int, default=2)
    ap.add_argument("--json", type=Path, help="also write every garment's rows here")
    args = ap.parse_args()
    if len(args.checkpoint) < 2:
        ap.error("give at least two --checkpoint files to compare")
    sets = case_sets_of(ap, args)
    for path in args.checkpoint:
        if path != "shipped" and not Path(path).is_file():
            ap.error(f"no model file {path}")
    torch.set_num_threads(args.threads)
    labels = _labels(args.checkpoint)
    pipes = {label: Pipeline.load(None if path == "shipped" else path)
             for label, path in zip(labels, args.checkpoint, strict=True)}
    results = {}
    for title, cases in sets:
        rows = []
        for case in cases:
            rows.append(score(pipes, case))
            r = rows[-1]
            cells = "  ".join(f"{label} {r[label]['chamfer'] * 1e3:6.3f}" for label in labels)
            print(f"[{len(rows):3d}] {r['id']:28s} chamfer {cells}", flush=True)
        results[title] = rows
    for title, rows in results.items():
        report(title, rows, labels)
    if args.json:
        args.json.write_text(json.dumps(results, indent=1, default=float))


if __name__ == "__main__":
    main()
