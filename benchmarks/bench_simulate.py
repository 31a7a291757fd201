"""Time integration at equal accuracy: IDAS (one run, as ``simulate`` does) against scipy's LSODA,
DOP853, Radau and BDF, each at the tolerance that gives the same final-state error against a tight
reference; and 10 s of flight with the default physics.

    python benchmarks/bench_simulate.py [--panels 101] [--duration 3] [--jit] [--repeats 3]

(1) Integrators (physics ``no_induction``: scipy needs an ODE, and without induction the algebraic
    states are w = 0 exactly, so IDAS and scipy integrate the same equations).  The release is the
    paper's vertical one tilted by 5 deg.  Reference: DOP853 at rtol 1e-12 (checked against IDAS at
    1e-12; their difference is printed).  Each method runs at rtol 1e-4 .. 1e-10 (atol = rtol /
    100); the final-state error is e = max_i |x_i - x_ref,i| / (1 + |x_ref,i|).  The time at equal
    error is interpolated in log-log between the tolerances that bracket the target error.  scipy
    gets the CasADi SX Function (and its exact Jacobian for the implicit methods) and, with
    ``--codegen``, also the same two as generated C called through CasADi's buffers ("LSODA C",
    ...: the fastest right-hand side a user can hand scipy from Python); the best of all the
    scipy rows is the reference of the ratio.
    With ``--codegen`` also ``simulate(codegen=True)``, which for this physics (alg = z) integrates
    the compiled ODE at z = 0 with CVODES ("CVODES C"; :mod:`eqsolve.simulate`, *Reduced ODE*); the
    ratio is the fastest SUNDIALS route against the best scipy route.
(2) 10 s of flight, ``default`` physics (N induced velocities as algebraic states): ``simulate``
    wall time (integrator built beforehand; the build time printed separately), plain SX and, with
    ``--codegen``, on the compiled DAE (compile or disk-cache load time printed), A/B in the same
    run against the compiled DAE with IDAS's exact Newton matrix (the 0.4.1 path; the default now
    hands IDAS the block-triangular Schur form, :mod:`eqsolve.simulate`, *Newton matrix*), with
    IDAS's counters (steps, residuals, Jacobians and the CPU inside them).

Every line carries the load average; ratios are measured in the same run; the equal-error table
and the flight lines also give the CPU time of this single-threaded process (what a free core
would take).
Targets (issue 14):
IDAS >= 10x faster than the best scipy route at equal accuracy; 10 s of default flight <= 0.1 s.
"""

from __future__ import annotations

import argparse
import dataclasses
import math
import os
import statistics
import time

import casadi as ca
import numpy as np
from scipy.integrate import solve_ivp

from _timing import busy  # benchmarks/_timing.py (the script's own folder)
from dynamics.model import NumpyCall, SamaraModel, compile_function
from dynamics.seed import load_seed
from eqsolve.simulate import get_simulator, release_state, simulate

RELEASE = {"kind": "vertical", "tilt_deg": 5.0}
RTOLS = (1e-3, 1e-4, 1e-5, 1e-6, 1e-7, 1e-8, 1e-9, 1e-10)
TARGET_ERRORS = (1e-4, 1e-6)
SUNDIALS = ("IDAS", "CVODES C")


def load() -> float:
    return os.getloadavg()[0]


CPU = {}  # the CPU-time median of the last ``med`` call (single-threaded: the time on a free core)


def med(fn, k):
    ts, cs, out = [], [], None
    for _ in range(k):
        t0, c0 = time.perf_counter(), time.process_time()
        out = fn()
        ts.append(time.perf_counter() - t0)
        cs.append(time.process_time() - c0)
    CPU["last"] = statistics.median(cs)
    return statistics.median(ts), out


def err_of(x, ref):
    return float(np.max(np.abs(x - ref) / (1.0 + np.abs(ref))))


def time_at_error(curve, e_target):
    """Log-log interpolation of (error, time) pairs at ``e_target``; None when not bracketed."""
    pts = sorted((e, t) for e, t in curve if e > 0 and np.isfinite(e))
    for (e0, t0), (e1, t1) in zip(pts, pts[1:]):
        if e0 <= e_target <= e1:
            if e1 == e0:
                return min(t0, t1)
            s = (math.log(e_target) - math.log(e0)) / (math.log(e1) - math.log(e0))
            return math.exp(math.log(t0) + s * (math.log(t1) - math.log(t0)))
    return None


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--panels", type=int, default=101)
    ap.add_argument("--duration", type=float, default=3.0,
                    help="simulated seconds of the integrator comparison")
    ap.add_argument("--repeats", type=int, default=3)
    ap.add_argument("--scipy-repeats", type=int, default=1)
    ap.add_argument("--methods", nargs="+", default=["LSODA", "DOP853", "Radau", "BDF"])
    ap.add_argument("--codegen", action="store_true",
                    help="also time IDAS on the compiled DAE (simulate(codegen=True): generated C "
                         "cached on disk; the first run compiles for minutes at 101 panels)")
    ap.add_argument("--skip-compare", action="store_true")
    ap.add_argument("--skip-flight", action="store_true")
    ap.add_argument("--busy", action="store_true",
                    help="run one CPU-bound process beside the benchmark (started and ended here)")
    a = ap.parse_args(argv)
    seed = dataclasses.replace(load_seed("mahogany_reference"), panels=a.panels)
    print(f"{a.panels} panels; load average at start {load():.2f}"
          f"{'; one busy process beside' if a.busy else ''}")
    with busy(a.busy):
        if not a.skip_compare:
            compare(seed, a)
        if not a.skip_flight:
            flight(seed, a)
    return 0


