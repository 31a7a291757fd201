"""Design optimisation: a known optimum through the same machinery, and the stability
requirement met exactly where it is active."""

from __future__ import annotations

import dataclasses

import casadi as ca
import numpy as np
import pytest

from dynamics.model import SamaraModel
from eqsolve.equilibrium import EquilibriumProblem
from eqsolve.optimise import DesignProblem, optimise, parse_constraint


@pytest.fixture(scope="module")
def setup(autorotating_seed):
    seed = dataclasses.replace(autorotating_seed, panels=21)
    model = SamaraModel(seed, "default")
    prob = EquilibriumProblem(model)
    eq = next(e for e in prob.solve().equilibria if e.classification == "autorotation")
    return model, prob, eq


def test_analytic_objective_reaches_its_known_optimum(setup):
    """Minimise the distance of the nut from a target point with the equilibrium equations as
    constraints: the optimum is the target itself (the equilibrium rides along)."""
    model, prob, eq = setup
    k0, k1 = model.param_index("nut.position[0]"), model.param_index("nut.position[1]")
    target = (0.0012, 0.0185)

    def objective(dp, d, u, p, q):
        return ((p[k0] - target[0]) / 0.01) ** 2 + ((p[k1] - target[1]) / 0.01) ** 2

    r = DesignProblem(prob, ["nut.position"], custom_objective=objective).solve(eq.unknowns)
    assert r.success, r.status
    assert r.design["nut.position[0]"] == pytest.approx(target[0], abs=1e-6 * 0.01)
    assert r.design["nut.position[1]"] == pytest.approx(target[1], abs=1e-6 * 0.01)
    assert prob.residual_norm(r.unknowns, r.p) < 1e-9


def test_stability_margin_is_met_and_active(setup):
    model, prob, eq = setup
    r, log = optimise(prob, eq.unknowns, ["nut.position"], constraints=["stability_margin>=1"])
    assert r.success, (r.status, log)
    lam = r.equilibrium.stability.eigenvalues
    assert np.max(lam.real) <= -1.0 + 1e-6
    # slowest descent pushes against the stability requirement: it is active at the optimum
    assert np.max(lam.real) == pytest.approx(-1.0, abs=1e-5)
    assert prob.residual_norm(r.unknowns, r.p) < 1e-9
    # it beats (or ties) every design of a coarse brute-force grid that meets the margin
    D = DesignProblem(prob, ["nut.position"], constraints=["stability_margin>=1"])
    best = D.stable_start(eq.unknowns, n_per_dim=6)
    assert best is not None
    assert r.equilibrium.descent_speed_m_s <= best[0] + 1e-9


def test_constraint_parser():
    assert parse_constraint("stability_margin>=2") == ("stability_margin", ">=", 2.0)
    assert parse_constraint(" mass = 0.0004") == ("mass", "=", 0.0004)
    with pytest.raises(ValueError, match="expected NAME"):
        parse_constraint("margin > 2")


# -- issue 12 item 5: an optimum worse than its start ------------------------------------------
#: the stability margin (1/s) ``optimise`` requires when none is given (eqsolve.optimise
#: .DEFAULT_MARGIN; spelled out so that these regression tests run against the old code too)
DEFAULT_MARGIN = 0.1


def test_default_margin_is_the_documented_one():
    from eqsolve import optimise as opt_mod

    assert opt_mod.DEFAULT_MARGIN == DEFAULT_MARGIN


@pytest.fixture(scope="module")
def reference21():
    """The reference seed at 21 strips: its realistic root is the stable 1.71 m/s autorotation
    that ``optimise`` without a constraint used to leave for an 8.5 m/s dart."""
    from dynamics.seed import load_seed

    seed = dataclasses.replace(load_seed("mahogany_reference"), panels=21)
    prob = EquilibriumProblem(SamaraModel(seed, "default"))
    eq = prob.solve().equilibria[0]
    assert eq.classification == "autorotation" and eq.stable
    return prob, eq


