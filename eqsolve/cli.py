"""The ``samara`` command.

Sub-commands::

    samara describe [SEED] [--set FIELD=VALUE ...] [--json]
    samara solve    [SEED] [--json] [--set FIELD=VALUE ...] [--physics NAME] [--thorough]
                    [--code auto|compiled|uncompiled]
    samara simulate [SEED] --duration T [--height H] [--wind U] [--release ...] --out DIR
    samara verify   [SEED] [--out DIR] [--duration T]
    samara continue [SEED] --param NAME --from A --to B --out DIR
    samara boundary [SEED] [--params P1 P2] [--bruteforce] --out DIR
    samara optimise [SEED] --vary FIELD ... [--constraint 'stability_margin>=2'] --out DIR
    samara cycle    [SEED] [--param P --from A --to B] --out DIR
    samara fit      [SEED] (--steady FILE.yaml | --trajectory FILE.csv) --vary FIELD ... --out DIR

SEED is a YAML seed file or the name of a bundled seed (default ``mahogany_reference``).
Exit codes: 0 success, 1 a solver did not converge, 2 bad input (a one-line error, no traceback),
70 an internal error (a bug: the message says where it was raised), 130 interrupted (Ctrl-C;
nothing is written).  Every numeric option is checked before any work
starts (:mod:`eqsolve._options`), and so is ``--out`` (:mod:`eqsolve._io`: samara only replaces
folders it wrote, unless ``--force``).  Set ``SAMARA_TRACEBACK=1`` to see the traceback of an
internal error beside its one-line summary, ``SAMARA_DEBUG=1`` the debug log records of the
library's fallbacks.  ``samara --version`` prints the versions.
"""

from __future__ import annotations

import argparse
import contextlib
import json
import logging
import os
import sys

from dynamics.safe_io import InputFileError
from dynamics.seed import SeedError

from . import _options as opt
from ._cli_base import InputError, Parser, add_seed_args, inputs_of, seed_from_args  # noqa: F401
from .errors import InvalidInput
from ._io import OutputDirError, check_output_dir, clean_leftovers, forced_output
from ._progress import Steps, plural
from .versions import versions
from dynamics.physics import PHYSICS_HELP


# the shared pieces live in _cli_base (the command modules import them from there, not from here);
# these names stay importable from eqsolve.cli
_Parser = Parser
_seed_from_args = seed_from_args
_inputs = inputs_of
_add_seed_args = add_seed_args


def cmd_describe(args) -> int:
    from .describe import describe_seed, format_description

    seed = _seed_from_args(args)
    d = describe_seed(seed)
    d["inputs"] = _inputs(args)
    d["seed_resolved"] = seed.to_dict()
    if args.json:
        print(json.dumps(d, indent=2))
    else:
        print(format_description(d))
    return 0


def cmd_solve(args) -> int:
    from .solve_cmd import run_solve

    seed = _seed_from_args(args)
    return run_solve(seed, args)


