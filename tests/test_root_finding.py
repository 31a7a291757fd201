"""Root finding that does not miss roots, reports only roots inside the documented bounds, and
whose every root passes an independent check of the DAE (issue 12 item 4; issue 13 item 7).

Oracles: the model's own ``ode``/``alg`` functions at the reported state (not the solver's
unknowns); the mirror symmetry of a symmetric-section model; the bounds written in
docs/commands.md; and, in the slow test, an exhaustive dense-start search with deflation.
"""

from __future__ import annotations

import dataclasses
import math
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from dynamics.model import SamaraModel
from dynamics.seed import apply_overrides, load_seed
from eqsolve.equilibrium import (CHECK_TOL, SPIN_MAX, V_MAX, V_MIN, EquilibriumProblem,
                                 _same_root, classify)

sys.path.insert(0, str(Path(__file__).resolve().parent))
from _root_population import maple_table, population  # noqa: E402

#: recall floors of the slow test, just below the values measured on this population (21 panels,
#: 33 seeds, 23 Dec 2026, after the edge-on starts): spinning roots 81 of 90 = 0.900, all roots 182
#: of 191 = 0.953.  The issue's target (>= 0.99) is NOT met; these floors only guard against
#: regressions of the default multistart
RECALL_SPINNING, RECALL_ALL = 0.89, 0.95

#: maple-type seeds (narrow root, widest at 60 / 65 % span, 65 % nut) on which 0.2.0's multistart
#: found no root at all ("no equilibrium converged", exit 1) although an autorotation exists
MAPLE_MISSED = [
    (0.60, ["nut.com=[0.0025,0.007]"], 21),
    (0.65, ["nut.com=[0.0025,0.007]"], 25),
]


def _maple(wid, extra, panels):
    seed = apply_overrides(load_seed("maple_like"),
                           [maple_table(wid, 0.0015), "nut.mass_fraction=0.65", *extra])
    return dataclasses.replace(seed, panels=panels)


def _assert_reported_roots_are_roots(prob, res):
    for eq in res.equilibria:
        assert eq.residual_norm <= 1e-9
        assert prob.independent_residual(eq) <= CHECK_TOL
        assert V_MIN <= eq.descent_speed_m_s <= V_MAX
        assert abs(eq.spin_rate_rad_s) <= SPIN_MAX
        assert abs(eq.coning_angle_deg) < 89.0


@pytest.mark.parametrize("wid,extra,panels", MAPLE_MISSED)
def test_maple_type_autorotation_is_found(wid, extra, panels):
    """Regression (issue 12 item 4): 0.2.0 returned no root for these seeds."""
    prob = EquilibriumProblem(SamaraModel(_maple(wid, extra, panels), "default"))
    res = prob.solve(stability=False)
    assert res.success, res.status
    _assert_reported_roots_are_roots(prob, res)
    # the missed root: leading edge first, spinning, slow (1.9-2.3 m/s, 45-55 rad/s)
    auto = [e for e in res.equilibria
            if e.spin_rate_rad_s > 10.0 and e.descent_speed_m_s < 3.0 and e.coning_angle_deg < 45]
    assert auto, [(e.descent_speed_m_s, e.spin_rate_rad_s) for e in res.equilibria]


def test_samara_solve_exits_0_on_a_maple_type_seed(tmp_path):
    """The command-line form of the regression: 0.2.0 exited 1, "no equilibrium converged"."""
    wid, extra, panels = MAPLE_MISSED[0]
    sets = [maple_table(wid, 0.0015), "nut.mass_fraction=0.65", *extra, f"panels={panels}"]
    cmd = [sys.executable, "-m", "eqsolve.cli", "solve", "maple_like", "--json"]
    for s in sets:
        cmd += ["--set", s]
    pr = subprocess.run(cmd, capture_output=True, text=True, cwd=tmp_path, timeout=300)
    assert pr.returncode == 0, pr.stderr
    assert '"converged": true' in pr.stdout


@pytest.fixture(scope="module")
def fast_seed_problem():
    """A heavy, small seed (1.5 g, 20 mm span): its equations have a 75 m/s edge-on dart and a
    2600 rad/s spin, outside the documented bounds (0.005-60 m/s, 2000 rad/s)."""
    seed = apply_overrides(load_seed("mahogany_reference"), [
        "mass=0.0015", "span=0.02", "planform.max_chord=0.004", "nut.com=[0.00096,0.004]",
        "nut.size=[0.0013,0.005,0.002]", "panels=21"])
    prob = EquilibriumProblem(SamaraModel(seed, "default"))
    return prob, prob.solve(stability=False)