def test_cli_unconstrained_minimum_descent_is_a_stable_autorotation(tmp_path, capsys):
    """``samara optimise --minimise descent_speed --vary nut.position`` (no constraint): the
    optimum is a stable autorotation that descends more slowly than the start, and the output says
    which requirements were applied by default."""
    import json

    from eqsolve import cli

    code = cli.main(["optimise", "--minimise", "descent_speed", "--vary", "nut.position",
                     "--set", "panels=21", "--out", str(tmp_path / "o")])
    out = capsys.readouterr().out
    rep = json.loads((tmp_path / "o" / "optimum.json").read_text())
    assert code == 0, (out, rep.get("failure_reasons"))
    assert rep["success"] and rep["equilibrium"]["classification"] == "autorotation"
    assert rep["equilibrium"]["max_real_eigenvalue_1_s"] <= -DEFAULT_MARGIN + 1e-6
    assert rep["equilibrium"]["descent_speed_m_s"] < rep["start"]["descent_speed_m_s"]
    assert {r["source"] for r in rep["requirements"]} == {"default"}
    assert "stability_margin>=0.1 1/s (default)" in out and "autorotation (default)" in out
    assert (tmp_path / "o" / "optimum_seed.yaml").exists()


@pytest.mark.parametrize("vary", [["nut.mass_fraction"], ["nut.position[1]"]])
def test_drift_optimum_is_stable_autorotation_at_least_as_good_as_start(reference21, vary):
    """``--maximise drift --wind 2`` used to 'succeed' (exit 0) at an unstable (+1.5 1/s) root
    over the nut's mass fraction and at a non-spinning 2.1 m/s root (worse than the 1.71 m/s
    start) over its spanwise position."""
    prob, eq = reference21
    r, log = optimise(prob, eq.unknowns, vary, objective="drift", wind=2.0, height=10.0)
    assert r.success, (r.reasons, log)
    assert r.equilibrium.classification == "autorotation"
    assert r.equilibrium.stability.max_real <= -DEFAULT_MARGIN + 1e-6
    drift_start = 2.0 * 10.0 / eq.descent_speed_m_s
    assert r.objective == pytest.approx(2.0 * 10.0 / r.equilibrium.descent_speed_m_s)
    assert r.objective >= drift_start


def test_end_point_of_another_class_is_a_failure(reference21):
    """With the default requirements switched off the NLP leaves the autorotation for a
    non-spinning root (an 8.5 m/s dart before the Galilean and classification changes of main,
    a 0.24 m/s flat dart after them): a failure with its reasons, the start kept as the best
    known point."""
    prob, eq = reference21
    r, _ = optimise(prob, eq.unknowns, ["nut.position"], default_margin=None,
                    require_class=None)
    assert not r.success
    text = " | ".join(r.reasons)
    # which non-autorotating root the unguarded NLP reaches depends on its start (with the roots
    # branch's multistart: a 0.31 m/s, 1.1 rad/s spiral glide); the check is that it is a failure
    end_class = r.equilibrium.classification
    assert end_class != "autorotation"
    assert f"the end point is a {end_class}" in text and "the start an autorotation" in text
    assert r.best_known is r.start
    assert r.best_known.equilibrium.descent_speed_m_s == pytest.approx(eq.descent_speed_m_s)


def test_end_point_worse_than_its_start_is_a_failure(reference21):
    """The check itself, on two real points of one class: the optimum of the default problem
    taken as the start, the seed's own root as the end point -- worse, and said so."""
    from eqsolve.optimise import end_point_failures

    prob, eq = reference21
    r, _ = optimise(prob, eq.unknowns, ["nut.position"])
    assert r.success, r.reasons
    D = DesignProblem(prob, ["nut.position"], constraints=["stability_margin>=0.1"],
                      require_class="autorotation")
    seed_as_end = dataclasses.replace(r.start, status="Solve_Succeeded")
    reasons = end_point_failures(D, seed_as_end, r)
    assert len(reasons) == 1 and "worse than its start" in reasons[0], reasons
    assert end_point_failures(D, r, seed_as_end) == []  # the other way round it passes