def cmd_boundary(args) -> int:
    import dataclasses

    from .boundary_map import bruteforce_grid, trace_boundary, write_boundary

    seed = _seed_from_args(args)
    if args.panels is not None:
        seed = dataclasses.replace(seed, panels=args.panels)
    na, nb = args.grid
    ra = tuple(args.range_a) if args.range_a else None
    rb = tuple(args.range_b) if args.range_b else None
    steps = Steps("boundary", quiet=args.quiet)
    steps(f"fold and Hopf curves in {args.params[0]}, {args.params[1]}; stability grid {na}x{nb}")
    try:
        res = trace_boundary(seed, args.physics, tuple(args.params), ra, rb, grid=(na, nb),
                             progress=(lambda k: steps(f"traced {plural(k, 'curve')}")))
    except RuntimeError as exc:
        print(f"samara: {exc}", file=sys.stderr)
        return 1
    if args.bruteforce:
        bna, bnb = args.bruteforce_grid or (na, nb)
        steps(f"brute-force grid {bna}x{bnb}: {bna * bnb} simulations")
        res.bruteforce = bruteforce_grid(seed, args.physics, res, (bna, bnb),
                                         workers=args.workers, scheduler=args.scheduler)
    write_boundary(res, seed, args.out, {"seed": seed.to_dict(), "physics": args.physics,
                                         "versions": versions()})
    t = res.timings
    print(f"{plural(len(res.curves), 'curve')} "
          f"({sum(c.kind == 'fold' for c in res.curves)} fold, "
          f"{sum(c.kind == 'hopf' for c in res.curves)} Hopf) in {t['two_parameter_s']:.1f} s; "
          f"stability grid {na}x{nb} in {t['stability_grid_s']:.1f} s; "
          f"{plural(int(res.stable.sum()), 'stable cell')} of {na * nb}")
    if res.bruteforce:
        bf = res.bruteforce
        far = int(bf["cells_far_from_boundary"])
        agree = int(round(bf["agreement"] * far))
        print(f"brute force: {plural(len(bf['cells']), 'simulation')} in "
              f"{bf['wall_time_s']:.1f} s; the map and the simulations agree on {agree} of "
              f"{plural(far, 'cell')} farther than one grid spacing from the stability boundary"
              + (f" ({100 * bf['agreement']:.1f} %)" if far >= 10 else ""))
    print(f"wrote {args.out}/boundary.csv, stability_grid.csv, boundary.json, "
          f"autorotation_map.png/pdf")
    return 0


def _version_text() -> str:
    v = versions()
    return (f"samara {v['samara_flight']} (CasADi {v['casadi']}, NumPy {v['numpy']}, "
            f"Python {v['python']})")


