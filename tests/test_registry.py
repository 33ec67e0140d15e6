"""The parameter registry (issue 18): every list of parameters is derived from `Params`' metadata.

Each list the package keeps is walked here: the options of `hillmt simulate`
and `hillmt sweep` (from the real parser), a grid's names and switches, the
MJCF numerics in the package's model files, the table and part columns (the
committed tables' too) and the keys `hillmt simulate --json` prints. A list
that names a field the registry lacks fails, and so does one that lacks a
registry field it should hold. The checkers are tested on lists made wrong on
purpose, so that they can fail.
"""

from __future__ import annotations

import argparse
import dataclasses
import inspect
import json
import pathlib
import xml.etree.ElementTree as ET

import pytest

from hillmt_mj.cli import checks, main
from hillmt_mj.cli import options as cli_options
from hillmt_mj.cli.parser import build_parser
from hillmt_mj.model import files, numerics, pulley
from hillmt_mj.params import BOUNDS, KINDS, PARAMETERS, Muscle, Params, fields, paper_inputs, parameters
from hillmt_mj.physics import muscle
from hillmt_mj.sim.metrics import NAMES
from hillmt_mj.sweeps import parts, sweep

ROOT = pathlib.Path(__file__).resolve().parents[1]

#: Options that set no parameter, by destination.
SIMULATE_OTHERS = {"help", "engine", "model", "dt", "json", "trace", "plot"}
SWEEP_OTHERS = {
    "help",
    "grid",
    "sensitivity",
    "engine",
    "model",
    "dt",
    "jobs",
    "workers",
    "scheduler",
    "resume",
    "overwrite",
    "yes",
    "batch_size",
    "out",
    "no_progress",
}
#: Numerics of a unit's file that hold no Params field (the out-lever R: EMA = r / R).
NUMERIC_OTHERS = {files.OUT_LEVER, files.MT_REST_LENGTH}
#: The run's energy balance, which `hillmt simulate` prints after the metrics and a table holds.
ENERGY = "energy_residual_1"
#: What `hillmt simulate --json` prints besides parameters and metrics.
JSON_OTHERS = {"virtual_mass_kg", "engine", "timestep_s"}

#: `hillmt simulate`'s options in help order, and its --json inputs (an
#: extension on) in print order: pinned, since scripts read both.
SIMULATE_FLAGS = (
    "--mass --beta --ema --stiffness --f-max --v-max --onset --duration --t-end --force-length"
    " --shortening-deactivation --optimal-length --fl-shape --start-length-ratio --deactivation-coefficient"
    " --law --optimal-fiber-length --tendon-slack-length --mt-length-at-rest --tendon-strain-at-f-max"
    " --passive-strain-at-f-max --passive-curve --passive-lmax --passive-fpmax --pennation-at-optimal"
    " --fiber-damping --min-activation --activation-dynamics"
    " --activation-time-constant --deactivation-time-constant --activation-smoothing-width"
    " --dynamic-ema --origin-distance --insertion-angle --added-mass-coefficient --fluid-density"
    " --foot-volume --sample-interval-s"
).split()
JSON_INPUTS = (
    "mass_kg beta_kg_per_m ema stiffness_N_per_m f_max_N v_max_m_per_s onset_s duration_s t_end_s"
    " dynamic_ema origin_distance_m insertion_angle_rad added_mass_coefficient fluid_density_kg_per_m3"
    " foot_volume_m3 virtual_mass_kg force_length shortening_deactivation optimal_length_m fl_shape"
    " start_length_ratio deactivation_coefficient sample_interval_s engine timestep_s"
).split()

