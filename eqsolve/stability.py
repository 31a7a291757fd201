"""Linear stability of a steady autorotation.

Reduced state
-------------
Position and the heading about the vertical do not enter the forces (translation and yaw symmetry),
so the attitude enters only through the upward vertical in the body frame, n_up_b, which obeys
d n_up_b / dt = -omega_b X n_up_b.  The linearisation uses X = (v_b, omega_b, n_up_b) (9 states)
with the induction unknowns w eliminated through the algebraic equations (index 1):

    J9 = f_X - f_w (g_w)^-1 g_X

The unit-vector constraint |n_up| = 1 is preserved by the flow, so the radial direction of n_up is
a neutral direction (eigenvalue exactly 0, an artefact of the coordinates).  It is removed by
restricting n_up to its tangent plane: with e_beta = dn/dbeta and e_theta = dn/dtheta / cos(beta)
(orthonormal at the root), J8 = P J9 E, E embedding (dv, domega, xi_beta, xi_theta) and P its
transpose on the n_up block.  Because the n_up-rows of J9 map into the tangent plane, the
eigenvalues of J8 are exactly those of J9 less the neutral zero.

Dynamic inflow (``physics.inflow = "dynamic"``)
----------------------------------------------
Then w is a state, dw/dt = g(X, w) / (2 L), L = 8 R_d / (3 pi) (:mod:`dynamics.model`); at a
root g = 0, so the derivative of 1/L drops out and the linearisation is the (8 + N) matrix

    A = [[P f_X E, P f_w], [g_X E / (2L), g_w / (2L)]]

whose eigenvalues replace those of J8 (the inflow lag damps or destabilises lightly damped modes;
the fast inflow modes themselves are strongly damped).  Mode shares use the first 8 components.

Verdict: stable when every eigenvalue of J8 (or A) has a negative real part.  The least-damped mode is the
eigenvalue with the largest real part; "what it mostly moves" is the largest of its eigenvector's
scaled components: descent (v along n_up) and drift (v across it) per V, spin (omega along n_up) and
wobble (omega across it) per Omega, coning (xi_beta) and pitch (xi_theta) per radian.
"""

from __future__ import annotations

import math
import weakref
from dataclasses import dataclass

import casadi as ca
import numpy as np

from ._dense import NumpyFunction
from ._threads import single_threaded

#: the reduced Jacobian Functions of the models used last (weakly keyed: a model that is no
#: longer used elsewhere is dropped; bounded, so a sweep over many models does not pile them up)
_JACOBIAN_CACHE: "weakref.WeakKeyDictionary" = weakref.WeakKeyDictionary()
_JACOBIAN_CACHE_SIZE = 16


@dataclass(frozen=True)
class StabilityResult:
    eigenvalues: np.ndarray  # complex, 1/s, sorted by decreasing real part
    stable: bool
    max_real: float
    least_damped: complex
    frequency_hz: float
    mode_dominant: str
    mode_shares: dict
    jacobian: np.ndarray  # J8

    def to_json(self) -> dict:
        return {
            "eigenvalues": [[float(e.real), float(e.imag)] for e in self.eigenvalues],
            "max_real_eigenvalue_1_s": self.max_real,
            "stability_margin_1_s": -self.max_real,
            "least_damped_mode": {
                "eigenvalue": [float(self.least_damped.real), float(self.least_damped.imag)],
                "frequency_hz": self.frequency_hz,
                "mostly_moves": self.mode_dominant,
                "shares": self.mode_shares,
            },
        }


def reduced_jacobian_functions(model):
    """CasADi Function of the reduced system's Jacobian blocks, built once per model and kept in a
    bounded module cache (weakly keyed by the model, never stored on it).  (CasADi's common
    subexpression elimination would save ~40 % of the instructions but costs 2.3 s more to
    build at 101 panels, more than a cold ``samara solve`` gains back.)"""
    cached = _JACOBIAN_CACHE.get(model)
    if cached is not None:
        return cached
    X = ca.SX.sym("X", 9)
    z = model.sym_z
    p = model.sym_p
    v, om, nu = X[0:3], X[3:6], X[6:9]
    vdot, wdot, res = model.core(v, v, om, nu, z, p)
    ndot = -ca.cross(om, nu)
    f = ca.vertcat(vdot, wdot, ndot)
    fun = ca.Function("reduced_jac", [X, z, p],
                      [ca.jacobian(f, X), ca.jacobian(f, z), ca.jacobian(res, X),
                       ca.jacobian(res, z)])
    _cache_put(_JACOBIAN_CACHE, model, fun)
    return fun


