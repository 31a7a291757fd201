"""The evidence that chooses the default (issue 15, 0.4.x): physics x seed anatomy x COM shift.

``python -m studies.physics_terms.decision --out OUT [--panels N] [--shard I/N]`` runs, for
each physics preset of :data:`PHYSICS` (``default``, ``revolving_plate_cp``, ``revolving``) and
each seed of :data:`SEEDS` (``mahogany_reference``, ``mahogany_vein``, the assumed-anatomy
``mahogany_le_vein`` and ``palmatum``), with the seed's COM moved along the chord by each shift
of :data:`COM_SHIFTS_M` (0, -1, -0.5, +0.5, +1 mm; + is aft; ``nut.com = [x_cm + dx, y_cm]``, so
the nut moves and the wing does not), the study's own :func:`~studies.physics_terms.__main__.run_variant`:
every root with its stability, the five releases of the brief (tilted vertical, flat, three
seeded random attitudes) classified against the roots, with the height fallen when descent and
spin came within 1 % of the reported root for good, and the mass-doubling factor.

Each case is written to ``OUT/cases/<seed>__<physics>__<shift>.json`` as soon as it is done, and
a case already there is not run again, so the study can be split over processes
(``--shard 0/2`` and ``--shard 1/2``) and resumed; a run without ``--shard`` (or with
``--assemble``) then writes, from whatever cases are present:

* ``decision_summary.csv`` (one row per case, with the pitch axis at 50 / 75 / 90 % span, the
  COM the model used and the Done-when checks), ``decision_releases.csv``,
  ``decision_equilibria.csv``;
* ``decision.md``: the base table (no shift), the robustness table (the checks at each shift)
  and the Done-when table per configuration.

Done-when checks (issue 15): mahogany seeds, a stable autorotation at 0.5-1.0 m/s, coning
5-30 deg, |pitch| <= 10 deg (``eq``); at least 4 of 5 releases within 1 % of it after at most
1 m of fall and none ending faster than 3 m/s (``rel``); the palmatum, a stable autorotation
within +-25 % of 1.2 m/s and 130.9 rad/s (Lee, Lee & Sohn 2014) with coning 12-32 deg (``eq``) and
the same release check (``rel``); on both a mass-doubling factor 1.3-1.6 (``mass``).  A
configuration is *robust* when its checks hold at every COM shift.
"""
from __future__ import annotations

import dataclasses
import json
import math
import time
from pathlib import Path

from dynamics.mass_properties import numeric_mass_properties, pitch_axis_chord_fraction
from dynamics.physics import PRESETS
from dynamics.seed import SeedError, apply_overrides, load_seed
from eqsolve.simulate import SteadyDetector

from .. import _output as io

STUDY = "physics_terms.decision"
SEEDS = ("mahogany_reference", "mahogany_vein", "mahogany_le_vein", "palmatum")
PHYSICS = ("default", "revolving_plate_cp", "revolving")
#: chordwise COM shifts (m, + aft), the base first
COM_SHIFTS_M = (0.0, -0.001, -0.0005, 0.0005, 0.001)
FULL = {"panels": 21, "duration_s": 8.0, "releases": 5}
QUICK = {"panels": 15, "duration_s": 2.0, "releases": 2, "seeds": ("mahogany_le_vein",),
         "physics": ("revolving_plate_cp",), "shifts": (0.0, 0.0005)}

#: issue 15's Done-when targets
MAHOGANY_DESCENT_M_S = (0.5, 1.0)
MAHOGANY_CONING_DEG = (5.0, 30.0)
PITCH_MAX_DEG = 10.0
#: Lee, Lee & Sohn 2014 (Exp. Fluids 55:1718), A. palmatum: 1.2 m/s, 130.9 rad/s; +-25 %
PALMATUM_DESCENT_M_S = (0.75 * 1.2, 1.25 * 1.2)
PALMATUM_SPIN_RAD_S = (0.75 * 130.9, 1.25 * 130.9)
PALMATUM_CONING_DEG = (12.0, 32.0)
REACH_M = 1.0
REACH_MIN = 4
FAST_M_S = 3.0
MASS_FACTOR_RANGE = (1.3, 1.6)

SUMMARY_COLUMNS = ["seed", "physics", "com_shift_mm", "com_x_mm", "com_y_mm",
                   "pitch_axis_50", "pitch_axis_75", "pitch_axis_90", "n_roots", "all_classes",
                   "classification", "stable", "descent_speed_m_s", "spin_rate_rad_s",
                   "coning_angle_deg", "pitch_angle_deg", "stability_margin_1_s",
                   "release_outcomes", "releases_reaching_root",
                   "releases_reaching_root_within_1m", "reach_heights_m", "reach_height_max_m",
                   "max_final_descent_m_s", "releases_ending_above_3m_s", "releases_failed",
                   "mass_doubling_factor", "check_eq", "check_rel", "check_mass",
                   "wall_time_s"]