#: A value away from its default for each extension (one valid condition with all of them).
EXTENSION_VALUES = {
    "force_length": True,
    "optimal_length_m": 0.03,
    "fl_shape": 0.5,
    "start_length_ratio": 1.1,
    "shortening_deactivation": True,
    "deactivation_coefficient": 2.0,
    "dynamic_ema": True,
    "origin_distance_m": 0.02,
    "insertion_angle_rad": 2.0,
    "added_mass_coefficient": 0.5,
    "fluid_density_kg_per_m3": 1100.0,
    "foot_volume_m3": 1e-6,
    "sample_interval_s": 0.01,
}
#: A value away from its default for each field of the unit's law (one valid De Groote condition).
LAW_VALUES = {
    "law": "degroote2016",
    "optimal_fiber_length_m": 0.02,
    "tendon_slack_length_m": 0.1633,
    "mt_length_at_rest_m": 0.184,
    "tendon_strain_at_f_max": 0.04,
    "passive_strain_at_f_max": 0.5,
    "passive_curve": "mujoco",
    "passive_lmax": 1.7,
    "passive_fpmax": 1.2,
    "pennation_at_optimal_rad": 0.1,
    "fiber_damping": 0.01,
    "min_activation": 0.02,
    "activation_dynamics": "degroote2016",
    "activation_time_constant_s": 0.02,
    "deactivation_time_constant_s": 0.05,
    "activation_smoothing_width": 0.2,
}


# -- the checkers ------------------------------------------------------------


def _problems(listed, expected, what: str) -> list[str]:
    """What a list of fields gets wrong against the registry's `expected`, in order."""
    listed, expected = list(listed), list(expected)
    out = [f"{what} names {n!r}, which the registry lacks" for n in listed if n not in PARAMETERS]
    out += [f"{what} lacks the registry's {n!r}" for n in expected if n not in listed]
    out += [f"{what} names {n!r} twice" for n in sorted(set(listed)) if listed.count(n) > 1]
    if not out and listed != expected:
        out.append(f"{what} is in the order {listed}, not {expected}")
    return out


def _subparser(parser: argparse.ArgumentParser, command: str) -> argparse.ArgumentParser:
    sub = next(a for a in parser._actions if isinstance(a, argparse._SubParsersAction))
    return sub.choices[command]


def _option_problems(parser: argparse.ArgumentParser, others: set[str]) -> list[str]:
    """Options that set a field the registry lacks, or set a registry field under another flag."""
    out = []
    for action in parser._actions:
        if action.dest in others:
            continue
        p = PARAMETERS.get(action.dest)
        if p is None:
            out.append(f"option {action.option_strings} sets {action.dest!r}, which the registry lacks")
        elif action.option_strings != [p.flag]:
            out.append(f"option {action.option_strings} sets {p.name!r}, whose flag is {p.flag!r}")
    return out


def _parameter_options(parser: argparse.ArgumentParser) -> list[argparse.Action]:
    return [a for a in parser._actions if a.dest in PARAMETERS]


def _default_problems(parser: argparse.ArgumentParser, *, unset=frozenset()) -> list[str]:
    """Options whose default or help drifts from Params' default.

    unset: the options whose default is None instead, though their help names Params' (a grid
    command's law options: one not given is the grid file's, else Params' default).
    """
    default = Params()
    out = []
    for action in _parameter_options(parser):
        p, value = PARAMETERS[action.dest], getattr(default, action.dest)
        expected = None if action.dest in unset else value
        if p.kind == "load":  # a run names its load: required, no default
            if not action.required or action.default is not None:
                out.append(f"{action.option_strings[0]} should be required, without a default")
        elif action.default != expected or type(action.default) is not type(expected):
            out.append(f"{action.option_strings[0]} defaults to {action.default!r}, not {expected!r}")
        elif not p.switch and not (action.help or "").endswith(_default_text(value)):
            out.append(f"{action.option_strings[0]}'s help {action.help!r} lacks the default {value!r}")
    return out


def _default_text(value) -> str:
    """How an option's help ends: its default, a named choice by its name, a length not given so."""
    if value is None:
        return "; not given by default"
    return f"; default {value}" if isinstance(value, str) else f"; default {value:g}"


def _numerics_in(xml_text: str) -> dict[str, float]:
    """A model file's unit numerics (name after the prefix -> first value), drag elements left out."""
    out = {}
    for element in ET.fromstring(xml_text).iter("numeric"):
        name = element.get("name")
        if name.startswith(files.PREFIX) and not name.startswith(files.DRAG_MARK):
            out[name.removeprefix(files.PREFIX)] = float(element.get("data").split()[0])
    return out


