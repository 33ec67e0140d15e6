"""`hillmt crosscheck`: run both sides, then write the tables, the figures and CROSSCHECK.md.

The folder it writes (docs/crosscheck in the repository):

- `prescribed.csv`: one row per prescribed trajectory: the tendon force's
  largest difference over OpenSim's peak, at OpenSim's accuracy and at the
  tighter one;
- `loads.csv`: one row per paper load: each side's peak MT power,
  amplification and class, the differences, at both accuracies, and where
  OpenSim's run ended;
- `timing.csv`: the 45 loads as whole processes on each side (`timing`);
- `traces/<run>.csv`: the figured runs' traces, both sides on one time base;
- `crosscheck_<run>.png`, `crosscheck_loads.png`: the figures, drawn from
  those tables by `hillmt_mj.analysis.crosscheck`;
- CROSSCHECK.md (`report.render`, from the tables alone).
"""

from __future__ import annotations

import dataclasses
import pathlib

import pandas as pd

from hillmt_mj.analysis import crosscheck as figure
from hillmt_mj.analysis.plotting import save
from hillmt_mj.studies.crosscheck import compare, opensim_side, ours, report, timing
from hillmt_mj.studies.crosscheck.unit import TRAJECTORIES, Unit, paper_loads
from hillmt_mj.sweeps.folder import SweepFolder, read_table

PRESCRIBED_CSV = "prescribed.csv"
LOADS_CSV = "loads.csv"
TIMING_CSV = "timing.csv"
TRACES = "traces"
#: The trace columns each side contributes to a figured run's table.
TRACE_COLUMNS = ("tendon_force_N", "fiber_length_m", "mt_power_W")


@dataclasses.dataclass(frozen=True)
class Outcome:
    """What a crosscheck found: its tables, and whether it met the issue's targets."""

    prescribed: pd.DataFrame
    loads: pd.DataFrame

    @property
    def met(self) -> bool:
        return report.targets_met(self.prescribed, self.loads)


def _trace_frame(ours_samples: dict, theirs: dict) -> pd.DataFrame:
    columns = {"time_s": theirs["time_s"]}
    for side, samples in (("opensim", theirs), ("ours", ours_samples)):
        derived = dict(samples, mt_power_W=compare.mt_power_W(samples))
        for name in TRACE_COLUMNS:
            columns[f"{side}_{name}"] = derived[name]
    return pd.DataFrame(columns)


def run_prescribed(unit: Unit, *, progress=print) -> tuple[pd.DataFrame, dict]:
    """The prescribed trajectories on both sides: the table and each run's trace frame."""
    rows, frames = [], {}
    for trajectory in TRAJECTORIES:
        progress(f"crosscheck: {trajectory.name}: OpenSim, then hillmt_mj")
        theirs, end = opensim_side.run_prescribed(unit, trajectory)
        tight, tight_end = opensim_side.run_prescribed(unit, trajectory, accuracy=opensim_side.TIGHT_ACCURACY)
        mine = ours.run_prescribed(unit, trajectory)
        common_end = min(theirs["time_s"][-1], tight["time_s"][-1], mine["time_s"][-1])
        mine_w = compare.window(mine, common_end)
        theirs_w, tight_w = compare.window(theirs, common_end), compare.window(tight, common_end)
        rows.append(
            {
                "trajectory": trajectory.name,
                "opensim_end": end,
                "opensim_tight_end": tight_end,
                "window_end_s": common_end,
                "samples": len(theirs_w["time_s"]),
                "peak_force_N_opensim": float(theirs_w["tendon_force_N"].max()),
                "peak_force_N_ours": float(mine_w["tendon_force_N"].max()),
                "force_error_of_peak": compare.force_error_of_peak(mine_w, theirs_w),
                "force_error_of_peak_tight": compare.force_error_of_peak(mine_w, tight_w),
                "opensim_accuracy_effect_of_peak": compare.force_error_of_peak(theirs_w, tight_w),
            }
        )
        frames[trajectory.name] = _trace_frame(mine_w, tight_w)
    return pd.DataFrame(rows), frames


def _load_row(
    load, unit, mine: dict, explicit: dict, theirs: dict, end: str, tight: dict, tight_end: str
) -> dict:
    common_end = min(theirs["time_s"][-1], tight["time_s"][-1], mine["time_s"][-1], explicit["time_s"][-1])
    sides = {
        "opensim": compare.measures(compare.window(theirs, common_end), unit),
        "opensim_tight": compare.measures(compare.window(tight, common_end), unit),
        "ours": compare.measures(compare.window(mine, common_end), unit),
        "ours_explicit": compare.measures(compare.window(explicit, common_end), unit),
    }
    row = {
        "mass_kg": load.mass_kg,
        "beta_kg_per_m": load.beta_kg_per_m,
        "ema": load.ema,
        "opensim_end": end,
        "opensim_tight_end": tight_end,
        "window_end_s": common_end,
        "ours_whole_run_class": compare.measures(mine, unit).classification,
    }
    for side, m in sides.items():
        row[f"peak_mt_power_W_{side}"] = m.peak_mt_power_W
        row[f"amplification_{side}"] = m.amplification
        row[f"class_{side}"] = m.classification
        row[f"min_recoil_fiber_power_W_{side}"] = m.min_fiber_power_after_peak_force_W
    # Ours against OpenSim at its accuracy and the tighter one; the explicit rates against the latter.
    for suffix, mine_side, truth in (
        ("", "ours", "opensim"),
        ("_tight", "ours", "opensim_tight"),
        ("_explicit", "ours_explicit", "opensim_tight"),
    ):
        for metric in ("peak_mt_power_W", "amplification"):
            name = "peak_mt_power_error" if metric == "peak_mt_power_W" else "amplification_error"
            row[f"{name}{suffix}"] = compare.relative_error(
                getattr(sides[mine_side], metric), getattr(sides[truth], metric)
            )
    return row


