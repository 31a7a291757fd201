"""The design optimiser against a brute-force grid of warm solves (issue 14: >= 50x).

    python benchmarks/bench_optimise.py [--panels 101] [--vary nut.position[1]] [--rtol 1e-4]
                                        [--max-cells 129] [--compile] [--busy]

The optimiser (:func:`eqsolve.optimise.optimise`, its defaults: stability margin >= 0.1 1/s, class
autorotation, the start grid, every round) is timed from the seed's root, NLP building included.

The brute force walks a uniform grid over the same (one-dimensional) design box: at each cell the
root is carried from the neighbouring cell by warm-started Newton (:func:`eqsolve.boundary.
march_root`, the optimiser's own start-grid step), then described, classified and linearised
(eigenvalues), and the best cell that meets the same requirements (autorotation, |coning| below
the steep limit, every eigenvalue's real part <= -margin) is its answer.  Grids of 9, 17, 33, ...
cells are run until the best cell of the optimiser's feasible window (the feasible cells
connected to its optimum) is within ``--rtol`` (relative) of its optimum, or up to ``--max-cells``;
beyond that the cells needed are estimated from the objective's slope at the optimum (the optimum
sits where a constraint becomes active, so the grid error is linear in the spacing: h <= rtol
|f_opt| / |f'|), and the brute-force time is those cells times the measured time per cell.  A
grid cell better than the optimum (another feasible window that the optimiser's start grid
missed) is reported: the optimum is then local.  Prints the ratio brute force / optimiser, CPU and
wall, and the load average.  ``--compile`` gives the grid the compiled warm
Newton and stability Jacobian (the fastest brute force; the optimiser's NLP is SX either way).
"""

from __future__ import annotations

import argparse
import dataclasses
import math
import os
import sys
import time

import numpy as np

from dynamics.model import SamaraModel
from dynamics.seed import apply_overrides, load_seed
from eqsolve.boundary import march_root
from eqsolve.classification import STEEP_CONING_DEG
from eqsolve.equilibrium import EquilibriumProblem, classify
from eqsolve.optimise import DEFAULT_MARGIN, DesignProblem, optimise
from eqsolve.stability import linear_stability

from _timing import busy  # benchmarks/_timing.py (the script's own folder)


def main(argv=None):
    ap = argparse.ArgumentParser()
    ap.add_argument("--panels", type=int, default=101)
    ap.add_argument("--vary", default="nut.position[1]",
                    help="one design parameter (the grid is one-dimensional)")
    ap.add_argument("--rtol", type=float, default=1e-4,
                    help="relative objective tolerance the grid must reach")
    ap.add_argument("--max-cells", type=int, default=129)
    ap.add_argument("--compile", action="store_true",
                    help="the grid's warm Newton and eigenvalues on the compiled compact graph")
    ap.add_argument("--busy", action="store_true",
                    help="run one other CPU-bound process beside the benchmark")
    args = ap.parse_args(argv)
    with busy(args.busy):
        return _run(args)


def _grid(prob, D, u_seed, d_seed, n, margin):
    """The cells of an n-cell grid: (d, descent, feasible) for every cell with a root."""
    cells = []
    u, d_prev = u_seed, d_seed
    for d in np.linspace(0.0, 1.0, n):
        u_new = march_root(prob, lambda x: D.p_of_d(np.array([x])), u, [d_prev], [d])
        if u_new is None:
            continue  # the next cell starts again from the last root reached
        u, d_prev = u_new, d
        p = D.p_of_d(np.array([d]))
        eq = prob.describe(u, p)
        ok = (abs(eq.coning_angle_deg) < STEEP_CONING_DEG and classify(eq) == "autorotation"
              and linear_stability(prob.model, eq, p).max_real <= -margin)
        cells.append((float(d), eq.descent_speed_m_s, ok))
    return cells


def _best(cells, d_opt=None):
    """(objective, d) of the best feasible cell; with ``d_opt``, only among the feasible cells
    connected to the one nearest ``d_opt`` (the optimiser's feasible window)."""
    if d_opt is not None:
        if not cells:
            return math.inf, None
        k = min(range(len(cells)), key=lambda i: abs(cells[i][0] - d_opt))
        if not cells[k][2]:
            return math.inf, None
        lo = hi = k
        while lo > 0 and cells[lo - 1][2]:
            lo -= 1
        while hi < len(cells) - 1 and cells[hi + 1][2]:
            hi += 1
        cells = cells[lo:hi + 1]
    feas = [(f, d) for d, f, ok in cells if ok]
    return min(feas) if feas else (math.inf, None)


