"""Continuation speed against brute force.

    python benchmarks/bench_continuation.py [--panels 101] [--boundary-panels 41] [--skip-boundary]
        [--compile] [--busy] [--against DIR [--rounds 2]]

Prints
* points per second along a one-parameter branch (nut spanwise position, 8..30 mm) at ``--panels``
  (target >= 200 points/s at 101 panels), median of repeated runs;
* seconds to trace the two-parameter boundary (fold and Hopf curves, ``samara boundary``'s
  procedure) at ``--boundary-panels``;
* the time one brute-force cell takes (a time-domain simulation from a perturbed equilibrium, 3 s
  of flight), and the brute-force time to resolve the boundary to the same spacing as the traced
  curves (their median point spacing, as a square grid over the same box), as a ratio
  (target >= 100x in favour of continuation).

``--against DIR`` (an unpacked copy of another version, e.g. ``git archive 63dd8f1 | tar -x -C
DIR``) instead measures the branch (plain SX and compiled) A/B: this script in child processes,
alternating between the package in DIR and this checkout's (``--rounds`` each, ``--busy`` beside
all of them), and prints both versions' points per CPU second, their ratio, and how far the
branch points, their largest real eigenvalue and the special points moved between the versions.
"""

from __future__ import annotations

import argparse
import dataclasses
import math
import os
import statistics
import sys
import time

import numpy as np

from dynamics.model import SamaraModel
from dynamics.seed import apply_overrides, load_seed
from eqsolve.branches import EquilibriumContinuation
from eqsolve.equilibrium import EquilibriumProblem, classify
from eqsolve.stability import compile_reduced_jacobian

from _timing import busy  # benchmarks/_timing.py (the script's own folder)


def main(argv=None):
    ap = argparse.ArgumentParser()
    ap.add_argument("--panels", type=int, default=101)
    ap.add_argument("--boundary-panels", type=int, default=41)
    ap.add_argument("--repeat", type=int, default=3)
    ap.add_argument("--skip-boundary", action="store_true")
    ap.add_argument("--compile", action="store_true",
                    help="also time the branch with the corrector's functions and the stability "
                         "Jacobian compiled (the first run compiles; later runs load from the "
                         "disk cache)")
    ap.add_argument("--busy", action="store_true",
                    help="run one other CPU-bound process beside the benchmark (the issue's "
                         "targets are stated that way)")
    ap.add_argument("--against", metavar="DIR",
                    help="A/B against the package in DIR (module doc)")
    ap.add_argument("--rounds", type=int, default=2)
    ap.add_argument("--json", help=argparse.SUPPRESS)  # a child of --against: write the branch
    args = ap.parse_args(argv)
    if args.json:
        return _branch_json(args)
    with busy(args.busy):
        return _ab(args) if args.against else _run(args)


def _setup(panels):
    base = apply_overrides(load_seed("mahogany_reference"), ["nut.com=[0.002,0.023]"])
    model = SamaraModel(dataclasses.replace(base, panels=panels), "default")
    prob = EquilibriumProblem(model)
    res = prob.solve(stability=False)
    eq = next(e for e in (prob.describe(r.unknowns) for r in res.equilibria)
              if classify(e) == "autorotation")
    return model, prob, eq


def _branch_json(args):
    """The plain SX and the compiled branch of the package first on sys.path, as JSON."""
    import json

    import eqsolve

    model, prob, eq = _setup(args.panels)
    out = {"package": os.path.dirname(os.path.abspath(eqsolve.__file__))}
    for name, compile_ in (("plain", False), ("compiled", True)):
        cont = EquilibriumContinuation(prob, "nut.position[1]", scale=0.022, compile=compile_)
        if compile_:
            compile_reduced_jacobian(model)
        w, c, br = _branch_rates(cont, eq, args.repeat)
        out[name] = {"wall": w, "cpu": c, "n": br.n_points, "values": br.values.tolist(),
                     "max_real": [r["max_real_eigenvalue_1_s"] for r in br.rows],
                     "special": [[s["kind"], s["nut.position[1]"]] for s in br.special]}
    with open(args.json, "w") as fh:
        json.dump(out, fh)
    return 0


