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

#: The session-wide in-process app's fixture (``tests/app/conftest.py``); the modules
#: that use it form one xdist group of that name.
INPROC = "inproc"
#: The work units that run longest in ``make test``'s second stage (wall seconds on 3
#: workers of the 2-core machine, the unit's tests together), in the order they should
#: start; every other module follows in collection order. ``inproc`` is the group of the
#: modules that use the in-process app (one unit, about 140 s: it must start early).
LONGEST_FIRST = (
    "e2e/test_viewer.py",  # ~140 s: Chromium, mostly waiting on real-time runs
    INPROC,  # ~140 s: hardening_faults 52, api_live 25, fixture_stop 22, sweeps_api 18...
    "e2e/test_page.py",  # ~93 s
    "e2e/test_pose.py",  # ~84 s
    "app/test_api_crash.py",  # ~68 s: five server starts
    "e2e/test_view.py",  # ~59 s
    "app/test_hardening_fuzz.py",  # ~55 s
    "app/test_sweeps_backends.py",  # ~48 s
    "e2e/test_datasets.py",  # ~42 s alone (a server start, two page tests)
    "app/test_api_loop.py",  # ~30 s
    "app/test_sweeps_ray.py",  # ~24 s with Ray's start
    "test_cli_execution.py",  # ~20 s
    "robot/test_deploy.py",  # ~30 s of franky-sim in real time (plus the learned model)
)
#: Folders and modules that run beside the soak (``make test``'s first stage): in-process
#: work only (no server, browser or worker pool), about as long on one worker as the
#: soak, which leaves most of the second core idle while it keeps real time.
BESIDE_SOAK = (
    "learning/",
    "sim/",
    "arch/",
    "app/test_store.py",
    "app/test_store_recording.py",
    "app/test_sweeps_store.py",
)
_HERE = Path(__file__).resolve().parent


def pytest_collection_modifyitems(items: list[pytest.Item]) -> None:
    rank = {name: i for i, name in enumerate(LONGEST_FIRST)}
    module = {
        item.nodeid: Path(str(item.path)).resolve().relative_to(_HERE).as_posix() for item in items
    }
    # xdist's groups (``--dist loadgroup``): a module is one group, except that the
    # modules using the in-process app share one, so one worker holds that app (a live
    # cell) instead of each worker its own.
    inproc = {module[i.nodeid] for i in items if INPROC in getattr(i, "fixturenames", ())}
    group = {nodeid: INPROC if name in inproc else name for nodeid, name in module.items()}
    items.sort(key=lambda item: rank.get(group[item.nodeid], len(rank)))  # stable
    for item in items:
        name = module[item.nodeid]
        item.add_marker(pytest.mark.xdist_group(group[item.nodeid]))
        if name.startswith(BESIDE_SOAK):
            item.add_marker(pytest.mark.beside_soak)


@pytest.fixture(scope="session")
def scripted_demos():
    from sim.teaching.demonstrator import synthesize_many

    return synthesize_many(6, seed=0)


@pytest.fixture(scope="session")
def learned_model(scripted_demos):
    from learning import learn

    return learn(scripted_demos)


@pytest.fixture(scope="session")
def reference(learned_model):
    from sim.control.reference import Reference

    return Reference.from_model(learned_model)
