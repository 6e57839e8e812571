"""Sets of demonstrations in and out as files: LeRobot v3.0, robomimic HDF5, CSV, NPZ.

The front doors (``lfd-studio demo export|import``, ``GET /api/sessions/{id}/export``,
``POST /api/sessions/{id}/import``, the page's buttons) call these. Writing is
all or nothing: a folder or file is assembled beside its destination and
renamed into place, so a refused or failed export or import leaves nothing
half-written behind; an import reads and checks every demonstration before
the first is stored (:func:`import_into_session`: one store transaction).

Formats and what each writes:

* ``lerobot``: a dataset folder (:mod:`app.services.lerobot_format`); a zip of it
  over HTTP.
* ``robomimic``: one HDF5 file (:mod:`app.services.robomimic_format`).
* ``csv``: a folder of ``demo_000.csv``, ... (:func:`app.services.demo_formats.to_csv`).
* ``npz``: a folder as ``lfd-studio demo synth`` writes it (``demo_000.npz``, ...
  and ``index.json``), which ``lfd-studio learn --demos`` reads.
"""

from __future__ import annotations

import io
import json
import os
import shutil
import tempfile
import zipfile
from collections.abc import Callable, Sequence
from pathlib import Path, PurePosixPath
from typing import Any

from app import limits
from app.services import demo_formats
from app.services.lerobot_format import write_lerobot
from app.services.lerobot_read import read_lerobot
from app.services.robomimic_format import read_robomimic, write_robomimic
from sim import Demonstration, InvalidDemonstration, InvalidParameter

__all__ = [
    "EXPORT_FORMATS",
    "IMPORT_FORMATS",
    "export_bytes",
    "export_to",
    "load_folder",
    "read_bytes",
    "read_from",
    "write_demo_folder",
]

EXPORT_FORMATS = ("lerobot", "robomimic", "csv", "npz")
IMPORT_FORMATS = ("lerobot", "robomimic")
#: Files a zipped dataset may expand to at most [bytes] (a small zip may not fill a disk).
MAX_UNZIPPED = 4 * limits.MAX_UPLOAD


def _check(fmt: str, allowed: tuple[str, ...]) -> str:
    if fmt not in allowed:
        raise InvalidParameter(f"format must be one of {', '.join(allowed)}, got {fmt!r}")
    return fmt


def load_folder(folder: Path) -> list[Demonstration]:
    """The demonstrations of a folder as ``demo synth`` writes it (every ``*.npz``, by name)."""
    if not folder.is_dir():
        raise FileNotFoundError(f"--demos folder {folder} does not exist")
    files = sorted(folder.glob("*.npz"))
    if not files:
        raise InvalidDemonstration(f"no demonstration .npz files in {folder}")
    demos = []
    for f in files:
        try:
            demos.append(demo_formats.from_npz(f.read_bytes()))
        except ValueError as exc:
            raise type(exc)(f"{f.name}: {exc}") from exc
    return demos


def _fresh(out: Path) -> None:
    """Refuse to write over something: ``out`` must not exist or be an empty folder."""
    if out.is_dir() and not any(out.iterdir()):
        return
    if out.exists():
        raise InvalidParameter(f"{out} exists; give a new path (nothing is overwritten)")
    if not out.parent.is_dir():
        raise FileNotFoundError(f"the folder {out.parent} for {out.name} does not exist")


def _into_place(out: Path, write: Callable[[Path], Any], folder: bool) -> Any:
    """``write(tmp)`` beside ``out``, then rename ``tmp`` to ``out``; on any error the
    temporary is removed and ``out`` stays as it was."""
    _fresh(out)
    tmp = Path(tempfile.mkdtemp(prefix=f".{out.name}.", dir=out.parent))
    target = tmp if folder else tmp / out.name
    try:
        result = write(target)
        if out.is_dir():
            out.rmdir()  # the empty folder _fresh allowed
        os.replace(target, out)
    finally:
        shutil.rmtree(tmp, ignore_errors=True)
    return result


def write_demo_folder(demos: Sequence[Demonstration], out: Path) -> dict[str, Any]:
    """``demo_000.npz``, ... and ``index.json`` in ``out`` (the ``demo synth`` layout),
    written all or nothing."""

    def write(folder: Path) -> dict[str, Any]:
        index = []
        for i, demo in enumerate(demos):
            name = f"demo_{i:03d}.npz"
            demo.save(folder / name)
            index.append({"file": name, **demo.metadata()})
        rates = sorted({float(d.rate) for d in demos})
        (folder / "index.json").write_text(
            json.dumps({"count": len(demos), "rates": rates, "demonstrations": index}, indent=2)
        )
        return {"episodes": len(demos), "frames": sum(d.samples for d in demos)}

    return _into_place(out, write, folder=True)