#: compiled reduced-Jacobian blocks on the compact graph, per model (see
#: :func:`compile_reduced_jacobian`); weakly keyed and bounded like the SX cache
_COMPILED_CACHE: "weakref.WeakKeyDictionary" = weakref.WeakKeyDictionary()


def _cache_put(cache, model, value):
    while len(cache) >= _JACOBIAN_CACHE_SIZE:
        del cache[next(iter(cache.keys()))]  # the oldest entry
    cache[model] = value


def compile_reduced_jacobian(model):
    """The reduced Jacobian blocks (fX, fz, gX, gz) of :func:`reduced_jacobian_functions` from
    the model's compiled compact DAE Jacobian (:meth:`SamaraModel.compact_functions`, issue 14),
    built and compiled once per model (disk cache of :func:`dynamics.model.compile_function`) and
    then used by :func:`reduced_jacobian`, :func:`dynamic_inflow_jacobian` and
    :func:`linear_stability` for that model.  Returns False (and the SX path stays in use)
    when the model has no compact graph (a wind varying along the path).

    The state of the compact DAE at (v, omega, n_up) is x = (0, q(n_up), v, omega) with the
    quaternion q = (1 + n_z, n_y, -n_x, 0), whose rotation takes n_up to the inertial vertical
    (normalised inside the model), so on the unit sphere the DAE sees the same n_up as ``core``
    and the derivatives along the sphere's tangent plane are the same; the radial derivative is
    not (it is the neutral direction the reduction removes).  So the n_up columns of J9 are
    those of d/dn_up restricted to the tangent plane (the radial direction mapped to zero): J8
    = E^T J9 E is the SX one to rounding (checked to 1e-10 relative in tests/test_stability.py),
    and J9's spectrum is J8's and the neutral zero.  The wind parameters are zeroed inside: the
    linearisation is in the air frame, as ``core(v, v, ...)`` of the SX path."""
    got = _COMPILED_CACHE.get(model)
    if got is not None:
        return got
    c = model.compact_functions()
    if c is None:
        _cache_put(_COMPILED_CACHE, model, False)
        return False
    from dynamics.model import compile_function

    n = model.n
    X = ca.MX.sym("X", 9)
    z = ca.MX.sym("z", n)
    pg = ca.MX.sym("pg", model.geometry_function().size1_out(0))
    pg_air = model.air_frame_params(pg)
    v, om, nu = X[0:3], X[3:6], X[6:9]
    x = ca.vertcat(0, 0, 0, 1 + nu[2], nu[1], -nu[0], 0, v, om)
    dx_dX = np.zeros((13, 9))
    dx_dX[3, 8], dx_dX[4, 7], dx_dX[5, 6] = 1.0, 1.0, -1.0  # dq / dn_up
    dx_dX[7:13, 0:6] = np.eye(6)
    J = c["jac_g"](x, z, pg_air)
    # the tangent projector I - n n^T on the n_up columns (n unit at a root)
    Pn = ca.MX.eye(3) - ca.mtimes(nu, nu.T)
    T = ca.blockcat([[ca.MX.eye(6), ca.MX(6, 3)], [ca.MX(3, 6), Pn]])
    dxT = ca.mtimes(ca.DM(dx_dX), T)

    def skew(a):
        return ca.vertcat(ca.horzcat(0, -a[2], a[1]), ca.horzcat(a[2], 0, -a[0]),
                          ca.horzcat(-a[1], a[0], 0))

    # d(-omega x n_up) / d(v, omega, n_up): exact, linear
    dn = ca.horzcat(ca.MX(3, 3), skew(nu), -ca.mtimes(skew(om), Pn))
    fX = ca.vertcat(ca.mtimes(J[7:13, 0:13], dxT), dn)
    fz = ca.vertcat(J[7:13, 13:], ca.MX(3, n))
    gX = ca.mtimes(J[13:, 0:13], dxT)
    gz = J[13:, 13:]
    fun = ca.Function("reduced_jac_c", [X, z, pg], [fX, fz, gX, gz], ["X", "z", "pg"],
                      ["fX", "fz", "gX", "gz"])
    out = compile_function(fun)  # the value must not refer to the model (weak key)
    _cache_put(_COMPILED_CACHE, model, out)
    return out


