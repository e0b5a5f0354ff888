"""Command line: `python -m sphcore run PARAMS --until T --out DIR` and friends.

Exit codes: 0 done, 2 bad input (parameters, restart file), 3 the simulation failed
(non-finite values, ...; the last good restart file is kept), 143/130 stopped by SIGTERM/SIGINT
after writing a restart file.
"""
from __future__ import annotations

import argparse
import os
import sys

from . import config as config_mod
from . import io


def _log(msg):
    print(msg, file=sys.stderr, flush=True)


def cmd_run(args) -> int:
    from .simulation import Simulation, SimulationError   # numba compile only when running

    try:
        cfg = config_mod.load_config(args.params)
        if args.until is not None and not args.until > 0:
            raise config_mod.ConfigError(f"--until: must be > 0, got {args.until}")
        if args.restart and args.init_from:
            raise config_mod.ConfigError("--restart and --init-from exclude each other")
        os.makedirs(args.out, exist_ok=True)
        start_ds = None
        if args.restart:
            start_ds = io.read_verified(args.restart)
            sim = Simulation.from_dataset(start_ds, cfg, log=_log)
            _log(f"restarting from {args.restart} at step {sim.step_count}")
        elif args.resume and (found := io.newest_good_checkpoint(args.out, log=_log)):
            path, start_ds = found
            sim = Simulation.from_dataset(start_ds, cfg, log=_log)
            _log(f"resuming from {path} at step {sim.step_count}")
        elif args.init_from:
            sim = Simulation.init_from(io.read_verified(args.init_from), cfg, log=_log)
            _log(f"new run from the state in {args.init_from}")
        else:
            sim = Simulation.from_config(cfg, log=_log)
            _log(f"new run {cfg['name']}: {sim.gas.n} particles, {sim.params.n_planets} planets")
    except (config_mod.ConfigError, io.CheckpointError) as exc:
        _log(f"error: {exc}")
        return 2
    try:
        path = sim.run(args.until, args.out, keep=args.keep)
    except SimulationError as exc:
        _log(f"simulation failed: {exc}")
        good = io.list_checkpoints(args.out)
        _log(f"last restart file kept: {good[-1] if good else 'none'}")
        return 3
    except KeyboardInterrupt as exc:
        return 143 if str(exc) == "SIGTERM" else 130
    c = sim.counters
    _log(f"done: {path} (the run took {c.cpu_seconds / 3600:.3g} CPU h, {c.wall_seconds / 3600:.3g} h wall, "
         "summed over its attempts)")
    return 0


def cmd_params(args) -> int:
    print(config_mod.describe_defaults())
    return 0


def cmd_check(args) -> int:
    try:
        config_mod.load_config(args.params)
    except config_mod.ConfigError as exc:
        _log(f"error: {exc}")
        return 2
    print(f"{args.params}: ok")
    return 0


def build_parser():
    parser = argparse.ArgumentParser(prog="python -m sphcore", description=__doc__.splitlines()[0])
    sub = parser.add_subparsers(dest="command", required=True)
    run = sub.add_parser("run", help="run (or continue) one simulation")
    run.add_argument("params", help="YAML parameter file")
    run.add_argument("--until", type=float, required=True, help="end time, in output.time_unit of the parameters")
    run.add_argument("--out", required=True, help="folder of the restart files")
    run.add_argument("--restart", help="continue exactly from this restart file")
    run.add_argument("--resume", action="store_true",
                     help="continue from the newest intact restart file in --out, if there is one")
    run.add_argument("--init-from", help="start a new run (t = 0) from the state in this restart file")
    run.add_argument("--keep", type=int, default=3, help="restart files kept in --out (default 3)")
    run.set_defaults(func=cmd_run)
    params = sub.add_parser("params", help="print the parameter fields, defaults and units")
    params.set_defaults(func=cmd_params)
    check = sub.add_parser("check", help="validate a parameter file")
    check.add_argument("params")
    check.set_defaults(func=cmd_check)
    return parser


def main(argv=None) -> int:
    args = build_parser().parse_args(argv)
    return args.func(args)


if __name__ == "__main__":
    sys.exit(main())