def _write_csv_folder(demos: Sequence[Demonstration], folder: Path) -> dict[str, Any]:
    folder.mkdir(exist_ok=True)
    for i, demo in enumerate(demos):
        (folder / f"demo_{i:03d}.csv").write_text(demo_formats.to_csv(demo))
    return {"episodes": len(demos), "frames": sum(d.samples for d in demos)}


def export_to(
    demos: Sequence[Demonstration], fmt: str, out: Path, *, fps: float | None = None
) -> dict[str, Any]:
    """Write ``demos`` to ``out`` in ``fmt`` (a folder; for ``robomimic`` a file).
    Returns the writer's summary (``episodes``, ``frames``, ...) with ``format`` and ``out``."""
    _check(fmt, EXPORT_FORMATS)
    if not demos:
        raise InvalidDemonstration("there are no demonstrations to export")
    if fps is not None and fmt != "lerobot":
        raise InvalidParameter("fps applies to the lerobot format only (the others keep the rate)")
    if fmt == "npz":
        summary = write_demo_folder(demos, out)
    elif fmt == "csv":
        summary = _into_place(out, lambda p: _write_csv_folder(demos, p), folder=True)
    elif fmt == "robomimic":
        summary = _into_place(out, lambda p: write_robomimic(demos, p), folder=False)
    else:
        summary = _into_place(out, lambda p: write_lerobot(demos, p, fps=fps), folder=True)
    return {"format": fmt, "out": str(out), **summary}


def read_from(src: Path, fmt: str) -> list[Demonstration]:
    """The demonstrations of ``src``: a LeRobot dataset folder or a robomimic file."""
    _check(fmt, IMPORT_FORMATS)
    if not src.exists():
        raise FileNotFoundError(f"{src} does not exist")
    if fmt == "lerobot":
        return read_lerobot(src)
    if not src.is_file():
        raise InvalidDemonstration(f"{src} is not a file; a robomimic dataset is one .hdf5 file")
    return read_robomimic(src)


def zip_folder(folder: Path, root_name: str) -> bytes:
    """Every file below ``folder`` in a zip, under the top-level folder ``root_name``."""
    buf = io.BytesIO()
    with zipfile.ZipFile(buf, "w", zipfile.ZIP_DEFLATED, compresslevel=1) as zf:
        for path in sorted(p for p in folder.rglob("*") if p.is_file()):
            zf.write(path, f"{root_name}/{path.relative_to(folder).as_posix()}")
    return buf.getvalue()


def _unzip(data: bytes, dest: Path) -> Path:
    """Extract the zip ``data`` into ``dest``; the dataset's root (the folder holding
    ``meta/info.json``). Refuses members that leave ``dest`` or expand too far."""
    try:
        zf = zipfile.ZipFile(io.BytesIO(data))
        members = zf.infolist()
    except zipfile.BadZipFile as exc:
        raise InvalidDemonstration(
            f"a LeRobot upload is a zip of the dataset folder; this is not a zip: {exc}"
        ) from exc
    if sum(m.file_size for m in members) > MAX_UNZIPPED:
        raise InvalidDemonstration(f"the zip expands to more than {MAX_UNZIPPED} bytes")
    with zf:
        for m in members:
            parts = PurePosixPath(m.filename).parts
            if m.filename.startswith("/") or ".." in parts:
                raise InvalidDemonstration(f"the zip member {m.filename!r} leaves its folder")
            try:
                zf.extract(m, dest)
            except Exception as exc:  # BadZipFile, OSError, EOFError, zlib.error...
                raise InvalidDemonstration(
                    f"the zip member {m.filename!r} does not read: {exc}"
                ) from exc
    infos = sorted(dest.glob("**/meta/info.json"), key=lambda p: len(p.parts))
    return infos[0].parent.parent if infos else dest


def read_bytes(data: bytes, fmt: str) -> list[Demonstration]:
    """The demonstrations of an upload: a zipped LeRobot folder or a robomimic file's bytes."""
    _check(fmt, IMPORT_FORMATS)
    if fmt == "robomimic":
        return read_robomimic(data)
    with tempfile.TemporaryDirectory(prefix="lfd-import-") as tmp:
        return read_lerobot(_unzip(data, Path(tmp)))


def export_bytes(
    demos: Sequence[Demonstration], fmt: str, stem: str, *, fps: float | None = None
) -> tuple[bytes, str, str]:
    """``(content, file name, media type)`` of ``demos`` in ``fmt`` for a download: the
    robomimic file as it is, a folder format as a zip of the folder ``stem``."""
    with tempfile.TemporaryDirectory(prefix="lfd-export-") as tmp:
        out = Path(tmp) / stem
        if fmt == "robomimic":
            out = out.with_suffix(".hdf5")
            export_to(demos, fmt, out)
            return out.read_bytes(), out.name, "application/x-hdf5"
        export_to(demos, fmt, out, fps=fps)
        return zip_folder(out, stem), f"{stem}.zip", "application/zip"
