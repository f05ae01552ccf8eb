"""Evaluation: reconstruction metrics, the retrieval and inflation baselines, report tables."""

from .baselines import (
    BaselineError,
    Match,
    RetrievalBaseline,
    inflate_sketch,
    inflation_height,
    sketch_descriptor,
    sketch_silhouette,
)
from .metrics import (
    MetricError,
    chamfer,
    chamfer_points,
    emd,
    emd_points,
    evaluate_pair,
    fscore,
    fscore_points,
    sample_points,
    topology,
)
from .report import ReportError, garment_table, markdown_table, summarise, write_report

__all__ = [
    "BaselineError",
    "Match",
    "MetricError",
    "ReportError",
    "RetrievalBaseline",
    "chamfer",
    "chamfer_points",
    "emd",
    "emd_points",
    "evaluate_pair",
    "fscore",
    "fscore_points",
    "garment_table",
    "inflate_sketch",
    "inflation_height",
    "markdown_table",
    "sample_points",
    "sketch_descriptor",
    "sketch_silhouette",
    "summarise",
    "topology",
    "write_report",
]
