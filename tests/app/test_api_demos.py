"""Demonstration export and re-import round-trip: NPZ and JSON exactly, CSV to the digit.

Over the in-process app with real SQLite: a scripted demonstration goes out
in each format and comes back in as a new demonstration whose arrays and
metadata equal the original's.
"""

from __future__ import annotations

import io
import json

import numpy as np
import pytest

from sim.teaching.demonstration import ARRAY_FIELDS, Demonstration

TYPES = {"json": "application/json", "csv": "text/csv", "npz": "application/octet-stream"}


def _npz(client, demo_id: int) -> Demonstration:
    r = client.get(f"/api/demos/{demo_id}/data", params={"format": "npz"})
    assert r.status_code == 200 and r.headers["content-type"] == "application/octet-stream"
    return Demonstration.from_npz_bytes(r.content)


def _assert_same(a: Demonstration, b: Demonstration) -> None:
    for name in ARRAY_FIELDS:
        x, y = getattr(a, name), getattr(b, name)
        assert x.dtype == y.dtype and x.shape == y.shape, name
        assert np.array_equal(x, y), name
    assert a.metadata() == b.metadata()


@pytest.mark.parametrize("fmt", ["json", "npz", "csv"])
def test_export_then_import_round_trips_exactly(inproc, trained, fmt):
    client, _ = inproc
    demo_id = trained["demo_ids"][0]
    original = _npz(client, demo_id)
    exported = client.get(f"/api/demos/{demo_id}/data", params={"format": fmt})
    assert exported.status_code == 200
    r = client.post(
        "/api/demos",
        content=exported.content,
        headers={"content-type": TYPES[fmt]},
        params={"name": f"re-imported {fmt}"},
    )
    assert r.status_code == 201, r.text
    info = r.json()
    assert info["name"] == f"re-imported {fmt}" and info["samples"] == original.samples
    assert info["status"] == "complete" and info["source"] == original.source
    _assert_same(original, _npz(client, info["id"]))
    assert client.delete(f"/api/demos/{info['id']}").status_code == 204
    assert client.get(f"/api/demos/{info['id']}").status_code == 404


def test_csv_layout(inproc, trained):
    client, _ = inproc
    text = client.get(f"/api/demos/{trained['demo_ids'][0]}/data", params={"format": "csv"}).text
    lines = text.splitlines()
    assert lines[0] == "# lfd-studio demonstration csv v1"
    assert json.loads(lines[1].removeprefix("# metadata: "))["rate"] == 100.0
    header = lines[2].split(",")
    assert header[:5] == ["t", "position_x", "position_y", "position_z", "orientation_w"]
    assert header[-3:] == ["fixture", "depth", "latch"] and len(header) == 20
    table = np.loadtxt(io.StringIO("\n".join(lines[3:])), delimiter=",")
    assert table.shape[1] == 20 and np.all(np.diff(table[:, 0]) > 0)


def test_import_the_npz_of_demo_synth(inproc, tmp_path):
    """A file written by `lfd-studio demo synth` (Demonstration.save) imports as it is."""
    from sim import Cell
    from sim.teaching.demonstrator import synthesize

    client, _ = inproc
    demo = synthesize(Cell(), seed=21)
    path = tmp_path / "demo_000.npz"
    demo.save(path)
    r = client.post(
        "/api/demos",
        content=path.read_bytes(),
        headers={"content-type": "application/octet-stream"},
        params={"session": "sample"},
    )
    assert r.status_code == 201, r.text
    assert r.json()["seed"] == 21 and r.json()["source"] == "scripted"
    _assert_same(demo, _npz(client, r.json()["id"]))


def test_import_refuses_nan_and_bad_shapes_without_storing(inproc, trained):
    client, studio = inproc
    data = client.get(f"/api/demos/{trained['demo_ids'][0]}/data").json()
    before = studio.store.counts()
    bad = json.loads(json.dumps(data))
    bad["arrays"]["force"][5][1] = float("nan")
    r = client.post(
        "/api/demos", content=json.dumps(bad).encode(), headers={"content-type": TYPES["json"]}
    )
    assert r.status_code == 422 and "NaN" in r.json()["detail"]
    short = json.loads(json.dumps(data))
    short["arrays"]["depth"] = short["arrays"]["depth"][:-1]
    r = client.post("/api/demos", json=short)
    assert r.status_code == 422 and "same length" in r.json()["detail"]
    backwards = json.loads(json.dumps(data))
    backwards["arrays"]["t"] = backwards["arrays"]["t"][::-1]
    r = client.post("/api/demos", json=backwards)
    assert r.status_code == 422 and "increasing" in r.json()["detail"]
    assert studio.store.counts() == before


def test_list_filters_by_session_and_status(inproc, trained):
    client, _ = inproc
    everything = client.get("/api/demos").json()
    sample = client.get("/api/demos", params={"session": "sample"}).json()
    assert {d["id"] for d in sample} <= {d["id"] for d in everything}
    assert set(trained["demo_ids"]) <= {d["id"] for d in sample}
    complete = client.get("/api/demos", params={"status": "complete"}).json()
    assert all(d["complete"] for d in complete)