def _numeric_problems(found: dict[str, float]) -> list[str]:
    """Numerics the registry lacks, registry numerics missing, and file values away from Params'."""
    by_numeric = {p.numeric: p for p in parameters() if p.numeric is not None}
    out = [
        f"numeric {files.PREFIX}{n} is no registry field's"
        for n in found
        if n not in by_numeric and n not in NUMERIC_OTHERS
    ]
    # A law numeric may be left out (the paper law, no lengths given): the files hold none.
    out += [
        f"the files lack {files.PREFIX}{n}, the numeric of {p.name!r}"
        for n, p in by_numeric.items()
        if n not in found and p.kind != "muscle_law"
    ]
    out += [
        f"the files hold {files.PREFIX}{n}, a law numeric"
        for n, p in by_numeric.items()
        if n in found and p.kind == "muscle_law"
    ]
    out += [
        f"{files.PREFIX}{n} = {found[n]!r} in the file, but Params' {p.name} = {p.default!r}"
        for n, p in by_numeric.items()
        if n in found and found[n] != float(p.default)
    ]
    return out


def _input_segment(columns) -> list[str]:
    """A table's parameter columns: those between base_run and engine."""
    columns = list(columns)
    return columns[columns.index("base_run") + 1 : columns.index("engine")]


# -- the registry itself -----------------------------------------------------


def test_the_registry_is_every_params_field_and_its_default():
    assert list(PARAMETERS) == [f.name for f in dataclasses.fields(Params)]
    default = Params()
    for p in PARAMETERS.values():
        assert p.kind in KINDS, p
        assert p.default == getattr(default, p.name) and type(p.default) is type(getattr(default, p.name))
        assert (p.bound is None) if (p.switch or p.choices) else (p.bound in BOUNDS), p
        assert p.choices is None or p.default in p.choices, p
        assert p.unit or p.switch, f"{p.name} has no unit"
        assert (p.flag is None) == (p.metavar is None) or p.switch, p
    # Muscle's fields carry the same entries as Params' (Params copies them).
    for f in dataclasses.fields(Muscle):
        assert f.metadata == Params.__dataclass_fields__[f.name].metadata
        assert f.default == PARAMETERS[f.name].default
    assert fields("muscle", "muscle_extension", "muscle_law") == tuple(
        f.name for f in dataclasses.fields(Muscle)
    )
    # The law's fields: an option named after the numeric (`--law`, `--tendon-slack-length`), a grid name.
    assert all(p.flag == "--" + p.numeric.replace("_", "-") and p.grid for p in parameters("muscle_law"))
    assert set(LAW_VALUES) == set(fields("muscle_law"))
    for attribute in ("flag", "numeric", "column"):
        taken = [getattr(p, attribute) for p in PARAMETERS.values() if getattr(p, attribute) is not None]
        assert len(taken) == len(set(taken)), f"two fields share a {attribute}"
    assert sorted(p.column for p in PARAMETERS.values() if p.column is not None) == list(
        range(len(paper_inputs()))
    )
    with pytest.raises(ValueError, match="unknown parameter kinds"):
        parameters("musle")


# -- the command line ----------------------------------------------------------


def test_simulate_s_options_are_the_registry_s_flags():
    sim = _subparser(build_parser(), "simulate")
    assert _option_problems(sim, SIMULATE_OTHERS) == []
    expected = [p.name for p in parameters() if p.flag is not None]
    assert _problems(sorted(a.dest for a in _parameter_options(sim)), sorted(expected), "simulate") == []
    assert [a.option_strings[0] for a in _parameter_options(sim)] == SIMULATE_FLAGS


def test_sweep_s_options_set_no_parameter_outside_the_registry():
    assert _option_problems(_subparser(build_parser(), "sweep"), SWEEP_OTHERS) == []


