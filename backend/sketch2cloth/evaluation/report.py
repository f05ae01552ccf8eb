"""Evaluation summaries: means per method and family, markdown tables, JSON and markdown files.

A *row* is one (method, garment) result: the dict of ``metrics.evaluate_pair`` plus at least
``method`` (e.g. "ours", "retrieval", "inflation") and the grouping key (``family`` by
default); an ``id`` names the garment in per-garment tables. A row whose ``error`` is set (the
method failed on that garment) counts in ``count`` and ``failed`` and in no mean.

Tables give chamfer x1e-3 and EMD x1e-2 (the scales of metrics.py), F-scores as fractions and
the two topology checks as percentages of garments.
"""

from __future__ import annotations

import json
import math
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

#: (row key, column title, scale, decimals); rates are printed as percentages.
COLUMNS = (
    ("chamfer", "chamfer x1e-3", 1e3, 2),
    ("emd", "EMD x1e-2", 1e2, 2),
    ("fscore@0.01", "F@0.01", 1.0, 3),
    ("fscore@0.02", "F@0.02", 1.0, 3),
    ("loops_match", "loops match", 100.0, 0),
    ("one_component", "one component", 100.0, 0),
)
METRICS = tuple(key for key, *_ in COLUMNS)
RATES = ("loops_match", "one_component")
OVERALL = "all"


class ReportError(ValueError):
    """Rows or a summary a report cannot be made from."""


def _mean(values: list[float]) -> float | None:
    return float(sum(values) / len(values)) if values else None


def _stats(rows: list[Mapping[str, Any]]) -> dict[str, Any]:
    ok = [r for r in rows if not r.get("error")]
    out: dict[str, Any] = {"count": len(rows), "failed": len(rows) - len(ok)}
    for key in METRICS:
        values = [float(r[key]) for r in ok if r.get(key) is not None]
        out[key] = _mean(values)
    return out


def summarise(rows: Sequence[Mapping[str, Any]], group_by: str = "family") -> dict[str, Any]:
    """Means of every metric per method, overall and per group.

    Args:
        rows: result rows (see the module docstring), each with ``method`` and ``group_by``.
        group_by: the row key to group by.

    Returns:
        ``{"group_by": group_by, "metrics": [...], "methods": {method: {"all": stats,
        "groups": {group: stats}}}}`` where stats has ``count``, ``failed`` and the mean of
        each metric in METRICS (None when no row has it); loops_match and one_component means
        are rates in [0, 1]. Methods keep their first-seen order, groups are sorted.

    Raises:
        ReportError: no rows, or a row without ``method`` or the group key.
    """
    if not rows:
        raise ReportError("no result rows to summarise")
    by_method: dict[str, list[Mapping[str, Any]]] = {}
    for i, row in enumerate(rows):
        for key in ("method", group_by):
            if row.get(key) is None:
                raise ReportError(f"row {i} has no {key!r}: {sorted(row)}")
        by_method.setdefault(str(row["method"]), []).append(row)
    methods: dict[str, Any] = {}
    for method, method_rows in by_method.items():
        groups: dict[str, list[Mapping[str, Any]]] = {}
        for row in method_rows:
            groups.setdefault(str(row[group_by]), []).append(row)
        methods[method] = {
            OVERALL: _stats(method_rows),
            "groups": {g: _stats(groups[g]) for g in sorted(groups)},
        }
    return {"group_by": group_by, "metrics": list(METRICS), "methods": methods}


def _cell(value: float | None, scale: float, decimals: int, rate: bool) -> str:
    if value is None or not math.isfinite(value):
        return "-"
    text = f"{value * scale:.{decimals}f}"
    return f"{text}%" if rate else text


def _check_methods(summary: Mapping[str, Any], methods: Sequence[str]) -> None:
    if "methods" not in summary:
        raise ReportError("not a summary of summarise(): no 'methods'")
    if not methods:
        raise ReportError("no methods to tabulate")
    missing = [m for m in methods if m not in summary["methods"]]
    if missing:
        raise ReportError(f"methods {missing} are not in the summary; it has "
                          f"{list(summary['methods'])}")


