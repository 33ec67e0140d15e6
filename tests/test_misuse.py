"""The misuse a new user finds (issue 40), through the real console script and the public API.

Each test reproduces one held-out check of the issue: the exact misuse, and
now a one-line refusal (exit 2 for bad input, 1 for a failed run, no
traceback) with nothing written before it, or the right result.
"""

import contextlib
import http.server
import threading
import time

import pytest

from tests.helpers import hillmt


def _one_line_error(out, *needles, status=2):
    assert out.returncode == status, (out.returncode, out.stderr)
    assert "Traceback" not in out.stderr
    lines = [line for line in out.stderr.splitlines() if line.strip()]
    assert len(lines) == 1, out.stderr
    for needle in needles:
        assert needle in lines[0], lines[0]


def _grid(tmp_path, text, name="grid.toml"):
    path = tmp_path / name
    path.write_text("[grid]\n" + text)
    return str(path)


@pytest.mark.slow
def test_a_grid_no_automatic_step_fits_is_refused_before_the_folder_is_touched(tmp_path):
    # Item 1: a 1e6-1e7 N/m tendon is too stiff for every step of the ladder.
    grid = _grid(
        tmp_path, "mass_kg = [0.003]\nbeta_kg_per_m = [0.025]\nema = [0.1]\nstiffness_N_per_m = [1e6, 1e7]\n"
    )
    out = tmp_path / "o"
    _one_line_error(
        hillmt("sweep", "--grid", grid, "--out", str(out), "--jobs", "1", "--no-progress"),
        "--dt",
        "no step",
        "give a timestep",
    )
    assert not out.exists()
    # A folder already there is left as it was.
    out.mkdir()
    _one_line_error(
        hillmt("sweep", "--grid", grid, "--out", str(out), "--jobs", "1", "--no-progress"), "--dt"
    )
    assert list(out.iterdir()) == []


@contextlib.contextmanager
def _http_server():
    """A plain HTTP server on a free loopback port, for the block: its address as tcp://HOST:PORT."""
    server = http.server.HTTPServer(("127.0.0.1", 0), http.server.SimpleHTTPRequestHandler)
    thread = threading.Thread(target=server.serve_forever, daemon=True)
    thread.start()
    try:
        yield f"tcp://127.0.0.1:{server.server_address[1]}"
    finally:
        server.shutdown()
        server.server_close()


def test_a_scheduler_address_where_an_http_server_listens_is_one_line_in_bounded_time(tmp_path):
    # Item 2: Dask's own connect timeout never ends a handshake the peer does not answer.
    grid = _grid(tmp_path, "mass_kg = [0.003]\nbeta_kg_per_m = [0.25]\nema = [0.1]\n")
    out = tmp_path / "o"
    with _http_server() as address:
        start = time.monotonic()
        done = hillmt("sweep", "--grid", grid, "--out", str(out), "--scheduler", address, "--no-progress")
        elapsed_s = time.monotonic() - start
    _one_line_error(done, "--scheduler", "no Dask scheduler answers", address)
    # CONNECT_TIMEOUT_S (5 s) and GRACE_S (1 s), and the process's start; it hung 100 s and more.
    assert elapsed_s < 30.0, elapsed_s
    assert not out.exists()
