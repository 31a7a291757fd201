"""Gauss-Newton trajectory fits: single shooting with IDAS forward sensitivities of the compiled
compact DAE, and a Levenberg-Marquardt iteration on the release state and the parameters.

Why this exists (issue 17)
--------------------------
A drop fit is a least-squares problem, min 0.5 |r(v)|^2 over v = (release state x0, parameters
theta), with r the samples' (model - measured) / sigma.  Gauss-Newton needs only the first
derivatives J = dr/dv, which are the forward sensitivities S = dx(t)/dv of the DAE at the
sample times, dh/dx S with h the measured quantities.  The collocation fit of
:mod:`eqsolve.fit` (Radau IIA, IPOPT, exact Hessian of the Lagrangian) spends its time and
memory on the NLP's second derivatives over ~10^5 unknowns; here one iteration is one
integration of the DAE with ~15 sensitivity directions.

The sensitivity DAE
-------------------
With the model's semi-explicit index-1 DAE x' = f(x, z, p), 0 = g(x, z, p) and the directions
v = (chosen x0 components, chosen parameters), the sensitivities S_x = dx/dv (13 x ns) and
S_z = dz/dv (N x ns) solve ::

    S_x' = f_x S_x + f_z S_z + f_v,      0 = g_x S_x + g_z S_z + g_v,
    S_x(0) = [E | 0],                    S_z(0) from the algebraic row (IDAS's calc_ic)

(E the selection of the free x0 components; f_v, g_v nonzero only for parameter directions).
The augmented DAE [x, vec S_x], [z, vec S_z] is integrated by IDAS in one run through all the
sample times.  f_x, f_z, g_x, g_z are the model's compact Jacobian
(:meth:`dynamics.model.SamaraModel.compact_functions`: the strip kernel's Jacobian once, mapped),
the parameter columns its forward derivative; all of it is generated C compiled once and cached
(:func:`dynamics.model.compile_function`).  The Newton matrix given to IDAS is the
block-diagonal part of the augmented Jacobian (the nominal Jacobian repeated ns + 1 times): the
exact one is block lower triangular with the second derivatives below the diagonal, and the
block-diagonal Newton iteration still converges (the nominal block is exact and the sensitivity
rows are linear in S) -- the simultaneous corrector of Maly & Petzold (1996) with IDAS's own
staggered-corrector simplification.  The linear solves are then ns + 1 independent sparse
factorisations of the nominal size, not one dense solve of (13 + N)(ns + 1) unknowns.  With
``sens_atol`` unset all states, sensitivities included, enter IDAS's error test; the drop fit
(:mod:`eqsolve.fit`) takes the sensitivities out of it (``sens_atol`` = 1e6), so that the steps
are the nominal trajectory's at ``sens_rtol`` and the sensitivities as accurate as those steps
make them (tests/test_fit_gn.py checks the fit's J against finite differences).  The model's
parameters enter as ``pg`` = [p; geometry(p)] (the parameter-only geometry computed once per
integration, :meth:`SamaraModel.extended_params`, the DAE :func:`eqsolve.simulate.simulate`
compiles and caches) with f_theta = f_pg dpg/dtheta, dpg/dtheta a numeric matrix passed with pg.

The iteration
-------------
Levenberg-Marquardt (Marquardt 1963; the damping update of Nielsen 1999) with Marquardt's
scaling D = diag(J^T J) on the unknowns in the tangent space of their equality constraints
(|q| = 1 and, when no horizontal position is measured, the heading gauge R_YX = 0): the step
solves (J_N^T J_N + mu D) e = -J_N^T r with J_N = J N, N a null-space basis of the constraints'
Jacobian, and the trial point v + N e is pulled back onto the constraints (minimum-norm Newton
steps on the quaternion).  A trial point costs one plain integration; an accepted one, one
sensitivity integration.  Far from the minimum the sensitivity integration is loose
(``Propagator.sens_rtol_loose``): J only steers the step there, and a J of relative error eps
moves the step by ~eps of itself, which costs no iterations while the iteration's own rate is
slower than eps.  Every convergence decision is taken on a tight J: a convergence reached on a
loose one is confirmed at that point on a tight one (the undamped step then promising no more
than ``ftol`` x (1 + cost)) or the iteration goes on, tight; and once the last two steps' rate
says the next step will pass the test, its J is computed tight.  Converged when the predicted decrease of the cost falls below
``ftol`` x (1 + cost) (default 1e-6: the cost is not known better than that at rtol 1e-8,
and the step left is then ~1e-3 standard errors) or the step below ``xtol`` relative to the
unknowns' scales.  The covariance uses the J of the last iterate but one (the last step is that
small).  The unknowns are not bounded; a caller checks the end point (:mod:`eqsolve.fit`
rejects parameters outside 1e-3..1e3 x their start, the collocation NLP's box).
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, field

import casadi as ca
import numpy as np

from dynamics.model import NX, SamaraModel, compile_function


class GaussNewtonError(RuntimeError):
    """The fit could not be carried out or did not converge; ``status`` names why."""

    def __init__(self, message, status=""):
        super().__init__(message)
        self.status = status


def _sens_functions(model: SamaraModel, pidx, ndir_x0):
    """The augmented (sensitivity) DAE in CasADi's integrator signature and its block-diagonal
    Newton Jacobian (the signature of ``Function.jacobian()``), over the compact graph.

    The integrator's parameter is ``[pg; vec G]``: ``pg`` = :meth:`SamaraModel.extended_params`
    (the parameters with their geometry computed once per integration, as
    :meth:`SamaraModel.integrator_functions` with ``extended=True``) and ``G`` = d pg / d theta
    (npg x ntheta, numeric, :func:`_geometry_jacobian`), so that the parameter columns
    f_theta = f_pg G are one forward derivative of the state-dependent layers, not of the
    geometry at every residual evaluation."""
    c = model.compact_functions()
    if c is None or model.dae_dynamic_inflow is not None:
        return None
    n = model.n
    npg = model.geometry_function().size1_out(0)
    ns = ndir_x0 + len(pidx)
    npar = npg * (1 + len(pidx))
    t, u = ca.MX.sym("t"), ca.MX.sym("u", 0)
    x, z, pa = ca.MX.sym("x", NX), ca.MX.sym("z", n), ca.MX.sym("p", npar)
    pg, G = pa[:npg], ca.reshape(pa[npg:], npg, len(pidx))
    Sx, Sz = ca.MX.sym("Sx", NX, ns), ca.MX.sym("Sz", n, ns)
    xdot, res = c["dae_g"](x, z, pg)
    J = c["jac_g"](x, z, pg)                           # d(xdot, res)/d(x, z)
    nth = len(pidx)
    fwd = c["dae_g"].forward(nth)                      # d(xdot, res)/d theta, forward mode
    dxd, dres = fwd(x, z, pg, xdot, res, ca.MX(NX, nth), ca.MX(n, nth), G)
    Fp = ca.vertcat(dxd, dres)
    seed = ca.horzcat(ca.MX(NX + n, ndir_x0), Fp)
    dS = ca.mtimes(J, ca.vertcat(Sx, Sz)) + seed
    xa, za = ca.vertcat(x, ca.vec(Sx)), ca.vertcat(z, ca.vec(Sz))
    empty = ca.MX(0, 1)
    f = ca.Function("samara_sens_g", [t, xa, za, pa, u],
                    [ca.vertcat(xdot, ca.vec(dS[:NX, :])), ca.vertcat(res, ca.vec(dS[NX:, :])),
                     empty, empty], ca.dyn_in(), ca.dyn_out())
    Jxx, Jxz, Jzx, Jzz = J[:NX, :NX], J[:NX, NX:], J[NX:, :NX], J[NX:, NX:]
    blocks = {("ode", "x"): Jxx, ("ode", "z"): Jxz, ("alg", "x"): Jzx, ("alg", "z"): Jzz}
    nxa, nza = NX * (ns + 1), n * (ns + 1)
    nrow = {"ode": nxa, "alg": nza, "quad": 0, "zero": 0}
    ncol = {"t": 1, "x": nxa, "z": nza, "p": npar, "u": 0}
    outs, names = [], []
    for o in ("ode", "alg", "quad", "zero"):
        for i in ("t", "x", "z", "p", "u"):
            names.append(f"jac_{o}_{i}")
            if (o, i) in blocks:
                outs.append(ca.diagcat(*([blocks[(o, i)]] * (ns + 1))))
            elif i == "p" and nrow[o] > 0:
                outs.append(ca.MX(ca.DM.nan(nrow[o], ncol[i])))  # never asked for
            else:
                outs.append(ca.MX(nrow[o], ncol[i]))
    outs_nom = [ca.MX.sym(f"out_{o}", nrow[o], 1) for o in ("ode", "alg", "quad", "zero")]
    jac = ca.Function("jac_samara_sens_g", [t, xa, za, pa, u, *outs_nom], outs,
                      ["t", "x", "z", "p", "u", "out_ode", "out_alg", "out_quad", "out_zero"],
                      names)
    return f, jac


def _geometry_jacobian(model: SamaraModel, pidx) -> ca.Function:
    """p -> d pg / d theta (npg x ntheta), pg = :meth:`SamaraModel.extended_params` (p)."""
    p = ca.SX.sym("p", len(model.param_names))
    jac = ca.jacobian(model.geometry_function()(p), p)
    return ca.Function("samara_geometry_jac", [p], [jac[:, list(pidx)]])


def _with_jacobian(f, jac):
    """``f`` with ``jac`` as its Jacobian (what :func:`compile_function` does in C)."""
    return ca.Function(f.name(), f.mx_in(), f.call(f.mx_in()), f.name_in(), f.name_out(),
                       {"custom_jacobian": jac, "jac_penalty": 0})


@dataclass
class Propagator:
    """Plain and sensitivity integrations of a model over fixed sample times (t[0] = 0).

    ``sens_rtol`` is the IDAS rtol of the sensitivity integrations (default ``rtol``);
    ``sens_rtol_loose`` that of the loose ones (``sensitivities(..., loose=True)``, default
    ``sens_rtol``), which only steer the iteration (see :func:`levenberg_marquardt`).  The plain
    integrations use the model's compiled quasi-steady DAE with the geometry precomputed
    (:meth:`SamaraModel.integrator_functions` with ``extended=True``: the library
    :func:`eqsolve.simulate.simulate` compiles, so its disk cache is shared)."""
    model: SamaraModel
    t: np.ndarray
    pidx: list
    x0_dirs: list
    rtol: float = 1e-8
    atol: float = 1e-10
    sens_rtol: float | None = None
    sens_atol: float | None = None
    sens_rtol_loose: float | None = None
    codegen: bool = True
    compile_time_s: float = 0.0
    n_plain: int = 0
    n_sens: int = 0
    n_sens_loose: int = 0
    _F: object = field(default=None, repr=False)
    _Fs: object = field(default=None, repr=False)
    _Fs_loose: object = field(default=None, repr=False)
    _G: object = field(default=None, repr=False)
    _root: object = field(default=None, repr=False)

    def __post_init__(self):
        t0 = time.perf_counter()
        m = self.model
        pair = m.integrator_functions(extended=True)
        sens = _sens_functions(m, self.pidx, len(self.x0_dirs))
        if pair is None or sens is None:
            raise GaussNewtonError("the Gauss-Newton fit needs the quasi-steady DAE with a "
                                   "uniform wind (compact functions); use method='collocation'",
                                   "unsupported model")
        if self.codegen:
            f = compile_function(pair[0], jacobian=pair[1])
            fs = compile_function(sens[0], jacobian=sens[1])
        else:   # the same graphs evaluated by CasADi's virtual machine (no compiler needed)
            f, fs = (_with_jacobian(*fj) for fj in (pair, sens))
        self.compile_time_s = time.perf_counter() - t0
        self._G = _geometry_jacobian(m, self.pidx)
        grid = [float(v) for v in self.t[1:]]
        base = {"abstol": self.atol, "max_num_steps": 20000, "calc_ic": True}
        self._F = ca.integrator("gn_plain", "idas", f, 0.0, grid,
                                dict(base, reltol=self.rtol))
        nd = len(self.x0_dirs) + len(self.pidx)
        so = dict(base)
        if self.sens_atol is not None:
            # the sensitivities out of (or loosely in) IDAS's error test: the step size is
            # then the nominal trajectory's
            sa = self.sens_atol
            so["abstolv"] = ([self.atol] * NX + [sa] * (NX * nd) + [self.atol] * m.n
                             + [sa] * (m.n * nd))
        tight = self.sens_rtol or self.rtol
        self._Fs = ca.integrator("gn_sens", "idas", fs, 0.0, grid, dict(so, reltol=tight))
        self._Fs_loose = (self._Fs if not self.sens_rtol_loose or self.sens_rtol_loose <= tight
                          else ca.integrator("gn_sens_loose", "idas", fs, 0.0, grid,
                                             dict(so, reltol=self.sens_rtol_loose)))
        zs = ca.MX.sym("z", m.n)
        xp = ca.MX.sym("xp", NX + len(m.param_names))
        res = m.compact_functions()["alg"](xp[:NX], zs, xp[NX:])
        self._root = ca.rootfinder("gn_z0", "newton", ca.Function("g0", [zs, xp], [res]),
                                   {"abstol": 1e-12, "max_iter": 50, "error_on_fail": False})

    @property
    def has_loose(self) -> bool:
        """Whether loose sensitivity integrations differ from the tight ones."""
        return self._Fs_loose is not self._Fs

    def z0(self, x0, p, guess=None):
        zg = np.zeros(self.model.n) if guess is None else guess
        z = np.array(self._root(zg, np.concatenate([x0, p]))).ravel()
        if not np.all(np.isfinite(z)):
            raise GaussNewtonError("no consistent induced velocities at the release state",
                                   "inconsistent start")
        return z

    def plain(self, x0, p, z0):
        """States at the sample times (ns x 13), or None when IDAS fails."""
        self.n_plain += 1
        try:
            out = self._F(x0=x0, z0=z0, p=self.model.extended_params(p))
        except RuntimeError:
            return None
        X = np.array(out["xf"]).T
        X = np.vstack([x0[None, :], X])
        return X if np.all(np.isfinite(X)) else None

    def sensitivities(self, x0, p, z0, loose=False):
        """States (ns x 13) and sensitivities (ns x 13 x ndir) at the sample times; ``loose``:
        integrated at ``sens_rtol_loose``."""
        self.n_sens += 1
        self.n_sens_loose += bool(loose and self.has_loose)
        nd = len(self.x0_dirs) + len(self.pidx)
        S0 = np.zeros((NX, nd))
        for j, i in enumerate(self.x0_dirs):
            S0[i, j] = 1.0
        pa = np.concatenate([self.model.extended_params(p),
                             np.array(self._G(p)).ravel("F")])
        try:
            out = (self._Fs_loose if loose else self._Fs)(
                x0=np.concatenate([x0, S0.ravel("F")]),
                z0=np.concatenate([z0, np.zeros(self.model.n * nd)]), p=pa)
        except RuntimeError:
            return None, None
        XA = np.array(out["xf"]).T                       # (ns-1) x (13 (nd + 1))
        X = np.vstack([x0[None, :], XA[:, :NX]])
        S = XA[:, NX:].reshape(-1, nd, NX).transpose(0, 2, 1)  # column-major vec(Sx)
        S = np.concatenate([S0[None], S], axis=0)
        if not (np.all(np.isfinite(X)) and np.all(np.isfinite(S))):
            return None, None
        return X, S


@dataclass
class GNResult:
    """The end point of :func:`levenberg_marquardt` (field names as
    :class:`eqsolve.trajopt.TrajectoryResult` where they mean the same)."""
    success: bool
    status: str
    iterations: int
    x0: np.ndarray
    p: np.ndarray
    xs: np.ndarray            # states at the sample times (ns x 13)
    t_samples: np.ndarray
    r: np.ndarray
    jac_r: np.ndarray         # dr / d(free x0, theta), physical units
    objective: float
    history: list             # (iteration, cost, mu, wall s)
    n_plain: int = 0
    n_sens: int = 0
    n_sens_loose: int = 0
    compile_time_s: float = 0.0
    wall_time_s: float = 0.0
    method: str = "gauss-newton"


def _null_space(C, n):
    if C is None or not np.size(C):
        return np.eye(n)
    _, s, vt = np.linalg.svd(np.atleast_2d(C))
    rank = int(np.sum(s > 1e-12 * max(s[0], 1e-300)))
    return vt[rank:].T


def levenberg_marquardt(prop: Propagator, p_full, pidx, x0, theta, residual, jacobian, *,
                        constraints=None, project=None, scales=None, max_iter=100,
                        xtol=1e-10, ftol=1e-6, verbose=False) -> GNResult:
    """Minimise 0.5 |r|^2 over v = (x0[prop.x0_dirs], theta) (see the module docstring).

    ``residual(X) -> r`` and ``jacobian(X, S) -> dr/dv`` take the states (ns x 13) and the
    sensitivities (ns x 13 x nv) at the sample times; ``constraints(v) -> C`` the Jacobian of
    the equality constraints on v (its null space is the search space) and ``project(v) -> v``
    puts a point back on them.  Raises :class:`GaussNewtonError` when the start cannot be
    integrated, no step decreases the cost, or ``max_iter`` is reached."""
    t0 = time.perf_counter()
    dirs = list(prop.x0_dirs)
    nx0 = len(dirs)
    base_x0 = np.asarray(x0, float).copy()
    v = np.concatenate([base_x0[dirs], np.asarray(theta, float)])
    project = project or (lambda w: w)
    v = project(v)
    sc = np.ones(v.size) if scales is None else np.asarray(scales, float)

    def unpack(w):
        xx = base_x0.copy()
        xx[dirs] = w[:nx0]
        pp = np.asarray(p_full, float).copy()
        pp[pidx] = w[nx0:]
        return xx, pp

    xx, pp = unpack(v)
    z0 = prop.z0(xx, pp)
    X = prop.plain(xx, pp, z0)
    if X is None:
        raise GaussNewtonError("the start (release guess) cannot be integrated over the drop",
                               "guess failed")
    r = residual(X)
    cost = 0.5 * float(r @ r)
    mu, nu = None, 2.0
    history = [(0, cost, math.nan, time.perf_counter() - t0)]
    status, J = "Maximum_Iterations_Exceeded", None
    it = 0
    # loose sensitivities steer the iteration while far from the minimum; every convergence
    # decision (and so the J of the covariance) is taken on tight ones
    tight = not prop.has_loose
    verify = False      # converged on loose sensitivities: to be confirmed on tight ones
    dec_prev = None
    for it in range(1, max_iter + 1):
        Xs, S = prop.sensitivities(xx, pp, z0, loose=not tight)
        if S is None:
            raise GaussNewtonError("the sensitivity integration failed at an iterate",
                                   "sensitivity failed")
        J = jacobian(X, S)
        j_tight = tight
        N = _null_space(None if constraints is None else constraints(v), v.size)
        JN = J @ N
        A = JN.T @ JN
        g = JN.T @ r
        d = np.maximum(np.diag(A), 1e-12 * max(np.max(np.diag(A)), 1e-300))
        if mu is None:
            mu = 1e-3   # relative to Marquardt's scaling D = diag(J^T J)
        # the decrease the undamped Gauss-Newton step predicts: nothing left to gain (to the
        # integration's accuracy) means converged
        # (from the normal equations: the same minimiser; a least-squares solve of the
        # n x n system of the n unknowns, not of the samples x n one: 40 ms a call under load)
        e_gn = np.linalg.lstsq(A, -g, rcond=None)[0]
        gn_pred = 0.5 * float(-(g @ e_gn))
        if gn_pred <= (ftol if verify else 1e-6 * ftol) * (1.0 + cost):
            if not j_tight:
                tight = True    # the same point again, on tight sensitivities
                continue
            status = "Solve_Succeeded"
            break
        verify = False
        accepted = False
        for _ in range(60):
            try:
                e = np.linalg.solve(A + mu * np.diag(d), -g)
            except np.linalg.LinAlgError:
                mu *= nu
                nu *= 2
                continue
            pred = 0.5 * float(e @ (mu * d * e - g))   # decrease the damped model predicts
            v_new = project(v + N @ e)
            x_new, p_new = unpack(v_new)
            try:
                z_new = prop.z0(x_new, p_new, z0)
                X_new = prop.plain(x_new, p_new, z_new)
            except GaussNewtonError:
                X_new = None
            if X_new is not None:
                r_new = residual(X_new)
                cost_new = 0.5 * float(r_new @ r_new)
                rho = (cost - cost_new) / pred if pred > 0 else -1.0
            else:
                rho = -1.0
            if rho > 0:
                accepted = True
                step = np.max(np.abs((v_new - v) / sc))
                pred_taken = pred
                v, xx, pp, z0, X, r = v_new, x_new, p_new, z_new, X_new, r_new
                cost_old, cost = cost, cost_new
                mu *= max(1.0 / 3.0, 1.0 - (2.0 * rho - 1.0) ** 3)
                nu = 2.0
                break
            mu *= nu
            nu *= 2.0
            if pred <= 1e-6 * ftol * (1.0 + cost):
                break   # no decrease left to find: at the minimum to the model's accuracy
        history.append((it, cost, mu, time.perf_counter() - t0))
        if verbose:
            print(f"gn: it {it} cost {cost:.10g} mu {mu:.3g} "
                  f"{time.perf_counter() - t0:.1f} s")
        if not accepted and not j_tight:
            tight = verify = True   # decide at this point on tight sensitivities
            continue
        if not accepted:
            # no damped step decreases the cost: at the minimum when even the undamped step
            # promised no more than the cost is known to (ftol x (1 + cost), the integration's
            # accuracy: exact data end here, at a cost of integration noise); stalled otherwise
            status = ("Solve_Succeeded" if gn_pred <= ftol * (1.0 + cost)
                      else "Search_Direction_Stalled")
            break
        dec = cost_old - cost
        if (step <= xtol or pred_taken <= ftol * (1.0 + cost_old)) and not j_tight:
            # converged on loose sensitivities: confirmed when the undamped step from here,
            # on tight ones, promises no more than ftol x (1 + cost); iterating on otherwise
            tight = verify = True
            continue
        if step <= xtol or pred_taken <= ftol * (1.0 + cost_old):
            # J is kept from the previous iterate: the last step moved the unknowns by
            # ~sqrt(2 ftol (1 + cost)) standard errors, which changes J (and the covariance) by
            # far less than the sensitivities' own integration error
            status = "Solve_Succeeded"
            break
        if not tight and dec_prev is not None and dec * (dec / dec_prev) <= ftol * (1.0 + cost):
            # the next step, at the last two steps' linear rate, passes the convergence test:
            # its J (the covariance's) is computed on tight sensitivities
            tight = True
        dec_prev = dec
    return GNResult(success=status == "Solve_Succeeded", status=status, iterations=it,
                    x0=xx, p=v[nx0:].copy(), xs=X, t_samples=np.asarray(prop.t, float), r=r,
                    jac_r=J, objective=cost, history=history, n_plain=prop.n_plain,
                    n_sens=prop.n_sens, n_sens_loose=prop.n_sens_loose,
                    compile_time_s=prop.compile_time_s,
                    wall_time_s=time.perf_counter() - t0)
