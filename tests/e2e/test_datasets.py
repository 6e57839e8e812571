"""The demonstrations panel's dataset buttons in Chromium, against a real ``serve --lite``.

Export: each format of the format list downloads the sample session's six
demonstrations (a zip of a LeRobot v3.0 folder, a robomimic HDF5 file, zips of CSV
and NPZ files), or only the selected ones when some are selected; the files are read
back with pyarrow, h5py and the studio's own readers. Import: in a session of its
own, a truncated LeRobot zip, an HDF5 file without ``data``, one without the wrench
and a file of neither kind are refused with a message that names what is wrong, and
the session stays empty; the robomimic file and the LeRobot zip just downloaded then
come in as six demonstrations each, equal to the originals.
"""

from __future__ import annotations

import json
import zipfile
from collections.abc import Callable
from pathlib import Path
from typing import Any

import h5py
import numpy as np
import pyarrow.parquet as pq

from app.services import demo_formats
from sim import Demonstration
from tests.e2e.conftest import Studio, open_studio_page, shot

SAMPLE = [f"scripted seed {i}" for i in range(6)]
SESSION = "datasets-in"
FIELDS = ("t", "position", "orientation", "force", "torque", "handle", "fixture", "depth", "latch")
#: The downloads of the export test, which the import test uploads again.
_DOWNLOADS: dict[str, Path] = {}


def _open(new_page: Callable[..., Any], studio: Studio) -> tuple[Any, list[str]]:
    return open_studio_page(new_page, studio)


def _sample(studio: Studio) -> list[dict[str, Any]]:
    demos = studio.http.get("/api/demos", params={"session": "sample"}).json()
    return [d for d in demos if d["name"] in SAMPLE]


def _demo(studio: Studio, demo_id: int) -> Demonstration:
    r = studio.http.get(f"/api/demos/{demo_id}/data", params={"format": "npz"})
    assert r.status_code == 200, r.text
    return Demonstration.from_npz_bytes(r.content)


def _same(a: Demonstration, b: Demonstration) -> bool:
    arrays = all(np.array_equal(getattr(a, f), getattr(b, f)) for f in FIELDS)
    return arrays and a.metadata() == b.metadata()


def _download(page: Any, fmt: str, folder: Path) -> Path:
    """Choose ``fmt``, press Export; the downloaded file, saved under ``folder``."""
    page.select_option("#dataset-format", fmt)
    with page.expect_download() as info:
        page.click("#dataset-export-btn")
    download = info.value
    assert download.failure() is None
    path = folder / download.suggested_filename
    download.save_as(str(path))
    page.wait_for_function(
        "f => document.querySelector('#dataset-status').textContent.includes(f)",
        arg=download.suggested_filename,
    )
    return path


def _lerobot_episodes(path: Path, root: Path) -> int:
    """Episodes of a zipped LeRobot dataset, each feature's shape checked against info.json."""
    with zipfile.ZipFile(path) as zf:
        zf.extractall(root)
    (folder,) = [p.parent.parent for p in root.glob("*/meta/info.json")]
    info = json.loads((folder / "meta" / "info.json").read_text())
    assert info["codebase_version"] == "v3.0"
    table = pq.read_table(folder / "data" / "chunk-000" / "file-000.parquet")
    assert table.num_rows == info["total_frames"]
    wrench = info["features"]["observation.wrench"]
    assert wrench["names"] == ["fx", "fy", "fz", "tx", "ty", "tz"] and wrench["shape"] == [6]
    assert len(table.column("observation.wrench")[0]) == 6
    return int(info["total_episodes"])


def test_export_downloads_every_format_of_all_or_the_selected_demonstrations(
    studio: Studio, new_page: Callable[..., Any], artifacts: Path, tmp_path: Path
) -> None:
    sample = _sample(studio)
    assert len(sample) == 6
    total = sum(d["samples"] for d in sample)
    page, errors = _open(new_page, studio)
    assert page.locator("#dataset-export-btn").inner_text() == "Export all"

    lerobot = _download(page, "lerobot", tmp_path)
    assert lerobot.name == "sample_lerobot.zip"
    assert _lerobot_episodes(lerobot, tmp_path / "lerobot") == 6
    assert "Exported 6 demonstration(s) as lerobot" in page.locator("#dataset-status").inner_text()
    robomimic = _download(page, "robomimic", tmp_path)
    assert robomimic.name == "sample_robomimic.hdf5"
    with h5py.File(robomimic, "r") as f:
        data, wrench = f["data"], f["data/demo_0/obs/wrench"]
        assert isinstance(data, h5py.Group) and isinstance(wrench, h5py.Dataset)
        assert data.attrs["total"] == total and wrench.shape == (sample[0]["samples"], 6)
        assert sorted(data) == [f"demo_{i}" for i in range(6)]
    _DOWNLOADS.update(lerobot=lerobot, robomimic=robomimic)
    with zipfile.ZipFile(_download(page, "csv", tmp_path)) as zf:
        csvs = sorted(n for n in zf.namelist() if n.endswith(".csv"))
        assert len(csvs) == 6
        back = demo_formats.from_csv(zf.read(csvs[0]).decode())
        assert np.array_equal(back.force, _demo(studio, sample[0]["id"]).force)
    shot(page, artifacts, "datasets_exported")

    # two selected: only they go out, in table order
    for d in (sample[4], sample[1]):
        page.get_by_label(f"select {d['name']}", exact=True).check()
    assert page.locator("#dataset-export-btn").inner_text() == "Export 2 selected"
    with zipfile.ZipFile(_download(page, "npz", tmp_path)) as zf:
        npzs = sorted(n for n in zf.namelist() if n.endswith(".npz"))
        back = [Demonstration.from_npz_bytes(zf.read(n)) for n in npzs]
    assert len(back) == 2
    assert _same(back[0], _demo(studio, sample[1]["id"]))
    assert _same(back[1], _demo(studio, sample[4]["id"]))
    assert "Exported 2 demonstration(s) as npz" in page.locator("#dataset-status").inner_text()
    assert errors == []