def _ab(args):
    import json
    import subprocess
    import tempfile

    here = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
    trees = {"before": os.path.abspath(args.against), "after": here}
    print(f"{os.cpu_count()} cores; load average at start {os.getloadavg()[0]:.2f}; busy process "
          f"beside: {'yes' if args.busy else 'no'}; A/B, {args.rounds} alternating rounds of "
          f"{args.repeat} runs, before = {trees['before']}, after = {trees['after']}")
    got = {k: [] for k in trees}
    with tempfile.TemporaryDirectory() as tmp:
        for r in range(args.rounds):
            for k, tree in trees.items():
                f = os.path.join(tmp, f"{k}{r}.json")
                env = dict(os.environ, PYTHONPATH=tree)
                subprocess.run([sys.executable, os.path.abspath(__file__), "--json", f,
                                "--panels", str(args.panels), "--repeat", str(args.repeat)],
                               env=env, check=True, cwd=tmp)
                with open(f) as fh:
                    got[k].append(json.load(fh))
    for path in ("plain", "compiled"):
        med = {}
        for k in trees:
            cpu = [d[path]["cpu"] for d in got[k]]
            wall = [d[path]["wall"] for d in got[k]]
            med[k] = statistics.median(cpu)
            print(f"  {path:8s} {k:6s}: {got[k][0][path]['n']} points, points per CPU second "
                  f"{', '.join(f'{x:.0f}' for x in cpu)} (wall {', '.join(f'{x:.0f}' for x in wall)})"
                  f"{' (package ' + got[k][0]['package'] + ')' if path == 'plain' else ''}")
        a, b = got["before"][0][path], got["after"][0][path]
        line = f"  {path:8s} after / before {med['after'] / med['before']:.2f}x CPU"
        if a["n"] == b["n"]:
            dv = np.max(np.abs(np.subtract(a["values"], b["values"])) / np.abs(a["values"]))
            de = np.max(np.abs(np.subtract(a["max_real"], b["max_real"]))
                        / np.maximum(1.0, np.abs(a["max_real"])))
            line += (f"; the same {a['n']} points: parameter values within {dv:.1e}, largest real "
                     f"eigenvalue within {de:.1e} (relative)")
        else:
            line += f"; point counts differ: {a['n']} -> {b['n']}"
        print(line)
        ka, kb = [s[0] for s in a["special"]], [s[0] for s in b["special"]]
        sa, sb = np.array([s[1] for s in a["special"]]), np.array([s[1] for s in b["special"]])
        ds = (f"{np.max(np.abs(sa - sb) / np.abs(sa)):.1e}" if ka == kb and len(sa)
              else "n/a")
        print(f"  {path:8s} special points before {ka}, after {kb}; parameter moved by at "
              f"most {ds} (relative)")
    print(f"load average now {os.getloadavg()[0]:.2f}")
    return 0


def _branch_rates(cont, eq, repeat):
    """(median points per wall second, median points per CPU second of this process, branch)."""
    wall, cpu = [], []
    for _ in range(repeat):
        t0, c0 = time.perf_counter(), time.process_time()
        br = cont.run(eq.unknowns, 0.008, 0.03, max_points=400)
        wall.append(br.n_points / (time.perf_counter() - t0))
        cpu.append(br.n_points / (time.process_time() - c0))
    return statistics.median(wall), statistics.median(cpu), br


