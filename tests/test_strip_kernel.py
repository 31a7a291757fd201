"""The per-strip kernel and the compact (mapped) graph: two formulations of one model agreeing.

The SX Functions every solver uses (``ode``, ``alg``, ``jacobian_functions``) inline the body
layer, the mapped strip kernel and the coupling layer; ``compact_functions`` keeps them as call
nodes and writes the Jacobian out by the chain rule through the layers.  Both must give the same
numbers, and the compact graph must not grow with the panel count.
"""

from __future__ import annotations

import dataclasses

import casadi as ca
import numpy as np
import pytest

from dynamics.model import SamaraModel, pack_state
from dynamics.physics import PRESETS, with_terms
from dynamics.seed import load_seed
from dynamics.strip_terms import OUT_FIELDS, strip_terms

CASES = [
    ("mahogany_reference", "default"),
    ("mahogany_reference", "paper"),
    ("mahogany_reference", "no_induction"),
    ("mahogany_reference", with_terms(PRESETS["default"], rotational_augmentation="snel")),
    ("maple_like", "default"),  # table planform, leading-edge offsets
    ("palmatum", "revolving"),
]


def _model(seed_name, physics, panels=13):
    return SamaraModel(dataclasses.replace(load_seed(seed_name), panels=panels), physics)


def _point(model, rng):
    x = pack_state(position_i=rng.normal(size=3), quat=rng.normal(size=4),
                   v_b=rng.normal(size=3) * 0.5 + (0.0, 0.0, -1.2),
                   omega_b=rng.normal(size=3) * (3.0, 3.0, 40.0))
    x[3:7] /= np.linalg.norm(x[3:7])
    z = rng.uniform(0.0, 0.4, model.n)
    p = model.p0.copy()
    p[model.param_index("wind[0]")] = 0.4  # a wind makes v_air differ from v_b
    return x, z, p


@pytest.mark.parametrize("seed_name, physics", CASES)
def test_compact_graph_equals_the_sx_model(seed_name, physics):
    model = _model(seed_name, physics)
    c = model.compact_functions()
    jac_sx = model.jacobian_functions()
    rng = np.random.default_rng(7)
    for _ in range(3):
        x, z, p = _point(model, rng)
        xdot, res = (np.array(v).ravel() for v in model.rhs(x, z, p))
        xdot_c, res_c = (np.array(v).ravel() for v in c["dae"](x, z, p))
        scale = np.abs(xdot).max()
        assert np.abs(xdot_c - xdot).max() <= 1e-13 * scale
        assert np.abs(res_c - res).max() <= 1e-13 * max(np.abs(res).max(), 1.0)
        J, Jc = jac_sx(x, z, p).full(), c["jac"](x, z, p).full()
        # row-wise relative: the rows carry different units (m/s^2, rad/s^2, m^2/s^2)
        row = np.maximum(np.abs(J).max(axis=1, keepdims=True), 1e-300)
        assert np.abs(Jc - J).max() / 1.0 <= 1e-12 * row.max()
        assert np.all(np.abs(Jc - J) <= 1e-11 * row + 1e-300)


def test_compact_jacobian_against_finite_differences():
    model = _model("mahogany_reference", "default", panels=9)
    c = model.compact_functions()
    x, z, p = _point(model, np.random.default_rng(3))
    J = c["jac"](x, z, p).full()
    v = np.concatenate([x, z])

    def f(v):
        return np.concatenate([np.array(a).ravel() for a in c["dae"](v[:13], v[13:], p)])

    h = 1e-6
    fd = np.column_stack([(f(v + h * e) - f(v - h * e)) / (2 * h) for e in np.eye(v.size)])
    # central differences: truncation ~h^2 |f'''| and round-off ~eps |f| / h, ~1e-7 relative
    assert np.abs(fd - J).max() <= 2e-6 * np.abs(J).max()


def test_kernel_on_one_strip_equals_the_vectorised_physics():
    # the same pure function called on NumPy columns of every strip and, strip by strip,
    # through the compiled kernel Function
    model = _model("maple_like", "default", panels=7)
    rng = np.random.default_rng(11)
    x, z, p = _point(model, rng)
    va, om, nu = x[7:10], x[10:13], np.array([0.1, -0.2, 0.97])
    nu = nu / np.linalg.norm(nu)
    S, b, _ = (np.array(a) for a in model.body_layer(va, om, nu, p))
    from dynamics.parameters import ParamView
    from dynamics.section_aero import bind_section_parameters

    P = ParamView(model.param_names, p)
    polar = bind_section_parameters(model.polar, P)
    out_np, _ = strip_terms(P, model.physics, polar, tuple(S[i] for i in range(4)), z,
                            tuple(b.ravel()))
    for k in range(model.n):
        out_k = np.array(model.strip_kernel(np.append(S[:, k], z[k]), b, p)[0]).ravel()
        want = np.array([np.broadcast_to(o, (model.n,))[k] for o in out_np], float)
        assert np.allclose(out_k, want, rtol=1e-13, atol=1e-18)
    assert len(out_np) == len(OUT_FIELDS)


