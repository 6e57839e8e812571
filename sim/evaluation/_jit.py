"""The evaluation's compiled kernels: one decorator, and a cache that follows every rule.

numba keys a cached kernel on the file that defines it, not on the files of the
functions it calls: a tick kernel that composes rules from other modules would keep a
rule's old machine code after the rule's module was edited. So this package's kernels
share one stamp, a hash of every module's source here; where it differs from the stamp
beside the cache, the package's cached kernels are dropped before any is loaded (this
module is imported before any kernel module).
"""

from __future__ import annotations

import hashlib
import os
from pathlib import Path

from numba import njit

__all__ = ["kernel"]

_HERE = Path(__file__).resolve().parent


def _cache_dirs() -> list[Path]:
    dirs = [_HERE / "__pycache__"]
    root = os.environ.get("NUMBA_CACHE_DIR")
    if root:  # numba mirrors the source tree below it
        dirs.append(Path(root) / _HERE.relative_to(_HERE.anchor))
    return dirs


def _refresh_cache() -> None:
    digest = hashlib.sha256()
    for path in sorted(_HERE.glob("*.py")):
        digest.update(path.name.encode() + path.read_bytes())
    stamp = digest.hexdigest()
    for folder in _cache_dirs():
        mark = folder / "kernels.stamp"
        try:
            if mark.read_text() == stamp:
                continue
        except OSError:
            pass
        try:
            for cached in [*folder.glob("*.nbi"), *folder.glob("*.nbc")]:
                cached.unlink(missing_ok=True)
            folder.mkdir(parents=True, exist_ok=True)
            mark.write_text(stamp)
        except OSError:
            continue  # a read-only tree: numba falls back to its own cache folder


_refresh_cache()

#: ``@kernel``: compiled, cached, releasing the GIL.
kernel = njit(cache=True, nogil=True)