def case_name(seed: str, physics: str, shift: float) -> str:
    return f"{seed}__{physics}__{shift * 1e3:+.1f}mm"


def shifted_seed(name: str, shift: float, panels: int):
    """The bundled seed ``name`` at ``panels`` strips with its COM moved ``shift`` m aft along
    the chord (``nut.com``: the nut moves, the wing mass stays)."""
    seed = apply_overrides(load_seed(name), [f"panels={panels}"])
    if shift:
        x, y = (float(v) for v in numeric_mass_properties(seed).com[:2])
        seed = apply_overrides(seed, [f"nut.com=[{x + shift!r}, {y!r}]"])
    return dataclasses.replace(seed, name=f"{name}@{shift * 1e3:+.1f}mm")


def checks(seed_name: str, s: dict) -> dict:
    """Issue 15's Done-when checks of one case summary (``None`` where not applicable)."""
    auto = s["classification"] == "autorotation" and bool(s["stable"])
    V, W, b = s["descent_speed_m_s"], s["spin_rate_rad_s"], s["coning_angle_deg"]
    if not auto:
        eq = False
    elif seed_name == "palmatum":
        eq = (PALMATUM_DESCENT_M_S[0] <= V <= PALMATUM_DESCENT_M_S[1]
              and PALMATUM_SPIN_RAD_S[0] <= abs(W) <= PALMATUM_SPIN_RAD_S[1]
              and PALMATUM_CONING_DEG[0] <= b <= PALMATUM_CONING_DEG[1])
    else:
        eq = (MAHOGANY_DESCENT_M_S[0] <= V <= MAHOGANY_DESCENT_M_S[1]
              and MAHOGANY_CONING_DEG[0] <= b <= MAHOGANY_CONING_DEG[1]
              and abs(s["pitch_angle_deg"]) <= PITCH_MAX_DEG)
    rel = bool(auto and s["releases_reaching_root_within_1m"] >= REACH_MIN
               and s["releases_ending_above_3m_s"] == 0)
    mf = s["mass_doubling_factor"]
    mass = None if mf is None or math.isnan(mf) else bool(
        MASS_FACTOR_RANGE[0] <= mf <= MASS_FACTOR_RANGE[1])
    return {"check_eq": bool(eq), "check_rel": rel, "check_mass": mass}


def run_case(seed_name: str, physics: str, shift: float, cfg: dict) -> dict:
    from .__main__ import releases, run_variant

    t0 = time.perf_counter()
    try:
        seed = shifted_seed(seed_name, shift, cfg["panels"])
    except SeedError as exc:
        # e.g. the palmatum's nut already sits on the leading edge: a COM 1 mm further forward
        # needs the nut outside the wing.  Recorded as a case that cannot be built.
        s = {c: None for c in SUMMARY_COLUMNS}
        s.update(seed=seed_name, physics=physics, com_shift_mm=shift * 1e3,
                 classification="not buildable", all_classes=str(exc), stable=False,
                 release_outcomes="–", releases_reaching_root=0,
                 releases_reaching_root_within_1m=0, releases_ending_above_3m_s=0,
                 releases_failed=0, check_eq=False, check_rel=False, check_mass=None,
                 wall_time_s=time.perf_counter() - t0)
        return {"summary": s, "equilibria": [], "releases": []}
    mp = numeric_mass_properties(seed)
    pa = pitch_axis_chord_fraction(seed)
    rels = releases(cfg["releases"])
    eq_rows, rel_rows, summ = run_variant(seed, physics, PRESETS[physics], rels,
                                          cfg["duration_s"], mass=True)
    reach = [r["reach_height_fallen_m"] for r in rel_rows if r["reaches_reported_root"]]
    ok = [r for r in rel_rows if r["ends_in"] != "failed"]
    s = {"seed": seed_name, "physics": physics, "com_shift_mm": shift * 1e3,
         "com_x_mm": float(mp.com[0]) * 1e3, "com_y_mm": float(mp.com[1]) * 1e3,
         "pitch_axis_50": pa[0.5], "pitch_axis_75": pa[0.75], "pitch_axis_90": pa[0.9]}
    for k in ("n_roots", "all_classes", "classification", "stable", "descent_speed_m_s",
              "spin_rate_rad_s", "coning_angle_deg", "pitch_angle_deg", "stability_margin_1_s",
              "release_outcomes", "releases_reaching_root", "releases_reaching_root_within_1m",
              "reach_height_max_m", "releases_ending_above_3m_s", "releases_failed",
              "mass_doubling_factor"):
        v = summ.get(k)
        s[k] = bool(v) if k == "stable" else v
    s["reach_heights_m"] = " ".join(f"{h:.2f}" for h in reach)
    s["max_final_descent_m_s"] = max((r["final_descent_speed_m_s"] for r in ok),
                                     default=math.nan)
    s.update(checks(seed_name, s))
    s["wall_time_s"] = time.perf_counter() - t0
    for r in eq_rows + rel_rows:
        r["seed"], r["com_shift_mm"] = seed_name, shift * 1e3
    return {"summary": s, "equilibria": eq_rows, "releases": rel_rows}


