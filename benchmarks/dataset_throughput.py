"""Data set build throughput: garments per second per core, end to end, with stage medians.

    .venv/bin/python benchmarks/dataset_throughput.py [--count 16] [--workers 1]

Builds ``count`` procedural garments (all families in turn) into a temporary folder with the
real builder (garment, 120,000 exact UDF samples, 36 contour sketches, files) and prints the
figures. The target of the data-set issue is at least 1 garment per second per core.
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import tempfile
import time
from pathlib import Path

# One core per worker, the main process included: libigl and BLAS would otherwise use both
# cores and the per-core figure would flatter us.
for var in ("IGL_NUM_THREADS", "OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ[var] = "1"

from sketch2cloth.dataset.build import build_dataset, finished_ids  # noqa: E402


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--count", type=int, default=16)
    ap.add_argument("--workers", type=int, default=1)
    args = ap.parse_args()
    with tempfile.TemporaryDirectory() as tmp:
        root = Path(tmp) / "ds"
        t = time.perf_counter()
        report = build_dataset(root, count=args.count, seed=123, workers=args.workers,
                               progress=False)
        wall = time.perf_counter() - t
        stages: dict[str, list[float]] = {}
        for gid in finished_ids(root):
            meta = json.loads((root / "garments" / gid / "meta.json").read_text())
            for k, v in meta["timings"].items():
                stages.setdefault(k, []).append(v)
    per_garment = [sum(vals) for vals in zip(*stages.values(), strict=True)]
    rate = report.made / wall
    print(f"garments built:            {report.made} (failed {len(report.failed)})")
    print(f"workers:                   {args.workers}")
    print(f"wall time:                 {wall:.2f} s")
    print(f"throughput:                {rate:.3f} garments/s = {rate / args.workers:.3f} "
          "garments/s/core")
    print(f"median per garment:        {statistics.median(per_garment):.3f} s (one core)")
    for k, vals in stages.items():
        print(f"  median {k:<18s} {statistics.median(vals):.3f} s")


if __name__ == "__main__":
    main()