def compare(seed, a):
    mdl = SamaraModel(seed, "no_induction")
    T, H = a.duration, 1.0e4
    x0, _ = release_state(mdl, RELEASE, height=H)
    p = mdl.p0
    f = ca.Function("f_ode", [mdl.sym_x, mdl.sym_p],
                    [ca.substitute(mdl.dae["ode"], mdl.sym_z, ca.DM.zeros(mdl.n))])
    J = ca.Function("J_ode", [mdl.sym_x, mdl.sym_p], [ca.jacobian(f(mdl.sym_x, mdl.sym_p),
                                                                  mdl.sym_x)])

    def rhs(t, x):
        return np.array(f(x, p)).ravel()

    def jac(t, x):
        return np.array(J(x, p))

    fns = {False: (rhs, jac)}
    if a.codegen:
        # scipy's best route from Python: the same ODE and Jacobian as generated C, called
        # through CasADi's buffers (no DM conversion): what a user would hand scipy
        fc, Jc = NumpyCall(compile_function(f)), NumpyCall(compile_function(J))
        fns[True] = (lambda t, x: fc(x, p)[0], lambda t, x: Jc(x, p)[0])

    def scipy_run(method, rtol, compiled=False):
        rhs_, jac_ = fns[compiled]
        kw = {"jac": jac_} if method in ("Radau", "BDF", "LSODA") else {}
        sol = solve_ivp(rhs_, (0.0, T), x0, method=method, rtol=rtol, atol=rtol * 1e-2, **kw)
        return sol.y[:, -1] if sol.success else np.full(len(x0), np.nan), sol.nfev

    def idas_run(rtol, codegen=False):
        r = simulate(mdl, T, release=RELEASE, height=H, rtol=rtol, atol=rtol * 1e-2,
                     codegen=codegen)
        return r.x[-1] if r.success else np.full(len(x0), np.nan)

    t0 = time.perf_counter()
    ref, _ = scipy_run("DOP853", 1e-12)
    t_ref = time.perf_counter() - t0
    ref_idas = idas_run(1e-12)
    print(f"\n(1) {T:g} s of the tilted vertical release, physics no_induction; reference DOP853 "
          f"rtol 1e-12 ({t_ref:.1f} s); IDAS at 1e-12 differs from it by e = "
          f"{err_of(ref_idas, ref):.1e}")
    curves, cpu = {}, {}  # (error, wall time) and (error, CPU time) per method
    print(f"{'method':8s} {'rtol':>7s} {'error e':>9s} {'time s':>8s} {'load':>6s}")
    for rtol in RTOLS:
        idas_run(rtol)  # builds (and caches) the integrator: not part of the time
        t, x = med(lambda: idas_run(rtol), a.repeats)
        e = err_of(x, ref)
        curves.setdefault("IDAS", []).append((e, t))
        cpu.setdefault("IDAS", []).append((e, CPU["last"]))
        print(f"{'IDAS':8s} {rtol:7.0e} {e:9.2e} {t:8.3f} {load():6.2f}", flush=True)
    if a.codegen:
        t0 = time.perf_counter()
        idas_run(1e-6, True)
        print(f"  (compiled DAE: compile or disk-cache load {time.perf_counter() - t0:.1f} s; "
              f"simulate(codegen=True) integrates the reduced ODE with CVODES)")
        for rtol in RTOLS:
            idas_run(rtol, True)
            t, x = med(lambda: idas_run(rtol, True), a.repeats)
            e = err_of(x, ref)
            curves.setdefault("CVODES C", []).append((e, t))
            cpu.setdefault("CVODES C", []).append((e, CPU["last"]))
            print(f"{'CVODES C':8s} {rtol:7.0e} {e:9.2e} {t:8.3f} {load():6.2f}", flush=True)
    for method in a.methods:
        for compiled in fns:
            name = method + (" C" if compiled else "")
            for rtol in RTOLS:
                if method in ("Radau", "BDF") and rtol < 1e-8:
                    continue  # minutes per run in pure-Python step control; bracketed above
                t, (x, nfev) = med(lambda: scipy_run(method, rtol, compiled), a.scipy_repeats)
                e = err_of(x, ref)
                curves.setdefault(name, []).append((e, t))
                cpu.setdefault(name, []).append((e, CPU["last"]))
                print(f"{name:8s} {rtol:7.0e} {e:9.2e} {t:8.3f} {load():6.2f}  nfev {nfev}",
                      flush=True)
    for what, cv in (("wall", curves), ("CPU", cpu)):
        equal_error_table(what, cv)


