"""Equilibrium solve times (medians of repeated runs) at 101 panels.

    python benchmarks/bench_equilibrium.py [--repeat 7] [--seed SEED] [--set FIELD=VALUE ...]
                                           [--busy] [--skip-integration]

Prints
* the warm solve time from the momentum-theory guess (one IPOPT solve on a built problem) of the
  first start that converges, and its IPOPT iterations;
* the warm-started time (Newton from a neighbouring root: the continuation case, the seed's
  mass changed by 0.1 %);
* the full multistart ``solve()``;
* the cold time of ``samara solve --json`` as a separate process;
* the paper's way: integrating from a start near the equilibrium until steady (IDAS), and the ratio.
Targets (issue): warm <= 5 ms, warm-started <= 2 ms, cold process <= 3 s.
"""

from __future__ import annotations

import argparse
import dataclasses
import os
import subprocess
import sys
import time

import numpy as np

from dynamics.model import SamaraModel
from dynamics.seed import apply_overrides, load_seed
from eqsolve.equilibrium import EquilibriumProblem

from _timing import busy, median_time  # benchmarks/_timing.py (the script's own folder)



def cpu_time(fn, repeat):
    """Median CPU time (this process) of ``repeat`` calls: the code's own cost, without the
    time spent waiting for a core on a loaded machine."""
    ts = []
    for _ in range(repeat):
        c0 = time.process_time()
        fn()
        ts.append(time.process_time() - c0)
    return sorted(ts)[len(ts) // 2]


def main(argv=None):
    ap = argparse.ArgumentParser()
    ap.add_argument("--repeat", type=int, default=7)
    ap.add_argument("--seed", default="mahogany_reference")
    ap.add_argument("--compile", action="store_true",
                    help="also time the warm start on the compiled compact residual and Jacobian "
                         "(compiles in seconds; later runs load it from the disk cache)")
    ap.add_argument("--set", action="append", default=None,
                    help="seed overrides; default puts the COM at (2 mm, 23 mm), where the "
                         "default model has a low-coning autorotation")
    ap.add_argument("--busy", action="store_true",
                    help="run one other CPU-bound process beside the benchmark (the issue's "
                         "targets are stated that way)")
    ap.add_argument("--skip-integration", action="store_true",
                    help="leave out the 30 s IDAS comparison at the end")
    args = ap.parse_args(argv)
    with busy(args.busy):
        return _run(args)


def _run(args):
    print(f"{os.cpu_count()} cores; load average at start {os.getloadavg()[0]:.2f}; "
          f"busy process beside: {'yes' if args.busy else 'no'}")
    overrides = args.set if args.set is not None else ["nut.com=[0.002,0.023]"]
    seed = apply_overrides(load_seed(args.seed), overrides)
    t0 = time.perf_counter()
    model = SamaraModel(seed, "default")
    t_model = time.perf_counter() - t0
    t0 = time.perf_counter()
    prob = EquilibriumProblem(model)
    t_prob = time.perf_counter() - t0
    print(f"seed {seed.name} {overrides}, {seed.panels} panels, physics default")
    print(f"model build {t_model * 1e3:.0f} ms, equilibrium problem build {t_prob * 1e3:.0f} ms")

    t_full, res = median_time(prob.solve, max(1, args.repeat // 3))
    print(f"full multistart solve(): median {t_full * 1e3:.0f} ms, {res.starts} starts, "
          f"{len(res.equilibria)} roots")
    if not res.success:
        print("no equilibrium: nothing more to time")
        return 1
    eq = res.equilibria[0]
    print(f"  first root: {eq.classification}, descent {eq.descent_speed_m_s:.4f} m/s, spin "
          f"{eq.spin_rate_rad_s:.2f} rad/s")

    # warm solve from the momentum-theory guesses: the first that converges to a root
    for u0 in prob.momentum_starts():
        ok, u, status, it = prob.solve_from(u0)
        if ok:
            break
    else:
        u0 = None
    if u0 is not None:
        t_warm, (ok, u, status, it) = median_time(lambda: prob.solve_from(u0), args.repeat)
        print(f"warm IPOPT solve from the momentum-theory guess: median {t_warm * 1e3:.2f} ms, "
              f"{it} iterations, status {status} (target <= 5 ms)")
    else:
        print("warm IPOPT solve from the momentum-theory guess: no momentum start converges")
    # IPOPT from the root itself (the floor of an IPOPT call)
    t_ip, (ok, u, status, it) = median_time(lambda: prob.solve_from(eq.unknowns), args.repeat)
    print(f"IPOPT started at the root: median {t_ip * 1e3:.2f} ms, {it} iterations")

    # warm-started: a neighbouring parameter (continuation step)
    p2 = model.params(dataclasses.replace(seed, mass=seed.mass * 1.001))
    t_ws, (ok, u2, rn) = median_time(lambda: prob.solve_warm(eq.unknowns, p2), args.repeat)
    c_ws = cpu_time(lambda: prob.solve_warm(eq.unknowns, p2), args.repeat)
    print(f"warm-started Newton (mass +0.1 %): median {t_ws * 1e3:.2f} ms (CPU {c_ws * 1e3:.2f} ms),"
          f" residual {rn:.1e} (target <= 2 ms)")
    if args.compile:
        t0 = time.perf_counter()
        cprob = EquilibriumProblem(model, compile=True)
        t_c = time.perf_counter() - t0
        t_wsc, (ok, u2, rn) = median_time(lambda: cprob.solve_warm(eq.unknowns, p2),
                                          args.repeat)
        c_wsc = cpu_time(lambda: cprob.solve_warm(eq.unknowns, p2), args.repeat)
        d = float(np.max(np.abs(u2 - prob.solve_warm(eq.unknowns, p2)[1])))
        if u0 is not None:
            c_ip = cpu_time(lambda: prob.solve_from(u0), args.repeat)
            t_ipc, (okc, uc, stc, itc) = median_time(lambda: cprob.solve_from(u0), args.repeat)
            c_ipc = cpu_time(lambda: cprob.solve_from(u0), args.repeat)
            c_rc = cpu_time(lambda: cprob.solve_from(eq.unknowns), args.repeat)
            it_rc = cprob.solve_from(eq.unknowns)[3]
            # a real re-solve: the neighbouring parameter (mass +0.1 %) from the previous root,
            # as the warm Newton below does
            c_rs = cpu_time(lambda: cprob.solve_from(eq.unknowns, p2), args.repeat)
            ok_rs, u_rs, _, it_rs = cprob.solve_from(eq.unknowns, p2)
            du = float(np.max(np.abs(uc - prob.solve_from(u0)[1])))
            print(f"  warm IPOPT on the compiled compact residual (the NLP built once, exact "
                  f"constraint Jacobian, zero Hessian): median {t_ipc * 1e3:.2f} ms wall, "
                  f"CPU {c_ipc * 1e3:.2f} ms against {c_ip * 1e3:.2f} ms plain SX ("
                  f"{c_ip / c_ipc:.2f}x), {itc} iterations, status {stc}; re-solve at mass "
                  f"+0.1 % from the root {c_rs * 1e3:.2f} ms CPU, {it_rs} iterations "
                  f"(converged {ok_rs}); from the root {c_rc * 1e3:.2f} ms CPU, {it_rc} "
                  f"iterations; max |u_compiled - u_plain| {du:.1e} (target <= 5 ms)")
        print(f"  with code generation, compact residual (build + compile or cache load "
              f"{t_c:.1f} s): median {t_wsc * 1e3:.2f} ms (CPU {c_wsc * 1e3:.2f} ms), residual "
              f"{rn:.1e}; ratio plain/compiled {t_ws / t_wsc:.2f}x wall, {c_ws / c_wsc:.2f}x CPU; "
              f"max |u_compiled - u_plain| {d:.1e}")

    # cold process
    def cold():
        return subprocess.run([sys.executable, "-m", "eqsolve.cli", "solve", args.seed, "--json",
                               *sum((["--set", o] for o in overrides), [])],
                              capture_output=True, check=False)

    t_cold, out = median_time(cold, max(1, args.repeat // 2))
    print(f"cold 'samara solve --json' process: median {t_cold:.2f} s (exit {out.returncode}) "
          f"(target <= 3 s)")

    print(f"load average after the cold runs {os.getloadavg()[0]:.2f}")
    if args.skip_integration:
        return 0
    # the paper's way: integrate until steady
    try:
        from eqsolve.simulate import simulate
    except ImportError:
        print("time integration not available: no ratio")
        return 0
    from dynamics.rigid_body import quat_from_n_up

    x0 = np.concatenate([[0, 0, 0], quat_from_n_up(eq.n_up_b), eq.v_b * 0.9, eq.omega_b * 0.9])
    t0 = time.perf_counter()
    try:
        sim = simulate(model, 30.0, x0=x0, progress=False)
        t_sim = time.perf_counter() - t0
        print(f"the paper's way (IDAS from a 10 % perturbed start, 30 s of flight, until steady): "
              f"{t_sim:.2f} s; ratio to the full multistart {t_sim / t_full:.1f}x, to a warm "
              f"IPOPT solve {t_sim / t_ip:.0f}x; reached steady: {getattr(sim, 'steady_time', None)}")
    except Exception as exc:  # noqa: BLE001 - benchmark reports and goes on
        print(f"time integration failed: {exc}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
