"""Speed of the trajectory fit (``samara fit --trajectory``'s library path) against
``scipy.optimize.least_squares`` wrapped around ``simulate`` (issue 17).

    python benchmarks/bench_fit.py                 # small case: 0.3 s drop, 11 strips
    python benchmarks/bench_fit.py --issue         # the issue's case: 3 s, 300 samples, 41 strips
    python benchmarks/bench_fit.py --issue --cold-cache   # the same, compiling from scratch
    python benchmarks/bench_fit.py --duration 0.5 --panels 21 --repeat 3

The data: a synthetic drop of the reference seed (the paper's vertical release tilted 20 deg,
spinning at -5 rad/s about the body z axis) with ``physics.spanwise_cf`` x 1.3 and ``mass``
x 1.1, sampled every 10 ms (height, descent, spin, coning, pitch) and given Gaussian noise of the
stated sigmas (``numpy.random.default_rng(1)``).  Both fits start from the same guess: the two
parameters at 0.9 and 1.05 of their true values and the release tilted 18 deg at -4 rad/s.

* the library: :func:`eqsolve.fit.fit_trajectory`, two parameters plus the release state, by
  its default method (``--method gauss-newton``: Levenberg-Marquardt on single shooting with
  IDAS forward sensitivities of the compiled DAE, :mod:`eqsolve.fit_gn`) or ``--method
  collocation`` (Radau collocation, IPOPT, exact Hessian); its cost 0.5 sum r^2 is the target;
* the reference: ``least_squares`` (trf, 2-point finite differences with relative step
  ``--diff-step``, default 1e-5, ``x_scale='jac'``) over the same unknowns (the quaternion
  normalised inside the residual), each residual one IDAS ``simulate`` (rtol 1e-10, atol 1e-12,
  so that the differences are not integration noise: with scipy's default step 1.5e-8 and
  rtol 1e-8 it stalls at a cost ~3x the library's; with step 1e-6 on the issue's case it stops
  0.18 % above the library's cost, with 1e-5 it reaches it); timed until its cost first
  reaches the library's cost x (1 + 1e-3), or until ``--scipy-budget`` seconds (then the
  ratio is a lower bound).

Prints the medians of ``--repeat`` library fits and the one least_squares run, their ratio
(measured in this run), wall and CPU times (the process and the C compiler it waits for), the
load average before and after, and the library's wall time against the issue's 30 s target
(stated for the issue's case).  The library's first fit of a model includes generating and
compiling its DAE and sensitivity DAE (cached on disk, ``$SAMARA_CACHE``); its compile (or cache
load) time is printed.  ``--cold-cache`` points ``$SAMARA_CACHE`` at an empty directory before
the library's fit (the honest first-run number; least_squares's ``simulate`` then loads the
DAE that fit compiled); without it the cache is as found (warm: a user's second fit).  The machine is shared: read the
ratio, not the absolute times.
"""

from __future__ import annotations

import argparse
import dataclasses
import os
import statistics
import sys
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))

from dynamics.model import SamaraModel  # noqa: E402
from dynamics.seed import load_seed  # noqa: E402
from eqsolve.fit import DropData, fit_trajectory, model_columns  # noqa: E402
from eqsolve.simulate import release_state, simulate  # noqa: E402

VARY = ["physics.spanwise_cf", "mass"]
FACTORS = (1.3, 1.1)
GUESS = (0.9, 1.05)
SIG = {"height": 0.002, "descent": 0.02, "spin": 0.5, "coning": 0.5, "pitch": 0.5}
DT = 0.01
TARGET_S = 30.0
#: release-state components free in both fits (x, y are not measured: fixed)
FREE = list(range(2, 13))


class _Budget(Exception):
    pass


def cpu_time():
    """CPU seconds of this process and of its waited-for children (the C compiler)."""
    t = os.times()
    return time.process_time() + t.children_user + t.children_system


