"""The architecture holds: no import cycle, and imports point one way.

``learning`` imports nothing of ours; ``sim`` imports ``learning`` at most;
inside ``sim`` the rooms import one way (``cell`` <- ``control`` <- {``teaching``,
``evaluation``} <- ``execution`` <- ``experiments``, all may import ``sim.errors``); inside
``app`` the settings import nothing of ours, the services never import a
front door (``app.api``, ``app.viewer``, ``app.commands``), the runtime
(``app.runtime``: worker processes, sweep backends) is used by the services and imports
none of them, nor the store, the live thread or a front door, and the front doors
never import each other.
"""

from __future__ import annotations

from pathlib import Path

import pytest

from tests.arch.imports import cycles, import_graph

ROOT = Path(__file__).resolve().parents[2]
PACKAGES = ("app", "sim", "learning")
FRONT_DOORS = ("app.api", "app.viewer", "app.commands")
#: What the runtime room (worker processes, sweep backends) never imports: the domain
#: services that use it, the store and the live thread they own, and the front doors.
RUNTIME_NEVER = ("app.services", "app.store", "app.live", *FRONT_DOORS)
#: The rooms of ``sim`` in import order: each may import those before it, never one after
#: it; teaching and evaluation stand side by side (neither imports the other).
SIM_ROOMS = ("cell", "control", ("teaching", "evaluation"), "execution", "experiments")


def _sim_room_pairs() -> list[tuple[str, str]]:
    levels = [r if isinstance(r, tuple) else (r,) for r in SIM_ROOMS]
    pairs = []
    for i, level in enumerate(levels):
        later = [room for lv in levels[i + 1 :] for room in lv]
        for src in level:
            pairs += [(f"sim.{src}", f"sim.{dst}") for dst in later]
            pairs += [(f"sim.{src}", f"sim.{dst}") for dst in level if dst != src]
    pairs += [("sim.errors", "sim")]
    return pairs


@pytest.fixture(scope="module")
def graph() -> dict[str, set[str]]:
    return import_graph(ROOT, PACKAGES)


def _inside(module: str, package: str) -> bool:
    return module == package or module.startswith(package + ".")


def _edges(graph: dict[str, set[str]], src: str, dst: str) -> list[str]:
    return sorted(
        f"{a} -> {b}"
        for a, targets in graph.items()
        if _inside(a, src)
        for b in targets
        if _inside(b, dst)
    )


def test_no_import_cycle(graph):
    assert len(graph) > 60, "the walk found too few modules"
    assert cycles(graph) == []


def test_the_checker_finds_a_cycle(tmp_path):
    pkg = tmp_path / "pkg"
    (pkg / "sub").mkdir(parents=True)
    (pkg / "__init__.py").write_text("")
    (pkg / "a.py").write_text("from pkg.sub import b\n")
    (pkg / "sub" / "__init__.py").write_text("")
    (pkg / "sub" / "b.py").write_text("def f():\n    from ..c import x\n")
    (pkg / "c.py").write_text(
        "from typing import TYPE_CHECKING\nif TYPE_CHECKING:\n    import pkg.a\nx = 1\n"
    )
    (pkg / "d.py").write_text("from . import c\n")
    found = cycles(import_graph(tmp_path, ("pkg",)))
    assert found == [["pkg.a", "pkg.c", "pkg.sub.b"]]


@pytest.mark.parametrize(
    ("src", "dst"),
    [
        ("learning", "sim"),
        ("learning", "app"),
        ("sim", "app"),
        *_sim_room_pairs(),
        ("app.settings", "app"),
        *[("app.services", door) for door in FRONT_DOORS],
        *[("app.live", door) for door in FRONT_DOORS],
        *[("app.store", door) for door in FRONT_DOORS],
        *[("app.runtime", room) for room in RUNTIME_NEVER],
        *[(a, b) for a in FRONT_DOORS for b in FRONT_DOORS if a != b],
    ],
)
def test_imports_point_one_way(graph, src, dst):
    edges = _edges(graph, src, dst)
    if src in ("app.settings", "sim.errors"):
        edges = [e for e in edges if not e.endswith(f"-> {src}")]
    assert edges == [], f"{src} must not import {dst}"


def test_sim_and_learning_do_not_import_the_web_stack():
    for package, banned in (("learning", ("mujoco", "viser", "fastapi")), ("sim", ("viser",))):
        for path in (ROOT / package).rglob("*.py"):
            text = path.read_text()
            for name in banned:
                assert f"import {name}" not in text and f"from {name}" not in text, path