def test_roots_outside_the_documented_bounds_are_not_reported(fast_seed_problem):
    """Regression (issue 13 item 7): 0.2.0 reported a 74.7 m/s dart and a 2618 rad/s spin for
    this seed.  The solver still meets them (they are roots of the unbounded equations) and must
    set them aside with the bound they break."""
    prob, res = fast_seed_problem
    _assert_reported_roots_are_roots(prob, res)
    reasons = " | ".join(r for r, _ in res.rejected)
    assert "descent" in reasons and "outside the bounds" in reasons, reasons


def test_independent_check_rejects_a_perturbed_root(fast_seed_problem):
    """The independent residual is not vacuous: a reported root moved by 1e-6 in its spin fails
    it by orders of magnitude (the equations are O(1) sensitive to the scaled unknowns)."""
    prob, res = fast_seed_problem
    eq = res.equilibria[0]
    assert prob.independent_residual(eq) <= CHECK_TOL
    bad = dataclasses.replace(eq, omega_b=eq.omega_b * (1 + 1e-6))
    assert prob.independent_residual(bad) > 100 * CHECK_TOL


@pytest.fixture(scope="module")
def maple_problem():
    prob = EquilibriumProblem(SamaraModel(_maple(0.65, ["nut.com=[0.0025,0.009]"], 21),
                                          "default"))
    return prob, prob.solve(stability=False)


def test_other_parametrisations_map_to_the_same_root(maple_problem):
    """n_up(pi - beta, theta + pi) = n_up(beta, theta), angles repeat every 2 pi, and a
    symmetric-section model's mirror twin (+z face down, spin reversed) is a root that maps back
    to the reported one."""
    prob, res = maple_problem
    assert prob.model.reflection_symmetric
    eq = res.equilibria[0]
    u = eq.unknowns
    twin = u.copy()
    twin[2], twin[3], twin[5] = -u[2], -u[3], math.pi - u[5]
    assert prob.residual_norm(twin) <= 1e-9  # the mirror twin solves the equations
    for img in prob._images(u) + [u + np.r_[0, 0, 0, 0, 2 * math.pi, -2 * math.pi,
                                            np.zeros(prob.n)]]:
        c = prob.canonical(img)
        assert c is not None
        assert _same_root(prob.describe(c), eq)


def test_twin_is_outside_the_parametrisation_without_symmetry():
    seed = dataclasses.replace(apply_overrides(load_seed("mahogany_reference"),
                                               ["airfoil=cambered_plate"]), panels=21)
    prob = EquilibriumProblem(SamaraModel(seed, "default"))
    assert not prob.model.reflection_symmetric
    u = prob.guess(1.0, 50.0, 20.0, 120.0)  # theta = 120 deg: +z face down
    assert prob.canonical(u) is None


def test_deflation_finds_a_different_root_from_the_same_start():
    """Farrell et al. 2015: with the root a start converges to deflated, Newton from that start
    converges to another root (or to none), never to the deflated one.  On the reference seed
    (21 panels) two of the 18 converging grid starts reach a second root this way."""
    seed = dataclasses.replace(load_seed("mahogany_reference"), panels=21)
    prob = EquilibriumProblem(SamaraModel(seed, "default"))
    found = 0
    for u0 in prob.grid_starts():
        u, rn = prob.newton(u0, max_iter=40, tol=1e-13)
        c = prob.canonical(u) if rn <= 1e-9 else None
        if c is None or prob.bounds_violation(c):
            continue
        first = prob.describe(c)
        u2, rn2 = prob.newton_deflated(u0, [c], max_iter=40)
        if rn2 > 1e-9:
            continue
        c2 = prob.canonical(u2)
        assert c2 is not None
        assert not _same_root(prob.describe(c2), first)
        found += 1
    assert found >= 1


