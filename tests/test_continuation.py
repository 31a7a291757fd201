"""The continuation engine on normal forms with known special points (fold x^2 - mu, Hopf)."""

from __future__ import annotations

import casadi as ca
import numpy as np
import pytest

from eqsolve.continuation import Continuation


def test_fold_of_x2_minus_mu_located_exactly():
    u = ca.SX.sym("u")
    mu = ca.SX.sym("mu")
    F = ca.Function("F", [u, mu], [u * u - mu])
    # start on the upper branch x = sqrt(mu) at mu = 1, continue towards decreasing mu
    br = Continuation(F).run([1.0], 1.0, -1.0, 2.0, h0=0.05, direction=-1.0)
    folds = [s for s in br.special if s.kind == "fold"]
    assert len(folds) == 1
    assert folds[0].lam == pytest.approx(0.0, abs=1e-6)
    assert folds[0].u[0] == pytest.approx(0.0, abs=1e-3)  # x ~ sqrt(mu error)
    # the branch turned round: it ends on the lower branch x = -sqrt(mu)
    assert br.points[-1].u[0] < 0
    for p in br.points:
        assert p.u[0] ** 2 == pytest.approx(p.lam, abs=1e-9)


def test_fold_embedded_in_a_larger_system():
    """Same fold with a spectator unknown coupled to it (the bordered solves must not care)."""
    u = ca.SX.sym("u", 2)
    mu = ca.SX.sym("mu")
    F = ca.Function("F", [u, mu], [ca.vertcat(u[0] ** 2 - mu + 0.1 * u[1], u[1] - 0.3 * u[0])])
    # x^2 + 0.03 x - mu = 0: fold at x = -0.015, mu = -0.015^2 = -2.25e-4
    br = Continuation(F).run([1.0, 0.3], 1.03, -1.0, 2.0, h0=0.05, direction=-1.0)
    folds = [s for s in br.special if s.kind == "fold"]
    assert len(folds) == 1
    assert folds[0].lam == pytest.approx(-2.25e-4, abs=1e-6)


def test_hopf_normal_form_located_exactly():
    """x' = mu x - y - x r^2, y' = x + mu y - y r^2: the origin loses stability at mu = 0 through
    a Hopf bifurcation with frequency 1 rad/s."""
    u = ca.SX.sym("u", 2)
    mu = ca.SX.sym("mu")
    r2 = u[0] ** 2 + u[1] ** 2
    f = ca.vertcat(mu * u[0] - u[1] - u[0] * r2, u[0] + mu * u[1] - u[1] * r2)
    F = ca.Function("F", [u, mu], [f])
    Jf = ca.Function("J", [u, mu], [ca.jacobian(f, u)])

    def eig(uu, m):
        return np.linalg.eigvals(np.array(Jf(uu, m)))

    br = Continuation(F, eigenvalues=eig).run([0.0, 0.0], -0.5, -1.0, 0.5, h0=0.05)
    hopf = [s for s in br.special if s.kind == "hopf"]
    assert len(hopf) == 1
    assert hopf[0].lam == pytest.approx(0.0, abs=1e-6)
    assert hopf[0].info["frequency_rad_s"] == pytest.approx(1.0, abs=1e-5)
    assert br.points[0].stable and not br.points[-1].stable
    assert not [s for s in br.special if s.kind == "fold"]


def test_transcritical_branch_point_flagged():
    """F = x (x - mu): two branches cross at (0, 0); the trivial branch x = 0 passes through it."""
    u = ca.SX.sym("u")
    mu = ca.SX.sym("mu")
    F = ca.Function("F", [u, mu], [u * (u - mu)])
    br = Continuation(F).run([0.0], -1.0, -1.0, 1.0, h0=0.07)
    bps = [s for s in br.special if s.kind == "branch_point"]
    assert len(bps) == 1
    assert bps[0].lam == pytest.approx(0.0, abs=1e-6)


def _counting(engine):
    """Wrap ``engine.correct`` to count the corrector solves of the special-point location."""
    calls = {"locate": 0}
    orig_locate, orig_correct = engine._locate, engine.correct
    inside = {"on": False}

    def correct(*a, **k):
        if inside["on"]:
            calls["locate"] += 1
        return orig_correct(*a, **k)

    def locate(*a, **k):
        inside["on"] = True
        try:
            return orig_locate(*a, **k)
        finally:
            inside["on"] = False

    engine.correct, engine._locate = correct, locate
    return calls


def test_hopf_located_to_1e10_by_regula_falsi():
    """A Hopf point off the grid of steps, with a real part nonlinear in mu:
    x' = a x - w y - x r^2, y' = w x + a y - y r^2, a = tanh(mu - mu0) + (mu - mu0)^2 / 2,
    w = 2 + mu: the origin's eigenvalues a +- i w cross the axis at mu = mu0 exactly.  Located
    to the engine's 1e-10 (relative in lam) with far fewer corrector solves than the ~30
    halvings a bisection to 1e-10 of a 0.05 step would take."""
    mu0 = 0.123456789
    u = ca.SX.sym("u", 2)
    mu = ca.SX.sym("mu")
    a = ca.tanh(mu - mu0) + 0.5 * (mu - mu0) ** 2
    w = 2 + mu
    r2 = u[0] ** 2 + u[1] ** 2
    f = ca.vertcat(a * u[0] - w * u[1] - u[0] * r2, w * u[0] + a * u[1] - u[1] * r2)
    Jf = ca.Function("J", [u, mu], [ca.jacobian(f, u)])
    eng = Continuation(ca.Function("F", [u, mu], [f]),
                       eigenvalues=lambda uu, m: np.linalg.eigvals(np.array(Jf(uu, m))))
    calls = _counting(eng)
    br = eng.run([0.0, 0.0], -0.5, -1.0, 0.5, h0=0.05)
    hopf = [s for s in br.special if s.kind == "hopf"]
    assert len(hopf) == 1
    assert abs(hopf[0].lam - mu0) < 1e-10
    assert hopf[0].info["frequency_rad_s"] == pytest.approx(2 + mu0, rel=1e-9)
    assert calls["locate"] <= 12


def test_fold_located_to_1e10_by_regula_falsi():
    """x^2 + 0.03 x - mu with a spectator unknown (the embedded fold above): the fold at
    mu = -2.25e-4 to 1e-10, by regula falsi on the tangent's lam-component."""
    u = ca.SX.sym("u", 2)
    mu = ca.SX.sym("mu")
    F = ca.Function("F", [u, mu], [ca.vertcat(u[0] ** 2 - mu + 0.1 * u[1], u[1] - 0.3 * u[0])])
    eng = Continuation(F)
    calls = _counting(eng)
    br = eng.run([1.0, 0.3], 1.03, -1.0, 2.0, h0=0.05, direction=-1.0)
    folds = [s for s in br.special if s.kind == "fold"]
    assert len(folds) == 1
    assert abs(folds[0].lam + 2.25e-4) < 1e-10
    assert calls["locate"] <= 12
