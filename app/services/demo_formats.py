"""Demonstration files at the API: JSON, CSV and NPZ, each readable back exactly.

* **NPZ**: :meth:`~sim.teaching.demonstration.Demonstration.to_npz_bytes`, the format
  of ``lfd-studio demo synth`` (arrays plus a JSON ``metadata`` entry).
* **JSON**: ``{"format", "metadata", "arrays": {name: nested lists}}``; floats
  are written with the shortest repr that reads back to the same double, so
  the round trip is exact.
* **CSV**: two comment lines (``# lfd-studio demonstration csv v1`` and
  ``# metadata: {json}``), a header (``t, position_x, ..., orientation_w, ...,
  latch``) and one row per sample, floats as shortest round-trip reprs.

Units as in :data:`sim.teaching.demonstration.ARRAY_FIELDS`: s, m, N, N m, wxyz.

Every reader refuses, before building anything, a file with more than
:data:`app.limits.MAX_SAMPLES` samples (413), an ``.npz`` that would expand
beyond :data:`app.limits.MAX_NPZ_BYTES` (413), arrays that do not hold real
numbers and metadata of the wrong types (422 ``invalid_demonstration``), so a
corrupt, truncated or hostile file is one clear error, never a 500.
"""

from __future__ import annotations

import io
import json
import math
import zipfile
from typing import Any

import numpy as np

from app import limits
from app.errors import MalformedJson, PayloadTooLarge
from sim.errors import InvalidDemonstration
from sim.teaching.demonstration import ARRAY_FIELDS, Demonstration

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
    if "metadata" in obj and (not isinstance(meta, dict) or "rate" not in meta):
        raise InvalidDemonstration(
            'a demonstration JSON\'s "metadata" must give the recording "rate" [Hz] (as GET '
            "/api/demos/{id}/data writes it); without metadata the rate is 1 / the median "
            "step of t"
        )
    arrays: dict[str, np.ndarray] = {}
    for name, value in obj["arrays"].items():
        if name not in ARRAY_FIELDS:
            raise InvalidDemonstration(f"unknown array {name!r}; allowed: {list(ARRAY_FIELDS)}")
        if isinstance(value, list):
            check_samples(len(value))
        try:
            arrays[name] = np.asarray(value, dtype=np.float64)
        except (TypeError, ValueError) as exc:
            raise InvalidDemonstration(f"array {name!r} is not numeric: {exc}") from exc
    return _build(arrays, meta)


def json_schema() -> dict[str, Any]:
    """The JSON Schema of the JSON import body (what :func:`from_json` reads), for the
    OpenAPI document. What JSON Schema cannot say is in the descriptions (and a 422):
    every array has the same number of samples, ``t`` strictly increases."""
    number = {"type": "number"}
    arrays: dict[str, Any] = {}
    for name, tail in ARRAY_FIELDS.items():
        item: dict[str, Any] = number
        if tail:
            item = {"type": "array", "items": number, "minItems": tail[0], "maxItems": tail[0]}
        arrays[name] = {"type": "array", "items": item, "minItems": 2}
    arrays["t"]["description"] = "sample times [s], strictly increasing"
    meta_types = {
        "rate": {"type": "number", "exclusiveMinimum": 0, "description": "[Hz]"},
        "scale": {"type": "number", "exclusiveMinimum": 0},
        "success": {"type": "boolean"},
        "complete": {"type": "boolean"},
        "source": {"type": ["string", "null"], "minLength": 1, "maxLength": 100},
        "seed": {"type": ["integer", "null"], "minimum": 0, "maximum": 2**63 - 1},
        "meta": {"type": "object"},
    }
    return {
        "type": "object",
        "required": ["arrays"],
        "additionalProperties": True,
        "properties": {
            "format": {"const": FORMAT},
            "metadata": {
                "type": "object",
                "required": ["rate"],
                "properties": meta_types,
                "description": "it must give the recording rate; without metadata (and in "
                "a CSV without its metadata line) the rate is 1 / the median step of t",
            },
            "arrays": {
                "type": "object",
                "required": list(ARRAY_FIELDS),
                "additionalProperties": False,
                "properties": arrays,
                "description": f"every array has the same number of samples, 2 to "
                f"{limits.MAX_SAMPLES} (more: 413); SI units (see GET /api/demos/{{id}}/data)",
            },
        },
    }


def check_samples(samples: int) -> None:
    """413 beyond :data:`app.limits.MAX_SAMPLES` samples in one demonstration."""
    if samples > limits.MAX_SAMPLES:
        raise PayloadTooLarge(
            f"the demonstration has {samples} samples; at most {limits.MAX_SAMPLES} are "
            "accepted per demonstration"
        )


#: Metadata keys the readers use, with the JSON types each accepts.
_META_TYPES: dict[str, tuple[type, ...]] = {
    "rate": (int, float),
    "scale": (int, float),
    "success": (bool,),
    "complete": (bool,),
    "source": (str, type(None)),
    "seed": (int, type(None)),
    "meta": (dict,),
    "fixture_pose": (dict,),
    "start_position": (list,),
    "start_orientation": (list,),
}


