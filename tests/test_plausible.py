"""Plausibility warnings (issue 29): what runs, but far from what the paper studied or the package validated.

Every list is the registry's (`hillmt_mj.params.PARAMETERS`: `paper`,
`warn_small`, `acts_with`); the console script's one-line form of each is in
tests/test_reliability.py.
"""

from __future__ import annotations

import time
import warnings

import pytest

from hillmt_mj.model import files, numerics
from hillmt_mj.params import (
    PARAMETERS,
    PLAUSIBLE_FACTOR,
    Params,
    PlausibilityWarning,
    idle,
    implausible,
    paper_grid,
    parameters,
)
from hillmt_mj.sweeps import cluster, sweep

CHECKED = [p for p in PARAMETERS.values() if p.paper]
WITH_SWITCHES = [p for p in PARAMETERS.values() if p.acts_with]


def _warned(make) -> list[str]:
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        make()
    return [str(w.message) for w in caught if issubclass(w.category, PlausibilityWarning)]


def test_the_checked_fields_are_the_paper_s_load():
    assert [p.name for p in CHECKED] == ["mass_kg", "beta_kg_per_m", "ema"]
    assert all(p.kind == "load" and p.grid for p in CHECKED)
    grid = sweep.paper_grid_values()
    assert {p.name: sorted(p.paper) for p in CHECKED} == {name: sorted(v) for name, v in grid.items()}


@pytest.mark.parametrize("p", CHECKED, ids=lambda p: p.name)
def test_a_value_beyond_the_paper_s_grid_is_warned_of_and_one_within_is_not(p):
    low, high = p.plausible
    assert high == max(p.paper) * PLAUSIBLE_FACTOR
    assert low == (min(p.paper) / PLAUSIBLE_FACTOR if p.warn_small else 0.0)
    if high * 1.01 <= (1.0 if p.name == "ema" else float("inf")):
        (line,) = implausible(Params(**{p.name: high * 1.01}))
        assert line.startswith(f"{p.name} = ") and p.flag in line and "largest" in line
    assert implausible(Params(**{p.name: high})) == ()
    assert implausible(Params(**{p.name: max(low, min(p.paper) / PLAUSIBLE_FACTOR)})) == ()
    if p.warn_small:
        (line,) = implausible(Params(**{p.name: low * 0.99}))
        assert "least" in line
    else:  # beta -> 0: the inertial-only load of the phase map and the extensions
        assert implausible(Params(**{p.name: 1e-9})) == ()


def test_params_warns_once_per_line_and_still_builds():
    mass = 7.654321  # a value no other test uses: the warning is once per process
    first = _warned(lambda: Params(mass_kg=mass))
    assert len(first) == 1 and f"mass_kg = {mass:g} kg" in first[0] and "g is" in first[0]
    again = _warned(lambda: [Params(mass_kg=mass), Params(mass_kg=mass).replace(ema=0.05)])
    assert again == []
    assert Params(mass_kg=mass).mass_kg == mass  # a warning, never a refusal


def test_the_package_s_own_conditions_warn_of_nothing():
    from hillmt_mj.studies import phasemap
    from hillmt_mj.studies.extensions import catalog

    jobs = (
        sweep.grid_jobs(
            sweep.paper_grid_values(), sensitivity=True, stiffnesses=sweep.OTHER_STIFFNESSES_N_PER_M
        )
        + catalog.jobs()
        + phasemap.jobs(phasemap.grid_values())
    )
    assert [implausible(j.params) for j in jobs if implausible(j.params)] == []
    assert all(implausible(p) == () for p in paper_grid())


def test_each_switched_parameter_names_fields_that_can_be_off():
    assert WITH_SWITCHES, "the registry declares no switch/parameter pair"
    for p in WITH_SWITCHES:
        for name in p.acts_with:
            switch = PARAMETERS[name]
            assert name != p.name and switch.kind == p.kind, (p.name, name)
            # "off" is the default: a switch's False, a number's 0 (the foot volume), or a named
            # choice's first (the paper's law and activation dynamics).
            off = switch.switch or switch.default == 0.0 or switch.default == (switch.choices or (None,))[0]
            assert off, (p.name, name)
    assert {n for p in WITH_SWITCHES for n in p.acts_with} >= {
        p.name for p in parameters("muscle_extension", "load_extension") if p.switch
    }