def make_drop(panels, duration, noise=True):
    seed = dataclasses.replace(load_seed("mahogany_reference"), panels=panels)
    m = SamaraModel(seed, "default")
    idx = [m.param_index(n) for n in VARY]
    p = m.p0.copy()
    p[idx] *= np.array(FACTORS)
    x0, _ = release_state(m, {"kind": "vertical", "tilt_deg": 20.0, "omega_b": [0, 0, -5.0]},
                          height=10.0, p=p)
    r = simulate(m, duration, x0=x0, p=p, t_out=DT, rtol=1e-10, atol=1e-12)
    if not r.success:
        raise SystemExit(f"bench_fit: the synthetic drop failed: {r.message}")
    t = np.asarray(r.t)
    mc = model_columns(np.asarray(r.x))
    rng = np.random.default_rng(1)
    cols = {k: (mc[k] + (rng.normal(0, s, t.size) if noise else 0.0), np.full(t.size, s))
            for k, s in SIG.items()}
    x0g, _ = release_state(m, {"kind": "vertical", "tilt_deg": 18.0, "omega_b": [0, 0, -4.0]},
                           height=10.0)
    return m, idx, p[idx].copy(), x0, DropData(t=t, columns=cols), x0g


def library_fit(m, d, x0g, theta_g, method="gauss-newton"):
    f = fit_trajectory(m, d, VARY, x0_guess=x0g, theta_guess=theta_g, method=method)
    res = f.trajectory["result"]
    return f, 0.5 * float(np.sum(np.asarray(res.r) ** 2))