def test_cli_failure_keeps_the_start_as_best_known(reference21, tmp_path, monkeypatch, capsys):
    """A failed end point is never written as the optimum: exit 1, the reasons on stderr, the
    start in ``design``/``equilibrium`` and ``best_known_seed.yaml``, the end point apart."""
    import json

    import yaml

    from eqsolve import cli, optimise_cmd
    from eqsolve import optimise as opt_mod

    def unguarded(*a, **k):
        return opt_mod.optimise(*a, default_margin=None, require_class=None, **k)

    monkeypatch.setattr(optimise_cmd, "optimise", unguarded)
    code = cli.main(["optimise", "--vary", "nut.position", "--set", "panels=21",
                     "--out", str(tmp_path / "o")])
    cap = capsys.readouterr()
    assert code == 1
    assert "samara: optimise FAILED:" in cap.err and "the end point is a " in cap.err
    rep = json.loads((tmp_path / "o" / "optimum.json").read_text())
    assert not rep["success"] and rep["failure_reasons"]
    assert rep["equilibrium"]["classification"] == "autorotation"
    assert rep["equilibrium"]["descent_speed_m_s"] == pytest.approx(
        rep["start"]["descent_speed_m_s"])
    assert rep["rejected_end_point"]["classification"] not in ("autorotation", "")
    assert f"the end point is a {rep['rejected_end_point']['classification']}" in cap.err
    assert not (tmp_path / "o" / "optimum_seed.yaml").exists()
    best = yaml.safe_load((tmp_path / "o" / "best_known_seed.yaml").read_text())
    seed = reference21[0].model.seed
    assert best["nut"]["position"] == pytest.approx(list(seed.nut.position), rel=1e-9)


def test_nan_warnings_become_one_message(reference21, capsys):
    """An objective undefined on part of the box (sqrt of y1 - 15 mm): CasADi's per-evaluation
    NaN lines are captured and summarised in one message that names the objective."""
    from eqsolve.optimise import _NAN_RE

    prob, eq = reference21
    k = prob.model.param_index("nut.position[1]")

    def objective(D, d, u, p, q):
        return ca.sqrt(p[k] - 0.015)

    r, _ = optimise(prob, eq.unknowns, ["nut.position[1]"], custom_objective=objective,
                    default_margin=None, require_class=None, grid_start=False)
    err = capsys.readouterr().err
    assert "CasADi" not in err and "detected" not in err  # nothing raw reaches the user
    assert r.solver_messages and all(_NAN_RE.search(ln) for ln in r.solver_messages)
    msg = r.numerical_message
    assert "\n" not in msg and "the objective" in msg
    assert f"at {len(r.solver_messages)} trial point" in msg


def test_nan_message_names_the_constraint_row_and_the_unknown(reference21):
    """CasADi gives only (row, col) of a NaN: the message turns them into the equation and the
    unknown of the NLP (row 7 = strip 2's induction balance; col 1 = nut.position[1])."""
    from eqsolve.optimise import summarise_solver_messages

    prob, _ = reference21
    D = DesignProblem(prob, ["nut.position"])
    line = ('CasADi - 2026-12-15 12:00:00 WARNING("design:nlp_jac_g failed: NaN detected for '
            'output jac_g_x, at (row 7, col 1).") [.../casadi/core/oracle_function.cpp:411]')
    msg = summarise_solver_messages([line, line.replace("row 7", "row 2")], D)
    assert "the derivative of 'induction balance of strip 2' with respect to nut.position[1]" \
        in msg
    assert "'force balance z (dv_b/dt)'" in msg and "at 2 trial point" in msg
    assert D.g_rows[6 + prob.n] == "descent_speed_m_s>=0.005"  # rows after the equilibrium


