"""The studio's size limits, in one place (the API answers 413 or 422 beyond them).

* :data:`MAX_BODY`: any request body except a demonstration upload [bytes].
* :data:`MAX_UPLOAD`: a demonstration upload (``POST /api/demos``) [bytes].
* :data:`MAX_SAMPLES`: samples of one demonstration, imported or recorded
  (a recording stops by itself when it reaches them), and of each
  demonstration a model is learned from.
* :data:`MAX_NPZ_BYTES`: the uncompressed size of an uploaded ``.npz``
  (a small compressed file may not expand into gigabytes).

Modules read these at call time (``limits.MAX_SAMPLES``), so a test may lower
them with ``monkeypatch.setattr``.
"""

from __future__ import annotations

__all__ = ["MAX_BODY", "MAX_NPZ_BYTES", "MAX_SAMPLES", "MAX_UPLOAD", "describe"]

MAX_BODY = 1024 * 1024
MAX_UPLOAD = 64 * 1024 * 1024
MAX_SAMPLES = 200_000
#: 22 float64 scalars per sample, times MAX_SAMPLES, plus room for the metadata and headers.
MAX_NPZ_BYTES = 22 * 8 * MAX_SAMPLES + 4 * 1024 * 1024


def describe() -> dict[str, int]:
    """The limits as ``/api/health`` reports them."""
    return {
        "max_body_bytes": MAX_BODY,
        "max_upload_bytes": MAX_UPLOAD,
        "max_samples": MAX_SAMPLES,
        "max_npz_bytes": MAX_NPZ_BYTES,
    }
