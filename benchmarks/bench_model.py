"""Cost of the samara DAE: model build, one right-hand-side evaluation (ode + alg) and its Jacobian
with respect to (x, z), for N = 25 .. 401 strips and the ``default`` and ``paper`` physics.

(a) the SX Function called from Python (includes ~tens of microseconds of Python/SWIG overhead
    per call), (b) generated C compiled by :func:`dynamics.model.compile_function` (gcc -O2 for
    small generated code such as the default physics' compact graphs, -O1 for larger), timed per call from Python and, to
    remove the call overhead, as ``Function.map(K, "serial")`` over K copies compiled the same
    way, the map's time divided by K; (c) the compact graph
    (:meth:`SamaraModel.compact_functions`: the per-strip kernel mapped over the strips, the
    Jacobian by the chain rule through the layers) compiled the same way, of (x, z, p) and of
    (x, z, pg) with the parameter-only geometry precomputed (``dae_g``/``jac_g``; the "pg"
    columns); its maps share one parameter vector over the K calls, as a solver's calls do.

The SX graph inlines every strip, so its generated C grows with N and gcc's time grows faster
(minutes at 101 panels): it is compiled only up to ``--sx-codegen-max`` panels.  The compact graph
is compiled at every N.  Per-call times are CPU time of this (single-threaded) process, which on
a shared machine stands for the time on a free core; the load average is printed beside.

Usage::

    python benchmarks/bench_model.py [--panels 25 51 101] [--physics default paper] [--repeat 7]

Compiled libraries go to a fresh temporary ``$SAMARA_CACHE`` unless ``--keep-cache`` is given, so
the compile times printed are real compiles.  Targets at 101 panels (code generation): RHS <= 20 us,
Jacobian <= 100 us per call, cost growing linearly in N.
"""

from __future__ import annotations

import argparse
import contextlib
import dataclasses
import os
import statistics
import tempfile
import time

import casadi as ca
import numpy as np
from _timing import busy  # benchmarks/_timing.py (the script's own folder)


def median_time(fn, repeat, min_time=0.05):
    """Median over ``repeat`` batches of the mean CPU time of one call (s); batches last >=
    min_time."""
    fn()
    t0 = time.process_time()
    fn()
    one = max(time.process_time() - t0, 1e-7)
    inner = max(1, int(min_time / one))
    samples = []
    for _ in range(repeat):
        t0 = time.process_time()
        for _ in range(inner):
            fn()
        samples.append((time.process_time() - t0) / inner)
    return statistics.median(samples)


def timed(fn):
    t0 = time.perf_counter()
    out = fn()
    return out, time.perf_counter() - t0


