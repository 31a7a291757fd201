"""``samara solve``: steady autorotation equilibria, their stability, and the momentum-theory block."""

from __future__ import annotations

import json
import math
import sys
import time

from dynamics import momentum_theory as mt
from dynamics.model import SamaraModel
from dynamics.quantities import flat_disc_radius_m

from .equilibrium import MAP_PANELS, EquilibriumProblem, SolveResult
from ._cli_base import inputs_of
from .errors import InvalidInput
from ._progress import Steps
from .versions import versions


#: panel count above which ``samara solve`` runs on compiled code (:func:`solve_report`): the
#: attitude map's coarse model (``equilibrium.MAP_PANELS``), below which the multistart is
#: already on the full model and takes about a second uncompiled
COMPILE_ABOVE_PANELS = MAP_PANELS


def solve_report(seed, physics="default", sensitivities=False,
                 thorough=False, progress=None, compile=None) -> tuple[dict, SolveResult]:
    """Solve ``seed`` and build the JSON-able report (the ``--json`` output).  ``progress(text)``
    is called as each long step starts.

    ``compile``: the equilibrium residual, its Jacobian, the attitude map's inner system and
    the stability Jacobian as generated C (``EquilibriumProblem(compile=True)``), compiled
    once per model structure (panel count, physics, tables) and then loaded from the disk
    cache (``$SAMARA_CACHE``): the first run on a new structure pays the compile (tens of
    seconds at 101 panels on a loaded machine), later ones skip the symbolic differentiation
    and the virtual machine of the uncompiled path (a cold 101-panel ``samara solve``
    2.0-2.4x less CPU, docs/performance.md).  The roots and eigenvalues are those of the
    uncompiled path to rounding (1e-12 relative on the reference seed).  ``None`` (default): compiled above
    ``COMPILE_ABOVE_PANELS`` strips, where the uncompiled multistart takes seconds; below it
    takes about one and a compile would cost more than it saves over many runs; and not
    with ``sensitivities`` (they differentiate the SX residual)."""
    step = progress or (lambda text: None)
    model = SamaraModel(seed, physics)
    if compile is None:
        # the sensitivities differentiate the problem's SX residual (eqsolve.sensitivity)
        compile = model.n > COMPILE_ABOVE_PANELS and not sensitivities
    code = None
    if compile:
        from dynamics.model import cache_dir

        cached = {f.name for f in cache_dir().glob("*.so")}
        t0 = time.perf_counter()
    prob = EquilibriumProblem(model, compile=compile)
    step("solving the equilibria" + (" (thorough search)" if thorough else ""))
    res = prob.solve(thorough=thorough)
    if compile:  # after the solve: the coarse model's functions are compiled on first use
        code = _code_record(prob, cached, time.perf_counter() - t0)
    eqs = res.equilibria
    disc_radius = eqs[0].disc_radius_m if eqs else flat_disc_radius_m(seed)
    block = mt.summary(seed.mass, disc_radius, seed.planform.max_chord, seed.span,
                       seed.air_density, seed.gravity)
    report = {
        "converged": bool(res.success),
        "equilibria": [e.to_json() for e in eqs],
        "momentum_theory": {
            "descent_speed_m_s": block["descent_speed_m_s"],
            "tip_speed_m_s": block["tip_speed_m_s"],
            "solidity": block["solidity"],
            "delta": block["delta"],
            "disc_radius_m": disc_radius,
            "disc_area_m2": block["disc_area_m2"],
            "disc_loading_N_m2": block["disc_loading_N_m2"],
            "note": "Azuma-Yasuda optimum (paper eqs. 1-2); S = pi R_d^2 with R_d the disc "
                    "radius of the first equilibrium (the flat wing's COM-to-tip-point "
                    "distance if none)",
        },
        "seed": seed.to_dict(),
        "mass_properties": _mass_record(model, seed),
        "physics": model.physics.describe(),
        "versions": versions(),
        "solver": {
            "status": res.status,
            "iterations": res.iterations,
            "wall_time_s": res.wall_time_s,
            "starts": res.starts,
            "failed_starts": res.failed_starts,
            "search": res.search,
            "roots_outside_bounds_not_reported": len(res.rejected),
            "code": code or "CasADi SX virtual machine (not compiled)",
            "method": "damped Newton, then IPOPT feasibility (limited-memory Hessian, exact "
                      "Jacobian), from momentum-theory starts; Newton from a coarse attitude "
                      "grid and the attitude-map brackets; deflation (Farrell et al. 2015) "
                      "from every converged start; each root checked against the documented "
                      "bounds and by the DAE residual at the reported state",
        },
        "conventions": {
            "descent_speed_m_s": "vertical speed of the COM, positive down",
            "spin_rate_rad_s": "omega . n_up, positive anticlockwise seen from above; with the "
                               "wing's +z face up, positive = leading edge first",
            "coning_angle_deg": "span axis above the horizontal, tip up positive",
            "pitch_angle_deg": "chord line against the horizontal, leading edge up positive",
            "eigenvalues": "[re, im] in 1/s of the reduced linearisation (8 states)",
        },
    }
    if sensitivities and eqs:
        from .sensitivity import Sensitivity

        step("building the sensitivity functions (implicit-function theorem)")
        sens = Sensitivity(prob)
        for k, (e, d) in enumerate(zip(eqs, report["equilibria"])):
            step(f"sensitivities of equilibrium {k + 1} of {len(eqs)}")
            d["sensitivities"] = sens.table(e.unknowns)
        report["sensitivities_note"] = (
            "per equilibrium: d(quantity)/d(parameter) in SI units per the parameter's unit, "
            "and the elasticity (p/q) dq/dp, by the implicit-function theorem (exact)")
    return report, res