def _truncated(zip_path: Path, out: Path) -> Path:
    """The LeRobot zip with its data file cut to a third."""
    with zipfile.ZipFile(zip_path) as src, zipfile.ZipFile(out, "w") as dst:
        for name in src.namelist():
            data = src.read(name)
            dst.writestr(name, data[: len(data) // 3] if "/data/" in name else data)
    return out


def _hdf5(out: Path, source: Path | None = None) -> Path:
    """A copy of the robomimic file ``source`` without the first demonstration's wrench;
    with no source, a file with ``mask`` but no ``data``."""
    with h5py.File(out, "w") as f:
        if source is None:
            f.create_group("mask")
            return out
        with h5py.File(source, "r") as src:
            src.copy("data", f)
        del f["data/demo_0/obs/wrench"]
    return out


def _rows(page: Any, n: int) -> None:
    page.wait_for_function(
        "n => document.querySelectorAll('#demos-table tbody tr').length === n", arg=n
    )


def test_import_refuses_bad_files_by_name_and_brings_both_formats_in(
    studio: Studio, new_page: Callable[..., Any], artifacts: Path, tmp_path: Path
) -> None:
    if not _DOWNLOADS:  # this test alone: the files over REST, as the page downloads them
        sessions = studio.http.get("/api/sessions").json()
        sid = next(s["id"] for s in sessions if s["name"] == "sample")
        for fmt, name in (("lerobot", "sample_lerobot.zip"), ("robomimic", "sample.hdf5")):
            r = studio.http.get(f"/api/sessions/{sid}/export", params={"format": fmt})
            assert r.status_code == 200, r.text
            (tmp_path / name).write_bytes(r.content)
            _DOWNLOADS[fmt] = tmp_path / name
    originals = [_demo(studio, d["id"]) for d in _sample(studio)]
    page, errors = _open(new_page, studio)
    page.fill("#session-name", SESSION)
    page.click("#session-create button")
    page.wait_for_function(
        "s => document.querySelector('#session-select').value === s", arg=SESSION
    )
    page.wait_for_selector("#demos-empty", state="visible")
    stored = len(studio.http.get("/api/demos").json())

    slot = page.locator("#demos-error")
    without_wrench = _hdf5(tmp_path / "no_wrench.hdf5", _DOWNLOADS["robomimic"])
    (tmp_path / "notes.txt").write_text("not a dataset")
    refusals = (
        (_truncated(_DOWNLOADS["lerobot"], tmp_path / "cut.zip"), "not a readable parquet file"),
        (_hdf5(tmp_path / "no_data.hdf5"), "no 'data' group"),
        (without_wrench, "data/demo_0: no wrist force"),
        (tmp_path / "notes.txt", "notes.txt is not a dataset this studio imports"),
    )
    for path, message in refusals:
        page.set_input_files("#dataset-file", str(path))
        page.wait_for_function(
            "m => document.querySelector('#demos-error').textContent.includes(m)", arg=message
        )
        assert slot.is_visible()
        if path.suffix != ".txt":
            assert slot.locator(".error-meta").inner_text() == "422 invalid_demonstration"
        assert page.locator("#demos-table tbody tr").count() == 0
        assert len(studio.http.get("/api/demos").json()) == stored  # nothing half-imported
    slot.scroll_into_view_if_needed()
    shot(page, artifacts, "datasets_import_refused")

    for fmt, n in (("robomimic", 6), ("lerobot", 12)):
        page.set_input_files("#dataset-file", str(_DOWNLOADS[fmt]))
        _rows(page, n)
        status = page.locator("#dataset-status")
        assert status.inner_text() == (
            f"Imported 6 demonstration(s) from {_DOWNLOADS[fmt].name} ({fmt})"
        )
        assert slot.is_hidden()
    listed = studio.http.get("/api/demos", params={"session": SESSION}).json()
    assert [d["name"] for d in listed] == [
        f"{fmt} episode {i}" for fmt in ("robomimic", "lerobot") for i in range(6)
    ]
    for d, original in zip(listed, originals + originals, strict=True):
        assert d["complete"] and _same(_demo(studio, d["id"]), original), d["name"]
    names = page.locator("#demos-table tbody td.name").all_inner_texts()
    assert names[0].startswith("robomimic episode 0") and names[6].startswith("lerobot episode 0")
    shot(page, artifacts, "datasets_imported")
    assert errors == []
