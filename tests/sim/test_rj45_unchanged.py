"""The RJ45 cell built from its task gives the outputs it gave before tasks existed.

``tests/data/rj45_baseline.json`` was written by ``scripts/rj45_baseline.py`` on the
cell before the task library (the six scripted demonstrations of seed 0, the learned
model, a nominal and a vibrating run, Table 1 at one trial); the same figures now must
be equal (to rounding in the last digits: same code path, same arithmetic).
"""

from __future__ import annotations

import json
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]
sys.path.insert(0, str(ROOT / "scripts"))

from rj45_baseline import baseline  # noqa: E402

BASELINE = ROOT / "tests" / "data" / "rj45_baseline.json"


def _close(got: object, want: object, where: str) -> list[str]:
    if isinstance(want, dict):
        assert isinstance(got, dict), where
        return [d for k in want for d in _close(got.get(k), want[k], f"{where}.{k}")]
    if isinstance(want, list):
        assert isinstance(got, list) and len(got) == len(want), where
        return [
            d
            for i, (g, w) in enumerate(zip(got, want, strict=True))
            for d in _close(g, w, f"{where}[{i}]")
        ]
    if isinstance(want, float) and not isinstance(want, bool):
        ok = isinstance(got, float) and got == pytest.approx(want, rel=1e-9, abs=1e-12)
        return [] if ok else [f"{where}: {got} != {want}"]
    return [] if got == want else [f"{where}: {got!r} != {want!r}"]


def test_rj45_outputs_are_unchanged(scripted_demos, learned_model, reference):
    want = json.loads(BASELINE.read_text())
    got = json.loads(json.dumps(baseline(scripted_demos, learned_model, reference)))
    diffs = _close(got, want, "rj45")
    assert not diffs, "\n".join(diffs)
