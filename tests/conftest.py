"""Shared fixtures: six scripted demonstrations and the model learned from them.

Synthesised once per test session (about 3 s), through the same haptic
teaching path as a person's demonstrations, and learned with the paper's
defaults (10 phases, 12 Gaussian components).
"""

from __future__ import annotations

import pytest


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