def build_parser() -> argparse.ArgumentParser:
    ap = _Parser(
        prog="samara",
        description="Autorotating samara seeds: describe a seed file, solve its steady "
                    "autorotation, simulate a release, verify, continue branches and map the "
                    "autorotation boundary.")
    ap.add_argument("--version", action="version", version=_version_text(),
                    help="print the versions of samara-flight, CasADi and NumPy, and exit")
    sub = ap.add_subparsers(dest="command", required=True, metavar="command")
    sp = sub.add_parser("describe", help="derived geometry and mass properties of a seed")
    _add_seed_args(sp)
    sp.add_argument("--json", action="store_true", help="print one JSON object")
    sp.set_defaults(func=cmd_describe)

    sp = sub.add_parser("solve", help="steady autorotation equilibria and their stability")
    _add_seed_args(sp)
    sp.add_argument("--json", action="store_true", help="print one JSON object")
    sp.add_argument("--physics", default="default",
                    help=PHYSICS_HELP)
    sp.add_argument("--sensitivities", action="store_true",
                    help="d(quantity)/d(parameter) and elasticities of every equilibrium "
                         "(implicit-function theorem): a table of elasticities, all of it in "
                         "--json")
    sp.add_argument("--quiet", action="store_true", help="no progress lines on stderr")
    sp.add_argument("--thorough", action="store_true",
                    help="exhaustive root search: 1568 more starts over descent x spin x coning "
                         "x pitch, deflated (5-7 times slower at 21 panels, more at 101)")
    sp.add_argument("--code", choices=("auto", "compiled", "uncompiled"), default="auto",
                    help="auto (default): generated C above 25 panels, compiled once per model "
                         "structure into $SAMARA_CACHE (the first run pays the compile); "
                         "compiled / uncompiled: force either (the same roots to rounding)")
    sp.set_defaults(func=cmd_solve)

    sp = sub.add_parser("boundary", help="fold and Hopf curves in two parameters: the "
                                         "autorotation region over the planform")
    _add_seed_args(sp)
    sp.add_argument("--params", nargs=2, default=["nut.position[1]", "nut.position[0]"],
                    metavar=("P1", "P2"), help="two model parameters (default: the nut's "
                                               "spanwise and chordwise position)")
    sp.add_argument("--range-a", nargs=2, type=opt.PARAM_VALUE, metavar=("LO", "HI"),
                    help="range of P1 (SI units; default: around the seed's value, inside the "
                         "planform for a nut position)")
    sp.add_argument("--range-b", nargs=2, type=opt.PARAM_VALUE, metavar=("LO", "HI"),
                    help="range of P2 (as --range-a)")
    sp.add_argument("--grid", type=opt.GRID, default=(24, 16), help="stability grid NAxNB")
    sp.add_argument("--panels", type=opt.PANELS, default=None,
                    help="strips, 5..2001 (fewer = faster)")
    sp.add_argument("--bruteforce", action="store_true",
                    help="also run the time-domain brute-force grid and report the agreement")
    sp.add_argument("--bruteforce-grid", type=opt.GRID, default=None,
                    help="brute-force grid NAxNB")
    sp.add_argument("--workers", type=opt.WORKERS, default=2,
                    help="processes for the brute force")
    sp.add_argument("--scheduler", default=None,
                    help="Dask scheduler address for the brute force (needs dask.distributed)")
    sp.add_argument("--physics", default="default", help=PHYSICS_HELP)
    sp.add_argument("--quiet", action="store_true", help="no progress lines on stderr")
    sp.add_argument("--out", required=True,
                    help="output folder: boundary.csv, stability_grid.csv, boundary.json, "
                         "autorotation_map.png/pdf")
    sp.set_defaults(func=cmd_boundary)

    # one command per module: import its add_X_parser and call it with the shared seed arguments
    from .continue_cmd import add_continue_parser
    from .optimise_cmd import add_optimise_parser
    from .simulate_cmd import add_simulate_parser
    from .verify_cmd import add_verify_parser

    add_simulate_parser(sub, _add_seed_args)
    add_verify_parser(sub, _add_seed_args)
    add_continue_parser(sub, _add_seed_args)
    add_optimise_parser(sub, _add_seed_args)
    from .batch_cmd import add_batch_parser  # issue 19
    from .disperse_cmd import add_disperse_parser  # issue 19

    add_disperse_parser(sub, _add_seed_args)
    add_batch_parser(sub)

    from .cycle_cmd import add_cycle_parser  # issue 18
    add_cycle_parser(sub, _add_seed_args)
    from .fit_cmd import add_fit_parser  # issue 17
    add_fit_parser(sub, _add_seed_args)
    seen = set()
    for sp in sub.choices.values():  # every command with --out gets --force
        if id(sp) in seen or not any(a.dest == "out" for a in sp._actions):
            continue
        seen.add(id(sp))
        sp.add_argument("--force", action="store_true",
                        help="replace the --out folder even if it is not empty and was not "
                             "written by samara (never '.', '..' or a parent of the current "
                             "folder)")
    return ap


def _one_line(msg) -> str:
    text = " ".join(str(msg).split())
    return text if len(text) <= 400 else text[:397] + "..."


def _check_before_work(args) -> None:
    """Everything that can be checked from the command line alone, before the seed is loaded."""
    out = getattr(args, "out", None)
    if out is not None:
        p = check_output_dir(out, force=getattr(args, "force", False))
        clean_leftovers(p.absolute().parent)  # leftovers of killed runs (dead processes)
    opt.check_args(args)


class _LogFormat(logging.Formatter):
    """``samara: warning: ...``, like the other one-line messages."""

    def format(self, record):
        return f"samara: {record.levelname.lower()}: {record.getMessage()}"


def _configure_logging() -> None:
    """Library log records (fallbacks, e.g. a compile that failed) on stderr, one line each;
    ``SAMARA_DEBUG=1`` shows the debug records too.  Left alone when the caller configured
    logging."""
    root = logging.getLogger()
    if root.handlers:
        return
    h = logging.StreamHandler(sys.stderr)
    h.setFormatter(_LogFormat())
    root.addHandler(h)
    root.setLevel(logging.DEBUG if os.environ.get("SAMARA_DEBUG") else logging.WARNING)


