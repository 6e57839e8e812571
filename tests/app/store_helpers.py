"""What the store's test modules share: deterministic chunks and demonstrations and a
bit-equal comparison (the ``store`` and ``session`` fixtures are in the conftest)."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from sim.teaching.demonstration import ARRAY_FIELDS, Demonstration

REPO = Path(__file__).resolve().parents[2]
CHUNK = 7  # samples per recording chunk


def _chunk(k: int, size: int = 7) -> dict:
    """Chunk ``k`` of a deterministic recording at 100 Hz (also run in the crash child)."""
    import numpy as np

    from sim.teaching.demonstration import ARRAY_FIELDS

    rng = np.random.default_rng(1000 + k)
    arrays = {name: rng.normal(size=(size, *tail)) for name, tail in ARRAY_FIELDS.items()}
    arrays["t"] = (k * size + np.arange(size)) / 100.0
    return arrays


def _demo(n: int = 120, rng_seed: int = 0, **metadata) -> Demonstration:
    rng = np.random.default_rng(rng_seed)
    arrays = {name: rng.normal(size=(n, *tail)) for name, tail in ARRAY_FIELDS.items()}
    arrays["t"] = np.cumsum(rng.uniform(0.005, 0.015, n))
    return Demonstration(**arrays, **{"rate": 100.0, **metadata})


def _assert_same_arrays(got: dict, want: dict) -> None:
    assert list(got) == list(want)
    for name, value in want.items():
        expected = np.asarray(value)
        assert got[name].dtype == expected.dtype, name
        assert got[name].shape == expected.shape, name
        assert got[name].tobytes() == expected.tobytes(), name  # bit-equal