def _json_default(v):
    if isinstance(v, float) and math.isnan(v):
        return None
    if hasattr(v, "item"):
        return v.item()
    return str(v)


def _clean(o):
    """NaN -> None recursively (strict JSON)."""
    if isinstance(o, dict):
        return {k: _clean(v) for k, v in o.items()}
    if isinstance(o, list):
        return [_clean(v) for v in o]
    if isinstance(o, float) and math.isnan(o):
        return None
    if hasattr(o, "item") and not isinstance(o, (str, bytes)):
        return _clean(o.item())
    return o


def cases(cfg: dict):
    return [(s, p, d) for d in cfg.get("shifts", COM_SHIFTS_M)
            for s in cfg.get("seeds", SEEDS) for p in cfg.get("physics", PHYSICS)]


def _nan(v):
    return math.nan if v is None else v


def _f(v, spec=".3g"):
    if v is None or (isinstance(v, float) and math.isnan(v)):
        return "–"
    return format(v, spec)


def _reach(s: dict) -> float:
    """The largest height after which a release stayed within 1 % of the reported root, shown
    only when that root is an autorotation (a release settling into a reported dart is not a
    release reaching the autorotation)."""
    return (_nan(s["reach_height_max_m"]) if s["classification"] == "autorotation"
            else math.nan)


def _mark(v) -> str:
    return "–" if v is None else ("yes" if v else "**no**")


def markdown(summaries: list[dict], cfg: dict) -> str:
    by = {(s["seed"], s["physics"], round(s["com_shift_mm"], 3)): s for s in summaries}
    seeds = [x for x in cfg.get("seeds", SEEDS)]
    phys = [x for x in cfg.get("physics", PHYSICS)]
    lines = ["### Base (COM as in the seed file)", "",
             "| seed | pitch axis 50/75/90 % | physics | root | stable | V (m/s) | Ω (rad/s) | "
             "coning (°) | pitch (°) | margin (1/s) | 5 releases end in | ≤ 1 m | reached by (m) "
             "| max final V (m/s) | V(2M)/V(M) | eq | rel | mass |",
             "|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|"]
    for sd in seeds:
        for ph in phys:
            s = by.get((sd, ph, 0.0))
            if s is None:
                continue
            pa = (f"{100 * s['pitch_axis_50']:.1f}/{100 * s['pitch_axis_75']:.1f}/"
                  f"{100 * s['pitch_axis_90']:.1f}")
            lines.append(
                f"| {sd} | {pa} | {ph} | {s['classification']} | "
                f"{'yes' if s['stable'] else 'no'} | {_f(_nan(s['descent_speed_m_s']))} | "
                f"{_f(_nan(s['spin_rate_rad_s']))} | {_f(_nan(s['coning_angle_deg']))} | "
                f"{_f(_nan(s['pitch_angle_deg']), '.2g')} | "
                f"{_f(_nan(s['stability_margin_1_s']), '.2g')} | {s['release_outcomes']} | "
                f"{s['releases_reaching_root_within_1m']} | "
                f"{_f(_reach(s), '.2f')} | "
                f"{_f(_nan(s['max_final_descent_m_s']))} | "
                f"{_f(_nan(s['mass_doubling_factor']))} | {_mark(s['check_eq'])} | "
                f"{_mark(s['check_rel'])} | {_mark(s['check_mass'])} |")
    shifts = [d for d in cfg.get("shifts", COM_SHIFTS_M) if d]
    if shifts:
        head = " | ".join(f"{d * 1e3:+.1f} mm" for d in sorted(shifts))
        lines += ["", "### Robustness: the COM moved along the chord (+ aft)", "",
                  "Each cell: autorotation root V (m/s) / coning (°) / stable; releases (of 5) that "
                  "reach it / that reach it within 1 m, the largest height after which a release stayed "
                  "within 1 % (m; – if none did); checks eq·rel·mass (y = met, n = not, – = n/a).", "",
                  f"| seed | physics | 0 mm | {head} | robust (eq, rel, mass) |",
                  "|---|---|---|" + "---|" * len(shifts) + "---|"]
        for sd in seeds:
            for ph in phys:
                cells, all_s = [], []
                for d in [0.0] + sorted(shifts):
                    s = by.get((sd, ph, round(d * 1e3, 3)))
                    all_s.append(s)
                    if s is None:
                        cells.append("not run")
                        continue
                    yn = "".join("–" if s[c] is None else ("y" if s[c] else "n")
                                 for c in ("check_eq", "check_rel", "check_mass"))
                    if s["classification"] == "not buildable":
                        cells.append("not buildable (nut outside the wing)")
                        continue
                    root = ("no autorotation" if s["classification"] != "autorotation" else
                            f"{_f(_nan(s['descent_speed_m_s']))} / "
                            f"{_f(_nan(s['coning_angle_deg']), '.3g')}° / "
                            f"{'stable' if s['stable'] else 'unstable'}")
                    n_reach = (s["releases_reaching_root"]
                               if s["classification"] == "autorotation" else 0)
                    cells.append(f"{root}; {n_reach}/{s['releases_reaching_root_within_1m']}, "
                                 f"{_f(_reach(s), '.2f')} m; {yn}")
                done = [s for s in all_s if s is not None]
                rob = ("incomplete" if len(done) < len(all_s) else ", ".join(
                    "–" if any(s[c] is None for s in done) else
                    ("yes" if all(s[c] for s in done) else "no")
                    for c in ("check_eq", "check_rel", "check_mass")))
                lines.append(f"| {sd} | {ph} | " + " | ".join(cells) + f" | {rob} |")
    lines += ["", *done_when(by, seeds, phys, shifts)]
    return "\n".join(lines) + "\n"