@pytest.mark.parametrize("command", ["simulate", "sweep", "check"])
def test_the_law_s_options_are_the_registry_s_on_each_command(command):
    sub = _subparser(build_parser(), command)
    laws = [a.dest for a in _parameter_options(sub) if PARAMETERS[a.dest].kind == "muscle_law"]
    assert _problems(laws, fields("muscle_law"), command) == []
    # On a grid's command, a law option not given is None: `--law paper` is told from no --law.
    assert _default_problems(sub, unset=set(laws) if command != "simulate" else set()) == []
    assert _option_problems(sub, {a.dest for a in sub._actions if a.dest not in PARAMETERS}) == []


def test_every_cli_default_is_params_default():
    parser = build_parser()
    assert _default_problems(_subparser(parser, "simulate")) == []
    # The options alone give Params(): no default of the CLI's own.
    args = parser.parse_args(["simulate", "--mass", "0.003", "--beta", "0.25", "--ema", "0.1"])
    assert checks.params_of(args) == Params()
    assert checks.extension_inputs(Params()) == {}


def test_the_cli_checkers_catch_a_stray_option_and_a_drifted_default():
    bad = argparse.ArgumentParser()
    bad.add_argument("--stiffness", dest="stiffness_N_per_m", type=float, default=1e3, help="k; default 1e3")
    bad.add_argument("--f-max", dest="f_max_N", type=float, default=10.0, help="F_max (N)")
    bad.add_argument("--pennation", dest="pennation_rad", type=float, default=0.0)
    bad.add_argument("--vmax", dest="v_max_m_per_s", type=float, default=0.18)
    problems = _option_problems(bad, {"help"})
    assert any("'pennation_rad', which the registry lacks" in s for s in problems)
    assert any("'--v-max'" in s for s in problems)
    drift = _default_problems(bad)
    assert any("--stiffness defaults to 1000.0" in s for s in drift)
    assert any("--f-max's help" in s for s in drift)


# -- grids ---------------------------------------------------------------------


def test_grid_names_and_switches_are_the_registry_s():
    grid = sorted(p.name for p in parameters() if p.grid)
    assert _problems(sorted(sweep.GRID_PARAMETERS + sweep.OPTIONAL_PARAMETERS), grid, "the grid names") == []
    # The product runs in the paper table's order, then the extensions in Params'.
    assert sweep.GRID_PARAMETERS == tuple(f for f in paper_inputs() if PARAMETERS[f].grid)
    assert sweep.EXTENSION_PARAMETERS == fields("muscle_extension", "load_extension")
    assert sweep.OPTIONAL_PARAMETERS == fields(
        "muscle_extension", "muscle_law", "load_extension", "measurement"
    )
    assert sweep.LAW_PARAMETERS == fields("muscle_law")
    switches = [p.name for p in parameters() if p.grid and p.switch]
    assert _problems(sweep._SWITCHES, switches, "_SWITCHES") == []


def test_a_grid_file_takes_every_registry_grid_name(tmp_path):
    lines = ["[grid]"]
    given = {}  # a length not given (None) has no TOML: a value of its own
    for p in parameters():
        if p.grid:
            value = given.setdefault(p.name, LAW_VALUES[p.name]) if p.default is None else p.default
            value = str(value).lower() if p.switch else f"[{value!r}]"
            lines.append(f"{p.name} = {value}")
    path = tmp_path / "all.toml"
    path.write_text("\n".join(lines) + "\n")
    values = sweep.read_grid(path)
    assert _problems(values, [p.name for p in parameters() if p.grid], "read_grid") == []
    (job,) = sweep.grid_jobs(values)
    assert job.params == Params(**given)
    # The law's names: a name or a list of names, one of its choices.
    path.write_text(
        '[grid]\nlaw = "degroote2016"\noptimal_fiber_length_m = [0.02]\ntendon_slack_length_m = [0.1633]\n'
    )
    assert sweep.read_grid(path)["law"] == ["degroote2016"]
    path.write_text("[grid]\nlaw = ['paper', 'degrote']\n")
    with pytest.raises(sweep.GridError, match="law is one of 'paper', 'degroote2016', or a list of them"):
        sweep.read_grid(path)
    path.write_text("[grid]\npennation_rad = [0.1]\n")
    with pytest.raises(sweep.GridError, match="unknown parameter 'pennation_rad'"):
        sweep.read_grid(path)