def _run(args):
    print(f"{os.cpu_count()} cores; load average at start {os.getloadavg()[0]:.2f}; "
          f"busy process beside: {'yes' if args.busy else 'no'}")
    base = apply_overrides(load_seed("mahogany_reference"), ["nut.com=[0.002,0.023]"])
    seed = dataclasses.replace(base, panels=args.panels)
    model = SamaraModel(seed, "default")
    prob = EquilibriumProblem(model)
    eq0 = next(e for e in prob.solve().equilibria if e.classification == "autorotation")
    print(f"seed {seed.name}, {args.panels} panels, default physics; seed's root descent "
          f"{eq0.descent_speed_m_s:.5f} m/s; vary {args.vary}")

    t0, c0 = time.perf_counter(), time.process_time()
    res, _ = optimise(prob, eq0.unknowns, [args.vary])
    t_opt, c_opt = time.perf_counter() - t0, time.process_time() - c0
    t0 = time.perf_counter()
    D = DesignProblem(prob, [args.vary], constraints=[("stability_margin", ">=",
                                                       DEFAULT_MARGIN)],
                      require_class="autorotation")
    t_build = time.perf_counter() - t0
    if not res.success:
        print(f"optimiser failed ({res.reasons}); no ratio")
        return 1
    f_opt = res.objective
    print(f"optimiser: {t_opt:.2f} s wall, {c_opt:.2f} s CPU ({res.status}, {res.iterations} "
          f"iterations); optimum {f_opt:.7f} m/s at {res.design}; one DesignProblem build "
          f"{t_build:.2f} s wall")

    gprob = EquilibriumProblem(model, compile=True) if args.compile else prob
    d_seed = float(np.clip((D.p0[D.idx][0] - D.lo[0]) / D.scale[0], 0, 1))
    d_opt = float((res.p[D.idx][0] - D.lo[0]) / D.scale[0])
    rows, n, better = [], 9, None
    while True:
        t0, c0 = time.perf_counter(), time.process_time()
        cells = _grid(gprob, D, eq0.unknowns, d_seed, n, DEFAULT_MARGIN)
        tw, tc = time.perf_counter() - t0, time.process_time() - c0
        (fg, dg), (fl, dl) = _best(cells), _best(cells, d_opt)
        err = (fl - f_opt) / abs(f_opt)
        rows.append((n, fl, err, tw, tc))
        print(f"  grid of {n} cells ({len(cells)} with a root): best in the optimiser's "
              f"feasible window {fl:.7f} m/s at d = {dl}, relative error {err:.2e}; best "
              f"anywhere {fg:.7f} m/s at d = {dg}; {tw:.2f} s wall, {tc:.2f} s CPU "
              f"({tc / n * 1e3:.1f} ms CPU a cell)")
        if fg < f_opt * (1 - args.rtol):
            better = (fg, dg, n)
        if abs(err) <= args.rtol or 2 * n - 1 > args.max_cells:
            break
        n = 2 * n - 1
    if better is not None:
        print(f"NOTE: the {better[2]}-cell grid found a feasible point (stable autorotation, the "
              f"same requirements) of {better[0]:.5f} m/s at d = {better[1]}, below the "
              f"optimiser's {f_opt:.5f} m/s: its optimum is local (another feasible window of "
              f"the same branch that its start grid missed); the ratio below is for resolving "
              f"the optimiser's own optimum")
    n_last, _, err_last, tw_last, tc_last = rows[-1]
    if abs(err_last) <= args.rtol:
        n_need, how = n_last, "measured"
    else:
        # the optimum sits where a constraint becomes active (or at a bound), so the objective
        # is linear there and a uniform grid is within rtol only with a spacing h <= rtol
        # |f_opt| / |f'|; f' from the two feasible cells of the window nearest the optimum
        win = sorted((c for c in cells if c[2]), key=lambda c: abs(c[0] - d_opt))[:2]
        if len(win) == 2 and win[0][0] != win[1][0]:
            slope = abs((win[0][1] - win[1][1]) / (win[0][0] - win[1][0]))
            h = args.rtol * abs(f_opt) / max(slope, 1e-300)
            n_need = int(math.ceil(1.0 / h)) + 1
            how = (f"estimated: the objective's slope at the optimum {slope:.3g} m/s per unit "
                   f"of the box needs a spacing of {h:.2e}")
        else:
            n_need, how = None, "no two feasible cells near the optimum to estimate a slope"
    if n_need is None:
        print(f"brute force: {how}; no ratio")
        return 0
    per_w, per_c = tw_last / n_last, tc_last / n_last
    t_bf, c_bf = n_need * per_w, n_need * per_c
    print(f"brute force to {args.rtol:g} relative: {n_need} cells ({how}), {t_bf:.1f} s wall, "
          f"{c_bf:.1f} s CPU")
    print(f"ratio brute force / optimiser: {t_bf / t_opt:.1f}x wall, {c_bf / c_opt:.1f}x CPU "
          f"(target >= 50x); load average now {os.getloadavg()[0]:.2f}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