def _code_record(prob, cached: set, seconds: float) -> str:
    """How the equilibrium functions ran: generated C loaded from the disk cache, compiled in
    this run (the first on a new model structure: panel count, physics, tables), or the SX
    virtual machine (no C compiler, or a wind that varies along the path: no compact graph)."""
    from dynamics.model import cache_dir

    if not prob._r.is_a("External"):
        return "CasADi SX virtual machine (no compiled compact residual for this model)"
    new = sorted({f.name for f in cache_dir().glob("*.so")} - cached)
    if new:
        return (f"generated C, compiled in this run ({len(new)} libraries; build, compile and "
                f"solve {seconds:.1f} s; once per panel count and physics) into {cache_dir()}")
    return f"generated C, loaded from the cache {cache_dir()}"


def _mass_record(model, seed) -> dict:
    """The mass, COM and inertia the model used (from its own parameter vector)."""
    from dynamics.mass_properties import pitch_axis_chord_fraction

    M, com, inertia, area = model.mass_numeric()
    return {"mass_kg": M, "com_m": [float(com[0]), float(com[1])],
            "inertia_about_com_kg_m2": inertia.tolist(), "wing_area_m2": area,
            "pitch_axis_chord_fraction": {f"{e:g}": v for e, v in
                                          pitch_axis_chord_fraction(seed).items()},
            "note": "COM (x1 aft of the leading-edge line, y1 from the root); pitch axis: "
                    "(x1_cm - le) / c where the spanwise body axis crosses the chord at 50, 75, "
                    "90 % span"}


def format_report(rep: dict) -> str:
    lines = [f"seed {rep['seed']['name']}   physics {rep['physics']}"]
    mtb = rep["momentum_theory"]
    lines.append(f"momentum theory (Azuma-Yasuda): descent {mtb['descent_speed_m_s']:.3f} m/s, "
                 f"tip speed {mtb['tip_speed_m_s']:.3f} m/s, solidity {mtb['solidity']:.4f}")
    sol = rep["solver"]
    lines.append(f"solver: {sol['status']}, {sol['starts']} starts ({sol['failed_starts']} did "
                 f"not converge), {sol['iterations']} IPOPT iterations, "
                 f"{sol['wall_time_s']:.2f} s")
    if "compiled in this run" in sol.get("code", ""):
        lines.append(f"code: {sol['code']}; later runs load them")
    if not rep["equilibria"]:
        lines.append("NO EQUILIBRIUM CONVERGED")
        return "\n".join(lines)
    hdr = (f"{'#':>2} {'class':13} {'descent':>8} {'spin':>8} {'spin':>6} {'coning':>7} "
           f"{'pitch':>7} {'tip':>6} {'C_T':>6} {'a':>6} {'flow':>10} {'stable':>6} "
           f"{'max Re':>8} {'mode':>8} {'axis':>7}")
    units = (f"{'':>2} {'':13} {'m/s':>8} {'rad/s':>8} {'rev/s':>6} {'deg':>7} {'deg':>7} "
             f"{'m/s':>6} {'':>6} {'':>6} {'':>10} {'':>6} {'1/s':>8} {'':>8} {'mm':>7}")
    lines += [hdr, units]
    for k, e in enumerate(rep["equilibria"]):
        ld = e.get("least_damped_mode", {})
        flow = "windmill" if e["flow_state"] == "windmill" else "turbulent"
        lines.append(
            f"{k + 1:>2} {e['classification']:13} {e['descent_speed_m_s']:8.3f} "
            f"{e['spin_rate_rad_s']:8.2f} {e['spin_rate_rev_s']:6.2f} "
            f"{e['coning_angle_deg']:7.2f} {e['pitch_angle_deg']:7.2f} {e['tip_speed_m_s']:6.2f} "
            f"{e['thrust_coefficient']:6.3f} {e['axial_induction']:6.3f} {flow:>10} "
            f"{'yes' if e['stable'] else 'no':>6} {e.get('max_real_eigenvalue_1_s', math.nan):8.3f} "
            f"{ld.get('mostly_moves', ''):>8} "
            f"{_axis(e.get('axis_distance_m')):>7}")
    lines.append("residual (scaled max-norm): " + ", ".join(
        f"{e['residual_norm']:.1e}" for e in rep["equilibria"]))
    return "\n".join(lines)


