"""Mutation testing of the physics code against the fast test tier.

Each mutant is one small change to one source file: an arithmetic operator
swapped (+ -, * /, ** *), a unary minus dropped, a comparison flipped or
loosened (< <=, > >=, == !=), a number changed (x -> 1.1 x, 0 -> 1, n -> n + 1),
a numpy reduction or clamp swapped (maximum minimum, max min, argmax argmin),
np.abs dropped, `and`/`or` swapped or a `not` dropped. Strings and docstrings
are left alone. Only the regions listed in TARGETS are mutated: whole modules
for the laws (physics/muscle.py, physics/load.py), traces, metrics and
reference; chosen functions of the model builder (model/), the callback
(control/callback.py, control/compiled.py), the stepping (sim/mjstep.py) and
the model's edges (sim/states.py).

Every mutant is written into a fresh copy of the package (the working tree is
never touched) and the fast tests chosen for that file run against it with
`pytest -x -m "not slow"`: a failing test kills the mutant, a pass lets it
survive, and a run over the time limit counts as killed (timeout).

Usage, from the repository root:

    .venv/bin/python tools/mutate.py                      # every target
    .venv/bin/python tools/mutate.py hillmt_mj/physics/muscle.py  # one file
    .venv/bin/python tools/mutate.py --list                       # the mutants, not run
    .venv/bin/python tools/mutate.py hillmt_mj/sim/mjstep.py --region record  # one function
"""

from __future__ import annotations

import argparse
import ast
import copy
import dataclasses
import os
import pathlib
import shutil
import subprocess
import sys
import tempfile
import time

ROOT = pathlib.Path(__file__).resolve().parent.parent

