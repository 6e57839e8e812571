"""The docs: the README stays a front page, every relative link resolves, every page
under docs/ is reachable from the README, and ``scripts/bench_table.py`` renders and
merges its sections (no bench is run)."""

from __future__ import annotations

import importlib.util
import re
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
README = ROOT / "README.md"
DOCS = ROOT / "docs"
_LINK = re.compile(r"\]\(([^)\s]+)\)")


def _pages() -> list[Path]:
    return [README, *sorted(DOCS.glob("*.md"))]


def _anchors(page: Path) -> set[str]:
    heads = re.findall(r"^#+ (.+)$", page.read_text(encoding="utf-8"), re.M)
    return {re.sub(r"[^\w\- ]", "", h).strip().lower().replace(" ", "-") for h in heads}


def _links(page: Path) -> list[tuple[Path, str]]:
    """(target file, anchor) of every relative link in ``page``."""
    out = []
    for target in _LINK.findall(page.read_text(encoding="utf-8")):
        if re.match(r"[a-z]+:", target) or target.startswith("#"):
            continue  # http(s), mailto; same-page anchors
        path, _, anchor = target.partition("#")
        out.append(((page.parent / path).resolve(), anchor))
    return out


def test_the_readme_is_a_front_page_with_the_two_commands_near_the_top():
    lines = README.read_text(encoding="utf-8").splitlines()
    assert len(lines) <= 200, f"README.md has {len(lines)} lines (limit 200)"
    top = "\n".join(lines[:30])
    assert "make run " in top and "make test " in top


def test_every_relative_link_resolves():
    broken = []
    for page in _pages():
        for target, anchor in _links(page):
            rel = target.relative_to(ROOT).as_posix() if target.is_relative_to(ROOT) else target
            if not target.exists():
                broken.append(f"{page.relative_to(ROOT)} -> {rel}")
            elif anchor and target.suffix == ".md" and anchor not in _anchors(target):
                broken.append(f"{page.relative_to(ROOT)} -> {rel}#{anchor}")
    assert not broken, broken


def test_every_docs_page_is_reachable_from_the_readme():
    seen, todo = {README.resolve()}, [README]
    while todo:
        for target, _ in _links(todo.pop()):
            if target.suffix == ".md" and target.exists() and target not in seen:
                seen.add(target)
                todo.append(target)
    unreachable = [p.name for p in DOCS.glob("*.md") if p.resolve() not in seen]
    assert not unreachable, unreachable


def _bench_table():
    path = ROOT / "scripts" / "bench_table.py"
    spec = importlib.util.spec_from_file_location("bench_table", path)
    assert spec and spec.loader
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def test_bench_table_replaces_the_sections_it_ran_and_keeps_the_others():
    bt = _bench_table()
    meta = {
        "command": "lfd-studio bench sim --json", "date": "2026-01-02", "wall_s": 1.0,
        "cores": 2, "load_before": "0.1", "load_after": "0.2", "python": "3.11", "machine": "x",
    }  # fmt: skip
    first = bt.merge(
        "",
        {
            "sim": bt.section("sim", {"rtf_free": 1.5, "nested": {"a": 1}}, meta),
            "execute": bt.section("execute", {"admittance_us": 6.0}, meta),
        },
    )
    assert "| `nested.a` | 1 |" in first and "`lfd-studio bench sim --json` on 2026-01-02" in first
    again = bt.merge(first, {"sim": bt.section("sim", {"rtf_free": 2.5}, meta)})
    assert "| `rtf_free` | 2.5 |" in again and "| `rtf_free` | 1.5 |" not in again
    assert "| `admittance_us` | 6.0 |" in again  # the bench not run is kept
    assert again.index("bench:sim") < again.index("bench:execute")
    assert bt.merge(again, {}) == again
