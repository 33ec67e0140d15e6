"""The docs hold: their examples run when copied, the help says what each command does, the map is whole.

Every ```bash and ```python block of README.md and docs/reuse.md runs on its
own, as a user would paste it, in an empty folder with the installed package
(`python`, `hillmt` and `.venv/bin/...` are this interpreter's). A block that
cannot run here says why in an HTML comment on the line before it,
`<!-- tests/test_docs.py does not run the next block: REASON -->`.
"""

import ast
import os
import pathlib
import re
import subprocess
import sys

import pytest

import hillmt_mj
from hillmt_mj.cli import parser as cli_parser
from tests.helpers import HILLMT, hillmt

ROOT = pathlib.Path(__file__).resolve().parents[1]
DOCS = ("README.md", "docs/reuse.md")
FENCE = re.compile(r"^```(bash|python)\n(.*?)^```$", re.M | re.S)
NOT_RUN = re.compile(r"<!-- tests/test_docs.py does not run the next block: (.+?) -->\n$")
#: Blocks that run longer than a few seconds: sweeps, the reference, a frog's 10,000 steps, MyoSuite's
#: leg converted.
SLOW = {("README.md", 2), ("README.md", 4), ("README.md", 5), ("docs/reuse.md", 4)}
TIMEOUT_S = 600


def _blocks():
    """(doc, index among its bash and python blocks, language, text, why it is not run or None)."""
    out = []
    for doc in DOCS:
        text = (ROOT / doc).read_text()
        for i, found in enumerate(FENCE.finditer(text)):
            before = text[: found.start()]
            reason = NOT_RUN.search(before)
            out.append((doc, i, found.group(1), found.group(2), reason.group(1) if reason else None))
    return out


BLOCKS = _blocks()


def _param(block):
    doc, i, lang, _, reason = block
    marks = [pytest.mark.slow] if (doc, i) in SLOW else []
    if reason:
        marks.append(pytest.mark.skip(reason=f"not run: {reason}"))
    return pytest.param(block, id=f"{doc}:{i}:{lang}", marks=marks)


def _environment(folder: pathlib.Path) -> dict:
    """The installed package where a user's shell finds it: on PATH, and as .venv in the folder."""
    (folder / ".venv").symlink_to(pathlib.Path(sys.prefix), target_is_directory=True)
    bin_dir = str(pathlib.Path(sys.executable).parent)
    env = {k: v for k, v in os.environ.items() if k != "PYTHONPATH"}
    return env | {"PATH": bin_dir + os.pathsep + env.get("PATH", ""), "MPLBACKEND": "Agg"}


@pytest.mark.parametrize("block", [_param(b) for b in BLOCKS])
def test_a_docs_block_runs_on_its_own(block, tmp_path):
    doc, i, lang, text, _ = block
    env = _environment(tmp_path)
    if lang == "python":
        script = tmp_path / "block.py"
        script.write_text(text)
        command = [sys.executable, str(script)]
    else:
        command = ["bash", "-euo", "pipefail", "-c", text]
    done = subprocess.run(command, cwd=tmp_path, env=env, capture_output=True, text=True, timeout=TIMEOUT_S)
    assert done.returncode == 0, f"{doc}, block {i} ({lang}):\n{text}\n--- stderr:\n{done.stderr[-4000:]}"
    assert "Traceback" not in done.stderr, done.stderr[-4000:]


def test_every_block_is_found_and_few_are_not_run():
    # The fence pattern finds every block the docs hold, and a block left out says why.
    for doc in DOCS:
        text = (ROOT / doc).read_text()
        fences = len(re.findall(r"^```(?:bash|python)$", text, re.M))
        assert fences == len([b for b in BLOCKS if b[0] == doc]) > 0, doc
    not_run = [(b[0], b[1]) for b in BLOCKS if b[4]]
    assert len(not_run) <= 3, not_run
    assert all(key in {(b[0], b[1]) for b in BLOCKS} for key in SLOW)
    for _, _, lang, text, _ in BLOCKS:
        if lang == "python":
            ast.parse(text)  # a fragment that is not Python fails here, even where it is not run


def test_the_readmes_second_reading_command_runs_as_written(tmp_path):
    # An inline command, not a block: the one the README gives for the 10 ms reading.
    found = re.search(r"`(hillmt simulate [^`]*--sample-interval-s[^`]*)`", (ROOT / "README.md").read_text())
    assert found, "the README names the second reading's command"
    done = hillmt(*found.group(1).split()[1:])
    assert done.returncode == 0, done.stderr
    assert "peak_mt_power_W" in done.stdout


def _commands():
    parser = cli_parser.build_parser()
    (sub,) = [a for a in parser._actions if a.__class__.__name__ == "_SubParsersAction"]
    return sub.choices


def _opening(help_text: str) -> str:
    """The help's first paragraph after its usage lines, as one line."""
    paragraphs = [p for p in help_text.split("\n\n") if p.strip()]
    assert paragraphs[0].startswith("usage:"), help_text
    return " ".join(paragraphs[1].split())


def _is_a_sentence(text: str) -> bool:
    words = text.split()
    # It opens with a verb in the third person ("Runs ...", "Checks ..."), and ends as a sentence.
    return len(words) >= 6 and words[0][0].isupper() and words[0].endswith("s") and text.endswith(".")


def test_every_commands_help_opens_with_what_it_does():
    commands = _commands()
    assert set(commands) == set(cli_parser.DESCRIPTIONS), "a command without its description"
    for name, command in commands.items():
        # argparse wraps the text, and may break it at a hyphen: compared without whitespace.
        opening, description = _opening(command.format_help()), cli_parser.DESCRIPTIONS[name]
        assert re.sub(r"\s", "", opening) == re.sub(r"\s", "", description), name
        assert _is_a_sentence(description), (name, description)


def test_the_console_scripts_help_opens_with_what_it_does():
    for args in ([], ["simulate"], ["check"]):
        done = subprocess.run([HILLMT, *args, "--help"], capture_output=True, text=True, timeout=60)
        assert done.returncode == 0, done.stderr
        opening = _opening(done.stdout)
        assert _is_a_sentence(opening), (args, opening)
    opening = _opening(subprocess.run([HILLMT, "--help"], capture_output=True, text=True).stdout)
    assert re.sub(r"\s", "", opening) == re.sub(r"\s", "", cli_parser.DESCRIPTION)


def test_the_architecture_page_names_every_module_and_public_name():
    doc = (ROOT / "docs" / "architecture.md").read_text()
    package = ROOT / "hillmt_mj"
    missing = []
    for path in sorted(package.rglob("*.py")):
        rel = path.relative_to(package)
        if path.name == "__main__.py" or "__pycache__" in rel.parts:
            continue
        if path.name == "__init__.py":
            if rel.parent.parts and f"`{rel.parent.name}/`" not in doc:
                missing.append(rel.parent.as_posix() + "/")
        elif rel.as_posix() not in doc and f"`{path.name}`" not in doc:
            missing.append(rel.as_posix())
    missing += [n for n in hillmt_mj.__all__ if not n.startswith("__") and f"`{n}`" not in doc]
    assert not missing, f"docs/architecture.md does not name: {missing}"