LAWS_TESTS = [
    "tests/test_laws.py",
    "tests/test_muscle.py",
    "tests/test_traces.py",
    "tests/test_transmission.py",
]
#: The tests that judge the transmission and the values written into the model.
MODEL_TESTS = [
    "tests/test_transmission.py",
    "tests/test_paper_values.py",
    "tests/test_model.py",
    "tests/test_reuse.py",
]
#: The tests that judge the MuJoCo side: the callback's laws and drag, the stepping loop.
ENGINE_TESTS = [
    "tests/test_transmission.py",
    "tests/test_paper_values.py",
    "tests/test_callback.py",
    "tests/test_model.py",
    "tests/test_reuse.py",
    "tests/test_load_extensions.py",  # the crank's rest length and hinge
    "tests/test_blade.py",  # the blade element's drag along its normal
]
_TENDON = "tests/test_tendon_unit.py::test_"
#: The tendon tests that judge the De Groote unit's law (fast, the numpy path).
UNIT_LAW_TESTS = [
    _TENDON + "the_rest_fiber_length_balances_the_tendon",
    _TENDON + "the_rest_fiber_length_balances_the_tendon_by_the_published_curves",
    _TENDON + "the_damped_force_balance_is_solved",
    _TENDON + "the_numpy_controller_matches_the_reference_on_the_recorded_length",
    _TENDON + "a_degroote_unit_starts_in_force_equilibrium_at_qpos0",
    _TENDON + "no_equilibrium_at_qpos0_is_refused_naming_the_lengths",
    _TENDON + "the_energy_stored_in_the_tendon_is_the_integral_of_its_force",
    _TENDON + "the_unit_s_rates_are_its_published_curves_composed",
    _TENDON + "a_unit_on_its_own_tendon_starts_with_the_fibre_at_l_opt_along_the_slack_tendon",
]
#: The tendon tests that judge the unit on a host's tendon: attach, its refusals, MuJoCo's length and arms.
TENDON_PATH_TESTS = [
    _TENDON + "every_actuator_of_the_unit_acts_on_the_host_s_tendon",
    _TENDON + "the_mt_length_and_joint_torques_are_mujoco_s_over_a_moving_run",
    _TENDON + "a_fixed_host_tendon_works_too",
    _TENDON + "tendon_goes_with_neither_joint_nor_moment_arm",
    _TENDON + "an_unknown_tendon_is_refused_naming_the_host_s",
    _TENDON + "no_equilibrium_at_qpos0_is_refused_naming_the_lengths",
    _TENDON + "a_tendon_driven_already_gets_a_one_line_warning_naming_it",
    _TENDON + "without_a_controller_the_unit_on_a_tendon_is_inert",
    _TENDON + "the_compiled_and_numpy_callbacks_give_the_same_bits_for_both_laws",
    _TENDON + "a_degroote_unit_on_joints_carries_its_force_on_a_force_actuator_and_a_paper_one_does_not",
    _TENDON + "the_paper_law_with_a_modeller_s_lengths_starts_its_fibre_at_the_slack_tendon",
]
#: file -> (regions to mutate (None: the whole module), tests that judge it).
#: A region is a function or method qualname, or "name=" for a module constant.
TARGETS = {
    "hillmt_mj/physics/muscle.py": (
        None,
        [*LAWS_TESTS, "tests/test_metrics.py", "tests/test_paper_values.py", "tests/test_extension_laws.py"],
    ),
    "hillmt_mj/sim/traces.py": (
        None,
        ["tests/test_traces.py", "tests/test_paper_values.py", "tests/test_extension_laws.py"],
    ),
    "hillmt_mj/sim/metrics.py": (None, ["tests/test_metrics.py", "tests/test_paper_values.py"]),
    "hillmt_mj/sim/reference.py": (
        None,
        [
            "tests/test_reference_rhs.py",
            "tests/test_transmission.py",
            "tests/test_traces.py",
            "tests/test_muscle.py",
            "tests/test_paper_values.py",
            "tests/test_extension_laws.py",
        ],
    ),
    # The old model.py's transmission and the values written into the model,
    # now in four modules of hillmt_mj/model/.
    "hillmt_mj/model/files.py": (["PULLEY_MASS_SHARE="], MODEL_TESTS),
    "hillmt_mj/model/numerics.py": (
        ["apply_params", "apply_muscle", "_refuse"],
        [*MODEL_TESTS, "tests/test_inert.py"],
    ),
    "hillmt_mj/model/components.py": (
        ["_span_joints", "add_drag"],
        [*MODEL_TESTS, "tests/test_unit_hardening.py", "tests/test_blade.py"],
    ),
    "hillmt_mj/model/pulley.py": (["_set_timestep"], MODEL_TESTS),
    # The load extensions' geometry and added mass (dynamic EMA, foot added mass).
    "hillmt_mj/physics/load.py": (None, ["tests/test_load_extensions.py"]),
    # The model's edges: the CE's minimum length, the crank's dead centre.
    "hillmt_mj/sim/states.py": (
        ["domain_error", "stroke_samples", "within_stroke", "length_samples", "within_run", "_cut"],
        [
            "tests/test_run_end.py",
            "tests/test_muscle_extensions.py",
            "tests/test_load_extensions.py",
            "tests/test_extensions.py",
        ],
    ),
    # The compiled callback's physics: judged by its bit-for-bit comparison
    # with the numpy path, whose own mutants the tests above pin.
    "hillmt_mj/control/compiled.py": (["_apply", "pack"], ["tests/test_compiled.py", "tests/test_blade.py"]),
    # The old engine.py: the numpy callback's laws and drag (now the Plan's), and the stepping loop.
    "hillmt_mj/control/plan.py": (
        ["Plan.__call__", "Plan._explicit", "Plan._implicit", "implicit_units", "fingerprint"],
        [*ENGINE_TESTS, "tests/test_unit_hardening.py", "tests/test_unit_step.py"],
    ),
    "hillmt_mj/control/callback.py": (
        ["Controller._refresh"],
        [*ENGINE_TESTS, "tests/test_unit_hardening.py"],
    ),
    # Issue 38: the implicit unit step, judged on closed forms, Radau and the hosts' landing.
    "hillmt_mj/physics/unit_step.py": (None, ["tests/test_unit_step.py"]),
    "hillmt_mj/control/install.py": (
        ["installed", "_joined"],
        [*ENGINE_TESTS, "tests/test_unit_hardening.py", "tests/test_threads.py"],
    ),
    # The hardened unit's excitation schedules, judged against ctrl set by hand.
    "hillmt_mj/control/schedule.py": (
        ["value_kernel", "encode"],
        ["tests/test_unit_hardening.py", "tests/test_blade.py"],
    ),
    # The blade element's normal, as written and read back.
    "hillmt_mj/model/readback.py": (
        ["find_drags", "_unit_actuator"],
        ["tests/test_blade.py", "tests/test_reuse.py", "tests/test_inert.py", "tests/test_names.py"],
    ),
    "hillmt_mj/sim/unit_state.py": (
        ["states_of", "mt_kinematics", "unit_state"],
        ["tests/test_inert.py", "tests/test_unit_hardening.py"],
    ),
    # The unit actuator's callbacks: its words of userdata into act_dot and into its bias.
    "hillmt_mj/control/see.py": (["_words", "_act_dyn", "_bias", "installed"], ["tests/test_inert.py"]),
    "hillmt_mj/sim/mjstep.py": (
        ["_tendon_joints", "simulate", "each", "_states_of", "record", "_roll_out"],
        [*ENGINE_TESTS, "tests/test_scale.py"],
    ),
    # Issue 30: the De Groote unit (its composition of physics/degroote.py's curves) and the
    # unit on a host's tendon, judged by the tendon tests (the law's curves by their own).
    # Judged by the tendon tests that reach the law through the numpy Controller, the reference and
    # the rest length (the compiled callback inlines it, and is judged against the numpy one).
    "hillmt_mj/physics/unit_law.py": (None, UNIT_LAW_TESTS),
    "hillmt_mj/model/tendons.py": (None, TENDON_PATH_TESTS),
    # Issue 32: the frog's tones, its stiff-mode monitor, its activation overlap and the replay's pull.
    "hillmt_mj/studies/frog/frog.py": (
        ["resting_force_N", "resting_activation", "resting_excitation"],
        ["tests/test_frog_tone.py"],
    ),
    "hillmt_mj/studies/frog/anatomy.py": (["tone_floor_N"], ["tests/test_frog_tone.py"]),
    "hillmt_mj/studies/frog/gait.py": (["activation_overlap"], ["tests/test_gait.py"]),
    "hillmt_mj/studies/frog/outputs.py": (["stiff_modes"], ["tests/test_gait.py"]),
    "hillmt_mj/studies/frog/replay.py": (["tendon_units", "finish"], ["tests/test_frog_path.py"]),
}
#: Issue 30's wiring of the law and the tendon path in modules mutated above for other regions:
#: mutated with `--region` (a region list per file), judged by the tendon tests.
TENDON_REGIONS = {
    "hillmt_mj/model/components.py": ["_attach_on_tendon", "_prepare", "_check_rest"],
    "hillmt_mj/model/readback.py": ["_at_rest"],
    "hillmt_mj/control/plan.py": ["Plan._degroote"],
    "hillmt_mj/control/compiled.py": ["_degroote"],
    "hillmt_mj/sim/unit_state.py": ["_spatial_kinematics", "tendon_moment_arms", "_degroote_states"],
    "hillmt_mj/sim/reference.py": ["unit_rhs", "simulate_unit"],
    "hillmt_mj/studies/check/prescribed.py": ["check_unit", "_error"],
}