def _axis(r) -> str:
    """Distance from the COM to the spin axis, printed in mm ('-' for a state that does not
    spin: it has no spin axis)."""
    return "-" if r is None else f"{1e3 * r:.3g}"


def run_solve(seed, args) -> int:
    sens = getattr(args, "sensitivities", False)
    # progress lines only where the solve is long: the sensitivities or the thorough search
    steps = Steps("solve", quiet=getattr(args, "quiet", False)
                  or not (sens or getattr(args, "thorough", False)))
    code = getattr(args, "code", "auto")
    if code == "compiled" and sens:
        raise InvalidInput("--code compiled cannot be combined with --sensitivities (they "
                           "differentiate the uncompiled residual): use --code auto or uncompiled")
    rep, res = solve_report(seed, args.physics, sens, getattr(args, "thorough", False),
                            progress=steps,
                            compile={"auto": None, "compiled": True, "uncompiled": False}[code])
    rep["inputs"] = inputs_of(args)
    if args.json:
        print(json.dumps(rep, indent=2))
    else:
        print(format_report(rep))
        if sens and rep["equilibria"]:
            print(format_sensitivities(rep))
    if not res.success:
        print(f"samara: no equilibrium converged (solver status: {res.status}; "
              f"{res.starts} starts tried)", file=sys.stderr)
        return 1
    return 0


#: quantities of the sensitivity table, with the short column names printed
SENSITIVITY_COLUMNS = (("descent_speed_m_s", "descent"), ("spin_rate_rad_s", "spin"),
                       ("coning_angle_deg", "coning"), ("pitch_angle_deg", "pitch"),
                       ("max_real_eigenvalue_1_s", "max Re"))


def format_sensitivities(rep: dict, rows: int = 12) -> str:
    """Elasticities (p/q) dq/dp of every equilibrium: one table per equilibrium, the ``rows``
    parameters that move the descent speed most first; all of them (and the derivatives) are in
    ``--json``."""
    lines = []
    for k, e in enumerate(rep["equilibria"]):
        tab = e.get("sensitivities")
        if not tab:
            continue
        cols = [(q, name) for q, name in SENSITIVITY_COLUMNS if q in tab]
        params = list(tab[cols[0][0]])

        def key(name):
            el = tab["descent_speed_m_s"][name]["elasticity"]
            return -abs(el) if el is not None else 0.0

        shown = sorted(params, key=key)[:rows]
        lines += ["", f"elasticities (p/q) dq/dp of equilibrium {k + 1} ({e['classification']}): "
                      "a 1 % change of the parameter changes the quantity by this many %"]
        lines.append(f"{'parameter':32}" + "".join(f"{name:>10}" for _, name in cols))
        for name in shown:
            cells = []
            for q, _ in cols:
                el = tab[q][name]["elasticity"]
                cells.append(f"{'-' if el is None else f'{el:+.3f}':>10}")
            lines.append(f"{name:32}" + "".join(cells))
        if len(params) > len(shown):
            lines.append(f"({len(params) - len(shown)} more parameters and every derivative "
                         "in --json)")
    return "\n".join(lines)
