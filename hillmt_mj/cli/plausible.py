"""The command line's warnings: input that runs, but far from what was validated; one line each.

Each is a `PlausibilityWarning`, which `hillmt` prints as ``hillmt: warning: ...``
on stderr (`hillmt_mj.cli.main`); none refuses the work. A load far outside the
paper's grid is `Params`' own warning (`hillmt_mj.params.implausible`), and a
grid file's are `sweeps.sweep.read_grid`'s.
"""

from __future__ import annotations

import warnings

from hillmt_mj.params import PARAMETERS, PlausibilityWarning, idle


def warn(line: str) -> None:
    """Warn of `line` as a PlausibilityWarning: one line on stderr under `hillmt`."""
    warnings.warn(line, PlausibilityWarning, stacklevel=2)


def step_warning(dt: float, engine: str = "mujoco") -> str | None:
    """The line to warn of where MuJoCo's step `dt` (s) lies above the validated range, else None.

    The reference's --dt is only its sample interval: nothing to warn of.
    """
    from hillmt_mj.control.callback import VALIDATED_MAX_TIMESTEP_S

    if engine != "mujoco" or dt <= VALIDATED_MAX_TIMESTEP_S:
        return None
    return (
        f"--dt {dt:g} s is above the validated range (<= {VALIDATED_MAX_TIMESTEP_S:g} s with RK4,"
        " docs/reuse.md): expect errors beyond the 0.5% tolerance against the reference; it runs as given"
    )


def warn_step(dt: float, engine: str = "mujoco") -> None:
    """Warn where MuJoCo's step `dt` (s) lies above the validated range (`step_warning`)."""
    line = step_warning(dt, engine)
    if line:
        warn(line)


def warn_idle_options(args, options) -> None:
    """Warn of each option set away from its default whose switch (`Parameter.acts_with`) is off.

    Args:
        args: the parsed command line; each option's destination is its field.
        options: the registry's entries of the command's options.
    """
    changed = [p.name for p in options if getattr(args, p.name) != p.default]
    for p in idle(changed, changed):
        switches = " or ".join(PARAMETERS[s].flag for s in p.acts_with)
        value = shown(getattr(args, p.name))
        warn(f"{p.flag} {value} changes nothing without {switches}: run as if not given")


def shown(value) -> str:
    """An option's value as a warning shows it: a named choice as it is, a number by :g."""
    return value if isinstance(value, str) else f"{value:g}"


def unstable(dt: float, reason) -> str:
    """The one line a run that went unstable at MuJoCo step `dt` (s) fails with: why, and what to do."""
    from hillmt_mj.control.callback import VALIDATED_MAX_TIMESTEP_S

    return (
        f"the run went unstable at --dt {dt:g} s ({str(reason).rstrip('.')}): use a smaller --dt"
        f" (validated: <= {VALIDATED_MAX_TIMESTEP_S:g} s with RK4)"
    )
