"""``lfd-studio demo export`` and ``demo import`` end to end (real files, real learning).

A ``demo synth`` folder goes out in every format; the LeRobot and robomimic
datasets come back as folders that ``lfd-studio learn --demos`` reads, and the
model learned from them equals the one learned from the synthesised folder.
Bad inputs exit 2 with one line and write nothing.
"""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import h5py
import numpy as np
import pytest

from app.cli import main
from app.model_io import load_model

REPO = Path(__file__).resolve().parents[1]


def _run(capsys, argv: list[str]) -> tuple[int, str, str]:
    code = main(argv)
    out = capsys.readouterr()
    return code, out.out, out.err


@pytest.fixture(scope="module")
def synth(tmp_path_factory) -> Path:
    out = tmp_path_factory.mktemp("synth") / "demos"
    assert main(["demo", "synth", "--count", "2", "--seed", "50", "--out", str(out), "--json"]) == 0
    return out


def _learn(capsys, demos: Path, out: Path) -> dict[str, np.ndarray]:
    argv = ["learn", "--demos", str(demos), "--clusters", "6", "--components", "8"]
    code, _, err = _run(capsys, [*argv, "--out", str(out), "--json"])
    assert code == 0, err
    return load_model(out).to_arrays()


@pytest.mark.parametrize("fmt", ["lerobot", "robomimic"])
def test_export_import_learn_gives_the_same_model(capsys, synth, tmp_path, fmt):
    dataset = tmp_path / ("ds.hdf5" if fmt == "robomimic" else "ds")
    code, out, err = _run(
        capsys,
        ["demo", "export", "--demos", str(synth), "--format", fmt, "--out", str(dataset), "--json"],
    )
    assert code == 0, err
    summary = json.loads(out)
    assert summary["episodes"] == 2 and summary["format"] == fmt and dataset.exists()
    back = tmp_path / "back"
    argv = ["demo", "import", str(dataset), "--format", fmt, "--out", str(back)]
    code, out, err = _run(capsys, argv)
    assert code == 0, err
    assert out.startswith(f"imported 2 demonstration(s) from {fmt}")
    assert sorted(p.name for p in back.iterdir()) == ["demo_000.npz", "demo_001.npz", "index.json"]
    original = _learn(capsys, synth, tmp_path / "original.npz")
    imported = _learn(capsys, back, tmp_path / "imported.npz")
    assert original.keys() == imported.keys()
    for key, value in original.items():
        np.testing.assert_allclose(imported[key], value, rtol=0, atol=1e-6, err_msg=key)


@pytest.mark.parametrize("fmt", ["csv", "npz"])
def test_export_as_files(capsys, synth, tmp_path, fmt):
    out = tmp_path / fmt
    code, _, err = _run(
        capsys, ["demo", "export", "--demos", str(synth), "--format", fmt, "--out", str(out)]
    )
    assert code == 0, err
    names = sorted(p.name for p in out.iterdir())
    assert names[:2] == [f"demo_000.{fmt}", f"demo_001.{fmt}"]
    if fmt == "npz":
        assert names[2] == "index.json"
        assert (out / "demo_001.npz").read_bytes() == (synth / "demo_001.npz").read_bytes()


def _refused(capsys, argv: list[str], message: str, out: Path) -> None:
    code, _, err = _run(capsys, argv)
    assert code == 2
    assert err.startswith("lfd-studio: error: ") and err.count("\n") == 1, err
    assert message in err
    assert not out.exists()
    assert not any(p.name.startswith(f".{out.name}.") for p in out.parent.iterdir())


def test_bad_datasets_exit_2_and_write_nothing(capsys, synth, tmp_path):
    ds = tmp_path / "ds"
    assert (
        main(["demo", "export", "--demos", str(synth), "--format", "lerobot", "--out", str(ds)])
        == 0
    )
    capsys.readouterr()
    data = ds / "data" / "chunk-000" / "file-000.parquet"
    whole = data.read_bytes()
    data.write_bytes(whole[:1000])
    out = tmp_path / "out"
    argv = ["demo", "import", str(ds), "--format", "lerobot", "--out", str(out)]
    _refused(capsys, argv, "data/chunk-000/file-000.parquet is not a readable parquet", out)
    data.write_bytes(whole)
    info = json.loads((ds / "meta" / "info.json").read_text())
    info["features"]["observation.wrench"]["names"] = ["a", "b", "c", "d", "e", "f"]
    (ds / "meta" / "info.json").write_text(json.dumps(info))
    _refused(capsys, argv, "no wrist force", out)
    empty = tmp_path / "empty.hdf5"
    with h5py.File(empty, "w") as f:
        f.attrs["note"] = "no data group"
    argv = ["demo", "import", str(empty), "--format", "robomimic", "--out", str(out)]
    _refused(capsys, argv, "no 'data' group", out)
    taken = tmp_path / "taken.hdf5"
    taken.write_text("mine")
    argv = ["demo", "export", "--demos", str(synth), "--format", "robomimic", "--out", str(taken)]
    code, _, err = _run(capsys, argv)
    assert code == 2 and "exists" in err and taken.read_text() == "mine"


def test_the_console_entry_point_exits_2_on_a_missing_folder(tmp_path):
    proc = subprocess.run(
        [
            sys.executable,
            "-m",
            "app.cli",
            "demo",
            "import",
            str(tmp_path / "nope"),
            "--format",
            "lerobot",
            "--out",
            str(tmp_path / "out"),
        ],  # fmt: skip
        cwd=REPO,
        capture_output=True,
        text=True,
        timeout=120,
        check=False,
    )
    assert proc.returncode == 2 and proc.stderr.count("\n") == 1
    assert "does not exist" in proc.stderr
