"""`hillmt bench`: the speed figures."""

from __future__ import annotations

import json

from hillmt_mj.cli.options import UsageError


def cmd_bench(args) -> int:
    from hillmt_mj.studies.bench import bench, processes

    if args.scale is not None:
        try:
            processes.scale_grid(args.scale)
            processes.scale_grid(args.scale_base)
        except ValueError as err:
            raise UsageError(str(err)) from None
        if not args.scale_limit > 0.0:
            raise UsageError(f"--scale-limit must be a positive number of seconds, got {args.scale_limit!r}")
        scaled = processes.scale(args.scale, base=args.scale_base, limit_s=args.scale_limit)
        result = {"machine": bench.machine(), "scale": scaled}
        print(json.dumps(result, indent=2) if args.json else bench.format_scale(result["scale"]))
        return 0
    result = bench.run_all(quick=args.quick, progress=not args.no_progress)
    print(json.dumps(result, indent=2) if args.json else bench.format_text(result))
    return 0