BINOPS = {ast.Add: ast.Sub, ast.Sub: ast.Add, ast.Mult: ast.Div, ast.Div: ast.Mult, ast.Pow: ast.Mult}
CMPOPS = {
    ast.Lt: ast.LtE,
    ast.LtE: ast.Lt,
    ast.Gt: ast.GtE,
    ast.GtE: ast.Gt,
    ast.Eq: ast.NotEq,
    ast.NotEq: ast.Eq,
    ast.Is: ast.IsNot,
    ast.IsNot: ast.Is,
}
SWAPS = {
    "maximum": "minimum",
    "minimum": "maximum",
    "max": "min",
    "min": "max",
    "argmax": "argmin",
    "argmin": "argmax",
}


@dataclasses.dataclass(frozen=True)
class Mutant:
    file: str
    index: int  # position of the node in ast.walk order
    kind: str
    line: int
    before: str
    after: str


def _regions(tree: ast.Module, names: list[str] | None) -> list[ast.AST]:
    if names is None:
        return [tree]
    found = {}
    for node in tree.body:
        if isinstance(node, ast.Assign) and isinstance(node.targets[0], ast.Name):
            found[node.targets[0].id + "="] = node
        if isinstance(node, ast.FunctionDef):
            found[node.name] = node
        if isinstance(node, ast.ClassDef):
            for sub in node.body:
                if isinstance(sub, ast.FunctionDef):
                    found[f"{node.name}.{sub.name}"] = sub
    missing = [n for n in names if n not in found]
    if missing:
        raise SystemExit(f"mutate: no region {missing} in the target")
    return [found[n] for n in names]


def _skipped(tree: ast.Module) -> set[int]:
    """ids of nodes never mutated: docstrings, f-strings, and the arguments of raise."""
    skip = set()
    for node in ast.walk(tree):
        if isinstance(node, (ast.JoinedStr, ast.Raise)) or (
            isinstance(node, ast.Expr) and isinstance(node.value, ast.Constant)
        ):
            skip.update(id(n) for n in ast.walk(node))
    return skip


