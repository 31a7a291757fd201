"""Run every issue-14 benchmark once, one after the other, and print the lines that state a target.

    python benchmarks/run_targets.py [--out DIR] [--only NAME ...] [--main DIR] [--quiet-machine]

Each benchmark runs in its own process with one CPU-bound process beside it (``--busy``), as the
issue's targets are stated, unless ``--quiet-machine`` is given.  The full output of each goes to
``DIR/NAME.txt`` (default ``benchmarks/results/<UTC time>/``) with the load average before and
after; the summary printed at the end is every line of those outputs that mentions a target, under
the benchmark's name.  The numbers are only comparable within one benchmark's output (its ratios
are measured in one run); the load is printed beside them for that reason.
"""

from __future__ import annotations

import argparse
import datetime as _dt
import os
import subprocess
import sys
import time
from pathlib import Path

HERE = Path(__file__).resolve().parent

#: name -> arguments of the benchmark script (101 panels, as the issue's table)
BENCHMARKS = {
    "model": ["bench_model.py", "--panels", "101"],
    "equilibrium": ["bench_equilibrium.py", "--compile", "--skip-integration"],
    "continuation": ["bench_continuation.py", "--compile", "--skip-boundary"],
    "simulate": ["bench_simulate.py", "--codegen"],
    "optimise": ["bench_optimise.py", "--panels", "101"],
    "cold": ["bench_cold.py", "--repeat", "3", "--first", "1"],
}
#: how each benchmark takes an older unpacked version for an A/B in the same run (``--main DIR``)
AGAINST = {"continuation": "--against", "cold": "--main"}


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", type=Path, default=None)
    ap.add_argument("--only", nargs="+", choices=sorted(BENCHMARKS), default=None)
    ap.add_argument("--main", type=Path, default=None,
                    help="an unpacked older version (git archive REV | tar -x -C DIR): the "
                         "benchmarks that can A/B against it do, in the same run")
    ap.add_argument("--quiet-machine", action="store_true",
                    help="run without the busy process beside (the issue's targets assume one)")
    args = ap.parse_args(argv)
    stamp = _dt.datetime.now(_dt.timezone.utc).strftime("%Y%m%dT%H%M%SZ")
    out = args.out or HERE / "results" / stamp
    out.mkdir(parents=True, exist_ok=True)
    names = args.only or list(BENCHMARKS)
    summary = []
    for name in names:
        cmd = [sys.executable, str(HERE / BENCHMARKS[name][0]), *BENCHMARKS[name][1:]]
        if not args.quiet_machine:
            cmd.append("--busy")
        if args.main is not None and name in AGAINST:
            cmd += [AGAINST[name], str(args.main)]
        load0 = os.getloadavg()[0]
        t0 = time.perf_counter()
        proc = subprocess.run(cmd, capture_output=True, text=True, cwd=HERE.parent)
        dt = time.perf_counter() - t0
        load1 = os.getloadavg()[0]
        text = (f"$ {' '.join(cmd[1:])}\n# load {load0:.2f} -> {load1:.2f}, {dt:.0f} s, "
                f"exit {proc.returncode}\n{proc.stdout}{proc.stderr}")
        (out / f"{name}.txt").write_text(text)
        lines = [ln for ln in proc.stdout.splitlines() if "target" in ln.lower()]
        summary.append(f"== {name} (exit {proc.returncode}, {dt:.0f} s, load {load0:.2f} -> "
                       f"{load1:.2f})")
        summary.extend("  " + ln.strip() for ln in lines)
        print(summary[-len(lines) - 1], flush=True)
    text = "\n".join(summary) + "\n"
    (out / "summary.txt").write_text(text)
    print(f"\n{text}outputs in {out}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
