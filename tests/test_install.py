"""hillmt_mj as a user installs it: a wheel in a fresh venv, run outside the checkout.

The slow test builds the wheel (`pip wheel --no-deps`), installs it with its
`[distributed]` extra, non-editable, into a new venv whose dependencies come
from the package index, and runs the console script from a folder outside the
checkout with an environment that names no checkout path. Dask workers are
started the same way, so they have only the wheel.

The fast tests pin the one-line errors for a missing or unreadable model file,
wherever its path comes from.
"""

from __future__ import annotations

import hashlib
import json
import os
import pathlib
import shutil
import subprocess
import sys
import time
import zipfile

import pandas as pd
import pytest

import hillmt_mj
from hillmt_mj.model import files
from tests.helpers import as_committed_before_energy, hillmt

ROOT = pathlib.Path(__file__).resolve().parents[1]
COMMITTED = ROOT / "docs" / "replication"
LOAD = ["--mass", "0.003", "--beta", "0.25", "--ema", "0.1"]
SMALL_GRID = "[grid]\nmass_kg = [0.003, 0.03]\nbeta_kg_per_m = [2.5e-4, 0.25]\nema = [0.1]\n"
#: Seconds each step of the install test may take before it counts as hung.
TIMEOUT_S = 900


def _one_line_error(out, *needles):
    assert out.returncode == 2, (out.returncode, out.stdout, out.stderr)
    assert "Traceback" not in out.stderr
    lines = [line for line in out.stderr.splitlines() if line.strip()]
    assert len(lines) == 1, out.stderr
    for needle in needles:
        assert needle in lines[0], lines[0]


# --- model files that are missing or unreadable ------------------------------


def test_version_is_the_package_version():
    out = hillmt("--version")
    assert out.returncode == 0, out.stderr
    assert out.stdout.strip() == f"hillmt {hillmt_mj.__version__}"


def test_package_model_files_come_from_the_package_data():
    import importlib.resources

    data = pathlib.Path(str(importlib.resources.files("hillmt_mj.mjcf")))
    assert files.MODEL_XML == data / "hillmt.xml" and files.MODEL_XML.is_file()
    assert files.SCENE_XML == data / "scene.xml" and files.SCENE_XML.is_file()


@pytest.mark.parametrize("command", ["simulate", "sweep"])
def test_model_that_is_a_directory(tmp_path, command):
    args = [*LOAD] if command == "simulate" else ["--dt", "2e-4", "--out", str(tmp_path / "o")]
    _one_line_error(hillmt(command, *args, "--model", str(tmp_path)), "--model", "is not a file")


@pytest.mark.parametrize("command", ["simulate", "sweep"])
def test_missing_model(tmp_path, command):
    args = [*LOAD] if command == "simulate" else ["--dt", "2e-4", "--out", str(tmp_path / "o")]
    _one_line_error(hillmt(command, *args, "--model", str(tmp_path / "no.xml")), "--model", "does not exist")


@pytest.mark.skipif(os.geteuid() == 0, reason="root reads files whatever their mode")
def test_unreadable_model(tmp_path):
    unreadable = tmp_path / "hillmt.xml"
    shutil.copy(files.MODEL_XML, unreadable)
    unreadable.chmod(0)
    _one_line_error(hillmt("simulate", *LOAD, "--model", str(unreadable)), "--model", "cannot be read")


def test_model_error_names_the_file_and_the_cause(tmp_path):
    for path, needle in ((tmp_path / "no.xml", "does not exist"), (tmp_path, "is not a file")):
        with pytest.raises(files.ModelError, match=needle):
            files.load_spec(path)
        with pytest.raises(files.ModelError, match=needle):
            files.model_hash(path)


# --- the wheel, outside the checkout ------------------------------------------


