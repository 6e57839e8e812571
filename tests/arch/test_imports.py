"""The architecture holds: no import cycle, and imports point one way.

``learning`` imports nothing of ours; ``sim`` imports ``learning`` at most;
inside ``sim`` the rooms import one way (``cell`` <- ``control`` <- {``teaching``,
``evaluation``} <- ``execution`` <- ``experiments``, all may import ``sim.errors``); inside
``app`` the settings import nothing of ours, the services never import a
front door (``app.api``, ``app.viewer``, ``app.commands``), the runtime
(``app.runtime``: worker processes, sweep backends) is used by the services and imports
none of them, nor the store, the live thread or a front door, and the front doors
never import each other. Only the front doors and the composition root
(``app.server``, ``app.cli``) import the web framework (fastapi, starlette): below them
errors are the domain's and ``app.api`` alone maps them to HTTP.
"""

from __future__ import annotations

from pathlib import Path

import pytest

from tests.arch.imports import cycles, external_imports, import_graph

ROOT = Path(__file__).resolve().parents[2]
PACKAGES = ("app", "sim", "learning")
FRONT_DOORS = ("app.api", "app.viewer", "app.commands")
#: What the runtime room (worker processes, sweep backends) never imports: the domain
#: services that use it, the store and the live thread they own, and the front doors.
#: The web framework, which only the front doors and the composition root may import.
WEB_FRAMEWORK = ("fastapi", "starlette")
WEB_FRAMEWORK_ALLOWED = (*FRONT_DOORS, "app.cli", "app.server")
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


def _web_framework_imports(root: Path, packages: tuple[str, ...]) -> list[str]:
    return sorted(
        f"{module} imports {name}"
        for module, names in external_imports(root, packages).items()
        if not any(_inside(module, door) for door in WEB_FRAMEWORK_ALLOWED)
        for name in names
        if name in WEB_FRAMEWORK
    )


def test_only_the_front_doors_import_the_web_framework():
    assert _web_framework_imports(ROOT, PACKAGES) == []


def test_the_checker_finds_a_web_framework_import(tmp_path):
    app = tmp_path / "app"
    for sub in ("api", "services"):
        (app / sub).mkdir(parents=True)
        (app / sub / "__init__.py").write_text("")
    (app / "__init__.py").write_text("")
    (app / "api" / "routes.py").write_text("from fastapi import APIRouter\n")
    (app / "services" / "lazy.py").write_text(
        "def f():\n    from starlette.responses import JSONResponse\n    return JSONResponse\n"
    )
    (app / "errors.py").write_text("import fastapi.exceptions\nfrom . import services\n")
    assert _web_framework_imports(tmp_path, ("app",)) == [
        "app.errors imports fastapi",
        "app.services.lazy imports starlette",
    ]
