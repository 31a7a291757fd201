"""``samara optimise``: the slowest (or fastest-spinning) stable autorotation over chosen seed
fields, verified in the time domain; see :mod:`eqsolve.optimise` for the formulation, the
requirements applied by default and the end-point checks.

Exit codes: 0 an optimum that passed the end-point checks and the time-domain check; 1 no valid
start, a failed end point (the reasons on stderr, the best known point -- a valid start -- in
``optimum.json`` and ``best_known_seed.yaml``), or a time-domain check that disagrees."""

from __future__ import annotations

import json
import sys
from pathlib import Path

import yaml

from dynamics.model import SamaraModel
from dynamics.seed import apply_overrides, seed_as_mapping

from .equilibrium import EquilibriumProblem
from .optimise import DEFAULT_CLASS, optimise, parse_bounds
from .verify import perturbation_check
from .versions import versions
from . import _options as opt
from ._io import atomic_output_dir, json_default
from ._cli_base import inputs_of, seed_from_args
from ._progress import Steps
from dynamics.physics import PHYSICS_HELP


def add_optimise_parser(sub, add_seed_args):
    sp = sub.add_parser("optimise", aliases=["optimize"],
                        help="slowest stable autorotation over chosen seed fields")
    add_seed_args(sp)
    grp = sp.add_mutually_exclusive_group()
    grp.add_argument("--minimise", "--minimize", dest="minimise", default=None,
                     choices=["descent_speed"], help="objective to minimise (default)")
    grp.add_argument("--maximise", "--maximize", dest="maximise", default=None,
                     choices=["spin_rate", "drift"], help="objective to maximise")
    sp.add_argument("--vary", nargs="+", required=True,
                    help="design fields, e.g. nut.position nut.mass_fraction planform.max_chord")
    sp.add_argument("--bounds", nargs="*", default=[], metavar="NAME=LO:HI",
                    help="bounds of the varied fields, SI units (default: each field's "
                         "physical range, e.g. the nut inside the planform)")
    sp.add_argument("--constraint", action="append", default=[],
                    help="e.g. 'stability_margin>=2' (1/s), 'mass=0.0004', "
                         "'coning_angle_deg<=30', 'wing_area_m2=0.0014' (repeatable)")
    sp.add_argument("--wind", type=opt.WIND_M_S, default=1.0, help="wind speed for --maximise drift")
    sp.add_argument("--height", type=opt.HEIGHT_M, default=10.0, help="release height for drift")
    sp.add_argument("--physics", default="default", help=PHYSICS_HELP)
    sp.add_argument("--quiet", action="store_true", help="no progress lines on stderr")
    sp.add_argument("--out", required=True,
                    help="output folder: optimum.json and optimum_seed.yaml (best_known_seed.yaml "
                         "when the optimiser fails)")
    sp.set_defaults(func=run_optimise_args)
    return sp


