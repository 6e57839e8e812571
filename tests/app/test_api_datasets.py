"""A session's demonstrations out and back in over HTTP: LeRobot (zip), robomimic, CSV, NPZ.

Over the in-process app with real SQLite: the scripted demonstrations of the
``trained`` fixture go out with ``GET /api/sessions/{id}/export`` and come back
with ``POST /api/sessions/{id}/import`` into a new session, equal to the originals;
bad files are refused with a 4xx and one message, and the store is unchanged.
"""

from __future__ import annotations

import io
import itertools
import zipfile

import h5py
import numpy as np
import pytest

from app.services import demo_formats
from sim import Demonstration

FIELDS = ("t", "position", "orientation", "force", "torque", "handle", "fixture", "depth", "latch")
_names = (f"datasets-{i}" for i in itertools.count())


def _npz(client, demo_id: int) -> Demonstration:
    r = client.get(f"/api/demos/{demo_id}/data", params={"format": "npz"})
    assert r.status_code == 200
    return Demonstration.from_npz_bytes(r.content)


def _assert_same(a: Demonstration, b: Demonstration) -> None:
    for name in FIELDS:
        assert np.array_equal(getattr(a, name), getattr(b, name)), name
    assert a.metadata() == b.metadata()


def _session_id(client, name: str = "sample") -> int:
    return next(s["id"] for s in client.get("/api/sessions").json() if s["name"] == name)


def _new_session(client) -> int:
    r = client.post("/api/sessions", json={"name": next(_names)})
    assert r.status_code == 201
    return int(r.json()["id"])


def _export(client, fmt: str, **params) -> bytes:
    r = client.get(f"/api/sessions/{_session_id(client)}/export", params={"format": fmt, **params})
    assert r.status_code == 200, r.text
    kind = {"robomimic": "application/x-hdf5"}.get(fmt, "application/zip")
    assert r.headers["content-type"] == kind
    assert "attachment; filename=" in r.headers["content-disposition"]
    return r.content


def _originals(client) -> list[Demonstration]:
    ids = [d["id"] for d in client.get("/api/demos", params={"session": "sample"}).json()]
    return [_npz(client, i) for i in ids]


@pytest.mark.parametrize("fmt", ["lerobot", "robomimic"])
def test_export_then_import_gives_the_same_demonstrations(inproc, trained, fmt):
    client, studio = inproc
    originals = _originals(client)
    assert len(originals) >= len(trained["demo_ids"])
    content = _export(client, fmt)
    target = _new_session(client)
    r = client.post(
        f"/api/sessions/{target}/import",
        params={"format": fmt},
        content=content,
        headers={"content-type": "application/octet-stream"},
    )
    assert r.status_code == 201, r.text
    infos = r.json()
    assert [i["session_id"] for i in infos] == [target] * len(originals)
    assert infos[0]["name"] == f"{fmt} episode 0" and infos[0]["status"] == "complete"
    for info, original in zip(infos, originals, strict=True):
        _assert_same(original, _npz(client, info["id"]))
    assert studio.store.sessions.get(target)["demonstrations"] == len(originals)


def test_a_chosen_set_exports_in_the_order_given(inproc, trained):
    client, _ = inproc
    first, second = trained["demo_ids"]
    content = _export(client, "npz", demo_ids=[second, first])
    with zipfile.ZipFile(io.BytesIO(content)) as zf:
        npzs = sorted(n for n in zf.namelist() if n.endswith(".npz"))
        back = [Demonstration.from_npz_bytes(zf.read(n)) for n in npzs]
    assert len(back) == 2
    _assert_same(back[0], _npz(client, second))
    _assert_same(back[1], _npz(client, first))
    other = _new_session(client)
    r = client.get(f"/api/sessions/{other}/export", params={"format": "npz", "demo_ids": first})
    assert r.status_code == 404 and f"[{first}] are not in session" in r.json()["detail"]
    # an id given twice is exported once
    with zipfile.ZipFile(io.BytesIO(_export(client, "npz", demo_ids=[first, first]))) as zf:
        assert len([n for n in zf.namelist() if n.endswith(".npz")]) == 1


