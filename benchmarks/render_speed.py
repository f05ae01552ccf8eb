"""Renderer speed: the 36 training views of a garment-sized mesh at 256 x 256, on one core.

    .venv/bin/python benchmarks/render_speed.py [--repeats 9]

Times ``rasterize`` over all 36 training cameras (target: at most 0.35 s in all) and
``render_views`` (rasterise + contour maps, what the data set builder calls), on an open cylinder
of about 15,000 faces and, when shared/data/real-dev is present, on the real GarmentCode t-shirt
(14,068 faces) normalised to garment space. Prints the median and the fastest of the repeats.
"""

from __future__ import annotations

import os

for _var in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(_var, "1")

import argparse  # noqa: E402
import statistics  # noqa: E402
import time  # noqa: E402
from collections.abc import Callable  # noqa: E402
from pathlib import Path  # noqa: E402

import numpy as np  # noqa: E402

from sketch2cloth.render.camera import training_cameras  # noqa: E402
from sketch2cloth.render.contours import render_views  # noqa: E402
from sketch2cloth.render.raster import rasterize  # noqa: E402

TARGET_S = 0.35
REAL_TSHIRT = (
    Path(__file__).resolve().parents[2] / "shared" / "data" / "real-dev" / "garmentcode_t-shirt.obj"
)


def open_cylinder(radius: float = 0.45, height: float = 1.6, n_theta: int = 200,
                  n_h: int = 38) -> tuple[np.ndarray, np.ndarray]:
    """A tube around +y without caps, 2 * n_theta * n_h faces (15,200 by default)."""
    t = np.linspace(0, 2 * np.pi, n_theta, endpoint=False)
    tt, yy = np.meshgrid(t, np.linspace(-height / 2, height / 2, n_h + 1))
    v = np.stack([radius * np.sin(tt), yy, radius * np.cos(tt)], axis=-1).reshape(-1, 3)
    j, i = np.meshgrid(np.arange(n_h), np.arange(n_theta), indexing="ij")
    a, b = j * n_theta + i, j * n_theta + (i + 1) % n_theta
    f = np.concatenate([np.stack([a, b, b + n_theta], -1), np.stack([a, b + n_theta, a + n_theta],
                                                                     -1)])
    return v, f.reshape(-1, 3)


def real_tshirt() -> tuple[np.ndarray, np.ndarray] | None:
    if not REAL_TSHIRT.exists():
        return None
    import trimesh

    from sketch2cloth.geometry.normalize import normalize

    mesh = trimesh.load(REAL_TSHIRT, force="mesh", process=False)
    return normalize(np.asarray(mesh.vertices))[0], np.asarray(mesh.faces)


def timed(fn: Callable[[], object], repeats: int) -> tuple[float, float, float]:
    """(median wall, min wall, median CPU) seconds of ``fn`` after one warm-up call.

    CPU time is this process's own: on a machine shared with other jobs it is the fairer figure.
    """
    fn()
    wall, cpu = [], []
    for _ in range(repeats):
        start, start_cpu = time.perf_counter(), time.process_time()
        fn()
        wall.append(time.perf_counter() - start)
        cpu.append(time.process_time() - start_cpu)
    return statistics.median(wall), min(wall), statistics.median(cpu)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeats", type=int, default=9)
    args = ap.parse_args()
    cameras = training_cameras()
    meshes = {"open cylinder": open_cylinder()}
    tshirt = real_tshirt()
    if tshirt is not None:
        meshes["real t-shirt"] = tshirt
    for name, (v, f) in meshes.items():
        raster = timed(lambda v=v, f=f: [rasterize(v, f, c) for c in cameras], args.repeats)
        views = timed(lambda v=v, f=f: render_views(v, f, cameras), args.repeats)
        verdict = "meets" if raster[0] <= TARGET_S else "MISSES"
        print(f"{name} ({len(f)} faces), 36 views at 256x256, one core:")
        for label, (med, low, cpu) in (("rasterize", raster), ("render_views", views)):
            print(f"  {label:<13s} median {med:.3f} s  (min {low:.3f} s, median CPU {cpu:.3f} s)")
        print(f"  rasterize {verdict} the {TARGET_S} s target; render_views = rasterize + "
              "contour maps")


if __name__ == "__main__":
    main()
