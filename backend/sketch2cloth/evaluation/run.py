"""``sketch2cloth evaluate``: the model beside its baselines, on a data set's test split and on
real garments, measured in one run with the same sketches and the same metrics.

For every test garment the query is its front-view training sketch (view 0, outline and
interior lines, as the renderer made it); for every real mesh (``--real``) it is the front
sketch rendered by the same renderer. Each method turns the query into a mesh:

- ``ours``: the learned model (sketch -> latent -> UDF -> open mesh),
- ``ours+fit`` (with ``fit``): the same, then fitted to the sketch's lines
  (``Pipeline.fit``),
- ``retrieval``: the nearest training garment of the data set by HOG descriptor of the front
  sketch (its pool is the data set's training split: for a like-for-like baseline, evaluate
  on the data set the model was trained on; ``--limit`` keeps the same test garments across
  builds of one generator, as the split is stable per garment id and sorted by it),
- ``inflation``: a Teddy-style inflation of the sketch's silhouette,

and each mesh is scored against the truth by :func:`~sketch2cloth.evaluation.metrics.
evaluate_pair` (chamfer in the Sketch2Mesh protocol, EMD, F-scores, topology).
"""

from __future__ import annotations

import json
import time
from collections.abc import Callable, Sequence
from pathlib import Path

import numpy as np

from sketch2cloth.dataset.build import guess_family, load_stored_mesh, stored_sketch
from sketch2cloth.evaluation.baselines import RetrievalBaseline, inflate_sketch
from sketch2cloth.evaluation.metrics import evaluate_pair
from sketch2cloth.evaluation.report import summarise, write_report

METHODS = ("ours", "retrieval", "inflation")
FITTED = "ours+fit"


def _score(method: str, predict: Callable, sketch: np.ndarray, truth, gid: str, family: str,
           expected: int | None, rng: np.random.Generator) -> dict:
    row = {"method": method, "id": gid, "family": family}
    t = time.perf_counter()
    try:
        pred = predict(sketch)
    except ValueError as exc:  # e.g. an empty field: a failure of the method, not of the run
        return {**row, "error": f"{type(exc).__name__}: {exc}"}
    row["seconds"] = round(time.perf_counter() - t, 4)
    return {**row, **evaluate_pair(pred, truth, rng, expected_loops=expected)}


def retrieval_pool(pool_ids: Sequence[str], model_ids: Sequence[str]) -> dict:
    """How retrieval's pool compares with the garments the model was trained on.

    Returns ``{"retrieval_pool", "model_training_garments", "shared", "like_for_like",
    "note"}``; ``like_for_like`` is True when the pool holds every one of the model's
    training garments (by id), and ``note`` says so in a sentence for the reports. A pool
    smaller than the model's training set makes the baseline weaker than it is: on the first
    116 test garments of generator version 3, retrieval's chamfer is 2.37 x1e-3 over 884
    training garments, 1.84 over 2,674 and 1.59 over 5,359 (model card, session 17).
    """
    pool, model = set(pool_ids), set(model_ids)
    shared = len(pool & model)
    like = bool(model) and model <= pool
    note = (f"Retrieval searches the {len(pool):,} training garments of this data set; the "
            f"model was trained on {len(model):,}")
    if not model:
        note += " (its file lists none)."
    elif like:
        note += ", all of them in the pool (a like-for-like baseline)."
    else:
        note += (f", {shared:,} of them in the pool: the baseline knows fewer garments than "
                 f"the model. Evaluate on the data set the model was trained on for a "
                 f"like-for-like baseline.")
    return {"retrieval_pool": len(pool), "model_training_garments": len(model),
            "shared": shared, "like_for_like": like, "note": note}


def evaluate(
    data: str | Path, out: str | Path, checkpoint: str | Path | None = None,
    real: str | Path | None = None, limit: int | None = None, resolution: int = 128,
    seed: int = 0, progress: bool = True, fit: bool = False,
) -> dict:
    """Evaluate on ``data``'s test split (and the meshes in ``real``); writes the report.

    ``fit``: also score the model's garments fitted to their sketches (``ours+fit``; a few
    seconds a garment more).

    Returns:
        ``{"test": summary, "real": summary or None, "files": [...], "pool":
        retrieval_pool(...)}``.
    """
    from tqdm import tqdm

    from sketch2cloth.dataset.ingest import load_garment_mesh
    from sketch2cloth.pipeline import Pipeline
    from sketch2cloth.render.camera import azimuth_camera
    from sketch2cloth.render.contours import render_sketch

    root = Path(data)
    split_path = root / "split.json"
    if not split_path.is_file():
        raise ValueError(f"{root} is not a data set folder (no split.json)")
    test_ids = json.loads(split_path.read_text())["test"][: limit or None]
    if not test_ids:
        raise ValueError(f"{root} has no test garments")
    pipe = Pipeline.load(checkpoint)
    retrieval = RetrievalBaseline.from_dataset(root, split="train")
    pool = retrieval_pool(retrieval.ids, pipe.info.get("train_ids") or [])

    def ours(sketch):
        g = pipe.generate(sketch, resolution=resolution)
        return g.vertices, g.faces

    def fitted(sketch):
        g = pipe.generate(sketch, resolution=resolution, fit=True)
        return g.vertices, g.faces

    predictors = {"ours": ours, FITTED: fitted, "retrieval": retrieval.predict,
                  "inflation": inflate_sketch}
    methods = (("ours", FITTED) if fit else ("ours",)) + METHODS[1:]
    rng = np.random.default_rng(seed)
    rows: list[dict] = []
    for gid in tqdm(test_ids, desc="test split", unit="garment", disable=not progress):
        gdir = root / "garments" / gid
        meta = json.loads((gdir / "meta.json").read_text())
        truth = load_stored_mesh(gdir)
        sketch = stored_sketch(gdir, 0)
        expected = meta.get("expected_boundary_loops")
        for method in methods:
            rows.append(_score(method, predictors[method], sketch, truth, gid,
                               meta.get("family", "unknown"), expected, rng))
    out = Path(out)
    test_summary = summarise(rows)
    files = list(write_report(out, test_summary, methods, rows, title="Procedural test split",
                              notes=pool["note"], stem="evaluation_test"))
    real_summary = None
    if real is not None:
        real_rows: list[dict] = []
        paths = sorted(p for p in Path(real).iterdir() if p.suffix.lower() in (".obj", ".ply"))
        for path in tqdm(paths, desc="real meshes", unit="garment", disable=not progress):
            truth = load_garment_mesh(path)
            sketch = render_sketch(truth[0], truth[1], azimuth_camera(0))
            family = guess_family(path.stem)
            for method in methods:
                real_rows.append(_score(method, predictors[method], sketch, truth, path.stem,
                                        family, None, rng))
        real_summary = summarise(real_rows)
        files += write_report(out, real_summary, methods, real_rows, title="Real garments",
                              notes=pool["note"], stem="evaluation_real")
    return {"test": test_summary, "real": real_summary, "files": [str(f) for f in files],
            "pool": pool}
