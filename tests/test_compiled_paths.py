"""The compiled warm paths of issue 14 against the SX ones (two formulations of the same
physics must agree): IPOPT on the compiled compact residual (``EquilibriumProblem(compile=True)``)
and the stability Jacobian from the compiled compact DAE Jacobian
(:func:`eqsolve.stability.compile_reduced_jacobian`)."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest

from dynamics.model import SamaraModel
from dynamics.physics import with_terms, PRESETS
from dynamics.seed import apply_overrides, load_seed
from eqsolve import stability
from eqsolve.equilibrium import EquilibriumProblem


def _model(panels=13, physics="default", seed_name="mahogany_reference"):
    seed = apply_overrides(load_seed(seed_name), ["nut.com=[0.002,0.023]"]) \
        if seed_name == "mahogany_reference" else load_seed(seed_name)
    return SamaraModel(dataclasses.replace(seed, panels=panels), physics)


def test_compiled_ipopt_reaches_the_sx_ipopt_root():
    model = _model(21)
    plain = EquilibriumProblem(model)
    cprob = EquilibriumProblem(model, compile=True)
    assert cprob.solver.name() == "equilibrium_c"  # the NLP over the compiled functions
    found = 0
    for u0 in plain.momentum_starts():
        ok1, u1, st1, it1 = plain.solve_from(u0, polish=False)
        ok2, u2, st2, it2 = cprob.solve_from(u0, polish=False)
        assert ok1 == ok2
        if ok1:
            found += 1
            assert np.max(np.abs(u2 - u1)) <= 1e-9 * np.max(np.abs(u1))
            assert cprob.residual_norm(u2) <= 1e-9
    assert found >= 1


@pytest.mark.parametrize("physics", ["default", "no_induction",
                                     with_terms(PRESETS["default"], inflow="dynamic")])
def test_compiled_stability_jacobian_equals_the_sx_one(physics):
    model = _model(13, physics)
    prob = EquilibriumProblem(model)
    eqs = prob.solve(stability=False).equilibria
    assert eqs
    rng = np.random.default_rng(5)
    # roots, and states off the roots (the Jacobian is a function of the state)
    states = [(e.v_b, e.omega_b, e.n_up_b, e.w) for e in eqs]
    e = eqs[0]
    for _ in range(2):
        b, t = rng.uniform(-0.8, 0.8, 2)
        nup = np.array([-math.sin(t) * math.cos(b), math.sin(b), math.cos(t) * math.cos(b)])
        states.append((e.v_b * rng.uniform(0.5, 1.5), e.omega_b + rng.normal(size=3),
                       nup, e.w * rng.uniform(0.5, 1.5, e.w.size)))
    want = []
    for v, om, nup, w in states:
        b, t = math.asin(nup[1]), math.atan2(-nup[0], nup[2])
        want.append(stability.reduced_jacobian(model, v, om, nup, w, model.p0, b, t))
    want_eq = [stability.linearisation(model, eq, model.p0) for eq in eqs]
    assert stability.compile_reduced_jacobian(model)
    for (v, om, nup, w), (J8, J9) in zip(states, want):
        b, t = math.asin(nup[1]), math.atan2(-nup[0], nup[2])
        J8c, J9c = stability.reduced_jacobian(model, v, om, nup, w, model.p0, b, t)
        assert np.max(np.abs(J8c - J8)) <= 1e-10 * np.max(np.abs(J8))
        # J9's n_up columns restricted to the tangent plane (the radial one is not the SX's)
        P = np.eye(9)
        P[6:, 6:] -= np.outer(nup, nup)
        assert np.max(np.abs(J9c - J9 @ P)) <= 1e-10 * np.max(np.abs(J9))
    for eq, A in zip(eqs, want_eq):
        Ac = stability.linearisation(model, eq, model.p0)
        assert np.max(np.abs(Ac - A)) <= 1e-10 * np.max(np.abs(A))
        lam, lam_c = np.sort_complex(np.linalg.eigvals(A)), np.sort_complex(np.linalg.eigvals(Ac))
        assert np.max(np.abs(lam_c - lam)) <= 1e-9 * np.max(np.abs(lam))
    stability._COMPILED_CACHE.pop(model, None)
