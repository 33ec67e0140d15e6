"""One entry of the parameter registry: `Parameter`, and the dataclass fields that carry it.

`hillmt_mj.params` holds the registry itself (`Params`, `Muscle` and
`PARAMETERS`, their fields' entries); this module holds what an entry is,
the kinds and bounds it may take, and the named choices (the unit's law), so
that the registry's module holds only the parameters.
"""

from __future__ import annotations

import dataclasses
import math
import numbers

#: A load this many times beyond the paper's grid (above its largest value, below its
#: smallest) is warned of (`PlausibilityWarning`): 3 for 3 g is a 3 kg plate, 100x the paper's.
PLAUSIBLE_FACTOR = 10.0


def is_real(value) -> bool:
    """A finite real number, numpy scalars included (np.float32(10.0) is one); a bool is not."""
    return isinstance(value, numbers.Real) and not isinstance(value, bool) and math.isfinite(value)


def require_positive(obj, names) -> None:
    """Refuse (ValueError, naming it) any of `obj`'s fields `names` that is not a finite number > 0."""
    for name in names:
        value = getattr(obj, name)
        if not is_real(value) or not value > 0.0:
            raise ValueError(f"{name} must be a finite number > 0, got {value!r}")


class PlausibilityWarning(UserWarning):
    """A value run as given, but far from what the paper studied or the package validated.

    `Params` warns of each line once per process; `hillmt` prints it as ``hillmt: warning: ...``.
    """


#: The kinds of parameter: the paper's load, muscle and excitation timing, and
#: the extensions beyond the paper (docs/model.md), off by default.
#: "measurement" is how the metrics read a run's traces, not the model (it never changes a run).
#: "muscle_law": a unit's law and a modeller's lengths (numerics optional; off the paper's tables).
KINDS = ("load", "muscle", "excitation", "muscle_extension", "load_extension", "measurement", "muscle_law")
#: The CLI's checks on a number (Params checks the rest, e.g. phi0 < pi).
BOUNDS = ("> 0", ">= 0", "(0, 1]")


@dataclasses.dataclass(frozen=True, kw_only=True)
class Parameter:
    """One field of `Params` (and of `Muscle`, for the muscle's) as the package's lists see it.

    Every list of parameters (the CLI's options, a grid's names and switches,
    the MJCF numerics, the table columns) is derived from these entries, which
    are the fields' metadata: a new parameter is one field here.

    Attributes:
        name: the field.
        default: the field's dataclass default.
        kind: one of KINDS.
        unit: its SI unit ("1": dimensionless; "" for a switch).
        help: its `hillmt simulate` option's help, with the unit.
        numeric: its MJCF numeric's name after the "hillmt_" prefix, or None:
            beta is held by a drag element, the EMA by the out-lever numeric,
            the excitation timing by no file.
        flag: its `hillmt simulate` option, or None.
        metavar: that option's metavar; None for a switch (a bare flag).
        bound: the numbers the CLI takes, one of BOUNDS; None for a switch or a
            named choice (`choices`).
        grid: a sweep's grid file may set it (by its name).
        column: its place among the paper table's input columns, or None: an
            extension's column appears only where a sweep sets it.
        acts_with: the fields that switch it on (any one): with each at its
            default (off; a foot volume of 0) it changes no run, and the CLI
            and grid files warn where it is set.
        paper: the paper's grid values (section 2.2), or (): a value beyond
            `plausible` is warned of (`PlausibilityWarning`).
        warn_small: warn below the smallest too; not beta: a drag near zero is
            the inertial-only load of the phase map and extensions (1e-9 kg/m).
    """

    name: str
    default: float | bool | str | None
    kind: str
    unit: str
    help: str
    numeric: str | None = None
    flag: str | None = None
    metavar: str | None = None
    bound: str | None = "> 0"
    grid: bool = False
    column: int | None = None
    acts_with: tuple[str, ...] = ()
    paper: tuple[float, ...] = ()
    warn_small: bool = True

    @property
    def switch(self) -> bool:
        """True for an on/off field (a bool; a 0/1 numeric, a bare flag, TOML booleans)."""
        return isinstance(self.default, bool)

    @property
    def plausible(self) -> tuple[float, float] | None:
        """The values run without a warning, (low, high), from the paper's grid; None: any."""
        if not self.paper:
            return None
        low = min(self.paper) / PLAUSIBLE_FACTOR if self.warn_small else 0.0
        return low, max(self.paper) * PLAUSIBLE_FACTOR

    @property
    def choices(self) -> tuple[str, ...] | None:
        """A named choice's allowed names (its numeric holds the name's index), else None."""
        return CHOICES.get(self.name)


def entry(default, **metadata):
    """A dataclass field whose metadata holds its `Parameter` entry (less name and default)."""
    if isinstance(default, bool):
        metadata.setdefault("bound", None)
    return dataclasses.field(default=default, metadata={"parameter": metadata})


def law_field(default, unit: str, help: str, numeric: str, metavar: str, *, bound="> 0", acts_with=("law",)):
    """A field of the unit's law (kind "muscle_law"); None: not given.

    Its option is its numeric's name, dashed (``--tendon-slack-length``), and a grid names it as
    the field. It acts with `acts_with` (the law, by default: the De Groote law's own fields).
    """
    flag = "--" + numeric.replace("_", "-")
    return entry(
        default, kind="muscle_law", unit=unit, help=help, numeric=numeric, bound=bound, flag=flag,
        metavar=metavar, grid=True, acts_with=acts_with,
    )  # fmt: skip


def activation_field(default, unit: str, help: str, numeric: str, metavar: str, *, bound="> 0"):
    """A field of the unit's activation law (a `law_field` that acts with activation_dynamics)."""
    return law_field(default, unit, help, numeric, metavar, bound=bound, acts_with=("activation_dynamics",))


def passive_field(default, help: str, word: str, *, bound="> 0"):
    """A number (1) of MuJoCo's passive fibre curve: numeric ``passive_<word>``, acting with passive_curve."""
    return law_field(
        default, "1", help, "passive_" + word, word.upper(), bound=bound, acts_with=("passive_curve",)
    )


#: The laws (the paper's, the default; De Groote et al. 2016's, as OpenSim's DeGrooteFregly2016Muscle),
#: activation laws and passive fibre curves: a named choice's numeric holds its name's index.
LAWS = ("paper", "degroote2016")
CHOICES = {
    "law": LAWS,
    "activation_dynamics": ("paper", "degroote2016", "mujoco"),
    "passive_curve": ("degroote2016", "mujoco"),
}