def scipy_fit(m, idx, d, x0g, theta_g, target_cost, budget_s, diff_step=1e-5):
    from scipy.optimize import least_squares

    T = d.duration
    y = np.concatenate([d.columns[k][0] for k in SIG])
    sg = np.concatenate([d.columns[k][1] for k in SIG])
    x_fixed = x0g.copy()
    trace = []   # (elapsed s, cost) of every residual evaluation
    t0 = time.perf_counter()
    c0 = cpu_time()

    def resid(z):
        if time.perf_counter() - t0 > budget_s:
            raise _Budget
        x0 = x_fixed.copy()
        x0[FREE] = z[:len(FREE)]
        x0[3:7] /= np.linalg.norm(x0[3:7])
        p = m.p0.copy()
        p[idx] = z[len(FREE):]
        r = simulate(m, T, x0=x0, p=p, t_out=DT, rtol=1e-10, atol=1e-12)
        if not r.success or len(r.t) != d.t.size:
            out = np.full(y.size, 1e3)
        else:
            mc = model_columns(np.asarray(r.x))
            out = (np.concatenate([mc[k] for k in SIG]) - y) / sg
        trace.append((time.perf_counter() - t0, 0.5 * float(out @ out),
                      cpu_time() - c0))
        return out

    z0 = np.concatenate([x0g[FREE], theta_g])
    final = None
    try:
        sol = least_squares(resid, z0, x_scale="jac", method="trf", diff_step=diff_step)
        final = float(sol.cost)
    except _Budget:
        pass
    total = time.perf_counter() - t0
    cpu = cpu_time() - c0
    reached = next((t for t, c, _ in trace if c <= target_cost * (1 + 1e-3)), None)
    reached_cpu = next((u for _, c, u in trace if c <= target_cost * (1 + 1e-3)), None)
    within = {tol: next(((t, u) for t, c, u in trace if c <= target_cost * (1 + tol)), None)
              for tol in (1e-2, 1e-1)}
    return {"time_to_target_s": reached, "cpu_to_target_s": reached_cpu,
            "time_within": within, "total_s": total,
            "cpu_s": cpu, "evaluations": len(trace),
            "best_cost": min(c for _, c, _ in trace) if trace else float("nan"),
            "final_cost": final, "budget_hit": final is None}


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--issue", action="store_true",
                    help="the issue's case: 3 s, 300 samples, 41 strips")
    ap.add_argument("--panels", type=int, default=11)
    ap.add_argument("--duration", type=float, default=0.3)
    ap.add_argument("--repeat", type=int, default=1, help="library fits (median)")
    ap.add_argument("--scipy-budget", type=float, default=1800.0,
                    help="seconds before least_squares is stopped (ratio then a lower bound)")
    ap.add_argument("--diff-step", type=float, default=1e-5,
                    help="least_squares' relative finite-difference step")
    ap.add_argument("--no-scipy", action="store_true")
    ap.add_argument("--cold-cache", action="store_true",
                    help="the library's first fit compiles into an empty $SAMARA_CACHE (a "
                         "temporary directory): the honest first-run time")
    ap.add_argument("--method", default="gauss-newton",
                    choices=("gauss-newton", "collocation", "shooting"),
                    help="the library's method (fit_trajectory's method=)")
    a = ap.parse_args(argv)
    if a.issue:
        a.panels, a.duration = 41, 2.99
    m, idx, true, x0, d, x0g = make_drop(a.panels, a.duration)
    theta_g = true * np.array(GUESS)
    print(f"case: {a.duration:g} s drop, {d.t.size} samples x {len(SIG)} columns, "
          f"{a.panels} strips; fit {', '.join(VARY)} + release state "
          f"({len(FREE)} components)")
    print(f"load average before: {', '.join(f'{v:.2f}' for v in os.getloadavg())} "
          f"({os.cpu_count()} cores)")
    if a.cold_cache:
        import tempfile
        cold = tempfile.mkdtemp(prefix="samara-cold-cache-")
        os.environ["SAMARA_CACHE"] = cold
        print(f"cache: cold ({cold}); the first library fit compiles, least_squares's "
              f"simulate then finds the compiled DAE there")
    else:
        print(f"cache: as found ({os.environ.get('SAMARA_CACHE', '~/.cache/samara-flight')}; "
              f"warm when this case was fitted before)")
    times, cpus, f, cost = [], [], None, None
    for _ in range(a.repeat):
        t0, c0 = time.perf_counter(), cpu_time()
        f, cost = library_fit(m, d, x0g, theta_g, a.method)
        times.append(time.perf_counter() - t0)
        cpus.append(cpu_time() - c0)
    lib = statistics.median(times)
    res = f.trajectory["result"]
    extra = (f"; {res.n_sens} sensitivity ({getattr(res, 'n_sens_loose', 0)} of them loose) "
             f"and {res.n_plain} plain integrations, compile (or cache load) "
             f"{res.compile_time_s:.1f} s" if hasattr(res, "n_sens") else "")
    est = np.array([f.estimates[n] for n in VARY])
    st = f.statistics
    se = [st.std_errors[st.names.index(n)] for n in VARY]
    print(f"library ({a.method}): median wall {lib:.1f} s over {a.repeat} "
          f"(all: {', '.join(f'{t:.1f}' for t in times)}; CPU "
          f"{', '.join(f'{t:.1f}' for t in cpus)}), {f.iterations} iterations{extra}, "
          f"cost {cost:.6g} ({d.t.size * len(SIG)} residuals); estimate / truth - 1 = "
          f"{np.round(est / true - 1, 4)}, in standard errors "
          f"{np.round((est - true) / np.array(se, float), 2)}")
    verdict = "meets" if lib <= TARGET_S else "misses"
    print(f"library wall time {lib:.1f} s against the 30 s target (stated for 3 s, 41 strips): "
          f"{verdict}")
    if a.no_scipy:
        return 0
    s = scipy_fit(m, idx, d, x0g, theta_g, cost, a.scipy_budget, a.diff_step)
    print(f"scipy least_squares around simulate: {s['evaluations']} simulations, "
          f"{s['total_s']:.1f} s wall ({s['cpu_s']:.1f} s CPU) in all, best cost "
          f"{s['best_cost']:.6g}"
          + (" (stopped at the budget)" if s["budget_hit"] else f", final {s['final_cost']:.6g}"))
    if s["time_to_target_s"] is not None:
        print(f"  reached the library's cost (x 1.001) after {s['time_to_target_s']:.1f} s "
              f"wall, {s['cpu_to_target_s']:.1f} s CPU; ratio scipy / library = "
              f"{s['time_to_target_s'] / lib:.2f} in wall time, "
              f"{s['cpu_to_target_s'] / statistics.median(cpus):.2f} in CPU time (target >= 10)")
    else:
        print(f"  never reached the library's cost (x 1.001); ratio > "
              f"{s['total_s'] / lib:.2f} in wall time, > {s['cpu_s'] / statistics.median(cpus):.2f}"
              f" in CPU time (lower bounds; target >= 10)")
    for tol, tu in s["time_within"].items():
        if tu is not None:
            print(f"  within {tol:g} of the library's cost after {tu[0]:.1f} s wall, "
                  f"{tu[1]:.1f} s CPU (ratio {tu[0] / lib:.2f} wall, "
                  f"{tu[1] / statistics.median(cpus):.2f} CPU)")
    print(f"load average after: {', '.join(f'{v:.2f}' for v in os.getloadavg())}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
