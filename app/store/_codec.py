"""Encoding of values for the store: arrays as ``.npy`` blobs, metadata as strict JSON.

Arrays go through :func:`numpy.save` with ``allow_pickle=False`` and come
back through :func:`numpy.load` with ``allow_pickle=False``, so object arrays
are refused on the way in and a tampered blob can never execute code on the
way out. JSON is strict (no NaN or infinity, which browsers cannot parse);
numpy scalars and small arrays are converted to plain numbers and lists.
"""

from __future__ import annotations

import io
import json
import re
from collections.abc import Mapping
from typing import Any

import numpy as np

from app.store.errors import InvalidRecord, StoreCorrupt

_NAME = re.compile(r"^[A-Za-z_][A-Za-z0-9_.\-]{0,63}$")


def encode_array(name: str, value: Any) -> bytes:
    """One array as the bytes of an ``.npy`` file.

    Raises:
        InvalidRecord: the name is not an identifier-like string, or the array
            holds Python objects (only numeric, boolean and fixed-width string
            dtypes can be stored).
    """
    if not isinstance(name, str) or not _NAME.match(name):
        raise InvalidRecord(
            f"array name {name!r} is not allowed; use 1-64 characters from "
            "letters, digits, '_', '.', '-' starting with a letter or '_'"
        )
    arr = np.asarray(value)
    if arr.dtype.hasobject:
        raise InvalidRecord(
            f"array {name!r} has dtype {arr.dtype}; only numeric, boolean and string "
            "arrays can be stored (no Python objects)"
        )
    buf = io.BytesIO()
    np.save(buf, arr, allow_pickle=False)
    return buf.getvalue()


def decode_array(name: str, data: bytes) -> np.ndarray:
    """The array of one ``.npy`` blob (never unpickles)."""
    try:
        return np.load(io.BytesIO(data), allow_pickle=False)
    except (ValueError, OSError, EOFError) as exc:
        raise StoreCorrupt(
            f"array {name!r} in the store is not a readable .npy blob: {exc}"
        ) from exc


def encode_arrays(arrays: Mapping[str, Any], what: str) -> list[tuple[str, bytes]]:
    """Every array of a mapping as ``(name, npy bytes)``, in the mapping's order."""
    if not isinstance(arrays, Mapping):
        raise InvalidRecord(
            f"{what} must be a mapping of name to array, got {type(arrays).__name__}"
        )
    return [(name, encode_array(name, value)) for name, value in arrays.items()]


def _plain(value: Any) -> Any:
    if isinstance(value, np.generic):
        return value.item()
    if isinstance(value, np.ndarray):
        return value.tolist()
    if isinstance(value, tuple | set | frozenset):
        return list(value)
    raise TypeError(f"{type(value).__name__} is not JSON-serialisable")


def encode_json(value: Any, what: str) -> str:
    """Strict JSON text of ``value``.

    Raises:
        InvalidRecord: ``value`` holds something JSON cannot carry (NaN,
            infinity, arbitrary objects), naming ``what`` it was.
    """
    try:
        return json.dumps(value, allow_nan=False, default=_plain, separators=(",", ":"))
    except (TypeError, ValueError) as exc:
        raise InvalidRecord(
            f"{what} must be JSON-serialisable (numbers, strings, lists, dicts, no NaN): {exc}"
        ) from exc


def encode_dict(value: Mapping[str, Any] | None, what: str) -> str:
    """Strict JSON text of a mapping (``None`` is the empty mapping)."""
    if value is None:
        return "{}"
    if not isinstance(value, Mapping):
        raise InvalidRecord(f"{what} must be a mapping (a JSON object), got {type(value).__name__}")
    return encode_json(dict(value), what)


def decode_json(text: str | None) -> Any:
    return None if text is None else json.loads(text)