# -- the MJCF numerics -----------------------------------------------------------


def test_the_model_files_numerics_are_the_registry_s():
    found = _numerics_in(files.MODEL_XML.read_text()) | _numerics_in(files.MUSCLE_XML.read_text())
    assert _numeric_problems(found) == []
    maps = files.MUSCLE_NUMERICS | files.LOAD_NUMERICS | files.EXTENSION_NUMERICS | files.LAW_NUMERICS
    maps[files.DYNAMIC_EMA] = "dynamic_ema"
    assert maps == {p.numeric: p.name for p in parameters() if p.numeric is not None}


def test_the_numerics_checker_catches_a_stray_a_missing_and_a_drifted_numeric():
    found = _numerics_in(files.MODEL_XML.read_text()) | _numerics_in(files.MUSCLE_XML.read_text())
    del found["fl_shape"]
    found["pennation"] = 0.0
    found["stiffness"] = 1000.0
    problems = _numeric_problems(found)
    assert any("hillmt_pennation is no registry field's" in s for s in problems)
    assert any("lack hillmt_fl_shape" in s for s in problems)
    assert any("hillmt_stiffness = 1000.0" in s for s in problems)


def _same(read: Params, expected: Params) -> bool:
    """Equal, but for the EMA, which reads back as r / R to rounding."""
    return read.ema == pytest.approx(expected.ema, rel=1e-12) and read.replace(ema=expected.ema) == expected


def test_one_reader_reads_a_spec_and_its_model_alike():
    assert _same(numerics.read_params(pulley.build_model()), Params())
    assert _same(numerics.params_from_spec(files.load_spec()), Params())
    # The sample interval is how the metrics read a run, so no model file holds it.
    model_values = {k: v for k, v in EXTENSION_VALUES.items() if k not in fields("measurement")}
    condition = Params(mass_kg=0.03, beta_kg_per_m=2.5, ema=0.05, f_max_N=12.0, **model_values)
    spec = files.load_spec()
    numerics.apply_params(spec, condition)
    assert _same(numerics.params_from_spec(spec), condition)
    assert _same(numerics.read_params(spec.compile()), condition)
    assert numerics.read_muscle(spec.compile()) == condition.muscle


@pytest.mark.parametrize(
    ("name", "value", "message"),
    [("f_max", None, "no numeric 'hillmt_f_max'"), ("force_length", 0.5, "is a switch and must be 0 or 1")],
)
def test_a_spec_and_its_model_refuse_a_bad_numeric_alike(name, value, message):
    spec = files.load_spec()
    if value is None:
        spec.delete(spec.numeric(files.PREFIX + name))
    else:
        spec.numeric(files.PREFIX + name).data = [value]
    model = spec.compile()
    with pytest.raises(files.ModelError, match=message):
        numerics.params_from_spec(spec)
    with pytest.raises(files.ModelError, match=message):
        numerics.read_params(model)


# -- table and part columns --------------------------------------------------------