def test_lerobot_zip_holds_the_v3_folder(inproc, trained):
    client, _ = inproc
    with zipfile.ZipFile(io.BytesIO(_export(client, "lerobot", fps=50))) as zf:
        names = set(zf.namelist())
        root = next(iter(names)).split("/")[0]
        for rel in (
            "meta/info.json",
            "meta/stats.json",
            "meta/tasks.parquet",
            "meta/episodes/chunk-000/file-000.parquet",
            "data/chunk-000/file-000.parquet",
        ):
            assert f"{root}/{rel}" in names
        assert b'"fps": 50' in zf.read(f"{root}/meta/info.json")


def test_csv_and_npz_exports_are_zips_of_demonstration_files(inproc, trained):
    client, _ = inproc
    originals = _originals(client)
    with zipfile.ZipFile(io.BytesIO(_export(client, "csv"))) as zf:
        csvs = sorted(n for n in zf.namelist() if n.endswith(".csv"))
        assert len(csvs) == len(originals)
        back = demo_formats.from_csv(zf.read(csvs[0]).decode())
    assert np.array_equal(back.force, originals[0].force)
    with zipfile.ZipFile(io.BytesIO(_export(client, "npz"))) as zf:
        assert any(n.endswith("/index.json") for n in zf.namelist())
        npzs = sorted(n for n in zf.namelist() if n.endswith(".npz"))
        _assert_same(originals[-1], Demonstration.from_npz_bytes(zf.read(npzs[-1])))


def _truncated_lerobot_zip(content: bytes) -> bytes:
    out = io.BytesIO()
    with zipfile.ZipFile(io.BytesIO(content)) as src, zipfile.ZipFile(out, "w") as dst:
        for name in src.namelist():
            data = src.read(name)
            dst.writestr(
                name, data[: len(data) // 3] if name.endswith("file-000.parquet") else data
            )
    return out.getvalue()


def _hdf5(build) -> bytes:
    buf = io.BytesIO()
    with h5py.File(buf, "w") as f:
        build(f)
    return buf.getvalue()


def test_bad_files_are_refused_and_nothing_is_stored(inproc, trained):
    client, studio = inproc
    target = _new_session(client)
    robomimic = _export(client, "robomimic")

    def no_wrench(f):
        with h5py.File(io.BytesIO(robomimic), "r") as src:
            src.copy("data", f)
        del f["data/demo_1/obs/wrench"]

    cases = {
        ("lerobot", "is not a readable parquet file"): _truncated_lerobot_zip(
            _export(client, "lerobot")
        ),
        ("lerobot", "not a zip"): b"PK\x03\x04 but no zip",
        ("robomimic", "no 'data' group"): _hdf5(lambda f: f.create_group("mask")),
        ("robomimic", "data/demo_1: no wrist force"): _hdf5(no_wrench),
        ("robomimic", "not a readable HDF5 file"): robomimic[: len(robomimic) // 2],
    }
    before = studio.store.counts()
    for (fmt, message), body in cases.items():
        r = client.post(
            f"/api/sessions/{target}/import",
            params={"format": fmt},
            content=body,
            headers={"content-type": "application/octet-stream"},
        )
        assert r.status_code == 422, (message, r.text)
        assert r.json()["error"] == "invalid_demonstration" and message in r.json()["detail"]
        assert "\n" not in r.json()["detail"]
    assert studio.store.counts() == before


def test_uploads_beyond_the_body_limit_reach_the_importer(inproc):
    """A dataset is larger than an ordinary body (1 MiB): the upload limit applies."""
    client, _ = inproc
    target = _new_session(client)
    r = client.post(
        f"/api/sessions/{target}/import",
        params={"format": "robomimic"},
        content=b"\0" * (2 * 1024 * 1024),
        headers={"content-type": "application/octet-stream"},
    )
    assert r.status_code == 422 and "HDF5" in r.json()["detail"]


def test_export_errors(inproc, trained):
    client, _ = inproc
    assert client.get("/api/sessions/999999/export", params={"format": "npz"}).status_code == 404
    r = client.get(f"/api/sessions/{_session_id(client)}/export", params={"format": "mp4"})
    assert r.status_code == 422 and "format" in r.json()["detail"]
    r = client.get(f"/api/sessions/{_new_session(client)}/export", params={"format": "lerobot"})
    assert r.status_code == 409 and "no demonstrations" in r.json()["detail"]
    r = client.post("/api/sessions/999999/import", params={"format": "robomimic"}, content=b"x")
    assert r.status_code == 404