def _mutations(node: ast.AST) -> list[tuple[str, object]]:
    """(kind, how) pairs for one node; `how` is applied by `_apply`."""
    out = []
    if isinstance(node, ast.BinOp) and type(node.op) in BINOPS:
        out.append(("binop", BINOPS[type(node.op)]))
    elif isinstance(node, ast.UnaryOp) and isinstance(node.op, (ast.USub, ast.Not)):
        out.append(("unary", None))
    elif isinstance(node, ast.Compare):
        for i, op in enumerate(node.ops):
            if type(op) in CMPOPS:
                out.append(("compare", (i, CMPOPS[type(op)])))
    elif isinstance(node, ast.BoolOp):
        out.append(("boolop", ast.Or if isinstance(node.op, ast.And) else ast.And))
    elif isinstance(node, ast.Constant) and type(node.value) in (int, float):
        v = node.value
        if isinstance(v, int):
            out.append(("number", v + 1))
        else:
            out.append(("number", 1.0 if v == 0.0 else v * 1.1))
    elif isinstance(node, ast.Attribute) and node.attr in SWAPS:
        out.append(("swap", SWAPS[node.attr]))
    elif (
        isinstance(node, ast.Call)
        and isinstance(node.func, ast.Attribute)
        and node.func.attr == "abs"
        and len(node.args) == 1
    ):
        out.append(("drop_abs", None))
    return out


def _apply(node: ast.AST, kind: str, how) -> ast.AST:
    """The mutated replacement of `node` (a new node or `node` changed in place)."""
    if kind == "binop":
        node.op = how()
    elif kind == "unary":
        return node.operand
    elif kind == "compare":
        i, op = how
        node.ops[i] = op()
    elif kind == "boolop":
        node.op = how()
    elif kind == "number":
        node.value = how
    elif kind == "swap":
        node.attr = how
    elif kind == "drop_abs":
        return node.args[0]
    return node


class _Replace(ast.NodeTransformer):
    def __init__(self, target: ast.AST, kind: str, how):
        self.target, self.kind, self.how = target, kind, how

    def visit(self, node):
        if node is self.target:
            return _apply(node, self.kind, self.how)
        return self.generic_visit(node)


def enumerate_mutants(file: str, regions: list[str] | None = None) -> list[tuple[Mutant, ast.Module]]:
    """Every mutant of one target file (of `regions` only, if given), with its mutated module."""
    source = (ROOT / file).read_text()
    tree = ast.parse(source)
    names, _ = TARGETS[file]
    names = regions or names
    skip = _skipped(tree)
    nodes = list(ast.walk(tree))
    in_region = {id(n) for r in _regions(tree, names) for n in ast.walk(r)}
    out = []
    for index, node in enumerate(nodes):
        if id(node) not in in_region or id(node) in skip:
            continue
        for kind, how in _mutations(node):
            mutated = copy.deepcopy(tree)
            target = list(ast.walk(mutated))[index]
            before = ast.unparse(target)
            new = _Replace(target, kind, how).visit(mutated)
            after_node = (
                target if kind not in ("unary", "drop_abs") else target.operand if kind == "unary" else None
            )
            after = ast.unparse(after_node) if after_node is not None else ast.unparse(target.args[0])
            ast.fix_missing_locations(new)
            out.append((Mutant(file, index, kind, node.lineno, before, after), new))
    return out


def _copy_tree(dest: pathlib.Path) -> None:
    for name in ("hillmt_mj", "mjcf", "analysis", "tests", "docs"):
        shutil.copytree(ROOT / name, dest / name, ignore=shutil.ignore_patterns("__pycache__"))
    shutil.copy(ROOT / "pyproject.toml", dest / "pyproject.toml")


def _clear_inlining_caches(workdir: pathlib.Path) -> None:
    """Drop the compiled callback's numba cache: it inlines the physics kernels, and numba's cache
    does not see an edit of a kernel inlined from another module (the mutant would run unmutated there)."""
    for path in (workdir / "hillmt_mj" / "control").rglob("*.nb[ic]"):
        path.unlink()


def _pytest(workdir: pathlib.Path, tests: list[str], timeout_s: float) -> tuple[str, float]:
    env = dict(os.environ, PYTHONDONTWRITEBYTECODE="1")
    cmd = [sys.executable, "-m", "pytest", "-x", "-q", "-m", "not slow", "-p", "no:cacheprovider", *tests]
    start = time.monotonic()
    try:
        done = subprocess.run(cmd, cwd=workdir, env=env, capture_output=True, timeout=timeout_s)
    except subprocess.TimeoutExpired:
        return "timeout", time.monotonic() - start
    return ("survived" if done.returncode == 0 else "killed"), time.monotonic() - start