def equal_error_table(what, curves):
    print(f"\n{what} time at equal final-state error (log-log interpolation):")
    print(f"{'error':>7s} " + " ".join(f"{k:>8s}" for k in curves) + f" {'best scipy':>11s}"
          f" {'ratio':>7s} {'target':>7s}")
    for e_t in TARGET_ERRORS:
        ts = {k: time_at_error(c, e_t) for k, c in curves.items()}
        sc = [v for k, v in ts.items() if k not in SUNDIALS and v is not None]
        best = min(sc) if sc else None
        su = [v for k, v in ts.items() if k in SUNDIALS and v is not None]
        fastest = min(su) if su else None
        ratio = best / fastest if best and fastest else None
        row = " ".join(f"{v:8.3f}" if v is not None else f"{'-':>8s}" for v in ts.values())
        print(f"{e_t:7.0e} {row} {best if best else float('nan'):11.3f} "
              f"{ratio if ratio else float('nan'):6.1f}x {'>= 10x':>7s} "
              f"{'met' if ratio and ratio >= 10 else 'NOT met'}")


def flight(seed, a):
    mdl = SamaraModel(seed, "default")
    H = 1.0e4
    print(f"\n(2) 10 s of flight, physics default, tilted vertical release, rtol 1e-6 / atol 1e-8")
    t0 = time.perf_counter()
    simulate(mdl, 10.0, release=RELEASE, height=H)
    print(f"  first call (builds the integrator)      {time.perf_counter() - t0:8.3f} s  "
          f"load {load():.2f}")
    t, r = med(lambda: simulate(mdl, 10.0, release=RELEASE, height=H), a.repeats)
    print(f"  IDAS plain SX, one run                  {t:8.3f} s  (CPU {CPU['last']:.3f} s)  "
          f"load {load():.2f}  "
          f"({r.message}; {r.stats['idas_runs']} IDAS run(s))  target <= 0.1 s: "
          f"{'met' if t <= 0.1 else 'NOT met'}")
    t1, r1 = med(lambda: simulate(mdl, 10.0, release=RELEASE, height=H, chunk=1.0), a.repeats)
    print(f"  IDAS plain SX, restarted every 1 s      {t1:8.3f} s  load {load():.2f}  "
          f"(ratio restarted / one run {t1 / t:.2f}x)")
    if a.codegen:
        import eqsolve.simulate as sim_mod

        t0 = time.perf_counter()
        get_simulator(mdl, 1e-6, 1e-8, 1 / 200, 200, True)
        simulate(mdl, 10.0, release=RELEASE, height=H, codegen=True)
        print(f"  compile or cache load (gcc)            {time.perf_counter() - t0:8.3f} s")
        # the A/B: a simulator on the compiled DAE with the exact Jacobian (0.4.1's Newton matrix)
        schur = sim_mod._schur_jacobian
        sim_mod._schur_jacobian = lambda jac: jac
        try:
            exact = sim_mod.Simulator(mdl, 1e-6, 1e-8, 1 / 200, 200, True)
        finally:
            sim_mod._schur_jacobian = schur
        new = get_simulator(mdl, 1e-6, 1e-8, 1 / 200, 200, True)
        key = (1e-6, 1e-8, 1 / 200, 200, True)
        rows = {}
        for _ in range(a.repeats):  # alternating, so that both see the same load
            for name, s in (("exact", exact), ("schur", new)):
                sim_mod._SIMULATORS[mdl][key] = s
                tj, rj = med(lambda: simulate(mdl, 10.0, release=RELEASE, height=H,
                                              codegen=True), 1)
                rows.setdefault(name, []).append((tj, CPU["last"], rj))
        sim_mod._SIMULATORS[mdl][key] = new
        for name, label in (("exact", "compiled DAE, exact Newton matrix"),
                            ("schur", "compiled DAE, Schur Newton matrix")):
            tj = statistics.median(r[0] for r in rows[name])
            cj = statistics.median(r[1] for r in rows[name])
            rj = rows[name][-1][2]
            s = exact if name == "exact" else new
            st = s.chunk_integrator(2000).stats()
            print(f"  IDAS {label} {tj:8.3f} s  (CPU {cj:.3f} s)  load {load():.2f}  "
                  f"(max |x_jit - x_plain| {np.max(np.abs(rj.x - r.x)):.1e})  target <= 0.1 s: "
                  f"{'met' if tj <= 0.1 else 'NOT met'}")
            print(f"      IDAS: {st['nsteps']} steps, {st['nfevals']} residuals "
                  f"({st['t_proc_daeF']:.3f} s CPU), {st['n_call_jacF']} Jacobians "
                  f"({st['t_proc_jacF']:.3f} s CPU), {st['nniters']} Newton iterations")
        ce = statistics.median(r[1] for r in rows["exact"])
        cs = statistics.median(r[1] for r in rows["schur"])
        print(f"  CPU ratio exact / Schur Newton matrix   {ce / cs:8.2f}x")


if __name__ == "__main__":
    main()