def _stable_auto(s) -> bool:
    return s is not None and s["classification"] == "autorotation" and bool(s["stable"])


def done_when(by: dict, seeds, phys, shifts) -> list[str]:
    """Issue 15's Done-when items per configuration (physics x mahogany anatomy; the palmatum
    under the same physics)."""
    aft = sorted(d * 1e3 for d in shifts if d > 0)
    lines = ["### Done-when items per configuration", "",
             "eq / rel / mass: the checks above at the seed file's COM; *COM shifts* counts the "
             "COM positions (of those run) where the check holds; *aft bound*: the first aft "
             "shift whose reported root is no longer a stable autorotation.", "",
             "| mahogany seed | physics | eq | rel (≥ 4 of 5 ≤ 1 m) | mass ×2 | eq at COM shifts "
             "| rel at COM shifts | aft bound within +1 mm | palmatum eq | palmatum rel "
             "| palmatum mass ×2 |",
             "|---|---|---|---|---|---|---|---|---|---|---|"]
    for sd in seeds:
        if sd == "palmatum":
            continue
        for ph in phys:
            b = by.get((sd, ph, 0.0))
            if b is None:
                continue
            runs = [by.get((sd, ph, round(d, 3))) for d in [0.0] + sorted(d * 1e3 for d in shifts)]
            runs = [s for s in runs if s is not None]
            n_eq = sum(bool(s["check_eq"]) for s in runs)
            n_rel = sum(bool(s["check_rel"]) for s in runs)
            bound = "–"
            if _stable_auto(b):
                bound = "not found"
                for d in aft:
                    s = by.get((sd, ph, round(d, 3)))
                    if s is not None and not _stable_auto(s):
                        bound = f"yes, at +{d:.1f} mm ({s['classification']}"
                        bound += ", unstable)" if s["classification"] == "autorotation" else ")"
                        break
            pm = by.get(("palmatum", ph, 0.0))
            pcols = (["–"] * 3 if pm is None else
                     [_mark(pm["check_eq"]), _mark(pm["check_rel"]),
                      _mark(pm["check_mass"]) + ("" if _stable_auto(pm) or pm["check_mass"] is None
                                                 else " (unstable root)")])
            mass = _mark(b["check_mass"]) + ("" if _stable_auto(b) or b["check_mass"] is None
                                             else " (unstable root)")
            lines.append(f"| {sd} | {ph} | {_mark(b['check_eq'])} | {_mark(b['check_rel'])} | "
                         f"{mass} | {n_eq} of {len(runs)} | "
                         f"{n_rel} of {len(runs)} | {bound} | " + " | ".join(pcols) + " |")
    return lines