def main(argv=None) -> int:
    _configure_logging()
    ap = build_parser()
    try:
        args = ap.parse_args(argv)
    except SystemExit as exc:  # a one-line usage error (2), or --help (0)
        return exc.code if isinstance(exc.code, int) else 2
    except KeyboardInterrupt:
        print("samara: interrupted", file=sys.stderr)
        return 130
    try:
        _check_before_work(args)
        out = getattr(args, "out", None)
        with forced_output(out) if out is not None and getattr(args, "force", False) \
                else contextlib.nullcontext():
            return int(args.func(args) or 0)
    except (ValueError, KeyError) as exc:
        if not _is_bad_input(exc):
            return _internal_error(exc)
        msg = exc.args[0] if exc.args else str(exc)
        print(f"samara: error: {_one_line(msg)}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print("samara: interrupted (nothing written)", file=sys.stderr)
        return 130
    except BrokenPipeError:  # output piped into e.g. `head`: not an error of ours
        return 0
    except OSError as exc:
        where = f"{exc.filename}: " if exc.filename else ""
        print(f"samara: error: {_one_line(where + str(exc.strerror or exc))}", file=sys.stderr)
        return 2
    except (RecursionError, MemoryError) as exc:
        print(f"samara: error: input too large or too deeply nested "
              f"({type(exc).__name__})", file=sys.stderr)
        return 2
    except Exception as exc:  # a bug of ours
        return _internal_error(exc)


#: exit code of an internal error (a bug): EX_SOFTWARE of sysexits.h
EXIT_BUG = 70


def _is_bad_input(exc) -> bool:
    """Bad input, not a bug: the typed input errors (SeedError, InputFileError, InvalidInput and
    InputError), and the ValueError/KeyError the model raises while it reads its inputs (airfoil
    tables, physics options, parameter names: dynamics/ cannot import eqsolve's errors).  A
    ValueError or KeyError the command line raises while it checks the options counts too.  A
    ValueError or KeyError from anywhere else (a solver, NumPy, CasADi) is a bug."""
    if isinstance(exc, (SeedError, InputFileError, InvalidInput, OutputDirError)):
        return True
    tb = exc.__traceback__
    while tb is not None and tb.tb_next is not None:
        tb = tb.tb_next
    module = tb.tb_frame.f_globals.get("__name__", "") if tb is not None else ""
    # the model reading its inputs, and the command line checking its options
    return (module.startswith("dynamics.") or module in ("eqsolve.cli", "eqsolve._cli_base",
                                                          "eqsolve._options")
            or module.endswith("_cmd"))


def _where(exc) -> str:
    """Where the exception was raised (file:line in function) and, when that is outside samara
    (NumPy, CasADi), the innermost frame of samara's own code it passed through."""
    import traceback

    frames = traceback.extract_tb(exc.__traceback__)
    if not frames:
        return "unknown location"

    def fmt(f):
        return f"{os.sep.join(f.filename.split(os.sep)[-2:])}:{f.lineno} in {f.name}"

    ours = [f for f in frames if any(os.sep + d + os.sep in f.filename
                                     for d in ("eqsolve", "dynamics"))]
    if not ours or ours[-1] is frames[-1]:
        return fmt(frames[-1])
    return f"{fmt(frames[-1])}, called from {fmt(ours[-1])}"


def _internal_error(exc) -> int:
    """A bug of ours: say so, with where it was raised; SAMARA_TRACEBACK=1 shows the traceback."""
    if os.environ.get("SAMARA_TRACEBACK"):
        import traceback

        traceback.print_exception(type(exc), exc, exc.__traceback__, file=sys.stderr)
    print(f"samara: internal error (a bug in samara, please report it): "
          f"{type(exc).__name__}: {_one_line(exc)[:200]} at {_where(exc)}"
          + ("" if os.environ.get("SAMARA_TRACEBACK") else
             "; SAMARA_TRACEBACK=1 shows the traceback"), file=sys.stderr)
    return EXIT_BUG


if __name__ == "__main__":
    sys.exit(main())