def _run(args):
    print(f"{os.cpu_count()} cores; load average at start {os.getloadavg()[0]:.2f}; "
          f"busy process beside: {'yes' if args.busy else 'no'}")
    base = apply_overrides(load_seed("mahogany_reference"), ["nut.com=[0.002,0.023]"])
    model, prob, eq = _setup(args.panels)
    cont = EquilibriumContinuation(prob, "nut.position[1]", scale=0.022)
    w_pl, c_pl, br = _branch_rates(cont, eq, args.repeat)
    print(f"one-parameter branch at {args.panels} panels (plain SX): {br.n_points} points, "
          f"median {w_pl:.0f} points/s wall, {c_pl:.0f} per CPU second (target >= 200), "
          f"special points: {[s['kind'] for s in br.special]}")
    if args.compile:
        t0 = time.perf_counter()
        ccont = EquilibriumContinuation(prob, "nut.position[1]", scale=0.022, compile=True)
        t_c = time.perf_counter() - t0
        w_c1, c_c1, br_c1 = _branch_rates(ccont, eq, args.repeat)
        print(f"  compiled corrector (compile or cache load {t_c:.1f} s), SX stability: median "
              f"{w_c1:.0f} points/s wall, {c_c1:.0f} per CPU second, {br_c1.n_points} points")
        t0 = time.perf_counter()
        compile_reduced_jacobian(model)
        t_s = time.perf_counter() - t0
        w_c, c_c, br_c = _branch_rates(ccont, eq, args.repeat)
        same = br_c.n_points == br_c1.n_points
        # the same branch, point by point: the largest real part of the eigenvalues
        dev = [abs(a["max_real_eigenvalue_1_s"] - b["max_real_eigenvalue_1_s"])
               / max(1.0, abs(b["max_real_eigenvalue_1_s"]))
               for a, b in zip(br_c.rows, br_c1.rows)] if same else [math.nan]
        print(f"  compiled corrector and compiled stability Jacobian (compile or cache load "
              f"{t_s:.1f} s): median {w_c:.0f} points/s wall, {c_c:.0f} per CPU second, "
              f"{br_c.n_points} points; ratio to plain SX {w_c / w_pl:.2f}x wall, "
              f"{c_c / c_pl:.2f}x CPU; largest real eigenvalue per point within "
              f"{max(dev):.1e} (relative) of the SX stability's, same points: {same}")
    print(f"load average now {os.getloadavg()[0]:.2f}")
    if args.skip_boundary:
        return 0
    from eqsolve.boundary_map import _bf_cell, trace_boundary

    bseed = dataclasses.replace(base, panels=args.boundary_panels)
    t0 = time.perf_counter()
    bres = trace_boundary(bseed, "default", grid=(12, 8))
    t_b = bres.timings["one_parameter_s"] + bres.timings["two_parameter_s"]
    print(f"boundary at {args.boundary_panels} panels: {len(bres.curves)} curves traced in "
          f"{t_b:.1f} s (+ {bres.timings['stability_grid_s']:.1f} s stability grid 12x8)")
    # spacing of the traced curves in the scaled parameter box
    sa = bres.grid_a[-1] - bres.grid_a[0]
    sb = bres.grid_b[-1] - bres.grid_b[0]
    steps = []
    for c in bres.curves:
        if len(c.a) > 1:
            steps.extend(np.hypot(np.diff(c.a) / sa, np.diff(c.b) / sb))
    h = float(np.median(steps))
    cells = math.ceil(1.0 / h) ** 2
    # one brute-force cell
    bmodel = SamaraModel(bseed, "default")
    bprob = EquilibriumProblem(bmodel)
    beq = next(e for e in bprob.solve().equilibria if e.classification == "autorotation")
    from dynamics.seed import seed_as_mapping

    phys = bmodel.physics
    job = {"seed": seed_as_mapping(bseed),
           "physics": {k: getattr(phys, k) for k in phys.__dataclass_fields__},
           "pa": "nut.position[1]", "pb": "nut.position[0]",
           "a": float(bmodel.p0[bmodel.param_index("nut.position[1]")]),
           "b": float(bmodel.p0[bmodel.param_index("nut.position[0]")]), "i": 0, "j": 0,
           "duration": 3.0, "duration_release": 15.0,
           "equilibrium": {"v_b": beq.v_b.tolist(), "omega_b": beq.omega_b.tolist(),
                           "n_up_b": beq.n_up_b.tolist(), "w": beq.w.tolist(),
                           "spin": beq.spin_rate_rad_s, "descent": beq.descent_speed_m_s}}
    ts = []
    for _ in range(3):
        t1 = time.perf_counter()
        _bf_cell(job)
        ts.append(time.perf_counter() - t1)
    t_cell = statistics.median(ts)
    t_bf = cells * t_cell
    print(f"brute force: one cell (3 s of flight from a perturbed equilibrium) {t_cell:.2f} s; "
          f"the curves' median spacing is {h:.4f} of the box, i.e. a {math.isqrt(cells)}^2 = "
          f"{cells} cell grid: {t_bf / 3600:.2f} h on one core ({t_bf / 7200:.2f} h on 2)")
    print(f"ratio brute force / continuation: {t_bf / t_b:.0f}x on one core, "
          f"{t_bf / 2 / t_b:.0f}x with 2 workers (target >= 100x)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
