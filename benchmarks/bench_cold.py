"""Cold ``samara solve --json`` processes, A/B against another checkout, CPU and wall.

    python benchmarks/bench_cold.py [--main DIR] [--repeat 3] [--busy] [--first 1]
                                    [--seed NAME] [--set FIELD=VALUE ...]

Each run is a new process ``python -m eqsolve.cli solve SEED --json`` (the README's main command),
timed by wall clock and by the CPU time of the process and its children (``getrusage``; a first
run's gcc included).  With ``--main DIR`` (an unpacked copy of main: ``git -C /work/main archive
REV | tar -x -C DIR``) the two checkouts alternate, ``--repeat`` runs each, in one run of this
script, so that the ratio is measured at one load; the numbers (roots, eigenvalues) of the last
runs are compared.

* warm cache: the compiled libraries already in ``$SAMARA_CACHE`` (a private folder, filled by
  one untimed run of this checkout first);
* ``--first N``: N runs of this checkout each with an empty cache (the compile included), the
  first ``samara solve`` of a model structure.

Target (issue 14): the cold process <= 3 s at 101 panels with one busy process beside
(``--busy``).
"""

from __future__ import annotations

import argparse
import json
import os
import resource
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))
from _timing import busy  # noqa: E402  (benchmarks/_timing.py, the script's own folder)

HERE = Path(__file__).resolve().parents[1]


def run_once(checkout: Path, argv: list, cache: str):
    """(wall s, CPU s of the process and its children, parsed JSON or None, exit code)."""
    env = dict(os.environ, SAMARA_CACHE=cache, PYTHONPATH=str(checkout))
    r0 = resource.getrusage(resource.RUSAGE_CHILDREN)
    t0 = time.perf_counter()
    out = subprocess.run([sys.executable, "-m", "eqsolve.cli", "solve", *argv, "--json"],
                         cwd=checkout, env=env, capture_output=True, text=True, check=False)
    wall = time.perf_counter() - t0
    r1 = resource.getrusage(resource.RUSAGE_CHILDREN)
    cpu = (r1.ru_utime - r0.ru_utime) + (r1.ru_stime - r0.ru_stime)
    try:
        rep = json.loads(out.stdout)
    except json.JSONDecodeError:
        rep = None
    return wall, cpu, rep, out.returncode


def worst_difference(a: dict, b: dict) -> tuple[float, str]:
    """Largest relative difference of the equilibria's numbers (|values| >= 1e-12; a state that
    does not spin has spin ~1e-32 rad/s of rounding either way, and an axis distance of
    |v_h| / |Omega| from it), and where."""
    worst = [0.0, ""]

    def walk(x, y, path):
        if isinstance(x, dict):
            for k in x:
                if k in y:
                    walk(x[k], y[k], f"{path}/{k}")
        elif isinstance(x, list) and isinstance(y, list) and len(x) == len(y):
            for i, (p, q) in enumerate(zip(x, y)):
                walk(p, q, f"{path}[{i}]")
        elif isinstance(x, float) and isinstance(y, float):
            big = max(abs(x), abs(y))
            if big < 1e-12 or ("axis_distance" in path and big > 1e20):
                return
            d = abs(x - y) / big
            if d > worst[0]:
                worst[:] = [d, path]

    walk(a["equilibria"], b["equilibria"], "equilibria")
    return worst[0], worst[1]


def summary(label, runs):
    w = [r[0] for r in runs]
    c = [r[1] for r in runs]
    print(f"  {label}: wall {' / '.join(f'{x:.2f}' for x in w)} s (median "
          f"{statistics.median(w):.2f}), CPU {' / '.join(f'{x:.2f}' for x in c)} s (median "
          f"{statistics.median(c):.2f}); exit {sorted({r[3] for r in runs})}")
    return statistics.median(w), statistics.median(c)


def main(argv=None):
    ap = argparse.ArgumentParser()
    ap.add_argument("--main", type=Path, help="an unpacked checkout to compare against (A/B)")
    ap.add_argument("--repeat", type=int, default=3)
    ap.add_argument("--first", type=int, default=1,
                    help="runs of this checkout with an empty cache (0: none)")
    ap.add_argument("--seed", default="mahogany_reference")
    ap.add_argument("--set", action="append", default=[],
                    help="seed overrides (default: none, the README's plain samara solve)")
    ap.add_argument("--busy", action="store_true",
                    help="one other CPU-bound process beside, as the issue's targets are stated")
    args = ap.parse_args(argv)
    solve_args = [args.seed, *sum((["--set", o] for o in args.set), [])]
    print(f"{os.cpu_count()} cores; load average at start {os.getloadavg()[0]:.2f}; busy "
          f"process beside: {'yes' if args.busy else 'no'}; PYTHONDONTWRITEBYTECODE="
          f"{os.environ.get('PYTHONDONTWRITEBYTECODE', '')!r}")
    print(f"command: samara solve {' '.join(solve_args)} --json")
    with busy(args.busy), tempfile.TemporaryDirectory() as tmp:
        warm = str(Path(tmp) / "warm")
        run_once(HERE, solve_args, warm)  # fills the cache (and writes bytecode if allowed)
        if args.main:
            run_once(args.main, solve_args, warm)
        runs = {"this": [], "main": []}
        for _ in range(args.repeat):
            runs["this"].append(run_once(HERE, solve_args, warm))
            if args.main:
                runs["main"].append(run_once(args.main, solve_args, warm))
        first = [run_once(HERE, solve_args, str(Path(tmp) / f"empty{k}"))
                 for k in range(args.first)]
        print(f"warm cache, alternating ({args.repeat} runs each):")
        wt, ct = summary(f"this checkout ({HERE})", runs["this"])
        rep = runs["this"][-1][2]
        if rep is not None:
            print(f"    code: {rep['solver'].get('code', '(not recorded)')}")
            print(f"    {len(rep['equilibria'])} roots: " + ", ".join(
                f"{e['classification']} {e['descent_speed_m_s']:.4f} m/s"
                for e in rep["equilibria"]))
        if args.main:
            wm, cm = summary(f"main ({args.main})", runs["main"])
            print(f"  ratio main / this: wall {wm / wt:.2f}x, CPU {cm / ct:.2f}x")
            rm = runs["main"][-1][2]
            if rep is not None and rm is not None:
                same = len(rm["equilibria"]) == len(rep["equilibria"])
                d, where = worst_difference(rm, rep) if same else (float("nan"), "")
                print(f"  same number of roots: {same}; largest relative difference "
                      f"{d:.1e} ({where})")
        if first:
            print("empty cache (the first run on this model structure, compile included):")
            summary("this checkout", first)
            if first[-1][2] is not None:
                print(f"    code: {first[-1][2]['solver'].get('code')}")
        print("target: <= 3 s (cold process, 101 panels, one busy process beside)")
    print(f"load average at the end {os.getloadavg()[0]:.2f}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
