"""Shared fixtures: six scripted demonstrations and the model learned from them.

Synthesised once per test session (about 3 s), through the same haptic
teaching path as a person's demonstrations, and learned with the paper's
defaults (10 phases, 12 Gaussian components).

The run order puts the longest modules first (:data:`LONGEST_FIRST`): ``make test``
hands whole modules to its xdist workers in collection order
(``--dist loadfile --no-loadscope-reorder``), so the long ones start at once and
the many short ones fill the gaps at the end instead of one long module running
alone while the other workers idle.
"""

from __future__ import annotations

from pathlib import Path

import pytest

#: Modules that run longest (wall seconds, measured alone on the 2-core machine), in
#: the order they should start; every other module follows in collection order.
LONGEST_FIRST = (
    "e2e/test_viewer.py",  # ~130 s: Chromium, mostly waiting on real-time runs
    "e2e/test_pose.py",  # ~85 s
    "e2e/test_page.py",  # ~65 s
    "e2e/test_view.py",  # ~60 s
    "app/test_api_crash.py",  # ~50 s: five server starts
    "app/test_sweeps_backends.py",
    "sim/test_execution.py",  # ~37 s
    "app/test_hardening_faults.py",
    "test_cli_execution.py",  # ~31 s
    "app/test_api_loop.py",  # ~30 s
    "app/test_hardening_fuzz.py",
    "sim/test_generalise.py",  # ~26 s
    "app/test_api_live.py",  # ~25 s
    "app/test_sweeps_api.py",
    "app/test_sweeps_ray.py",  # ~27 s with Ray's start
    "app/test_sweeps_pose.py",
)
_HERE = Path(__file__).resolve().parent


def pytest_collection_modifyitems(items: list[pytest.Item]) -> None:
    rank = {name: i for i, name in enumerate(LONGEST_FIRST)}

    def key(item: pytest.Item) -> int:
        rel = Path(str(item.path)).resolve().relative_to(_HERE).as_posix()
        return rank.get(rel, len(rank))

    items.sort(key=key)  # stable: the order within a module stays


@pytest.fixture(scope="session")
def scripted_demos():
    from sim.demonstrator import synthesize_many

    return synthesize_many(6, seed=0)


@pytest.fixture(scope="session")
def learned_model(scripted_demos):
    from learning import learn

    return learn(scripted_demos)


@pytest.fixture(scope="session")
def reference(learned_model):
    from sim.reference import Reference

    return Reference.from_model(learned_model)
