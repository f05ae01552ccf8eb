"""Speed of open-surface extraction (sketch2cloth.extract) on the analytic test fields.

Prints, per resolution and field, the median over repeats of the extraction's own time (all of
it except the field's evaluation, which here is cheap analytic numpy), in wall and in CPU time
(the machine is shared, and other people's load inflates wall time), its stages, the points
evaluated and field calls, and the field's cost as a neural decoder would charge it:
points * --field-cost-us microseconds (about 1 us per point for the project's decoder on this
CPU). Runs on one thread, as on one core. Targets at resolution 128: extraction well under
0.5 s, under ~300k points evaluated.

    .venv/bin/python benchmarks/extract_speed.py [--resolutions 128 256] [--repeats 5]
"""

from __future__ import annotations

import os

for _var in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(_var, "1")

import argparse  # noqa: E402
import statistics  # noqa: E402
import time  # noqa: E402
from collections.abc import Callable  # noqa: E402

import numpy as np  # noqa: E402

from sketch2cloth.extract import analytic  # noqa: E402
from sketch2cloth.extract.udf_to_mesh import extract_open_surface  # noqa: E402

FIELDS = {
    "disc": analytic.tilted_disc,
    "cylinder": analytic.open_cylinder,
    "hemisphere": analytic.hemisphere,
    "bag": analytic.capped_cylinder,
    "bag+noise": lambda: analytic.with_smooth_noise(analytic.capped_cylinder()),
    # Flat near zero across a slab 6 cells thick at 128, as a decoder unsure of a messy
    # skirt's flutes: the only field here whose slab is collapsed (the "medial" stage).
    "tube+slab": lambda: analytic.thick_tube(0.05),
}
STAGES = ("band", "medial", "signs", "marching_cubes", "filter", "repair")


class CpuTimed:
    """A field that adds up the CPU time spent inside it (the machine is shared: wall time
    grows with other people's load, CPU time much less)."""

    def __init__(self, udf: Callable[[np.ndarray], tuple[np.ndarray, np.ndarray]]) -> None:
        self.udf = udf
        self.seconds = 0.0

    def __call__(self, points: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        start = time.process_time()
        out = self.udf(points)
        self.seconds += time.process_time() - start
        return out


def run_once(udf: Callable, resolution: int) -> tuple[dict[str, float], float, int, int]:
    """One extraction: its timings, its CPU time outside the field, points, field calls."""
    field = CpuTimed(udf)
    start = time.process_time()
    result = extract_open_surface(field, resolution)
    cpu = time.process_time() - start - field.seconds
    return result.timings, cpu, result.points_evaluated, result.field_calls


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--resolutions", type=int, nargs="+", default=[128, 256])
    parser.add_argument("--repeats", type=int, default=5)
    parser.add_argument("--field-cost-us", type=float, default=1.0)
    args = parser.parse_args()

    header = (
        f"{'res':>4} {'field':<11} {'extract s':>9} {'cpu s':>6} {'points':>8} {'calls':>5} "
        f"{'field s*':>8} {'total s*':>8}  " + " ".join(f"{s:>8.8}" for s in STAGES)
    )
    print(header)
    worst: dict[int, tuple[float, float, int]] = {}
    for resolution in args.resolutions:
        for name, make in FIELDS.items():
            udf = make().udf
            run_once(udf, resolution)  # warm caches and imports
            runs = [run_once(udf, resolution) for _ in range(args.repeats)]
            overhead = statistics.median(t["overhead"] for t, _, _, _ in runs)
            cpu = statistics.median(c for _, c, _, _ in runs)
            stages = [statistics.median(t[s] for t, _, _, _ in runs) for s in STAGES]
            _, _, points, calls = runs[0]
            field_s = points * args.field_cost_us * 1e-6
            print(
                f"{resolution:>4} {name:<11} {overhead:>9.3f} {cpu:>6.3f} {points:>8d} {calls:>5d} "
                f"{field_s:>8.3f} {overhead + field_s:>8.3f}  "
                + " ".join(f"{s:>8.3f}" for s in stages)
            )
            before = worst.get(resolution, (0.0, 0.0, 0))
            worst[resolution] = (
                max(before[0], overhead), max(before[1], cpu), max(before[2], points)
            )
    print(
        f"* field at {args.field_cost_us:g} us per point. extract s: wall time without the "
        "field; cpu s: the same in CPU time."
    )
    for resolution, (overhead, cpu, points) in worst.items():
        print(
            f"resolution {resolution}: slowest extraction {overhead:.3f} s wall, {cpu:.3f} s CPU; "
            f"most points {points}"
        )


if __name__ == "__main__":
    main()