#: NumPy evaluators (:class:`eqsolve._dense.NumpyFunction`) of the block Functions above, per
#: model: (the Function they wrap, the evaluator)
_EVALUATORS: "weakref.WeakKeyDictionary" = weakref.WeakKeyDictionary()


def _evaluator(model, fun, vectors=()):
    got = _EVALUATORS.get(model)
    if got is None:
        got = {}
        _cache_put(_EVALUATORS, model, got)
    ev = got.get(fun.name())
    if ev is None or ev[0] is not fun:
        ev = got[fun.name()] = (fun, NumpyFunction(fun, vectors=vectors))
    return ev[1]


def _blocks(model, X, w, p):
    """(fX, fz, gX, gz) as dense arrays: compiled on the compact graph when
    :func:`compile_reduced_jacobian` was called for ``model``, else the SX Function."""
    got = _COMPILED_CACHE.get(model)
    if got:
        return _evaluator(model, got)(X, w, model.extended_params(p))
    return _evaluator(model, reduced_jacobian_functions(model))(X, w, p)


def _solve_gz(gz, gX):
    """gz^-1 gX.  With quasi-steady BEM gz is diagonal (strip k's balance involves only w_k):
    then the solve is a division: what LU gives for a diagonal matrix (its substitutions add
    exact zeros; BLAS may multiply by 1/d instead, a last-bit difference) without the O(N^3)
    factorisation."""
    d = np.diag(gz)
    if np.all(d != 0) and np.count_nonzero(gz) == np.count_nonzero(d):
        return gX / d[:, None]
    return np.linalg.solve(gz, gX)


def tangent_basis(beta, theta):
    """The orthonormal tangent basis of n_up at (beta, theta) (module doc): e_beta = dn/dbeta and
    e_theta = dn/dtheta / cos(beta), each a 3-tuple; floats or CasADi expressions.  The one
    definition: the numeric and symbolic linearisations and the perturbation check use it."""
    if isinstance(beta, (ca.SX, ca.MX)) or isinstance(theta, (ca.SX, ca.MX)):
        sin, cos = ca.sin, ca.cos
    else:
        sin, cos = math.sin, math.cos
    e_beta = (sin(theta) * sin(beta), cos(beta), -cos(theta) * sin(beta))
    e_theta = (-cos(theta), 0.0, -sin(theta))
    return e_beta, e_theta


def tangent_embedding(beta, theta):
    """E (9 x 8): (dv, domega, xi_beta, xi_theta) into the 9 states, n_up on its tangent plane."""
    e_beta, e_theta = tangent_basis(beta, theta)
    E = np.zeros((9, 8))
    E[:6, :6] = np.eye(6)
    E[6:, 6] = e_beta
    E[6:, 7] = e_theta
    return E


def reduced_jacobian_sym(model, v_b, omega_b, n_up_b, w, p, beta, theta):
    """J8 as a CasADi expression (for the optimiser's eigenvalue constraints, the boundary's Hopf
    curves and the sensitivities): the same blocks (:func:`reduced_jacobian_functions`), the same
    elimination of the induction and the same tangent basis as :func:`reduced_jacobian`.

    The induction block g_w is eliminated by division when it is structurally diagonal (the
    quasi-steady BEM: strip k's balance involves only w_k), by a symbolic solve otherwise.  The
    quasi-steady J8 is what it linearises; for ``physics.inflow = "dynamic"`` the stability
    verdict uses the (8 + N) matrix of :func:`linearisation` instead."""
    fun = reduced_jacobian_functions(model)
    X = ca.vertcat(v_b, omega_b, n_up_b)
    fX, fz, gX, gz = fun(X, w, p)
    if fun.sparsity_out(3).is_diag():
        J9 = fX - ca.mtimes(fz, gX / ca.repmat(ca.diag(gz), 1, 9))
    else:
        J9 = fX - ca.mtimes(fz, ca.solve(gz, gX))
    e_beta, e_theta = tangent_basis(beta, theta)
    E = ca.SX.zeros(9, 8) if isinstance(J9, ca.SX) else ca.MX.zeros(9, 8)
    E[0:6, 0:6] = ca.DM.eye(6)
    E[6:9, 6] = ca.vertcat(*e_beta)
    E[6:9, 7] = ca.vertcat(*e_theta)
    return ca.mtimes([E.T, J9, E])


