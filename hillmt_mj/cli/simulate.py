"""`hillmt simulate`: one condition, its summary metrics and energy balance, traces and plot."""

from __future__ import annotations

import json

from hillmt_mj.cli import plausible
from hillmt_mj.cli.checks import (
    check_engine,
    check_model,
    check_plot,
    check_writable,
    extension_inputs,
    params_of,
    timestep_of,
)
from hillmt_mj.cli.options import CONDITION_OPTIONS, LOAD_EXTENSION_OPTIONS


def cmd_simulate(args) -> int:
    check_engine(args.engine)
    params = params_of(args)
    dt = timestep_of(args, params)
    model_path = check_model(args.model)
    check_writable("--trace", args.trace)
    check_plot("--plot", args.plot)

    from hillmt_mj.sim import energy, resolution
    from hillmt_mj.sim.mjstep import SimulationError, counted_warnings
    from hillmt_mj.sim.runs import run
    from hillmt_mj.sweeps import sweep

    # Warned of after the run, in place of the Controller's notice: a run the step makes
    # unstable fails with one line that says so.
    step = plausible.step_warning(dt, args.engine)
    try:
        with counted_warnings() as raw:
            result = run(
                params, engine_name=args.engine, timestep_s=dt, model_path=model_path, warn=step is None
            )
    except SimulationError as err:
        raise RuntimeError(plausible.unstable(dt, f"MuJoCo: {raw[0]}" if raw else err)) from None
    # The run checks itself: its energy books must close (`sim.energy`), or it failed.
    residual = energy.residual_1(result.trace)
    if energy.problem(residual):
        raise RuntimeError(energy.problem(residual))
    # Then the engine's run again at half the step: a step that does not resolve it fails, never a
    # confident wrong answer (`sim.resolution`).
    change = None
    if args.engine == "mujoco":
        try:
            change = resolution.step_change_1(
                result, params, timestep_s=dt, engine_name=args.engine, model_path=model_path, warn=False
            )
        except SimulationError as err:
            raise RuntimeError(plausible.unstable(dt / 2, err)) from None
        reason = resolution.unresolved(change, dt)
        if reason:
            raise RuntimeError(reason)
    for line in ([step] if step else []) + [f"MuJoCo: {m}" for m in raw]:
        plausible.warn(line)
    metrics = result.metrics.as_dict() | {energy.ENERGY: residual}
    inputs = {
        # The condition's options, then the load extensions' (the muscle's only where set).
        **{p.name: getattr(params, p.name) for p in CONDITION_OPTIONS + LOAD_EXTENSION_OPTIONS},
        "virtual_mass_kg": params.virtual_mass_kg,
        **extension_inputs(params),
        "engine": args.engine,
        "timestep_s": dt,
        **({} if change is None else {"step_change_1": change}),
    }
    if params.force_length:
        # Where the run ended (at t_end or the CE's minimum length), as a sweep's table records it.
        metrics |= {name: getattr(result.trace, name) for name in sweep.END_COLUMNS}
    if args.json:
        print(json.dumps({**inputs, **metrics}, allow_nan=False))
    else:
        for name, value in {**inputs, **metrics}.items():
            print(f"{name:24s} {value:.6g}" if isinstance(value, float) else f"{name:24s} {value}")
    if args.trace:
        result.trace.to_frame().to_csv(args.trace, index=False, float_format="%.10g")
    if args.plot:
        from hillmt_mj.analysis import plotting
        from hillmt_mj.sim.metrics import ce_power_limit_W

        limit_W = ce_power_limit_W(params)
        title = (
            f"{args.engine}: m = {params.mass_kg * 1e3:g} g, beta = {params.beta_kg_per_m:g} kg/m,"
            f" EMA = {params.ema:g}"
        )
        plotting.save(
            plotting.trace_panels(result.trace.to_frame(), title=title, power_limit_W=limit_W), args.plot
        )
    return 0