def markdown_table(summary: Mapping[str, Any], methods: Sequence[str]) -> str:
    """The methods side by side: one block of rows per group, one row per method.

    Columns: the group key, method, garments (n, with failures), then COLUMNS' titles. The
    overall block ("all") comes first, then the groups in sorted order.

    Args:
        summary: the result of `summarise`.
        methods: which methods, in this order.

    Returns:
        A GitHub markdown table, lines joined by newlines, ending with one.

    Raises:
        ReportError: a method not in the summary, or no methods.
    """
    _check_methods(summary, methods)
    header = [str(summary.get("group_by", "group")), "method", "n"] + [c[1] for c in COLUMNS]
    lines = ["| " + " | ".join(header) + " |",
             "|" + "|".join(["---"] * 2 + ["---:"] * (len(header) - 2)) + "|"]
    groups = sorted({g for m in methods for g in summary["methods"][m]["groups"]})
    for group in [OVERALL, *groups]:
        for method in methods:
            entry = summary["methods"][method]
            stats = entry[OVERALL] if group == OVERALL else entry["groups"].get(group)
            if stats is None:
                cells = ["0"] + ["-"] * len(COLUMNS)
            else:
                n = str(stats["count"]) + (f" ({stats['failed']} failed)" if stats["failed"]
                                           else "")
                cells = [n] + [_cell(stats.get(key), scale, decimals, key in RATES)
                               for key, _, scale, decimals in COLUMNS]
            lines.append("| " + " | ".join([group, method, *cells]) + " |")
    return "\n".join(lines) + "\n"


def garment_table(
    rows: Sequence[Mapping[str, Any]], methods: Sequence[str], metric: str = "chamfer"
) -> str:
    """One metric per garment (``id``), the methods in columns: e.g. the real-dev chamfers.

    Args:
        rows: result rows with ``id`` and ``method``.
        methods: the column order.
        metric: a key of METRICS.

    Returns:
        A markdown table, lines joined by newlines, ending with one; "-" where a method has no
        value for a garment, "failed" where it failed.
    """
    column = {key: (title, scale, decimals) for key, title, scale, decimals in COLUMNS}
    if metric not in column:
        raise ReportError(f"metric must be one of {METRICS}, got {metric!r}")
    if not methods:
        raise ReportError("no methods to tabulate")
    title, scale, decimals = column[metric]
    cells: dict[str, dict[str, str]] = {}
    for i, row in enumerate(rows):
        if row.get("id") is None or row.get("method") is None:
            raise ReportError(f"row {i} needs 'id' and 'method': {sorted(row)}")
        value = "failed" if row.get("error") else _cell(row.get(metric), scale, decimals,
                                                        metric in RATES)
        cells.setdefault(str(row["id"]), {})[str(row["method"])] = value
    lines = ["| garment | " + " | ".join(f"{m} {title}" for m in methods) + " |",
             "|---|" + "---:|" * len(methods)]
    for gid in sorted(cells):
        lines.append(f"| {gid} | " + " | ".join(cells[gid].get(m, "-") for m in methods) + " |")
    return "\n".join(lines) + "\n"


def _plain(value: Any) -> Any:
    """numpy scalars and arrays and paths as JSON-ready Python values."""
    if hasattr(value, "tolist"):
        return value.tolist()
    if isinstance(value, Path):
        return str(value)
    raise TypeError(f"cannot write a {type(value).__name__} to JSON")


def write_report(
    out_dir: str | Path, summary: Mapping[str, Any], methods: Sequence[str] | None = None,
    rows: Sequence[Mapping[str, Any]] | None = None, title: str = "Evaluation",
    notes: str | None = None, stem: str = "evaluation",
) -> tuple[Path, Path]:
    """Write ``<stem>.json`` (summary and rows) and ``<stem>.md`` (tables) into ``out_dir``.

    Args:
        out_dir: folder, created if missing.
        summary: the result of `summarise`.
        methods: table column order (default: the summary's order).
        rows: the per-garment rows; when given they go into the JSON and, if they have
            ``id``, a per-garment chamfer table goes into the markdown.
        title: the markdown heading.
        notes: a paragraph under the heading (data set, checkpoint, timings ...).
        stem: file name stem.

    Returns:
        (json path, markdown path).
    """
    methods = list(summary.get("methods", {})) if methods is None else list(methods)
    _check_methods(summary, methods)
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    json_path, md_path = out / f"{stem}.json", out / f"{stem}.md"
    payload: dict[str, Any] = {"summary": summary}
    if rows is not None:
        payload["rows"] = list(rows)
    json_path.write_text(json.dumps(payload, indent=2, default=_plain) + "\n")
    parts = [f"# {title}\n"]
    if notes:
        parts.append(notes.strip() + "\n")
    parts.append("Chamfer: Sketch2Mesh protocol (10,000 points, squared L2, both directions "
                 "summed). EMD: 2,048 points, exact assignment, mean Euclidean distance. "
                 "F-score thresholds in garment units.\n")
    parts.append(markdown_table(summary, methods))
    if rows and all(r.get("id") is not None for r in rows):
        parts.append("## Per garment\n")
        parts.append(garment_table(rows, methods))
    md_path.write_text("\n".join(parts))
    return json_path, md_path