def test_stability_margin_upper_bound_is_refused(reference21):
    prob, _ = reference21
    with pytest.raises(ValueError, match="from below"):
        DesignProblem(prob, ["nut.position"], constraints=["stability_margin<=2"])


# -- the optimiser's start grid missed a stable window (bench_optimise.py, perf3) ----------------
def _nut_case(panels):
    """The benchmark's case: the reference seed with nut.com = [0.002, 0.023], its autorotation,
    and the optimum over nut.position[1] with the default requirements."""
    from dynamics.seed import apply_overrides, load_seed

    base = apply_overrides(load_seed("mahogany_reference"), ["nut.com=[0.002,0.023]"])
    prob = EquilibriumProblem(SamaraModel(dataclasses.replace(base, panels=panels), "default"))
    eq = next(e for e in prob.solve().equilibria if e.classification == "autorotation")
    r, log = optimise(prob, eq.unknowns, ["nut.position[1]"])
    D = DesignProblem(prob, ["nut.position[1]"],
                      constraints=[("stability_margin", ">=", DEFAULT_MARGIN)],
                      require_class="autorotation", build_solver=False)
    return prob, eq, r, log, D


@pytest.fixture(scope="module")
def nut_case21():
    return _nut_case(21)


def _descent_along_branch(prob, D, u, d_from, d):
    from eqsolve.boundary import march_root

    u2 = march_root(prob, lambda x: D.p_of_d(np.array([x])), u, [d_from], [d])
    assert u2 is not None
    return prob.describe(u2, D.p_of_d(np.array([d]))).descent_speed_m_s


def test_optimum_no_worse_than_a_dense_brute_force_grid(nut_case21):
    """Two formulations of "the slowest stable autorotation over nut.position[1]" on the
    reference seed with nut.com = [0.002, 0.023] (the benchmark's case): the optimiser (NLP from
    its starts) and a dense brute-force grid over the same box, each cell's root carried from the
    neighbouring cell by warm Newton and kept when it is an autorotation with |coning| below the
    steep limit and every eigenvalue's real part <= -margin.  An optimum is a point of that same
    feasible set, so it can be no worse than the grid's best cell.  The optimiser used to stop at
    1.241 m/s (nut y1 = 16.3 mm) while the grid finds 0.82 m/s at y1 ~ 23 mm, in a second stable
    window of the branch (0.05 of the box wide) that its 5-cell start grid missed."""
    from eqsolve.boundary import march_root
    from eqsolve.classification import STEEP_CONING_DEG
    from eqsolve.equilibrium import classify
    from eqsolve.stability import linear_stability

    prob, eq, r, log, D = nut_case21
    assert r.success, (r.reasons, log)
    # the brute force: 65 cells (spacing 1/64 of the box, not the optimiser's start grid)
    d_prev = float(np.clip((D.p0[D.idx][0] - D.lo[0]) / D.scale[0], 0, 1))
    u, best = eq.unknowns, np.inf
    for d in np.linspace(0.0, 1.0, 65):
        u_new = march_root(prob, lambda x: D.p_of_d(np.array([x])), u, [d_prev], [d])
        if u_new is None:
            continue  # the next cell starts from the last root reached
        u, d_prev = u_new, d
        p = D.p_of_d(np.array([d]))
        e = prob.describe(u, p)
        if (abs(e.coning_angle_deg) < STEEP_CONING_DEG and classify(e) == "autorotation"
                and linear_stability(prob.model, e, p).max_real <= -DEFAULT_MARGIN):
            best = min(best, e.descent_speed_m_s)
    assert np.isfinite(best)
    assert r.equilibrium.descent_speed_m_s <= best * (1 + 1e-9), (r.design, best, log)
    assert r.multistart["starts"] >= 2 and r.multistart["grid_windows_found"] >= 1