def test_table_and_part_columns_are_the_registry_s():
    placed = sorted((p for p in parameters() if p.column is not None), key=lambda p: p.column)
    inputs = [p.name for p in placed]
    assert _problems(sweep.INPUT_COLUMNS, inputs, "INPUT_COLUMNS") == []
    assert _problems(_input_segment(sweep.COLUMNS), inputs, "COLUMNS") == []
    kinds = ("muscle_extension", "muscle_law", "load_extension", "measurement")
    extensions = [p.name for p in parameters(*kinds) if p.grid]
    assert _problems(_input_segment(parts.PART_COLUMNS), inputs + extensions, "PART_COLUMNS") == []
    # The paper law's extensions and the De Groote law exclude each other: a job of each.
    jobs = [
        sweep.Job(0, "grid", 0, Params(**EXTENSION_VALUES)),
        sweep.Job(1, "grid", 1, Params(**LAW_VALUES)),
    ]
    assert _problems(sweep.extension_columns(jobs), extensions, "extension_columns") == []
    assert _problems(_input_segment(sweep.columns(jobs)), inputs + extensions, "columns") == []
    assert sweep.extension_columns([sweep.Job(0, "grid", 0, Params())]) == ()
    assert muscle.EXTENSION_FIELDS == fields("muscle_extension") + ("f_max_N",)
    keyword_only = [
        n for n, a in inspect.signature(muscle.capacity_scale).parameters.items() if a.kind is a.KEYWORD_ONLY
    ]
    assert _problems(keyword_only, muscle.EXTENSION_FIELDS, "capacity_scale's arguments") == []


@pytest.mark.parametrize(
    "table", sorted(str(p.relative_to(ROOT)) for p in (ROOT / "docs").rglob("sweep_*.csv")), ids=str
)
def test_the_committed_tables_columns_are_the_registry_s(table):
    header = (ROOT / table).open().readline().strip().split(",")
    segment = _input_segment(header)
    extra = [c for c in segment if c not in sweep.INPUT_COLUMNS]
    expected = list(sweep.INPUT_COLUMNS) + [c for c in sweep.OPTIONAL_PARAMETERS if c in extra]
    assert _problems(segment, expected, table) == []


def test_the_list_checker_catches_a_stray_a_missing_and_a_moved_field():
    good = list(sweep.INPUT_COLUMNS)
    assert _problems(good, good, "list") == []
    assert _problems(good[:-1], good, "list") == ["list lacks the registry's 't_end_s'"]
    assert _problems([*good, "pennation_rad"], good, "list") == [
        "list names 'pennation_rad', which the registry lacks"
    ]
    assert "in the order" in _problems(good[::-1], good, "list")[0]
    assert "twice" in _problems([*good, good[0]], good, "list")[0]


# -- simulate --json -----------------------------------------------------------------


def test_simulate_json_keys_are_the_registry_s(capsys):
    base = ["simulate", "--mass", "0.003", "--beta", "0.25", "--ema", "0.1", "--engine", "reference"]
    times = ["--onset", "0.01", "--duration", "0.01", "--t-end", "0.03", "--dt", "1e-3", "--json"]
    assert main([*base, *times, "--force-length", "--sample-interval-s", "0.01"]) == 0
    keys = list(json.loads(capsys.readouterr().out))
    inputs = [k for k in keys if k not in (*NAMES, ENERGY, *sweep.END_COLUMNS)]
    # The metrics, the run's energy balance, and (force-length on) where the run ended.
    assert keys[len(inputs) :] == [*NAMES, ENERGY, *sweep.END_COLUMNS]
    assert inputs == JSON_INPUTS
    listed = [k for k in inputs if k not in JSON_OTHERS]
    # The law's fields are printed where the law is not the paper's (below).
    flagged = sorted(p.name for p in parameters() if p.flag is not None and p.kind != "muscle_law")
    assert _problems(sorted(listed), flagged, "--json") == []
    lengths = ["--optimal-fiber-length", "0.02", "--tendon-slack-length", "0.1633"]
    assert main([*base, *times, "--law", "degroote2016", *lengths]) == 0
    printed = json.loads(capsys.readouterr().out)
    law_keys = [k for k in printed if k in fields("muscle_law")]
    assert law_keys == list(fields("muscle_law")) and printed["law"] == "degroote2016"
    assert printed["optimal_fiber_length_m"] == 0.02 and printed["mt_length_at_rest_m"] is None
    # A paper run prints no muscle extension.
    assert main([*base, *times]) == 0
    paper = list(json.loads(capsys.readouterr().out))
    assert [k for k in paper if k in fields("muscle_extension", "measurement") + sweep.END_COLUMNS] == []
    assert cli_options.EXTENSION_DESTS == {f: f for f in JSON_INPUTS if f in fields("muscle_extension")}
