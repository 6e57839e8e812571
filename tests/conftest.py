"""Shared fixtures: six scripted demonstrations and the model learned from them.

Synthesised once per test session (about 3 s), through the same haptic
teaching path as a person's demonstrations, and learned with the paper's
defaults (10 phases, 12 Gaussian components).

The run order puts the longest modules first (:data:`LONGEST_FIRST`): ``make test``
hands whole modules to its xdist workers in collection order
(``--dist loadgroup --no-loadscope-reorder``, a module a group), so the long ones
start at once and the many short ones fill the gaps at the end instead of one long
module running alone while the other workers idle. The modules that use the
in-process app (``inproc``) form one group, run by one worker.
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
#: Folders and modules that run beside the soak (``make test``'s first stage): in-process
#: work only (no server, browser or worker pool), about as long on one worker as the
#: soak, which leaves most of the second core idle while it keeps real time.
BESIDE_SOAK = (
    "learning/",
    "sim/",
    "arch/",
    "app/test_store.py",
    "app/test_sweeps_store.py",
)
_HERE = Path(__file__).resolve().parent
#: The session-wide in-process app's fixture (``tests/app/conftest.py``).
INPROC = "inproc"


def pytest_collection_modifyitems(items: list[pytest.Item]) -> None:
    rank = {name: i for i, name in enumerate(LONGEST_FIRST)}
    module = {
        item.nodeid: Path(str(item.path)).resolve().relative_to(_HERE).as_posix() for item in items
    }
    items.sort(key=lambda item: rank.get(module[item.nodeid], len(rank)))  # stable
    # xdist's groups (``--dist loadgroup``): a module is one group, except that the
    # modules using the in-process app share one, so one worker holds that app (a live
    # cell, about 0.1 core while it idles) instead of each worker its own.
    inproc = {module[i.nodeid] for i in items if INPROC in getattr(i, "fixturenames", ())}
    for item in items:
        name = module[item.nodeid]
        item.add_marker(pytest.mark.xdist_group(INPROC if name in inproc else name))
        if name.startswith(BESIDE_SOAK):
            item.add_marker(pytest.mark.beside_soak)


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
