"""Learned models on disk: one ``.npz`` with the model's arrays plus a
``metadata`` entry holding a JSON string (config, reference, quality report,
timings). ``learn`` writes it; ``execute`` and the studio read it.
"""

from __future__ import annotations

import io
import json
import os
import tempfile
import zipfile
from pathlib import Path
from typing import Any

import numpy as np

from learning import InvalidModel, LearnedModel

__all__ = ["ModelNotFound", "load_model", "model_from_bytes", "model_to_bytes", "save_model"]


class ModelNotFound(InvalidModel):
    """No model file at the given path."""


def model_to_bytes(model: LearnedModel) -> bytes:
    """The model as ``.npz`` bytes (no pickles)."""
    buf = io.BytesIO()
    payload: dict[str, Any] = {
        **model.to_arrays(),
        "metadata": np.array(json.dumps(model.metadata())),
    }
    np.savez(buf, **payload)
    return buf.getvalue()


def model_from_bytes(data: bytes, *, source: str = "model") -> LearnedModel:
    """Inverse of :func:`model_to_bytes`.

    Raises:
        InvalidModel: not an ``.npz``, no metadata, or arrays that do not
            describe a model; the message says which.
    """
    try:
        with np.load(io.BytesIO(data), allow_pickle=False) as z:
            if "metadata" not in z.files:
                raise InvalidModel(f"{source} has no 'metadata' entry; is it a learned model?")
            arrays = {k: z[k] for k in z.files if k != "metadata"}
            metadata = json.loads(str(z["metadata"]))
    except InvalidModel:
        raise
    except (zipfile.BadZipFile, ValueError, OSError, EOFError, KeyError) as exc:
        raise InvalidModel(f"{source} is not a readable model .npz file: {exc}") from exc
    if not isinstance(metadata, dict):
        raise InvalidModel(f"{source} metadata is not a JSON object")
    try:
        return LearnedModel.from_arrays(arrays, metadata)
    except InvalidModel as exc:
        raise InvalidModel(f"{source}: {exc}") from exc


def save_model(model: LearnedModel, path: str | Path) -> Path:
    """Write ``model`` to ``path`` atomically (temporary file, then rename).

    Returns:
        The path written.
    """
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=f".{path.name}.", suffix=".tmp")
    try:
        with os.fdopen(fd, "wb") as fh:
            fh.write(model_to_bytes(model))
        os.replace(tmp, path)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise
    return path


def load_model(path: str | Path) -> LearnedModel:
    """Read a model written by :func:`save_model`.

    Raises:
        ModelNotFound: no file at ``path``.
        InvalidModel: the file is corrupt or not a model.
    """
    path = Path(path)
    if not path.is_file():
        raise ModelNotFound(f"no model file at {path}; run `lfd-studio learn --out {path}` first")
    return model_from_bytes(path.read_bytes(), source=str(path))