@pytest.mark.parametrize("p", WITH_SWITCHES, ids=lambda p: p.name)
def test_idle_finds_a_parameter_whose_switches_are_all_off(p):
    assert idle([p.name], []) == (p,)
    for switch in p.acts_with:
        assert idle([p.name], [switch]) == ()


def _read(tmp_path, text):
    path = tmp_path / "g.toml"
    path.write_text(text)
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        values = sweep.read_grid(path)
    return values, [str(w.message) for w in caught if issubclass(w.category, PlausibilityWarning)]


LOAD = "mass_kg = [0.003]\nbeta_kg_per_m = [0.25]\nema = [0.1]\n"


def test_a_grid_leaving_out_each_load_parameter_is_warned_of(tmp_path):
    assert _read(tmp_path, "[grid]\n" + LOAD)[1] == []
    for p in parameters("load"):
        if not p.grid:
            continue
        kept = "".join(line + "\n" for line in LOAD.splitlines() if not line.startswith(p.name + " "))
        _, lines = _read(tmp_path, "[grid]\n" + kept)
        assert len(lines) == 1 and f"leaves out {p.name}" in lines[0] and f"{p.default:g}" in lines[0], lines


@pytest.mark.parametrize("p", [p for p in WITH_SWITCHES if p.grid], ids=lambda p: p.name)
def test_a_grid_setting_a_parameter_without_its_switch_is_warned_of(tmp_path, p):
    # Away from the default: a named choice's other name, a length not given (None) a length.
    value = f'"{p.choices[-1]}"' if p.choices else "[0.02]" if p.default is None else f"[{p.default * 1.1!r}]"
    _, lines = _read(tmp_path, f"[grid]\n{LOAD}{p.name} = {value}\n")
    assert len(lines) == 1 and f"{p.name} changes no run" in lines[0], lines
    switch = PARAMETERS[p.acts_with[0]]
    # On: a switch's true, a number away from 0, a named choice other than the default; and what
    # that one acts with in turn (the De Groote activation's time constants: its dynamics, its law).
    chain = [switch]
    while chain[-1].acts_with:
        chain.append(PARAMETERS[chain[-1].acts_with[0]])
    on = "".join(f"{s.name} = {_on(s)}\n" for s in chain)
    assert _read(tmp_path, f"[grid]\n{LOAD}{p.name} = {value}\n{on}")[1] == []
    # Left off in a list that also turns it on somewhere: it acts in those runs.
    if switch.switch:
        assert _read(tmp_path, f"[grid]\n{LOAD}{p.name} = {value}\n{switch.name} = [false, true]\n")[1] == []


def _on(switch) -> str:
    return "true" if switch.switch else f'"{switch.choices[-1]}"' if switch.choices else "[1e-6]"


def test_a_file_whose_native_values_contradict_its_numerics_is_refused(tmp_path):
    numerics.check_file(files.MODEL_XML)  # the package's own agrees
    text = files.MODEL_XML.read_text()
    (tmp_path / files.MUSCLE_XML.name).write_bytes(files.MUSCLE_XML.read_bytes())  # its include
    for numeric, value in (("hillmt_mass", "0.03"), ("hillmt_out_lever", "0.1")):
        start = text.index(f'<numeric name="{numeric}" data="')
        end = text.index("/>", start)
        path = tmp_path / f"{numeric}.xml"
        path.write_text(text[:start] + f'<numeric name="{numeric}" data="{value}"' + text[end:])
        with pytest.raises(files.ModelError, match=f"{path.name}.*{value}"):
            numerics.check_file(path)


def test_a_scheduler_address_is_checked_in_a_bounded_time():
    with pytest.raises(cluster.ClusterError, match="not a scheduler address"):
        cluster.probe("notanaddress")
    start = time.monotonic()
    with pytest.raises(cluster.ClusterError, match="no Dask scheduler answers"):
        cluster.probe("tcp://127.0.0.1:1", timeout_s=1.0)
    assert time.monotonic() - start < 10.0
