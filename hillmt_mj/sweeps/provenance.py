"""What a sweep records about where it came from: the fingerprint of its inputs, versions, commit."""

from __future__ import annotations

import functools
import os
import pathlib
import platform
import subprocess

import numpy as np
import pandas as pd

from hillmt_mj.model import files
from hillmt_mj.sim import reference


def fingerprint(
    *, grid: dict, engine_name: str, timestep_s: float | list, n_runs: int, model_path: str | None = None
) -> dict:
    """What identifies a sweep's results: a resume must match it exactly."""
    import mujoco

    from hillmt_mj._version import __version__

    return {
        "package_version": __version__,
        "mujoco_version": mujoco.__version__,
        "mjcf_sha256": files.model_hash(model_path),
        "grid": grid,
        "engine": engine_name,
        "timestep_s": timestep_s,
        "runs": n_runs,
    }


#: How metadata names the package's own model file: the package data, wherever it is installed.
PACKAGE_MODEL = "hillmt_mj.mjcf/" + files.MODEL_XML.name


def model_name(model_path: str | pathlib.Path | None, out_dir: str | pathlib.Path | None) -> str:
    """The model file as metadata records it: never an absolute path of the machine that ran.

    The package's own model is `PACKAGE_MODEL`; another file is its path
    relative to the output folder (out_dir; the working directory where
    there is none), so that a folder moved or committed names it the same.
    """
    if model_path is None:
        return PACKAGE_MODEL
    path = pathlib.Path(model_path).resolve()
    if path == files.MODEL_XML.resolve():
        return PACKAGE_MODEL
    base = pathlib.Path(out_dir if out_dir is not None else os.getcwd()).resolve()
    try:
        return os.path.relpath(path, base)
    except ValueError:  # another drive (Windows): no relative path exists
        return path.name


def metadata(
    *,
    grid: dict,
    command: list[str],
    engines: list[str],
    model_path: str | None = None,
    out_dir: str | pathlib.Path | None = None,
) -> dict:
    """What a reader needs to know how a table was made (each sweep's step is beside it).

    Args:
        out_dir: the folder the metadata goes into; a model file of the
            user's is named relative to it (`model_name`).
        Others: as recorded.
    """
    import importlib.metadata

    import mujoco

    from hillmt_mj._version import __version__

    return {
        "package": "hillmt_mj",
        "package_version": __version__,
        "mujoco_version": mujoco.__version__,
        "numpy_version": np.__version__,
        # The installed distribution's version, which is scipy.__version__,
        # without importing scipy (0.1-0.3 s) in a sweep that may not use it.
        "scipy_version": importlib.metadata.version("scipy"),
        "pandas_version": pd.__version__,
        "python_version": platform.python_version(),
        **provenance(),
        "mjcf": model_name(model_path, out_dir),
        "mjcf_sha256": files.model_hash(model_path),
        "integrator": "RK4",
        "reference_method": reference.DEFAULT_METHOD,
        "reference_rtol": reference.DEFAULT_RTOL,
        "engines": engines,
        "grid": grid,
        "command": command,
    }


@functools.cache
def provenance() -> dict:
    """The git commit the package runs from and whether its tracked files differ from it.

    Computed once per process, before the command writes anything, so a
    folder inside the checkout (docs/replication) does not make its own
    tree look changed. Both are None where the package is not a tracked
    file of a git checkout (an installed wheel, a copy, no git).
    """
    unknown = {"git_commit": None, "git_dirty": None}
    package = pathlib.Path(__file__).resolve()
    top = _git(package.parent, "rev-parse", "--show-toplevel")
    if top is None:
        return unknown
    root = pathlib.Path(top).resolve()
    inside = root / "hillmt_mj" / package.parent.name / package.name
    # A wheel in a venv inside some checkout is not that checkout's code.
    if inside.resolve() != package or _git(root, "ls-files", "--error-unmatch", str(inside)) is None:
        return unknown
    commit = _git(root, "rev-parse", "HEAD")
    status = _git(root, "status", "--porcelain", "--untracked-files=no")
    if commit is None or status is None:
        return unknown
    return {"git_commit": commit, "git_dirty": bool(status)}


def _git(cwd: pathlib.Path, *args: str) -> str | None:
    """git's stdout, stripped; None where git is missing or fails."""
    try:
        out = subprocess.run(["git", *args], cwd=cwd, capture_output=True, text=True, timeout=10, check=True)
    except (OSError, subprocess.SubprocessError):
        return None
    return out.stdout.strip()