class Installed:
    """A fresh venv holding the wheel, and a working folder outside the checkout."""

    def __init__(self, base: pathlib.Path):
        self.timings_s: dict[str, float] = {}
        self.wheel = self._build(base / "wheel")
        self.venv = base / "venv"
        self.work = base / "work"
        self.work.mkdir()
        # No PYTHONPATH or venv of the checkout leaks in; PATH finds the new venv first.
        self.env = {
            k: v for k, v in os.environ.items() if k not in ("PYTHONPATH", "PYTHONHOME", "VIRTUAL_ENV")
        }
        self.env.update(PATH=f"{self.venv / 'bin'}{os.pathsep}{os.environ.get('PATH', '')}", MPLBACKEND="Agg")
        self._timed("venv", [sys.executable, "-m", "venv", str(self.venv)], cwd=base)
        self._timed("install", [self.bin("pip"), "install", "-q", f"{self.wheel}[distributed]"], cwd=base)

    def _build(self, out: pathlib.Path) -> pathlib.Path:
        # From a copy of what a clone holds: pip builds in the source tree, and
        # setuptools' build/ there would keep files the checkout has since dropped.
        source = out.parent / "source"
        _copy_checkout(source)
        pip_wheel = [sys.executable, "-m", "pip", "wheel", "--no-deps", "-q", "-w", str(out), str(source)]
        self._timed("wheel", pip_wheel)
        (wheel,) = out.glob("hillmt_mj-*.whl")
        return wheel

    def _timed(self, name, argv, **kwargs):
        start = time.perf_counter()
        out = subprocess.run(argv, capture_output=True, text=True, timeout=TIMEOUT_S, **kwargs)
        self.timings_s[name] = time.perf_counter() - start
        assert out.returncode == 0, (argv, out.stdout[-2000:], out.stderr[-4000:])
        return out

    def bin(self, name: str) -> str:
        return str(self.venv / "bin" / name)

    def run(self, name: str, *args: str, timed: str | None = None) -> subprocess.CompletedProcess:
        start = time.perf_counter()
        out = subprocess.run(
            [self.bin(name), *args],
            cwd=self.work,
            env=self.env,
            capture_output=True,
            text=True,
            timeout=TIMEOUT_S,
        )
        if timed:
            self.timings_s[timed] = time.perf_counter() - start
        return out

    def popen(self, name: str, *args: str, log: pathlib.Path) -> subprocess.Popen:
        with log.open("w") as sink:  # the child keeps its own copy of the descriptor
            return subprocess.Popen(
                [self.bin(name), *args], cwd=self.work, env=self.env, stdout=sink, stderr=subprocess.STDOUT
            )


def _copy_checkout(dest: pathlib.Path) -> None:
    """Copy the checkout's files that git does not ignore (without git: all but caches and builds)."""
    try:
        listing = subprocess.run(
            ["git", "ls-files", "-z", "--cached", "--others", "--exclude-standard"],
            cwd=ROOT,
            capture_output=True,
            timeout=60,
        )
    except OSError:  # no git
        listing = None
    if listing is None or listing.returncode != 0:
        skip = shutil.ignore_patterns(
            ".git", ".venv", "build", "*.egg-info", "__pycache__", ".*_cache", "out"
        )
        shutil.copytree(ROOT, dest, ignore=skip)
        return
    for name in filter(None, listing.stdout.decode().split("\0")):
        if (ROOT / name).is_file():  # a tracked file deleted in the working tree is left out
            (dest / name).parent.mkdir(parents=True, exist_ok=True)
            shutil.copy2(ROOT / name, dest / name)


def _inside_checkout(path: str) -> bool:
    return pathlib.Path(path or ".").resolve().is_relative_to(ROOT)


#: Where a process finds the package, its model and figure scripts, and its sys.path.
WHERE = """
def where():
    import sys
    import hillmt_mj, hillmt_mj.analysis.fig4, hillmt_mj.model.files
    return {
        "package": hillmt_mj.__file__,
        "model": str(hillmt_mj.model.files.MODEL_XML),
        "figures": hillmt_mj.analysis.fig4.__file__,
        "path": sys.path,
    }
"""
#: Run by the new venv's python: WHERE for the process itself.
PRINT_WHERE = WHERE + "import json; print(json.dumps(where()))"


def _print_workers_where(scheduler_file: pathlib.Path) -> str:
    """Code for the new venv's python: WHERE for each Dask worker of the scheduler."""
    return WHERE + (
        "import json; from distributed import Client\n"
        f"client = Client(scheduler_file={str(scheduler_file)!r}, timeout=120)\n"
        "client.wait_for_workers(2, timeout=120)\n"
        "print(json.dumps(client.run(where)))\n"
    )


@pytest.fixture(scope="module")
def installed(tmp_path_factory):
    base = tmp_path_factory.mktemp("install")
    assert not _inside_checkout(str(base))
    inst = Installed(base)
    yield inst
    print("install test timings (s):", json.dumps({k: round(v, 1) for k, v in inst.timings_s.items()}))


@pytest.mark.slow
def test_wheel_carries_every_model_file_and_figure_script(installed):
    names = set(zipfile.ZipFile(installed.wheel).namelist())
    for path in [*(ROOT / "mjcf").rglob("*.xml"), *(ROOT / "analysis").rglob("*.py")]:
        rel = path.relative_to(ROOT).as_posix()
        assert f"hillmt_mj/{rel}" in names, rel
    # Mapped into the package, not left as top-level names in site-packages.
    assert not any(n.startswith(("mjcf/", "analysis/", "tests/")) for n in names)


