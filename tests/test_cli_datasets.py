"""``lfd-studio demo export`` and ``demo import`` end to end (real files, real learning).

A ``demo synth`` folder goes out in every format; the LeRobot and robomimic
datasets come back as folders that ``lfd-studio learn --demos`` reads, and the
model learned from them equals the one learned from the synthesised folder.
Bad inputs exit 2 with one line and write nothing.
"""

from __future__ import annotations

import json
from pathlib import Path

import h5py
import numpy as np
import pytest

from app.model_io import load_model
from tests.support import run_cli, run_main


@pytest.fixture(scope="module")
def synth(tmp_path_factory) -> Path:
    out = tmp_path_factory.mktemp("synth") / "demos"
    assert (
        run_main(
            "demo", "synth", "--count", "2", "--seed", "50", "--out", str(out), "--json"
        ).returncode
        == 0
    )
    return out


def _learn(demos: Path, out: Path) -> dict[str, np.ndarray]:
    argv = ["learn", "--demos", str(demos), "--clusters", "6", "--components", "8"]
    code, _, err = run_main(*argv, "--out", str(out), "--json")
    assert code == 0, err
    return load_model(out).to_arrays()


@pytest.mark.parametrize("fmt", ["lerobot", "robomimic"])
def test_export_import_learn_gives_the_same_model(synth, tmp_path, fmt):
    dataset = tmp_path / ("ds.hdf5" if fmt == "robomimic" else "ds")
    code, out, err = run_main(
        "demo", "export", "--demos", str(synth), "--format", fmt, "--out", str(dataset), "--json"
    )
    assert code == 0, err
    summary = json.loads(out)
    assert summary["episodes"] == 2 and summary["format"] == fmt and dataset.exists()
    back = tmp_path / "back"
    argv = ["demo", "import", str(dataset), "--format", fmt, "--out", str(back)]
    code, out, err = run_main(*argv)
    assert code == 0, err
    assert out.startswith(f"imported 2 demonstration(s) from {fmt}")
    assert sorted(p.name for p in back.iterdir()) == ["demo_000.npz", "demo_001.npz", "index.json"]
    original = _learn(synth, tmp_path / "original.npz")
    imported = _learn(back, tmp_path / "imported.npz")
    assert original.keys() == imported.keys()
    for key, value in original.items():
        np.testing.assert_allclose(imported[key], value, rtol=0, atol=1e-6, err_msg=key)


@pytest.mark.parametrize("fmt", ["csv", "npz"])
def test_export_as_files(synth, tmp_path, fmt):
    out = tmp_path / fmt
    code, _, err = run_main(
        "demo", "export", "--demos", str(synth), "--format", fmt, "--out", str(out)
    )
    assert code == 0, err
    names = sorted(p.name for p in out.iterdir())
    assert names[:2] == [f"demo_000.{fmt}", f"demo_001.{fmt}"]
    if fmt == "npz":
        assert names[2] == "index.json"
        assert (out / "demo_001.npz").read_bytes() == (synth / "demo_001.npz").read_bytes()


def _refused(argv: list[str], message: str, out: Path) -> None:
    code, _, err = run_main(*argv)
    assert code == 2
    assert err.startswith("lfd-studio: error: ") and err.count("\n") == 1, err
    assert message in err
    assert not out.exists()
    assert not any(p.name.startswith(f".{out.name}.") for p in out.parent.iterdir())


def test_bad_datasets_exit_2_and_write_nothing(synth, tmp_path):
    ds = tmp_path / "ds"
    argv = ["demo", "export", "--demos", str(synth), "--format", "lerobot", "--out", str(ds)]
    assert run_main(*argv).returncode == 0
    data = ds / "data" / "chunk-000" / "file-000.parquet"
    whole = data.read_bytes()
    data.write_bytes(whole[:1000])
    out = tmp_path / "out"
    argv = ["demo", "import", str(ds), "--format", "lerobot", "--out", str(out)]
    _refused(argv, "data/chunk-000/file-000.parquet is not a readable parquet", out)
    data.write_bytes(whole)
    info = json.loads((ds / "meta" / "info.json").read_text())
    info["features"]["observation.wrench"]["names"] = ["a", "b", "c", "d", "e", "f"]
    (ds / "meta" / "info.json").write_text(json.dumps(info))
    _refused(argv, "no wrist force", out)
    empty = tmp_path / "empty.hdf5"
    with h5py.File(empty, "w") as f:
        f.attrs["note"] = "no data group"
    argv = ["demo", "import", str(empty), "--format", "robomimic", "--out", str(out)]
    _refused(argv, "no 'data' group", out)
    taken = tmp_path / "taken.hdf5"
    taken.write_text("mine")
    argv = ["demo", "export", "--demos", str(synth), "--format", "robomimic", "--out", str(taken)]
    code, _, err = run_main(*argv)
    assert code == 2 and "exists" in err and taken.read_text() == "mine"


def test_the_console_entry_point_exits_2_on_a_missing_folder(tmp_path):
    proc = run_cli(
        "demo", "import", str(tmp_path / "nope"), "--format", "lerobot",
        "--out", str(tmp_path / "out"), timeout=120,
    )  # fmt: skip
    assert proc.returncode == 2 and proc.stderr.count("\n") == 1
    assert "does not exist" in proc.stderr
