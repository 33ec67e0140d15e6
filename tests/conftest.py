"""Shared fixtures: the paper grid run once per session on both integrators."""

import pytest

from hillmt_mj.params import paper_grid
from hillmt_mj.runs import run_many


@pytest.fixture(scope="session")
def paper_conditions():
    return paper_grid()


@pytest.fixture(scope="session")
def paper_engine(paper_conditions):
    return run_many(paper_conditions, engine_name="mujoco")


@pytest.fixture(scope="session")
def paper_reference(paper_conditions):
    return run_many(paper_conditions, engine_name="reference")