def run_loads(unit: Unit, *, progress=print) -> tuple[pd.DataFrame, dict]:
    """The paper's 45 loads on both sides: the table and each run's trace frame."""
    loads = paper_loads()
    progress(
        f"crosscheck: {len(loads)} paper loads: ours at {ours.TIMESTEP_S:g} s, the {ours.LOAD_UNIT_STEP}"
        " unit step and the explicit rates"
    )
    mine_all = ours.run_loads(unit, loads)
    explicit_all = ours.run_loads(unit, loads, unit_step="explicit")
    rows, frames = [], {}
    progress(f"crosscheck: {len(loads)} paper loads: OpenSim, at two accuracies")
    for i, (load, mine, explicit) in enumerate(zip(loads, mine_all, explicit_all, strict=True)):
        theirs, end = opensim_side.run_load(unit, load)
        tight, tight_end = opensim_side.run_load(unit, load, accuracy=opensim_side.TIGHT_ACCURACY)
        rows.append(_load_row(load, unit, mine, explicit, theirs, end, tight, tight_end))
        common_end = rows[-1]["window_end_s"]
        frames[i] = _trace_frame(compare.window(mine, common_end), compare.window(tight, common_end))
    return pd.DataFrame(rows), frames


def _write_frame(folder: SweepFolder, name: str, frame: pd.DataFrame) -> pathlib.Path:
    (folder.root / TRACES).mkdir(exist_ok=True)
    return folder.write(f"{TRACES}/{name}.csv", frame.to_csv(index=False, float_format="%.10g"))


def run(out_dir, *, progress=print, with_timing: bool = True) -> Outcome:
    """Run the crosscheck into out_dir: tables, figured traces, figures and CROSSCHECK.md.

    Args:
        out_dir: the folder (created if missing).
        progress: called with one line per stage.
        with_timing: also time the 45 loads as whole processes on both sides (`timing`).
    """
    out = pathlib.Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    folder = SweepFolder(out)
    unit = Unit()
    prescribed, prescribed_frames = run_prescribed(unit, progress=progress)
    loads, load_frames = run_loads(unit, progress=progress)
    folder.write(PRESCRIBED_CSV, prescribed.to_csv(index=False, float_format="%.10g"))
    folder.write(LOADS_CSV, loads.to_csv(index=False, float_format="%.10g"))
    for name, frame in prescribed_frames.items():
        _write_frame(folder, name, frame)
    for name, index in report.figured_loads(loads).items():
        _write_frame(folder, name, load_frames[index])
    if with_timing:
        progress("crosscheck: timing the 45 loads as whole processes")
        folder.write(TIMING_CSV, timing.measure(repeats=3).to_csv(index=False, float_format="%.6g"))
    write_report(out)
    return Outcome(prescribed, loads)


def read_tables(out: pathlib.Path) -> tuple[pd.DataFrame, pd.DataFrame, pd.DataFrame | None]:
    """The folder's prescribed, loads and timing tables (timing None where it was not measured)."""
    timing_path = out / TIMING_CSV
    return (
        read_table(out / PRESCRIBED_CSV),
        read_table(out / LOADS_CSV),
        read_table(timing_path) if timing_path.is_file() else None,
    )


def figure_titles(prescribed: pd.DataFrame, loads: pd.DataFrame) -> dict[str, str]:
    """Each figured run's name (its trace table's and figure's) and title, in the figures' order."""
    titles = {name: f"prescribed MT length: {name}" for name in prescribed["trajectory"]}
    titles |= {name: report.load_title(loads.iloc[i]) for name, i in report.figured_loads(loads).items()}
    return titles


def figure_names(prescribed: pd.DataFrame, loads: pd.DataFrame) -> list[str]:
    """The figures' file names, in the report's order: each figured run's, then the loads'."""
    return [f"crosscheck_{name}.png" for name in figure_titles(prescribed, loads)] + ["crosscheck_loads.png"]


def draw_figures(out: pathlib.Path) -> list[str]:
    """The figures, from the folder's tables and traces; the paths written."""
    prescribed, loads, _ = read_tables(out)
    paths = []
    for name, title in figure_titles(prescribed, loads).items():
        frame = read_table(out / TRACES / f"{name}.csv")
        paths += save(figure.draw(frame, title=title), out / f"crosscheck_{name}.png")
    paths += save(figure.draw_loads(loads), out / "crosscheck_loads.png")
    return paths


def write_report(out: pathlib.Path) -> str:
    """Draw the figures and write CROSSCHECK.md from the folder's tables; its text."""
    drawn = draw_figures(out)
    prescribed, loads, timing_table = read_tables(out)
    text = report.render(prescribed, loads, timing_table, figures=[pathlib.Path(p).name for p in drawn])
    SweepFolder(out).write(report.REPORT, text)
    return text
