"""Sweep rows as a table (CSV) and as heatmaps (PNG): what the CLI writes and the API serves.

A heatmap is drawn over two chosen axes; where the design has more axes, each
cell aggregates the cases that share its two values: the share of successes
(outcome map) and the mean of mean |FY| (force map).
"""

from __future__ import annotations

import csv
import io
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np

__all__ = ["OUTCOMES", "axes_of", "flat", "heatmap", "summary", "to_csv", "write_figures"]

OUTCOMES = ("success", "stopped", "failed", "error")
_METRICS = (
    "outcome",
    "classification",
    "stop_s",
    "stop_reason",
    "peak_force_n",
    "mean_abs_fx_n",
    "mean_abs_fy_n",
    "mean_abs_fz_n",
    "amplitude_estimate_mm",
    "duration_s",
    "final_depth_mm",
    "error",
)


def axes_of(design: dict[str, Any]) -> list[str]:
    """The swept axes of a design dict, in its order."""
    return list((design.get("grid") or design.get("random") or {}).keys())


def flat(row: dict[str, Any]) -> dict[str, Any]:
    """One row with its params and per-axis forces as columns."""
    force = row.get("mean_abs_force_n") or [None, None, None]
    out = {"index": row["index"], **row.get("params", {})}
    out.update({k: row.get(k) for k in _METRICS if not k.startswith("mean_abs_")})
    out.update(mean_abs_fx_n=force[0], mean_abs_fy_n=force[1], mean_abs_fz_n=force[2])
    return out


def to_csv(rows: Sequence[dict[str, Any]], params: Sequence[str]) -> str:
    """The rows as CSV: index, the params, then the metrics."""
    buf = io.StringIO()
    writer = csv.DictWriter(
        buf, fieldnames=["index", *params, *_METRICS], extrasaction="ignore", lineterminator="\n"
    )
    writer.writeheader()
    for row in rows:
        writer.writerow(flat(row))
    return buf.getvalue()


def summary(rows: Sequence[dict[str, Any]]) -> dict[str, int]:
    """Cases per outcome."""
    return {k: sum(1 for r in rows if r["outcome"] == k) for k in OUTCOMES}


def heatmap(rows: Sequence[dict[str, Any]], x: str, y: str) -> dict[str, Any]:
    """Success share and mean |FY| [N] on the grid of ``x`` and ``y`` values.

    Returns ``{"x": values, "y": values, "success": (ny, nx), "fy": (ny, nx),
    "count": (ny, nx)}``; cells without a finished case hold None. An axis with more
    than :data:`MAX_CELLS` distinct numbers (a random design) is binned into that many
    equal bins, labelled by their centres.
    """
    bx, by = (
        _binner([r["params"].get(x) for r in rows]),
        _binner([r["params"].get(y) for r in rows]),
    )
    xs = sorted({bx(r["params"].get(x)) for r in rows}, key=_order)
    ys = sorted({by(r["params"].get(y)) for r in rows}, key=_order)
    ok = np.zeros((len(ys), len(xs)))
    fy = np.zeros((len(ys), len(xs)))
    n = np.zeros((len(ys), len(xs)), dtype=int)
    nf = np.zeros((len(ys), len(xs)), dtype=int)
    for r in rows:
        i, j = ys.index(by(r["params"].get(y))), xs.index(bx(r["params"].get(x)))
        n[i, j] += 1
        ok[i, j] += r["outcome"] == "success"
        if r.get("mean_abs_force_n"):
            fy[i, j] += r["mean_abs_force_n"][1]
            nf[i, j] += 1

    def cells(total: np.ndarray, count: np.ndarray) -> list[list[float | None]]:
        return [
            [float(total[i, j] / count[i, j]) if count[i, j] else None for j in range(len(xs))]
            for i in range(len(ys))
        ]

    return {"x": xs, "y": ys, "success": cells(ok, n), "fy": cells(fy, nf), "count": n.tolist()}


#: The most cells along one heatmap axis before its values are binned.
MAX_CELLS = 12


def _order(v: Any) -> Any:
    return (0, v) if isinstance(v, int | float) else (1, str(v))


def _binner(values: list[Any]) -> Any:
    """Identity, or the centre of the value's bin when there are too many numbers."""
    distinct = set(values)
    numeric = all(isinstance(v, int | float) and not isinstance(v, bool) for v in distinct)
    if len(distinct) <= MAX_CELLS or not numeric:
        return lambda v: v
    lo, hi = float(min(distinct)), float(max(distinct))
    width = (hi - lo) / MAX_CELLS or 1.0

    def centre(v: Any) -> float:
        k = min(MAX_CELLS - 1, int((float(v) - lo) / width))
        return round(lo + (k + 0.5) * width, 6)

    return centre


def write_figures(rows: Sequence[dict[str, Any]], x: str, y: str, out: Path) -> list[str]:
    """``sweep_outcome.png`` and ``sweep_fy.png`` over axes ``x`` and ``y`` in ``out``."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    hm = heatmap(rows, x, y)
    paths = []
    for name, field, title, cmap in (
        ("sweep_outcome.png", "success", "success share", "RdYlGn"),
        ("sweep_fy.png", "fy", "mean |FY| [N]", "viridis"),
    ):
        data = np.array([[np.nan if v is None else v for v in line] for line in hm[field]])
        fig, ax = plt.subplots(figsize=(6, 4.5))
        im = ax.imshow(data, origin="lower", aspect="auto", cmap=cmap)
        ax.set_xticks(range(len(hm["x"])), [_label(v) for v in hm["x"]], rotation=45)
        ax.set_yticks(range(len(hm["y"])), [_label(v) for v in hm["y"]])
        ax.set_xlabel(x)
        ax.set_ylabel(y)
        ax.set_title(f"{title} over {len(rows)} cases")
        fig.colorbar(im, ax=ax)
        fig.tight_layout()
        path = out / name
        fig.savefig(path, dpi=110)
        plt.close(fig)
        paths.append(str(path))
    return paths


def _label(v: Any) -> str:
    return f"{v:.3g}" if isinstance(v, float) else str(v)
