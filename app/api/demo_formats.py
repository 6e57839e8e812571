"""Demonstration files at the API: JSON, CSV and NPZ, each readable back exactly.

* **NPZ**: :meth:`~sim.demonstration.Demonstration.to_npz_bytes`, the format
  of ``lfd-studio demo synth`` (arrays plus a JSON ``metadata`` entry).
* **JSON**: ``{"format", "metadata", "arrays": {name: nested lists}}``; floats
  are written with the shortest repr that reads back to the same double, so
  the round trip is exact.
* **CSV**: two comment lines (``# lfd-studio demonstration csv v1`` and
  ``# metadata: {json}``), a header (``t, position_x, ..., orientation_w, ...,
  latch``) and one row per sample, floats as shortest round-trip reprs.

Units as in :data:`sim.demonstration.ARRAY_FIELDS`: s, m, N, N m, wxyz.
"""

from __future__ import annotations

import io
import json
from typing import Any

import numpy as np

from app.errors import MalformedJson
from sim.demonstration import ARRAY_FIELDS, Demonstration
from sim.errors import InvalidDemonstration

FORMAT = "lfd-studio.demonstration/1"
CSV_MAGIC = "# lfd-studio demonstration csv v1"
_SUFFIX = {3: ("x", "y", "z"), 4: ("w", "x", "y", "z")}


def csv_columns() -> list[str]:
    """The CSV header: one column per scalar of every array field, in file order."""
    cols: list[str] = []
    for name, tail in ARRAY_FIELDS.items():
        cols.extend([name] if not tail else [f"{name}_{s}" for s in _SUFFIX[tail[0]]])
    return cols


def to_json(demo: Demonstration) -> dict[str, Any]:
    return {
        "format": FORMAT,
        "metadata": demo.metadata(),
        "arrays": {k: v.tolist() for k, v in demo.arrays().items()},
    }


def from_json(obj: Any) -> Demonstration:
    """Inverse of :func:`to_json` (``format`` optional)."""
    if not isinstance(obj, dict) or not isinstance(obj.get("arrays"), dict):
        raise InvalidDemonstration(
            'a demonstration JSON must be an object {"metadata": {...}, "arrays": {name: '
            f"[...]}}}} with the arrays {list(ARRAY_FIELDS)}"
        )
    if obj.get("format", FORMAT) != FORMAT:
        raise InvalidDemonstration(f"format must be {FORMAT!r}, got {obj.get('format')!r}")
    meta = obj.get("metadata", {})
    if not isinstance(meta, dict):
        raise InvalidDemonstration("metadata must be a JSON object")
    arrays: dict[str, np.ndarray] = {}
    for name, value in obj["arrays"].items():
        if name not in ARRAY_FIELDS:
            raise InvalidDemonstration(f"unknown array {name!r}; allowed: {list(ARRAY_FIELDS)}")
        try:
            arrays[name] = np.asarray(value, dtype=np.float64)
        except (TypeError, ValueError) as exc:
            raise InvalidDemonstration(f"array {name!r} is not numeric: {exc}") from exc
    return Demonstration.from_arrays(arrays, _with_rate(meta, arrays))


def _with_rate(meta: dict[str, Any], arrays: dict[str, np.ndarray]) -> dict[str, Any]:
    if "rate" in meta or "t" not in arrays or arrays["t"].ndim != 1 or arrays["t"].size < 2:
        return meta
    dt = float(np.median(np.diff(arrays["t"])))
    return {**meta, "rate": 1.0 / dt} if np.isfinite(dt) and dt > 0 else meta


def to_csv(demo: Demonstration) -> str:
    cols = [a.reshape(demo.samples, -1) for a in demo.arrays().values()]
    table = np.concatenate(cols, axis=1)
    lines = [CSV_MAGIC, "# metadata: " + json.dumps(demo.metadata()), ",".join(csv_columns())]
    lines.extend(",".join(map(repr, row)) for row in table.tolist())
    return "\n".join(lines) + "\n"


def from_csv(text: str) -> Demonstration:
    """Inverse of :func:`to_csv`; the metadata line is optional (rate from ``t``)."""
    lines = text.splitlines()
    meta: dict[str, Any] = {}
    i = 0
    while i < len(lines) and lines[i].startswith("#"):
        if lines[i].startswith("# metadata:"):
            try:
                meta = json.loads(lines[i][len("# metadata:") :])
            except json.JSONDecodeError as exc:
                raise InvalidDemonstration(f"the CSV metadata line is not JSON: {exc}") from exc
        i += 1
    if i >= len(lines):
        raise InvalidDemonstration("the CSV has no header line")
    header = [c.strip() for c in lines[i].split(",")]
    want = csv_columns()
    if header != want:
        raise InvalidDemonstration(f"the CSV header must be exactly {','.join(want)}")
    try:
        table = np.loadtxt(io.StringIO("\n".join(lines[i + 1 :])), delimiter=",", ndmin=2)
    except ValueError as exc:
        raise InvalidDemonstration(f"the CSV rows are not {len(want)} numbers each: {exc}") from exc
    if table.shape[1] != len(want):
        raise InvalidDemonstration(f"every CSV row needs {len(want)} numbers")
    arrays: dict[str, np.ndarray] = {}
    col = 0
    for name, tail in ARRAY_FIELDS.items():
        width = int(np.prod(tail)) if tail else 1
        block = table[:, col : col + width]
        arrays[name] = block[:, 0] if not tail else block.reshape(-1, *tail)
        col += width
    if not isinstance(meta, dict):
        raise InvalidDemonstration("the CSV metadata must be a JSON object")
    return Demonstration.from_arrays(arrays, _with_rate(meta, arrays))


def from_npz(data: bytes) -> Demonstration:
    return Demonstration.from_npz_bytes(data)


def parse_json_bytes(data: bytes) -> Demonstration:
    try:
        obj = json.loads(data)
    except (json.JSONDecodeError, UnicodeDecodeError) as exc:
        raise MalformedJson(f"the body is not valid JSON: {exc}; send a JSON object") from exc
    return from_json(obj)