def test_compact_graph_does_not_grow_with_the_panel_count():
    # the kernel is one Function whatever N; the compact graphs have the same node count at
    # 11 and 41 panels (every strip operation is one node over all strips), while the inlined
    # SX graph grows in proportion to N
    small, big = (_model("mahogany_reference", "default", panels=n) for n in (11, 41))
    assert small.strip_kernel.n_instructions() == big.strip_kernel.n_instructions()
    for key in ("dae", "jac"):
        assert small.compact_functions()[key].n_nodes() == big.compact_functions()[key].n_nodes()
    ratio = big.ode.n_instructions() / small.ode.n_instructions()
    assert 3.0 < ratio < 41 / 11 * 1.1


def test_integrator_functions_blocks():
    model = _model("mahogany_reference", "default", panels=9)
    f, jac = model.integrator_functions()
    assert jac.name() == "jac_" + f.name()
    ref = model.jacobian_functions()
    x, z, p = _point(model, np.random.default_rng(5))
    out = f(0.0, x, z, p, ca.DM(0, 1))
    J = dict(zip(jac.name_out(), jac(0.0, x, z, p, ca.DM(0, 1), *out)))
    Jr = ref(x, z, p).full()
    assert np.allclose(J["jac_ode_x"].full(), Jr[:13, :13], rtol=1e-12, atol=1e-14)
    assert np.allclose(J["jac_alg_z"].full(), Jr[13:, 13:], rtol=1e-12, atol=1e-14)
    # parameter sensitivities are not provided: NaN, never a silent zero
    assert np.all(np.isnan(J["jac_ode_p"].full()))
    assert np.all(J["jac_ode_t"].full() == 0.0)
    dyn = _model("mahogany_reference", with_terms(PRESETS["default"], inflow="dynamic"), 9)
    assert dyn.integrator_functions() is None


def _fade_band_point(model, rng, lam_target):
    """A random state whose spin puts the tip-speed ratio lambda = |Omega| R_d / |U| of the
    BEM fade at ``lam_target`` (dynamics.induction): the fade's switch, where it changes fastest,
    which the random states of :func:`_point` (spins ~40 rad/s) mostly pass over."""
    from scipy.optimize import brentq

    from dynamics.induction import U_EPS
    from dynamics.rigid_body import quat_to_rotation
    from dynamics.strip_terms import BODY_FIELDS

    x, z, p = _point(model, rng)
    R = np.array(quat_to_rotation(tuple(x[3:7])), float)
    n_up = R[2]  # R^T e_Z
    v_air = x[7:10] - R.T @ np.array([p[model.param_index("wind[0]")],
                                      p[model.param_index("wind[1]")], 0.0])
    om_perp = x[10:13] - np.dot(x[10:13], n_up) * n_up

    def lam(Omega):  # lambda of the body layer at spin Omega about n_up (plus a wobble)
        x[10:13] = 0.1 * om_perp + Omega * n_up
        b = np.array(model.body_layer(v_air, x[10:13], n_up, p)[1]).ravel()
        k = {nm: b[i] for i, nm in enumerate(BODY_FIELDS)}
        return abs(k["Omega"]) * k["R_d"] / np.hypot(k["U"], U_EPS)

    s = np.sign(lam_target)
    om = brentq(lambda om: lam(s * om) - abs(lam_target), 1e-3, 1e4, xtol=1e-12, rtol=1e-13)
    return x, z, p, lam(s * om)


@pytest.mark.parametrize("preset", sorted(PRESETS))
def test_compact_jacobian_equals_the_ad_jacobian_for_every_preset(preset):
    # the chain-rule Jacobian of the compact graph (the one compiled for IDAS and the
    # Gauss-Newton sensitivities) against CasADi's AD Jacobian of the inlined SX residual, both
    # as (x, z, p) and as the (x, z, pg) form IDAS integrates, at random states and at states on
    # the tip-speed-ratio fade's switch (lambda / lambda_0 = 0.7 .. 1.4: the fade from 0.005 to
    # 0.995 with the power 16) and at a spin of the opposite sign
    model = _model("mahogany_reference", preset, panels=7)
    c = model.compact_functions()
    assert c is not None  # every preset has uniform wind and a compact graph
    jac_sx = model.jacobian_functions()
    rng = np.random.default_rng(17)
    lam0 = model.p0[model.param_index("physics.disc_fade_tsr")]
    pts = [_point(model, rng) for _ in range(3)]
    lams = []
    for r in (0.7, 0.9, 1.0, 1.1, 1.4, -1.0):
        x, z, p, lam = _fade_band_point(model, rng, r * lam0)
        pts.append((x, z, p))
        lams.append(lam / lam0)
    # the band is really sampled (lambda is computed from the body layer, not assumed)
    assert np.allclose(lams, np.abs([0.7, 0.9, 1.0, 1.1, 1.4, -1.0]), rtol=1e-6)
    for x, z, p in pts:
        J = jac_sx(x, z, p).full()
        pg = model.extended_params(p)
        row = np.maximum(np.abs(J).max(axis=1, keepdims=True), 1e-300)
        for Jc in (c["jac"](x, z, p).full(), c["jac_g"](x, z, pg).full()):
            # row-wise relative: rows carry different units (m/s^2, rad/s^2, m^2/s^2)
            assert np.all(np.abs(Jc - J) <= 1e-10 * row), preset