def reduced_jacobian(model, v_b, omega_b, n_up_b, w, p, beta, theta):
    """(J8, J9) at a root; compiled on the compact graph after :func:`compile_reduced_jacobian`
    for ``model`` (then J9's n_up columns are restricted to the tangent plane; J8 the same)."""
    X = np.concatenate([v_b, omega_b, n_up_b])
    fX, fz, gX, gz = _blocks(model, X, w, p)
    J9 = fX - fz @ _solve_gz(gz, gX)
    E = tangent_embedding(beta, theta)
    return E.T @ J9 @ E, J9


def dynamic_inflow_jacobian(model, v_b, omega_b, n_up_b, w, p, beta, theta, disc_radius):
    """The (8 + N) linearisation with the induced velocities as states (module doc)."""
    X = np.concatenate([v_b, omega_b, n_up_b])
    fX, fz, gX, gz = _blocks(model, X, w, p)
    E = tangent_embedding(beta, theta)
    two_L = 2.0 * 8.0 / (3.0 * math.pi) * disc_radius
    return np.block([[E.T @ fX @ E, E.T @ fz], [gX @ E / two_L, gz / two_L]])


def linearisation(model, eq, p) -> np.ndarray:
    """The matrix whose eigenvalues decide the stability of root ``eq``: J8, or the (8 + N)
    matrix when the model's inflow is dynamic (module doc)."""
    beta = math.radians(eq.coning_angle_deg)
    nup = eq.n_up_b
    theta = math.atan2(-nup[0], nup[2])
    if getattr(model, "dae_dynamic_inflow", None) is not None:
        return dynamic_inflow_jacobian(model, eq.v_b, eq.omega_b, nup, eq.w, p, beta, theta,
                                       eq.disc_radius_m)
    return reduced_jacobian(model, eq.v_b, eq.omega_b, nup, eq.w, p, beta, theta)[0]


@single_threaded
def linear_stability(model, eq, p) -> StabilityResult:
    nup = eq.n_up_b
    J8 = linearisation(model, eq, p)
    lam, vecs = np.linalg.eig(J8)
    order = np.argsort(-lam.real)
    lam, vecs = lam[order], vecs[:, order]
    k = 0
    vec = vecs[:, k]
    V = max(eq.descent_speed_m_s, 1e-3)
    Om = max(abs(eq.spin_rate_rad_s), 1e-3)
    dv, dw, xi = vec[0:3], vec[3:6], vec[6:8]
    shares = {
        "descent": abs(np.dot(dv, nup)) / V,
        "drift": np.linalg.norm(dv - np.dot(dv, nup) * nup) / V,
        "spin": abs(np.dot(dw, nup)) / Om,
        "wobble": np.linalg.norm(dw - np.dot(dw, nup) * nup) / Om,
        "coning": abs(xi[0]),
        "pitch": abs(xi[1]),
    }
    tot = sum(shares.values()) or 1.0
    shares = {k_: float(v_ / tot) for k_, v_ in shares.items()}
    dom = max(shares, key=shares.get)
    mr = float(lam[0].real)
    return StabilityResult(eigenvalues=lam, stable=bool(mr < 0.0), max_real=mr,
                           least_damped=complex(lam[0]),
                           frequency_hz=float(abs(lam[0].imag) / (2 * math.pi)),
                           mode_dominant=dom, mode_shares=shares, jacobian=J8)