def bench_one(seed, physics, n, repeat, k_map, jac_codegen_max, rhs_codegen=True):
    from dynamics.model import SamaraModel, compile_function, pack_state

    s = dataclasses.replace(seed, panels=n)
    mdl, t_build = timed(lambda: SamaraModel(s, physics))
    x, z, p = mdl.sym_x, mdl.sym_z, mdl.sym_p
    rhs = ca.Function("rhs", [x, z, p], [mdl.dae["ode"], mdl.dae["alg"]],
                      ["x", "z", "p"], ["xdot", "res"])
    jac, t_jac_build = timed(mdl.jacobian_functions)
    x0 = pack_state(quat=(0.99, 0.1, 0.05, 0.0), v_b=(0.05, -0.02, -1.0),
                    omega_b=(0.5, -0.3, 60.0))
    x0[3:7] /= np.linalg.norm(x0[3:7])
    z0 = np.full(n, 0.1)
    p0 = mdl.p0
    row = {"N": n, "physics": physics, "build_s": t_build, "jac_build_s": t_jac_build,
           "jac_nnz": jac.sparsity_out(0).nnz()}
    row["rhs_sx"] = median_time(lambda: rhs(x0, z0, p0), repeat)
    row["jac_sx"] = median_time(lambda: jac(x0, z0, p0), repeat)
    row["n_instr_rhs"], row["n_instr_jac"] = rhs.n_instructions(), jac.n_instructions()
    c, row["build_c_s"] = timed(mdl.compact_functions)
    row["nodes_c"] = c["jac"].n_nodes()
    pg0 = mdl.extended_params(p0)
    # "_cc": the compact graph of (x, z, p), the geometry in every call; "_cg": of (x, z, pg),
    # the parameter-only geometry precomputed once (what IDAS and the compiled Newton call)
    for name, key, K in (("rhs_cc", "dae", k_map), ("jac_cc", "jac", max(10, k_map // 5)),
                         ("rhs_cg", "dae_g", k_map), ("jac_cg", "jac_g", max(10, k_map // 5))):
        f = c[key]
        par = pg0 if key.endswith("_g") else p0
        fc, t_c = timed(lambda: compile_function(f))
        ref = [rhs(x0, z0, p0)] if key.startswith("dae") else [[jac(x0, z0, p0)]]
        got = fc(x0, z0, par)
        got = got if key.startswith("dae") else [got]
        for a, b in zip(ref[0], got):
            err = float(ca.norm_inf(a - b)) / max(float(ca.norm_inf(a)), 1e-300)
            if err > 1e-12:
                raise RuntimeError(f"compact compiled {key} differs from SX: {err:.2e}")
        row[f"{name}_compile_s"] = t_c
        # K evaluations at one parameter vector (the parameter input shared, not tiled: as a
        # solver calls it)
        fm = f.map(f"map_{key}", "serial", K, [2], [])
        fmc, t_mc = timed(lambda: compile_function(fm))
        X, Z = np.tile(x0[:, None], K), np.tile(z0[:, None], K)
        row[f"{name}_loop"] = median_time(lambda: fmc(X, Z, par), repeat) / K
    jobs = [("rhs", rhs, k_map)] if rhs_codegen and n <= jac_codegen_max else []
    if not jobs:
        for k in ("compile_s", "c_call", "map_compile_s", "c_loop"):
            row[f"rhs_{k}"] = float("nan")
    if n <= jac_codegen_max:
        jobs.append(("jac", jac, max(10, k_map // 5)))
    else:  # gcc -O1 time on the one-function Jacobian grows ~N^2 (45 s at N = 101 default)
        for k in ("compile_s", "c_call", "map_compile_s", "c_loop"):
            row[f"jac_{k}"] = float("nan")
    for name, f, K in jobs:
        fc, t_c = timed(lambda: compile_function(f))
        if fc.class_name() != "External":
            raise RuntimeError(f"compile_function({name}) fell back to the SX function "
                               f"(no working gcc?)")
        # the compiled function must reproduce the SX one
        for a, b in zip(f(x0, z0, p0) if name == "rhs" else [f(x0, z0, p0)],
                        fc(x0, z0, p0) if name == "rhs" else [fc(x0, z0, p0)]):
            err = float(ca.norm_inf(a - b)) / max(float(ca.norm_inf(a)), 1e-300)
            if err > 1e-12:
                raise RuntimeError(f"compiled {name} differs from SX: {err:.2e}")
        row[f"{name}_compile_s"] = t_c
        row[f"{name}_c_call"] = median_time(lambda: fc(x0, z0, p0), repeat)
        fm = f.map(K, "serial")
        fmc, t_mc = timed(lambda: compile_function(fm))
        X, Z, P = np.tile(x0[:, None], K), np.tile(z0[:, None], K), np.tile(p0[:, None], K)
        row[f"{name}_map_compile_s"] = t_mc
        row[f"{name}_c_loop"] = median_time(lambda: fmc(X, Z, P), repeat) / K
        row[f"{name}_K"] = K
    return row


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--panels", type=int, nargs="+", default=[25, 51, 101, 201, 401])
    ap.add_argument("--physics", nargs="+", default=["default", "paper"])
    ap.add_argument("--repeat", type=int, default=7)
    ap.add_argument("--k-map", type=int, default=1000, help="copies in the mapped RHS "
                    "(the Jacobian uses K/5)")
    ap.add_argument("--jac-codegen-max", "--sx-codegen-max", type=int, default=25,
                    help="compile the inlined SX RHS and Jacobian only up to this N (gcc time "
                         "grows faster than N: minutes at 101; larger N print nan)")
    ap.add_argument("--no-rhs-codegen", action="store_true",
                    help="skip compiling the RHS (SX times, build and instruction counts only)")
    ap.add_argument("--keep-cache", action="store_true",
                    help="use the normal $SAMARA_CACHE (repeat runs then skip compiles)")
    ap.add_argument("--busy", action="store_true",
                    help="run one CPU-bound process beside the benchmark (started and ended here)")
    args = ap.parse_args(argv)
    tmp = None
    if not args.keep_cache:
        tmp = tempfile.TemporaryDirectory(prefix="samara-bench-")
        os.environ["SAMARA_CACHE"] = tmp.name
    from dynamics.seed import load_seed
    from eqsolve.versions import versions

    seed = load_seed("mahogany_reference")
    print(f"samara DAE cost, seed {seed.name}; versions {versions()}"
          f"{'; one busy process beside' if args.busy else ''}")
    stack = contextlib.ExitStack()
    stack.enter_context(busy(args.busy))
    print("times: median of one call; 'C loop' = compiled map(K, serial) time / K; us = 1e-6 s")
    for physics in args.physics:
        print(f"\nphysics {physics}")
        print(f"{'':4} {'build':>6} {'build':>6} | {'SX':>7} {'SX C':>7} {'SX':>7} {'SX C':>7} "
              f"{'SX cmp':>7} | {'cmp':>6} {'cmp':>6} {'rhs':>7} {'jac':>7} {'rhs/N':>6} "
              f"{'jac/N':>6} {'rhs pg':>7} {'jac pg':>7} {'nodes':>5} {'load':>5}")
        print(f"{'N':>4} {'SX s':>6} {'cmp s':>6} | {'rhs us':>7} {'rhs us':>7} {'jac us':>7} "
              f"{'jac us':>7} {'jac s':>7} | {'rhs s':>6} {'jac s':>6} {'us':>7} {'us':>7} "
              f"{'ns':>6} {'ns':>6} {'us':>7} {'us':>7} {'':>5} {'':>5}")
        rows = []
        for n in args.panels:
            r = bench_one(seed, physics, n, args.repeat, args.k_map, args.jac_codegen_max,
                          not args.no_rhs_codegen)
            r["load"] = os.getloadavg()[0]
            rows.append(r)
            us = 1e6
            print(f"{n:4d} {r['build_s']:6.3f} {r['build_c_s']:6.3f} | {r['rhs_sx'] * us:7.1f} "
                  f"{r['rhs_c_loop'] * us:7.2f} {r['jac_sx'] * us:7.1f} "
                  f"{r['jac_c_loop'] * us:7.2f} "
                  f"{r['jac_compile_s']:7.2f} | {r['rhs_cc_compile_s']:6.2f} "
                  f"{r['jac_cc_compile_s']:6.2f} {r['rhs_cc_loop'] * us:7.2f} "
                  f"{r['jac_cc_loop'] * us:7.2f} {r['rhs_cc_loop'] / n * 1e9:6.0f} "
                  f"{r['jac_cc_loop'] / n * 1e9:6.0f} {r['rhs_cg_loop'] * us:7.2f} "
                  f"{r['jac_cg_loop'] * us:7.2f} {r['nodes_c']:5d} {r['load']:5.2f}",
                  flush=True)
        if len(rows) > 1:
            a, b = rows[0], rows[-1]
            print(f"  growth {a['N']} -> {b['N']} panels (x{b['N'] / a['N']:.0f}): compiled "
                  f"compact (geometry precomputed) "
                  f"rhs x{b['rhs_cg_loop'] / a['rhs_cg_loop']:.1f}, jac "
                  f"x{b['jac_cg_loop'] / a['jac_cg_loop']:.1f}, jac compile "
                  f"x{b['jac_cg_compile_s'] / a['jac_cg_compile_s']:.1f}; SX build "
                  f"x{b['build_s'] / a['build_s']:.1f}, SX jac instructions "
                  f"x{b['n_instr_jac'] / a['n_instr_jac']:.1f}")
        for r in rows:
            if r["N"] == 101:
                print(f"  targets at 101 panels (compact, compiled, geometry precomputed): rhs "
                      f"{r['rhs_cg_loop'] * 1e6:.1f} us (target <= 20 us), jac "
                      f"{r['jac_cg_loop'] * 1e6:.1f} us (<= 100 us), jac compile "
                      f"{r['jac_cg_compile_s']:.1f} s (<= 10 s); with the geometry in every "
                      f"call rhs {r['rhs_cc_loop'] * 1e6:.1f} us, jac "
                      f"{r['jac_cc_loop'] * 1e6:.1f} us")
    stack.close()
    if tmp is not None:
        tmp.cleanup()


if __name__ == "__main__":
    main()
