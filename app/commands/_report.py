"""Printing a flat dict of figures: one JSON object, or aligned ``key: value`` lines."""

from __future__ import annotations

import json
from collections.abc import Mapping
from typing import Any


def print_figures(figures: Mapping[str, Any], *, as_json: bool) -> None:
    """Print ``figures`` as one JSON line (``--json``) or one aligned line per key."""
    if as_json:
        print(json.dumps(dict(figures)))
        return
    width = max((len(k) for k in figures), default=0)
    for k, v in figures.items():
        print(f"{k:>{width}}: {v}")
