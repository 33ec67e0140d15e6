"""Shared fixtures: the paper grid run once per session on both integrators."""

import os

import pytest

from hillmt_mj.params import paper_grid
from hillmt_mj.sim.runs import run_many


@pytest.fixture(scope="session")
def paper_conditions():
    return paper_grid()


@pytest.fixture(scope="session")
def paper_engine(paper_conditions):
    return run_many(paper_conditions, engine_name="mujoco")


@pytest.fixture(scope="session")
def paper_reference(paper_conditions):
    return run_many(paper_conditions, engine_name="reference")


@pytest.fixture(scope="session", autouse=True)
def _timestep_cache(tmp_path_factory):
    """Keep the timestep choice's cache out of the user's home: one folder for the session."""
    previous = os.environ.get("HILLMT_CACHE_DIR")
    os.environ["HILLMT_CACHE_DIR"] = str(tmp_path_factory.mktemp("hillmt_cache"))
    yield
    if previous is None:
        os.environ.pop("HILLMT_CACHE_DIR", None)
    else:
        os.environ["HILLMT_CACHE_DIR"] = previous