def run_optimise_args(args) -> int:
    seed = seed_from_args(args)
    objective = args.maximise or args.minimise or "descent_speed"
    steps = Steps("optimise", quiet=getattr(args, "quiet", False))
    model = SamaraModel(seed, args.physics)
    prob = EquilibriumProblem(model)
    steps("solving the seed's equilibria (the start)")
    res = prob.solve()
    roots = [e for e in res.equilibria if e.classification == DEFAULT_CLASS]
    if not roots:
        found = ", ".join(f"{e.classification} at {e.descent_speed_m_s:.3g} m/s"
                          for e in res.equilibria) or f"none ({res.status})"
        print(f"samara: the seed has no {DEFAULT_CLASS} root to start from (roots: {found}); "
              f"optimise searches over {DEFAULT_CLASS}s and needs one to start", file=sys.stderr)
        return 1
    steps(f"optimising {', '.join(args.vary)} (a start grid, then IPOPT)")
    try:
        r, log = optimise(prob, roots[0].unknowns, args.vary, objective=objective,
                          bounds=parse_bounds(args.bounds), constraints=args.constraint,
                          wind=args.wind, height=args.height)
    except RuntimeError as exc:
        print(f"samara: {exc}", file=sys.stderr)
        return 1
    if r.numerical_message:
        print(f"samara: note: {r.numerical_message}", file=sys.stderr)
    req = ", ".join(f"{t}{' (default)' if src == 'default' else ''}" for t, src in r.requirements)
    best = r.best_known
    chk = None
    if r.success:
        steps("checking the optimum by time integration (perturbation check)")
        chk = perturbation_check(model, r.equilibrium, r.p)
        chk = chk[0] if isinstance(chk, tuple) else chk
    ms = r.multistart
    seed_start = "seed" in ms.get("start_names", [])
    starts_text = (f"the best of the local optima reached from {ms.get('starts', 1)} start(s) ("
                   + ("the seed's root and " if seed_start else "")
                   + f"the best cell of each of {ms.get('grid_windows_used', 0)} stable "
                   f"window(s) of the start grid, {ms.get('grid_windows_found', 0)} found); a "
                   f"local optimum, not a proven global one")
    opt_seed = apply_overrides(seed, [f"{k}={v!r}" for k, v in best.design.items()])
    start = r.start
    report = {
        "success": r.success, "status": r.status, "objective": objective,
        "requirements": [{"requirement": t, "source": src} for t, src in r.requirements],
        # on failure these describe the best known point (a valid start), never the end point
        "objective_value": best.objective, "design": best.design,
        "equilibrium": best.equilibrium.to_json(),
        "best_known_is": "the optimum" if r.success else (
            "the seed's own root" if best.status.startswith("start: the seed")
            else "the best valid cell of the start grid"),
        "optimum_is": starts_text if r.success else None, "multistart": ms,
        "failure_reasons": r.reasons,
        "rejected_end_point": None if r.success else r.summary_json(),
        "active_constraints": r.active if r.success else [],
        # what limits the optimum (an active constraint, a fold, a collision of eigenvalues, or
        # none: an interior optimum), with the numbers behind it (DesignProblem.limit)
        "limited_by": r.limited_by if r.success else None,
        "limit": r.limit if r.success else None,
        "iterations": r.iterations, "wall_time_s": r.wall_time_s, "rounds": log,
        "start": {"descent_speed_m_s": roots[0].descent_speed_m_s,
                  "stable": roots[0].stable,
                  "max_real_eigenvalue_1_s": roots[0].stability.max_real,
                  "classification": roots[0].classification,
                  "optimised_from": start.summary_json() if start is not None else None},
        "time_domain_check": chk,
        "numerical_warnings": {"message": r.numerical_message,
                               "solver_messages": r.solver_messages},
        "optimum_seed" if r.success else "best_known_seed": opt_seed.to_dict(),
        "inputs": inputs_of(args) | {
            "vary": args.vary, "bounds": args.bounds, "constraints": args.constraint},
        "versions": versions(),
    }
    out = Path(args.out)
    out.parent.mkdir(parents=True, exist_ok=True)
    seed_file = "optimum_seed.yaml" if r.success else "best_known_seed.yaml"
    with atomic_output_dir(out, ".optimise-") as tmp:
        (tmp / "optimum.json").write_text(json.dumps(report, indent=2, default=json_default))
        (tmp / seed_file).write_text(
            ("# optimum of samara optimise" if r.success else
             "# samara optimise FAILED; this is the best known point (a valid start), not an "
             "optimum") + "; see optimum.json for how it was found\n"
            + yaml.safe_dump(seed_as_mapping(opt_seed), sort_keys=False))
    print(f"requirements: {req or 'none'}")
    eq0 = roots[0]
    if r.success:
        eq = r.equilibrium
        print(f"optimum ({r.status}, {r.iterations} iterations, {r.wall_time_s:.1f} s): "
              + ", ".join(f"{k} = {v:.6g}" for k, v in r.design.items()))
        print(f"  {eq.classification}: descent {eq.descent_speed_m_s:.4f} m/s (seed's root "
              f"{eq0.descent_speed_m_s:.4f}), spin {eq.spin_rate_rad_s:.2f} rad/s, coning "
              f"{eq.coning_angle_deg:.1f} deg, pitch {eq.pitch_angle_deg:.1f} deg, max Re "
              f"eigenvalue {eq.stability.max_real:+.4f} 1/s")
        if objective == "drift":
            print(f"  drift {r.objective:.4g} m in a {args.wind:g} m/s wind from {args.height:g} m")
        print(f"  active: {', '.join(r.active) or 'none'}")
        print(f"  limited by {r.limited_by}")
        print(f"  this optimum is {starts_text}")
        if "measured_rate_1_s" in chk:
            print(f"  time-domain check: predicted rate {chk['predicted_rate_1_s']:+.4f} 1/s, "
                  f"measured {chk['measured_rate_1_s']:+.4f} 1/s -> "
                  f"{'agrees' if chk['passed'] else 'DISAGREES'}"
                  + (f"; returned within 0.1 %: {chk['returned']}" if "returned" in chk else ""))
    else:
        print(f"samara: optimise FAILED: {'; '.join(r.reasons)}", file=sys.stderr)
        be = best.equilibrium
        print(f"NO OPTIMUM ({r.status}); best known point is {report['best_known_is']}: "
              + ", ".join(f"{k} = {v:.6g}" for k, v in best.design.items()))
        print(f"  {be.classification}: descent {be.descent_speed_m_s:.4f} m/s, spin "
              f"{be.spin_rate_rad_s:.2f} rad/s, coning {be.coning_angle_deg:.1f} deg, max Re "
              f"eigenvalue {be.stability.max_real:+.4f} 1/s")
    print(f"wrote {out}/optimum.json, {seed_file}")
    if not r.success:
        return 1
    return 0 if chk.get("passed", False) else 1