def run_file(file: str, *, workdir: pathlib.Path, log, regions=None, lines=None) -> list[tuple[Mutant, str]]:
    names, tests = TARGETS[file]
    mutants = [
        (m, t) for m, t in enumerate_mutants(file, regions) if lines is None or lines[0] <= m.line <= lines[1]
    ]
    original = (ROOT / file).read_text()
    verdict, base_s = _pytest(workdir, tests, 600)
    if verdict != "survived":
        raise SystemExit(f"mutate: the tests for {file} fail on the unmutated code")
    timeout_s = max(30.0, 5.0 * base_s)
    log(f"{file}: {len(mutants)} mutants, tests {' '.join(tests)} ({base_s:.1f} s unmutated)")
    results = []
    try:
        for i, (mutant, tree) in enumerate(mutants, 1):
            (workdir / file).write_text(ast.unparse(tree) + "\n")
            if file.startswith("hillmt_mj/physics/"):
                _clear_inlining_caches(workdir)
            verdict, _ = _pytest(workdir, tests, timeout_s)
            results.append((mutant, verdict))
            mark = "SURVIVED" if verdict == "survived" else verdict
            log(f"  [{i}/{len(mutants)}] {mark:8} line {mutant.line}: {mutant.before}  ->  {mutant.after}")
    finally:
        (workdir / file).write_text(original)
    return results


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("files", nargs="*", help="target files (default: all of TARGETS)")
    parser.add_argument("--list", action="store_true", help="list the mutants without running them")
    parser.add_argument(
        "--region",
        action="append",
        metavar="NAME",
        help="mutate only this function (qualname; repeatable), e.g. a law just added",
    )
    parser.add_argument(
        "--tendon",
        action="store_true",
        help="mutate issue 30's regions of modules mutated elsewhere (TENDON_REGIONS), by the tendon tests",
    )
    parser.add_argument(
        "--lines", metavar="A-B", help="mutate only lines A to B of the file (a branch just added, say)"
    )
    args = parser.parse_args(argv)
    lines = tuple(int(x) for x in args.lines.split("-")) if args.lines else None
    files = args.files or list(TARGETS)
    if args.tendon:
        files = args.files or list(TENDON_REGIONS)
        for f in files:
            TARGETS[f] = (TENDON_REGIONS[f], [*UNIT_LAW_TESTS, *TENDON_PATH_TESTS])
    unknown = [f for f in files if f not in TARGETS]
    if unknown:
        print(
            f"mutate: not a target: {', '.join(unknown)}; choose from {', '.join(TARGETS)}", file=sys.stderr
        )
        return 2
    if args.list:
        for f in files:
            for m, _ in enumerate_mutants(f, args.region):
                if lines and not lines[0] <= m.line <= lines[1]:
                    continue
                print(f"{f}:{m.line} {m.kind}: {m.before}  ->  {m.after}")
        return 0
    commit = subprocess.run(["git", "rev-parse", "--short", "HEAD"], cwd=ROOT, capture_output=True, text=True)
    print(f"mutation run on commit {commit.stdout.strip()}", flush=True)
    summary = []
    with tempfile.TemporaryDirectory(prefix="hillmt-mutate-") as tmp:
        workdir = pathlib.Path(tmp)
        _copy_tree(workdir)
        check = subprocess.run(
            [sys.executable, "-c", "import hillmt_mj; print(hillmt_mj.__file__)"],
            cwd=workdir,
            capture_output=True,
            text=True,
        )
        if not check.stdout.strip().startswith(str(workdir)):
            raise SystemExit(f"mutate: the copy is not what Python imports ({check.stdout.strip()})")
        for f in files:
            results = run_file(
                f, workdir=workdir, log=lambda s: print(s, flush=True), regions=args.region, lines=lines
            )
            killed = sum(v != "survived" for _, v in results)
            summary.append((f, killed, len(results), [m for m, v in results if v == "survived"]))
    print("\n| file | killed | mutants | score |\n|---|---|---|---|")
    for f, killed, n, _ in summary:
        print(f"| {f} | {killed} | {n} | {100.0 * killed / max(n, 1):.1f}% |")
    for f, _, _, survivors in summary:
        for m in survivors:
            print(f"survived: {f}:{m.line} {m.kind}: {m.before}  ->  {m.after}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