@pytest.mark.slow
def test_installed_package_runs_outside_the_checkout(installed):
    where = installed.run("python", "-c", PRINT_WHERE)
    assert where.returncode == 0, where.stderr
    where = json.loads(where.stdout)
    site = installed.venv / "lib"
    for key in ("package", "model", "figures"):
        assert pathlib.Path(where[key]).resolve().is_relative_to(site.resolve()), where
    assert not any(_inside_checkout(p) for p in where["path"] if p), where["path"]

    version = installed.run("hillmt", "--version")
    assert version.stdout.strip() == f"hillmt {hillmt_mj.__version__}", version

    # simulate --json: the same numbers as the checkout's package.
    sim = installed.run("hillmt", "simulate", *LOAD, "--json", timed="simulate")
    assert sim.returncode == 0, sim.stderr
    here = hillmt("simulate", *LOAD, "--json")
    assert here.returncode == 0, here.stderr
    assert json.loads(sim.stdout) == json.loads(here.stdout)

    # A paper sweep on two worker processes, from the package's model file.
    sw = installed.run(
        "hillmt", "sweep", "--jobs", "2", "--out", "sweep", "--no-progress", timed="paper sweep"
    )
    assert sw.returncode == 0, sw.stderr
    table = pd.read_csv(installed.work / "sweep" / "sweep_mujoco.csv")
    assert len(table) == 45 and (table.status == "ok").all()
    meta = json.loads((installed.work / "sweep" / "metadata.json").read_text())
    # The package's model, named as package data (no path of this machine), and the venv's file hashed.
    assert meta["mjcf"] == "hillmt_mj.mjcf/hillmt.xml"
    # The model file's bytes and those of the muscle file it includes.
    digest = hashlib.sha256((ROOT / "mjcf" / "hillmt.xml").read_bytes())
    digest.update((ROOT / "mjcf" / "hillmt_muscle.xml").read_bytes())
    assert meta["mjcf_sha256"] == digest.hexdigest()

    # replicate: tables, figures and REPLICATION.md as committed.
    rep = installed.run(
        "hillmt", "replicate", "--jobs", "2", "--out", "rep", "--no-progress", timed="replicate"
    )
    assert rep.returncode == 0, rep.stderr
    out = installed.work / "rep"
    for name in ("sweep_mujoco.csv", "sweep_reference.csv"):
        committed = _read(COMMITTED / name)
        pd.testing.assert_frame_equal(as_committed_before_energy(_read(out / name), committed), committed)
    assert (out / "REPLICATION.md").read_text() == (COMMITTED / "REPLICATION.md").read_text()
    for png in (COMMITTED / "figures").glob("*.png"):
        assert (out / "figures" / png.name).stat().st_size > 10_000, png.name


@pytest.mark.slow
def test_broken_install_is_a_one_line_error(installed):
    data = pathlib.Path(json.loads(installed.run("python", "-c", PRINT_WHERE).stdout)["model"])
    aside = data.with_name("hillmt.xml.aside")
    data.rename(aside)
    try:
        out = installed.run("hillmt", "simulate", *LOAD)
        _one_line_error(out, str(data), "does not exist", "reinstall")
        out = installed.run("hillmt", "sweep", "--dt", "2e-4", "--out", "broken")
        _one_line_error(out, str(data), "does not exist")
    finally:
        aside.rename(data)


@pytest.mark.slow
def test_dask_workers_need_only_the_wheel(installed, tmp_path):
    (installed.work / "small.toml").write_text(SMALL_GRID)
    sched_file = tmp_path / "scheduler.json"
    common = ["--scheduler-file", str(sched_file), "--no-dashboard"]
    procs = [installed.popen("dask", "scheduler", "--port", "0", *common, log=tmp_path / "scheduler.log")]
    try:
        deadline = time.monotonic() + 120
        while not sched_file.exists():
            assert time.monotonic() < deadline and procs[0].poll() is None, (
                tmp_path / "scheduler.log"
            ).read_text()
            time.sleep(0.5)
        procs.append(
            installed.popen(
                "dask", "worker", "--nworkers", "2", "--nthreads", "1", *common, log=tmp_path / "worker.log"
            )
        )
        # Each worker process: the package and the model from the venv, no checkout on sys.path.
        out = installed.run("python", "-c", _print_workers_where(sched_file))
        assert out.returncode == 0, (out.stderr, (tmp_path / "worker.log").read_text())
        workers = json.loads(out.stdout)
        assert len(workers) == 2
        for where in workers.values():
            assert pathlib.Path(where["model"]).resolve().is_relative_to(installed.venv.resolve()), where
            assert not any(_inside_checkout(p) for p in where["path"] if p), where["path"]

        address = json.loads(sched_file.read_text())["address"]
        grid = ["--grid", "small.toml", "--dt", "2e-4", "--no-progress", "--batch-size", "1"]
        on_dask = installed.run(
            "hillmt", "sweep", *grid, "--scheduler", address, "--out", "dask", timed="dask sweep"
        )
        assert on_dask.returncode == 0, (on_dask.stderr, (tmp_path / "worker.log").read_text())
        local = installed.run("hillmt", "sweep", *grid, "--out", "local")
        assert local.returncode == 0, local.stderr
        table = (installed.work / "dask" / "sweep_mujoco.csv").read_bytes()
        assert table == (installed.work / "local" / "sweep_mujoco.csv").read_bytes()
        assert len(pd.read_csv(installed.work / "dask" / "sweep_mujoco.csv")) == 4
    finally:
        for proc in reversed(procs):
            proc.terminate()
        for proc in reversed(procs):
            try:
                proc.wait(timeout=30)
            except subprocess.TimeoutExpired:
                proc.kill()
                proc.wait()


def _read(path):
    return pd.read_csv(path, keep_default_na=False, na_values=[""])