def test_multistart_returns_the_fast_roots_newton_finds_from_known_starts():
    """Two formulations of "the roots of the reference seed": the default multistart, and
    targeted Newton on the same equations from known starts, the roots of 0.2.0's default
    (``default_0.2``, whose BEM regularisations do not vanish at operating points).  0.4.0's
    multistart missed the 8.75 m/s steep dive and both edge-on darts at 101 strips (and the dive
    at 21 and 41) although Newton from 0.2.0's roots converges to them.  At 41 strips (the
    largest on which the grid runs on the full model; 101 strips take several times longer),
    every fast root (descent above 3 m/s) that Newton reaches must be among the multistart's."""
    seed = dataclasses.replace(load_seed("mahogany_reference"), panels=41)
    old = EquilibriumProblem(SamaraModel(seed, "default_0.2")).solve(stability=False)
    prob = EquilibriumProblem(SamaraModel(seed, "default"))
    targeted = []
    for e in old.equilibria:
        u, rn = prob.newton(e.unknowns, max_iter=40, tol=1e-13)
        c = prob.canonical(u) if rn <= 1e-9 else None
        if c is None or prob.bounds_violation(c):
            continue
        f = prob.describe(c)
        if f.descent_speed_m_s > 3.0 and not any(_same_root(f, g) for g in targeted):
            targeted.append(f)
    kinds = sorted(classify(f) for f in targeted)
    # not vacuous: Newton reaches the steep dive and the two darts (mirror-image pair)
    assert kinds.count("dart") == 2 and "steep_dive" in kinds, kinds
    res = prob.solve(stability=False)
    _assert_reported_roots_are_roots(prob, res)
    missed = [(f.descent_speed_m_s, f.spin_rate_rad_s, f.coning_angle_deg) for f in targeted
              if not any(_same_root(f, e, rtol=1e-6) for e in res.equilibria)]
    assert not missed, missed


#: spin (rad/s) below which a root does not spin (a dart); the recall is reported for both kinds
SPINNING = 1.0


@pytest.mark.slow
def test_multistart_recall_against_dense_search():
    """Done-when of issue 12: the default multistart against the dense search (1568 more Newton
    starts over descent x spin x coning x pitch, deflated) over a population of >= 30 varied
    seeds; mirror twins are identified (``canonical``), only roots inside the documented bounds
    count, and every root of either search passes the independent DAE check.

    Measured (21 panels, 33 seeds, 23 Dec 2026, 24 min at load 4-9 on a shared 2-core machine):
    the default finds 182 of the dense search's 191 roots (0.953) and 81 of its 90 spinning
    roots (0.900); it finds no root the dense search misses.  Before the edge-on starts
    (0.4.0, whose BEM change moved every root) it found 176 (0.922) and 79 (0.878); 0.2.0 on its
    own roots 177 of 191 and 84 of 90.  All 9 misses spin: 8 fast roots (8.4-9.5 m/s) with
    the wing plane within 8 deg of vertical (|theta| 82-90 deg; 2 on the cambered seed) whose
    spin or coning the edge-on starts do not reach, and one 0.95 m/s reverse spin at -283
    rad/s.  The
    issue's target, >= 0.99, is not met; the asserted floors (``RECALL_*``) guard against
    regressions."""
    pop = population()
    assert len(pop) >= 30
    counts = {"all": [0, 0, 0], "spinning": [0, 0, 0]}  # dense, found by default, default only
    lines = []
    for sid, seed in pop:
        prob = EquilibriumProblem(SamaraModel(seed, "default"))
        d = prob.solve(stability=False).equilibria
        D = prob.solve(stability=False, thorough=True).equilibria
        for eq in d + D:
            assert prob.independent_residual(eq) <= CHECK_TOL
        for kind, keep in (("all", lambda e: True),
                           ("spinning", lambda e: abs(e.spin_rate_rad_s) >= SPINNING)):
            dk, Dk = [e for e in d if keep(e)], [e for e in D if keep(e)]
            c = counts[kind]
            c[0] += len(Dk)
            c[1] += sum(any(_same_root(e, f, rtol=1e-4) for f in dk) for e in Dk)
            c[2] += sum(not any(_same_root(f, e, rtol=1e-4) for e in Dk) for f in dk)
        missed = [f"{e.descent_speed_m_s:.3f} m/s {e.spin_rate_rad_s:.2f} rad/s "
                  f"{e.coning_angle_deg:.1f} deg" for e in D
                  if not any(_same_root(e, f, rtol=1e-4) for f in d)]
        lines.append(f"{sid:40s} dense {len(D):2d} default {len(d):2d} missed {missed}")
    print("\n".join(lines))
    recall = {k: c[1] / c[0] for k, c in counts.items()}
    for k, c in counts.items():
        print(f"{k} roots over {len(pop)} seeds: dense {c[0]}, found by default {c[1]}, "
              f"found only by default {c[2]}; recall {recall[k]:.4f}")
    assert recall["spinning"] >= RECALL_SPINNING
    assert recall["all"] >= RECALL_ALL