def test_what_limits_the_optimum_and_its_derivative_along_the_branch(nut_case21):
    """At 21 panels the optimum over nut.position[1] has no active constraint: it is an interior
    minimum, and the result says so.  ``DesignProblem.limit``'s derivative of the objective
    along the equilibrium branch (implicit-function theorem) is checked against central
    differences of the descent speed along the branch (roots carried by warm Newton) at a point
    beside the optimum, and is zero to IPOPT's tolerance at the optimum itself, where the
    branch's descent speed is no lower on either side."""
    prob, eq, r, log, D = nut_case21
    assert r.success, (r.reasons, log)
    assert not r.active and r.limited_by.startswith("no constraint: an interior optimum")
    d_opt = float((r.p[D.idx][0] - D.lo[0]) / D.scale[0])
    (g_opt,) = r.limit["objective_derivative_along_branch"]
    h = 1e-4
    f0 = r.equilibrium.descent_speed_m_s
    fp = _descent_along_branch(prob, D, r.unknowns, d_opt, d_opt + h)
    fm = _descent_along_branch(prob, D, r.unknowns, d_opt, d_opt - h)
    assert min(fp, fm) >= f0 - 1e-12
    # stationary: |df/dd| far below the slope the branch has one step h away, ~2 (f(h) - f0) / h
    assert abs(g_opt) < 1e-3 * 2 * (max(fp, fm) - f0) / h
    # beside the optimum: the implicit-function derivative against finite differences
    d1 = d_opt + 0.005
    from eqsolve.boundary import march_root

    u1 = march_root(prob, lambda x: D.p_of_d(np.array([x])), r.unknowns, [d_opt], [d1])
    (g1,) = D.limit(D.point([d1], u1))[1]["objective_derivative_along_branch"]
    fd = (_descent_along_branch(prob, D, u1, d1, d1 + h)
          - _descent_along_branch(prob, D, u1, d1, d1 - h)) / (2 * h)
    assert g1 == pytest.approx(fd, rel=1e-4), (g1, fd)


def test_a_collision_of_carried_eigenvalues_is_found(nut_case21):
    """``DesignProblem.collisions``: a carried eigenvalue with a second eigenvalue within
    COLLISION_RTOL of it (a double eigenvalue, two real modes becoming a complex pair) is at a
    collision; a carried eigenvalue far from all others is not."""
    from types import SimpleNamespace

    from eqsolve.optimise import COLLISION_RTOL

    D = nut_case21[4]
    lam = np.array([-0.24 + 110.3j, -0.24 - 110.3j, -5.73, -15.717 + 1e-6j, -15.717 - 1e-6j,
                    -72.9])
    r = SimpleNamespace(equilibrium=SimpleNamespace(stability=SimpleNamespace(eigenvalues=lam)),
                        carried_eigenvalues=[-0.24 + 110.3j, -15.717 + 0j, -72.9 + 0j])
    assert D.collisions(r) == [-15.717 + 0j]
    lam2 = lam.copy()
    lam2[4] = -15.717 * (1 + 10 * COLLISION_RTOL)
    r.equilibrium.stability.eigenvalues = lam2
    assert D.collisions(r) == []


@pytest.mark.slow
def test_optimum_without_active_constraint_is_stationary_at_101_panels():
    """The benchmark's case at 101 panels: 0.4.1's optimiser stopped at 0.80361 m/s where two
    carried real eigenvalues (-15.7 1/s) collided, with no constraint active, although the
    descent speed still fell along the (stable) branch beyond it.  An optimum with no active
    constraint must be stationary along the branch: no lower descent on either side."""
    prob, eq, r, log, D = _nut_case(101)
    assert r.success, (r.reasons, log)
    assert not D.collisions(r)
    if r.active:
        return
    d_opt = float((r.p[D.idx][0] - D.lo[0]) / D.scale[0])
    f0 = r.equilibrium.descent_speed_m_s
    for step in (1e-3, -1e-3):
        assert _descent_along_branch(prob, D, r.unknowns, d_opt, d_opt + step) >= f0 - 1e-12, (
            step, r.design, log)