def check_metadata(meta: Any) -> dict[str, Any]:
    """``meta`` if it is an object whose known keys have the right types (finite numbers,
    booleans, a short source name, an integer seed); else :class:`InvalidDemonstration`."""
    if not isinstance(meta, dict):
        raise InvalidDemonstration(f"metadata must be a JSON object, got {type(meta).__name__}")
    for key, kinds in _META_TYPES.items():
        if key not in meta:
            continue
        value = meta[key]
        numeric = kinds[0] is int and bool not in kinds
        if not isinstance(value, kinds) or (numeric and isinstance(value, bool)):
            names = " or ".join("null" if k is type(None) else k.__name__ for k in kinds)
            raise InvalidDemonstration(
                f"metadata {key!r} must be {names}, got {type(value).__name__} {value!r:.40}"
            )
        if key in ("rate", "scale") and not (math.isfinite(value) and value > 0):
            raise InvalidDemonstration(f"metadata {key!r} must be a positive number, got {value}")
        if key == "seed" and value is not None and not 0 <= value < 2**63:
            raise InvalidDemonstration(f"metadata 'seed' must be within [0, 2**63), got {value}")
        if key == "source" and value is not None and not 0 < len(value) <= 100:
            raise InvalidDemonstration("metadata 'source' must have 1 to 100 characters")
    return meta


def _build(arrays: dict[str, np.ndarray], meta: Any) -> Demonstration:
    """The demonstration of checked arrays and metadata (shapes, NaN, time order: 422)."""
    meta = check_metadata(meta)
    for arr in arrays.values():
        if arr.ndim >= 1:
            check_samples(int(arr.shape[0]))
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
    rows = sum(1 for line in lines[i + 1 :] if line.strip())
    check_samples(rows)
    header = [c.strip() for c in lines[i].split(",")]
    want = csv_columns()
    if header != want:
        raise InvalidDemonstration(f"the CSV header must be exactly {','.join(want)}")
    if rows < 2:
        raise InvalidDemonstration(f"the CSV has {rows} data rows; a demonstration needs 2")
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
    return _build(arrays, meta)


def from_npz(data: bytes) -> Demonstration:
    """An ``.npz`` as :meth:`~sim.teaching.demonstration.Demonstration.to_npz_bytes` writes it.

    Each member's ``.npy`` header is read first: more than
    :data:`app.limits.MAX_SAMPLES` samples or more than
    :data:`app.limits.MAX_NPZ_BYTES` in all is a 413 before any array is loaded;
    a truncated or corrupt archive, pickled objects or non-numeric arrays are 422."""
    try:
        with zipfile.ZipFile(io.BytesIO(data)) as zf:
            budget = limits.MAX_NPZ_BYTES
            for member in zf.infolist():
                with zf.open(member) as fp:
                    version = np.lib.format.read_magic(fp)
                    shape, _, dtype = (
                        np.lib.format.read_array_header_1_0(fp)
                        if version == (1, 0)
                        else np.lib.format.read_array_header_2_0(fp)
                    )
                name = member.filename.removesuffix(".npy")
                if name != "metadata" and dtype.kind not in "biuf":
                    raise InvalidDemonstration(
                        f"array {name!r} must hold real numbers, got dtype {dtype}"
                    )
                if name != "metadata" and shape:
                    check_samples(int(shape[0]))
                budget -= math.prod(shape) * dtype.itemsize
                if budget < 0:
                    raise PayloadTooLarge(
                        f"the .npz expands to more than {limits.MAX_NPZ_BYTES} bytes, the "
                        "most accepted"
                    )
            with np.load(io.BytesIO(data), allow_pickle=False) as z:
                arrays = {k: np.asarray(z[k], dtype=np.float64) for k in z.files if k != "metadata"}
                raw = str(z["metadata"]) if "metadata" in z.files else "{}"
    except (InvalidDemonstration, PayloadTooLarge):
        raise
    except zipfile.BadZipFile as exc:
        raise InvalidDemonstration(
            f"not a readable demonstration .npz file (truncated, corrupt or not a zip "
            f"archive): {exc}"
        ) from exc
    except Exception as exc:  # ValueError, KeyError, EOFError, zlib.error...
        raise InvalidDemonstration(f"not a readable demonstration .npz file: {exc}") from exc
    try:
        meta = json.loads(raw)
    except json.JSONDecodeError as exc:
        raise InvalidDemonstration(f"the .npz metadata is not JSON: {exc}") from exc
    return _build(arrays, meta)


def parse_json_bytes(data: bytes) -> Demonstration:
    try:
        obj = json.loads(data)
    except (json.JSONDecodeError, UnicodeDecodeError) as exc:
        raise MalformedJson(f"the body is not valid JSON: {exc}; send a JSON object") from exc
    return from_json(obj)
