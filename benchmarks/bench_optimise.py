"""The design optimiser against a brute-force grid of warm solves (issue 14: >= 50x).

    python benchmarks/bench_optimise.py [--panels 101] [--vary nut.position[1]] [--rtol 1e-4]
                                        [--max-cells 129] [--compile] [--busy]

The optimiser (:func:`eqsolve.optimise.optimise`, its defaults: stability margin >= 0.1 1/s, class
autorotation, the start grid, every round) is timed from the seed's root, NLP building included,
with its CPU time split into NLP builds, solves and the start grid.  Its result says what limits
the optimum (``DesignResult.limited_by``).

The brute force walks a uniform grid over the same (one-dimensional) design box: at each cell the
root is carried from the neighbouring cell by warm-started Newton (:func:`eqsolve.boundary.
march_root`, the optimiser's own start-grid step), then described, classified and linearised
(eigenvalues), and the best cell that meets the same requirements (autorotation, |coning| below
the steep limit, every eigenvalue's real part <= -margin) is its answer.  Grids of 9, 17, 33, ...
cells are run up to ``--max-cells`` (the time per cell is the largest grid's).  The cells a
uniform grid needs to be sure of ``--rtol`` (relative; its nearest cell is at most half a spacing
from the optimum) come from the objective's local shape there, printed with the formula:

* interior optimum (no constraint active, stationary along the branch): f - f* = f''/2 x^2, so
  h = sqrt(8 rtol |f*| / f''), f'' by a central difference of warm solves at d* +- 1e-3;
* a fold of the equilibrium branch: f - f* = c sqrt(x), so h = (rtol |f*| / c)^2;
* an active constraint or bound: f is linear there, h = rtol |f*| / |f'|.

When a grid of the sequence lands within rtol (by where its cells fall) that is printed too, with
its own ratio.  A grid cell better than the optimum (another feasible window that the optimiser's
start grid missed) is reported: the optimum is then local.  Prints the ratios brute force /
optimiser, CPU and wall, and the load average.  ``--compile`` gives the grid the compiled warm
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


def _phases():
    """Wrap the optimiser's phases (NLP builds, solves, the start grid) to add up their CPU
    time; returns the totals and a function that restores the originals."""
    t = {"NLP builds (DesignProblem.__init__: SX graph + IPOPT's derivatives)": [0, 0.0],
         "solves (DesignProblem.solve: IPOPT, Newton polish, eigenvalues)": [0, 0.0],
         "start grid (DesignProblem.stable_start)": [0, 0.0]}
    names = list(t)
    orig = {m: getattr(DesignProblem, m) for m in ("__init__", "solve", "stable_start")}

    def wrap(m, key):
        def f(self, *a, **k):
            c0 = time.process_time()
            try:
                return orig[m](self, *a, **k)
            finally:
                t[key][0] += 1
                t[key][1] += time.process_time() - c0
        return f

    for m, key in zip(orig, names):
        setattr(DesignProblem, m, wrap(m, key))

    def restore():
        for m, f in orig.items():
            setattr(DesignProblem, m, f)
    return t, restore


def _objective_at(prob, D, u, d_from, d):
    """The descent speed of the root carried from ``u`` (at scaled design ``d_from``) to ``d``
    by warm Newton (Newton's tolerance 1e-12), or None."""
    u2 = march_root(prob, lambda x: D.p_of_d(np.array([x])), u, [d_from], [d])
    return None if u2 is None else prob.describe(u2, D.p_of_d(np.array([d]))).descent_speed_m_s


def _cells_from_shape(res, prob, D, d_opt, f_opt, rtol, cells):
    """The cells a uniform grid over the unit box needs so that its nearest cell to the optimum
    is within ``rtol`` (relative) of it, from the objective's local shape at the optimum (what
    limits it, ``res.limited_by``): (cells, the formula with its numbers) or (None, why)."""
    delta = 1e-3  # of the scaled box: a central difference, truncation error O(delta^2)
    af = abs(f_opt)
    if not res.active and not res.limit.get("colliding_eigenvalues_1_s") and \
            not res.limited_by.startswith("a fold"):
        # interior optimum: f = f_opt + f''/2 (d - d_opt)^2; the nearest cell is at most h/2
        # away, so the grid is within rtol when f'' h^2 / 8 <= rtol |f_opt|
        fp, fm = (_objective_at(prob, D, res.unknowns, d_opt, d_opt + s * delta) for s in (1, -1))
        if fp is None or fm is None:
            return None, "no root at d_opt +- delta for the curvature"
        f2 = (fp + fm - 2 * f_opt) / delta ** 2
        if not f2 > 0:
            return None, f"curvature {f2:.3g} not positive at the interior optimum"
        h = math.sqrt(8 * rtol * af / f2)
        return int(math.ceil(1.0 / h)) + 1, (
            f"interior optimum: h = sqrt(8 rtol |f| / f'') = sqrt(8 x {rtol:g} x {af:.5f} / "
            f"{f2:.4g}) = {h:.3e} of the box, f'' = (f(d+e) + f(d-e) - 2 f(d)) / e^2 with "
            f"e = {delta:g}")
    if res.limited_by.startswith("a fold"):
        # at a fold the objective moves as sqrt of the distance to it: f - f_opt = c sqrt(x)
        # with x the distance into the window; a cell within h of the fold is within c sqrt(h)
        for s_ in (1, -1):
            f1 = _objective_at(prob, D, res.unknowns, d_opt, d_opt + s_ * delta)
            if f1 is not None:
                c = abs(f1 - f_opt) / math.sqrt(delta)
                h = (rtol * af / c) ** 2
                return int(math.ceil(1.0 / h)) + 1, (
                    f"fold: h = (rtol |f| / c)^2 with c = |f(d +- e) - f(d)| / sqrt(e) = {c:.4g}"
                    f", e = {delta:g}: h = {h:.3e}")
        return None, "no root on either side of the fold"
    # an active constraint (or bound): the objective is linear there, h <= rtol |f| / |f'|,
    # f' from the two feasible cells of the window nearest the optimum
    win = sorted((c for c in cells if c[2]), key=lambda c: abs(c[0] - d_opt))[:2]
    if len(win) == 2 and win[0][0] != win[1][0]:
        slope = abs((win[0][1] - win[1][1]) / (win[0][0] - win[1][0]))
        h = rtol * af / max(slope, 1e-300)
        return int(math.ceil(1.0 / h)) + 1, (
            f"active constraint: h = rtol |f| / |f'| with f' = {slope:.4g} m/s per unit of the "
            f"box (two feasible cells nearest the optimum): h = {h:.3e}")
    return None, "no two feasible cells near the optimum to estimate a slope"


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

    phases, restore = _phases()
    t0, c0 = time.perf_counter(), time.process_time()
    try:
        res, _ = optimise(prob, eq0.unknowns, [args.vary])
    finally:
        restore()
    t_opt, c_opt = time.perf_counter() - t0, time.process_time() - c0
    if not res.success:
        print(f"optimiser failed ({res.reasons}); no ratio")
        return 1
    f_opt = res.objective
    print(f"optimiser: {t_opt:.2f} s wall, {c_opt:.2f} s CPU ({res.status}, {res.iterations} "
          f"iterations); optimum {f_opt:.7f} m/s at {res.design}; max Re "
          f"{res.equilibrium.stability.max_real:+.4f} 1/s; limited by {res.limited_by}")
    rest = c_opt - sum(v[1] for v in phases.values())
    for k, (n_calls, tc) in phases.items():
        print(f"  {k}: {n_calls} call(s), {tc:.2f} s CPU ({100 * tc / c_opt:.0f} %)")
    print(f"  the rest (start points' eigenvalues, checks, what limits the optimum): "
          f"{rest:.2f} s CPU ({100 * rest / c_opt:.0f} %)")
    D = DesignProblem(prob, [args.vary], constraints=[("stability_margin", ">=",
                                                       DEFAULT_MARGIN)],
                      require_class="autorotation", build_solver=False)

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
    per_w, per_c = tw_last / n_last, tc_last / n_last
    n_shape, how = _cells_from_shape(res, prob, D, d_opt, f_opt, args.rtol, cells)
    out = []
    if n_shape is not None:
        out.append((n_shape, f"estimated from the optimum's local shape ({how})"))
    else:
        print(f"brute force: no estimate from the local shape ({how})")
    if abs(err_last) <= args.rtol:
        out.append((n_last, f"measured: the first grid of 9, 17, 33, ... cells within "
                            f"{args.rtol:g} (depends on where its cells happen to fall)"))
    for n_need, text in out:
        t_bf, c_bf = n_need * per_w, n_need * per_c
        print(f"brute force to {args.rtol:g} relative: {n_need} cells, {text}; {t_bf:.1f} s "
              f"wall, {c_bf:.1f} s CPU at {per_c * 1e3:.1f} ms CPU a cell")
        print(f"  ratio brute force / optimiser: {t_bf / t_opt:.2f}x wall, {c_bf / c_opt:.2f}x "
              f"CPU (target >= 50x)")
    print(f"load average now {os.getloadavg()[0]:.2f}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