def assemble(out: Path, cfg: dict, inputs: dict) -> list[dict]:
    summaries, eqs, rels = [], [], []
    for seed, phys, shift in cases(cfg):
        p = out / "cases" / f"{case_name(seed, phys, shift)}.json"
        if not p.exists():
            continue
        d = json.loads(p.read_text())
        s = {k: (math.nan if v is None and k not in ("check_mass",) else v)
             for k, v in d["summary"].items()}
        summaries.append(s)
        eqs += d["equilibria"]
        rels += d["releases"]
    from .__main__ import EQ_COLUMNS, REL_COLUMNS

    comments = io.provenance_lines(STUDY, inputs)
    io.write_csv(out / "decision_summary.csv", SUMMARY_COLUMNS, summaries, comments)
    io.write_csv(out / "decision_equilibria.csv", ["com_shift_mm", *EQ_COLUMNS], eqs, comments)
    io.write_csv(out / "decision_releases.csv", ["com_shift_mm", *REL_COLUMNS], rels, comments)
    table = markdown(summaries, cfg)
    (out / "decision.md").write_text(table)
    print(table)
    return summaries


def run(out: Path, quick: bool, panels: int | None = None, shard: str | None = None,
        assemble_only: bool = False, base_only: bool = False) -> list[dict]:
    from .__main__ import releases

    cfg = dict(QUICK if quick else FULL)
    if panels:
        cfg["panels"] = panels
    if base_only:
        cfg["shifts"] = (0.0,)
    inputs = {"seeds": list(cfg.get("seeds", SEEDS)), "physics": {
        p: PRESETS[p].describe() for p in cfg.get("physics", PHYSICS)},
        "com_shifts_m": list(cfg.get("shifts", COM_SHIFTS_M)),
        "com_shift_override": "nut.com=[x_cm + dx, y_cm] after the seed file",
        "panels": cfg["panels"], "duration_s": cfg["duration_s"],
        "releases": dict(releases(cfg["releases"])),
        "steady_detector": dataclasses.asdict(SteadyDetector(stop=True)),
        "targets": {"mahogany_descent_m_s": MAHOGANY_DESCENT_M_S,
                    "mahogany_coning_deg": MAHOGANY_CONING_DEG, "abs_pitch_max_deg": PITCH_MAX_DEG,
                    "palmatum_descent_m_s": PALMATUM_DESCENT_M_S,
                    "palmatum_spin_rad_s": PALMATUM_SPIN_RAD_S,
                    "palmatum_coning_deg": PALMATUM_CONING_DEG,
                    "releases": f">= {REACH_MIN} of 5 within 1 % after <= {REACH_M} m, none "
                                f"> {FAST_M_S} m/s", "mass_doubling_factor": MASS_FACTOR_RANGE},
        "quick": quick}
    (out / "cases").mkdir(parents=True, exist_ok=True)
    todo = cases(cfg)
    if shard is not None:
        i, n = (int(v) for v in shard.split("/"))
        todo = todo[i::n]
    if not assemble_only:
        for seed, phys, shift in todo:
            p = out / "cases" / f"{case_name(seed, phys, shift)}.json"
            if p.exists():
                continue
            d = run_case(seed, phys, shift, cfg)
            d["inputs"] = inputs
            p.write_text(json.dumps(_clean(d), default=_json_default, indent=1))
            s = d["summary"]
            print(f"  {case_name(seed, phys, shift):45s} {s['classification']:12s} "
                  f"V {_f(_nan(s['descent_speed_m_s']))} releases {s['release_outcomes']} "
                  f"({s['wall_time_s']:.0f} s)", flush=True)
    if shard is None or assemble_only:
        return assemble(out, cfg, inputs)
    return []


def main(argv=None) -> int:
    p = io.parser(__doc__.splitlines()[0])
    p.add_argument("--panels", type=int, default=None,
                   help=f"strips per wing (default {FULL['panels']}; --quick: {QUICK['panels']})")
    p.add_argument("--shard", default=None,
                   help="run only cases i, i+n, ... (I/N), for parallel processes; then run "
                        "once without it (or with --assemble) to write the tables")
    p.add_argument("--assemble", action="store_true",
                   help="only write the tables from the cases already in OUT/cases")
    p.add_argument("--base-only", action="store_true",
                   help="only the COM of the seed files (no shifts), e.g. at 41 panels")
    args = p.parse_args(argv)
    run(args.out, args.quick, args.panels, args.shard, args.assemble, args.base_only)
    return 0


if __name__ == "__main__":
    import sys

    sys.exit(main())
