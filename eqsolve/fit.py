"""Identification: fit seed fields and ``physics.*`` constants to measured steady states and to
recorded drops (``samara fit``).

Unknowns and what is fitted
---------------------------
``vary`` names model parameters (:attr:`dynamics.model.SamaraModel.param_names`: numeric seed
fields such as ``mass`` or ``nut.position[1]``, and the physics constants ``physics.*``; a family
name such as ``nut.position`` expands to its components).  Each is solved for as
theta = theta_0 + s (theta_0 the seed's value, s = |theta_0| or 1), kept on the sign of theta_0.

Steady states (:func:`fit_steady`)
    One IPOPT problem over theta and one block of equilibrium unknowns per measured seed
    (:mod:`eqsolve.equilibrium`, the same scaled equations F(u, p) = 0 as constraints):

        minimise 0.5 sum_i sum_q ((q_i(u_i) - y_iq) / sigma_iq)^2   s.t.  F(u_i, p_i(theta)) = 0

    with q the descent speed (m/s), the spin rate magnitude (rad/s), the coning angle (deg, tip
    up positive) and the pitch angle (deg, leading edge up positive), any subset per seed.
    ``physics.*`` constants are shared by all seeds; a seed field varies per seed (named
    ``FIELD@LABEL`` when more than one seed is measured).  Exact Hessian (small problem).
    Each block starts from the seed's own equilibrium nearest the measurement (stable
    autorotations first), found by the multistart of :meth:`EquilibriumProblem.solve`.

Recorded drops (:func:`fit_trajectory`)
    The unknowns are theta and the release state x(0) (position components that are measured,
    the attitude quaternion with |q| = 1 and, when no horizontal position is measured, the
    heading fixed by R_YX = 0 -- yaw is then invisible in the data -- the body velocity and
    angular velocity); the residuals are the samples' (model - measured) / sigma.  Methods:

    ``"gauss-newton"`` (the default, :mod:`eqsolve.fit_gn`)
        Levenberg-Marquardt on single shooting from the estimated release: each iteration is
        one IDAS integration of the compiled compact DAE with its forward sensitivities to the
        ~13 unknowns (J = dh/dx S), each trial step one plain integration.  The problem is
        least squares, so J^T J needs only these first derivatives; loose sensitivities
        (``SENS_RTOL_LOOSE``) steer it far from the minimum, tight ones (``SENS_RTOL``) take the
        convergence decisions and give the covariance.  Measured on the issue's case (3 s, 300
        samples, 41 strips): 5 iterations, ~6 s CPU with the compiled code cached
        (benchmarks/bench_fit.py, docs/fit.md).
    ``"collocation"``
        :class:`eqsolve.trajopt.TrajectoryProblem`, Radau IIA collocation on a ``MESH_STEP_S``
        mesh with IPOPT and the exact Hessian; warm start from a :func:`eqsolve.simulate.simulate`
        run of the release guess.  The same optimum (tests/test_fit_trajectory.py), but its
        time and memory go to the NLP's second derivatives: 33 s on a 0.3 s drop at 11 strips,
        and no result in 20 min (> 0.9 GB) on the issue's case.
    ``"shooting"``
        The same problem as an IPOPT multiple-shooting NLP (CasADi's own integrator
        sensitivities; minutes per iteration at 21 strips).

Statistics (:func:`gauss_newton_statistics`)
--------------------------------------------
At the optimum, J = d r / d theta (the reduced Jacobian: the equilibrium or trajectory equations
held, by the implicit-function theorem) gives the Fisher information F = J^T J (the sigmas are
taken as known 1-sigma uncertainties), the covariance C = F^-1, standard errors sqrt(C_jj),
95 % intervals theta_j +- 1.96 se_j and the correlations.  Constraints on the unknowns (|q| = 1,
the heading) are projected out (C = N (N^T F N)^-1 N^T, N a null-space basis).  The chi-square
and its reduced value chi^2 / (m - n) are reported: a reduced chi-square far above 1 says the
uncertainties are too small or the model misses something, and the intervals are then too narrow.

**Identifiability.**  The singular values of J S (S = diag of the parameter magnitudes: relative
sensitivities) are checked; a singular value below ``RANK_RTOL`` x the largest (or fewer data than
parameters) means the data cannot separate the parameters in its right singular vector, which are
named in :attr:`FitResult.warnings` (for example ``mass`` and ``air.density``, which enter the
steady equations only as their ratio: every force is rho times a shape, every mass property M
times one); those parameters get no standard error (None), never a number from a pseudo-inverse.
A condition number above ``COND_WARN`` (but full rank) is named as weakly separable.

Failures
--------
:class:`FitError` (a ``RuntimeError``) when IPOPT does not converge (its status named), when a
seed has no equilibrium to start from, or when the release guess cannot be integrated; input
errors are :class:`eqsolve.errors.InvalidInput` (a ``ValueError``) with one line naming the
file, the column or field and what is allowed.

Why this module is long
-----------------------
Two fits (steady states, recorded drops; the drop fit's Gauss-Newton iteration itself is in
:mod:`eqsolve.fit_gn`) share the statistics (Gauss-Newton covariance, rank and
condition, intervals, residuals in sigma), the unknowns' scaling and bounds and the ``--vary``
expansion; each also reads its own measurement format with field-by-field errors. Splitting the
formats out is the obvious next step when a third fit arrives.
"""

from __future__ import annotations

import csv
import dataclasses
import io
import math
import re
import time
from dataclasses import dataclass, field
from pathlib import Path

import casadi as ca
import numpy as np

from dynamics.model import SamaraModel
from dynamics.rigid_body import quat_to_rotation

from .errors import InvalidInput
from .equilibrium import EquilibriumProblem, V_MAX, V_MIN, n_up_of
from .optimise import expand_vary  # the one --vary expansion (optimise and fit)
from .trajopt import Guess, TrajectoryError, TrajectoryProblem

#: relative singular value (of the relative-sensitivity matrix) below which a direction is
#: not identified by the data
RANK_RTOL = 1e-7
#: condition number above which the parameters are reported as weakly separable
COND_WARN = 1e4
#: steady quantities that can be measured: file key -> (unit, description)
STEADY_QUANTITIES = {
    "descent_m_s": ("m/s", "descent speed"),
    "spin_rad_s": ("rad/s", "spin rate magnitude"),
    "coning_deg": ("deg", "coning angle, tip up positive"),
    "pitch_deg": ("deg", "pitch angle, leading edge up positive"),
}


class FitError(RuntimeError):
    """A fit that did not converge or could not start; the message is one line."""

    def __init__(self, message, status=""):
        super().__init__(message)
        self.status = status


# ---------------------------------------------------------------------------------------------
# Statistics
# ---------------------------------------------------------------------------------------------
@dataclass
class Statistics:
    names: list
    values: np.ndarray
    std_errors: list            # float, or None where not identifiable
    correlation: np.ndarray     # NaN where not identifiable
    covariance: np.ndarray
    chi2: float
    dof: int
    singular_values: np.ndarray
    condition: float
    unidentified: list          # groups of names the data cannot separate
    weak: list                  # names in the weakest direction when ill conditioned
    warnings: list

    @property
    def reduced_chi2(self) -> float:
        return self.chi2 / self.dof if self.dof > 0 else math.nan

    def interval95(self, j):
        se = self.std_errors[j]
        return None if se is None else (self.values[j] - 1.96 * se, self.values[j] + 1.96 * se)

    def to_json(self, report_names=None) -> dict:
        keep = [j for j, n in enumerate(self.names) if report_names is None or n in report_names]
        return {
            "parameters": {self.names[j]: {
                "estimate": float(self.values[j]),
                "std_error": self.std_errors[j],
                "ci95": self.interval95(j)} for j in keep},
            "correlation": {"names": [self.names[j] for j in keep],
                            "matrix": [[None if not np.isfinite(self.correlation[a, b])
                                        else float(self.correlation[a, b]) for b in keep]
                                       for a in keep]},
            "chi2": self.chi2, "dof": self.dof, "reduced_chi2": self.reduced_chi2,
            "singular_values_relative": (self.singular_values / self.singular_values[0]).tolist()
            if self.singular_values.size and self.singular_values[0] > 0 else [],
            "condition_number": self.condition,
            "not_separable": self.unidentified, "weakly_separable": self.weak,
            "warnings": self.warnings,
        }


def gauss_newton_statistics(J, r, names, values, *, constraint_jac=None, report=None):
    """Gauss-Newton covariance, standard errors, correlations and identifiability at an optimum.

    ``J`` (m x n) is d r / d theta in physical units, ``r`` the residuals in units of their
    uncertainty, ``constraint_jac`` (k x n) the Jacobian of equality constraints on theta (they
    are projected out).  ``report``: the names whose identifiability is checked and warned about
    (default all); the others (nuisance unknowns such as a release state) still enter the
    covariance."""
    J = np.asarray(J, float)
    values = np.asarray(values, float)
    n = len(names)
    m = J.shape[0]
    scale = np.where(np.abs(values) > 0, np.abs(values), 1.0)
    N = np.eye(n)
    if constraint_jac is not None and np.size(constraint_jac):
        A = np.asarray(constraint_jac, float) * scale[None, :]
        u_, s_, vt = np.linalg.svd(A)
        rank = int(np.sum(s_ > 1e-10 * max(s_[0], 1e-300)))
        N = vt[rank:].T
    Js = (J * scale[None, :]) @ N                 # relative sensitivities in the free directions
    U, s, Vt = np.linalg.svd(Js, full_matrices=False) if Js.size else (None, np.zeros(0), None)
    k = N.shape[1]
    smax = s[0] if s.size else 0.0
    good = s > RANK_RTOL * smax if smax > 0 else np.zeros_like(s, bool)
    report = set(names if report is None else report)
    unidentified, weak, warnings = [], [], []
    null_dirs = []
    if Vt is not None:
        null_dirs = [Vt[i] for i in range(len(s)) if not good[i]]
    if m < k:
        # fewer data than free directions: the remaining directions are null too
        if Vt is not None:
            full = np.linalg.svd(Js, full_matrices=True)[2]
            null_dirs += [full[i] for i in range(len(s), k)]
    flagged = set()
    for v in null_dirs:
        comp = N @ v
        idx = [j for j in np.argsort(-np.abs(comp)) if abs(comp[j]) > 0.15 * np.max(np.abs(comp))]
        grp = [names[j] for j in idx]
        flagged.update(idx)
        if any(g in report for g in grp):
            unidentified.append(grp)
    cond = float(smax / s[good].min()) if np.any(good) else math.inf
    if null_dirs:
        cond = math.inf
    # covariance on the identified subspace only
    C = np.full((n, n), np.nan)
    if np.any(good):
        Vg = Vt[good]
        inv = (Vg.T / s[good] ** 2) @ Vg           # (N^T S F S N)^-1 restricted
        Cs = N @ inv @ N.T
        C = Cs * scale[:, None] * scale[None, :]
    se = []
    for j in range(n):
        if j in flagged or not np.isfinite(C[j, j]) or C[j, j] < 0:
            se.append(None)
        else:
            se.append(float(math.sqrt(C[j, j])))
    corr = np.full((n, n), np.nan)
    for a in range(n):
        for b in range(n):
            if se[a] is not None and se[b] is not None and se[a] > 0 and se[b] > 0:
                corr[a, b] = C[a, b] / (se[a] * se[b])
    for grp in unidentified:
        shown = [g for g in grp if g in report] or grp
        if len(shown) == 1:
            warnings.append(f"the data do not determine {shown[0]}: the fitted quantities do "
                            f"not change with it at the estimate (a zero singular value of the "
                            f"Fisher information); fix it (no standard error is given)")
            continue
        warnings.append(
            f"the data cannot separate {_and(shown)}: they enter the fitted quantities only "
            f"in a combination (a zero singular value of the Fisher information); fix all but "
            f"one of them (no standard errors are given for them)")
    if not unidentified and math.isfinite(cond) and cond > COND_WARN and Vt is not None:
        v = N @ Vt[np.flatnonzero(good)[-1]]
        idx = [j for j in np.argsort(-np.abs(v)) if abs(v[j]) > 0.3 * np.max(np.abs(v))]
        weak = [names[j] for j in idx if names[j] in report]
        if weak:
            warnings.append(f"{_and(weak)} are weakly separable by these data (condition number "
                            f"of the relative Fisher information {cond ** 2:.2g}); their "
                            f"standard errors are large and strongly correlated")
    chi2 = float(np.dot(r, r))
    return Statistics(names=list(names), values=values, std_errors=se, correlation=corr,
                      covariance=C, chi2=chi2, dof=int(m - k), singular_values=s,
                      condition=cond, unidentified=unidentified, weak=weak, warnings=warnings)


def _at_bounds(names, d, lo, hi) -> list:
    """Warnings for estimates stopped by the search box (their intervals mean nothing)."""
    out = []
    for n, v, a, b in zip(names, d, lo, hi):
        if min(abs(v - a), abs(v - b)) <= 1e-4:  # d is in units of |start value|
            out.append(f"{n} stopped at the search bound (1e-3 or 1e3 times its start value): "
                       f"the data push it out of range; its interval is not meaningful")
    return out


def _and(names):
    names = list(names)
    return names[0] if len(names) == 1 else ", ".join(names[:-1]) + " and " + names[-1]


# ---------------------------------------------------------------------------------------------
# Parameters
# ---------------------------------------------------------------------------------------------
def _scale_of(v0: float) -> float:
    return abs(v0) if v0 != 0 else 1.0


def _bounds_of(v0: float, s: float):
    """Sign-keeping bounds in the scaled unknown (theta = v0 + s d)."""
    if v0 > 0:
        return (1e-3 * v0 - v0) / s, (1e3 * v0 - v0) / s
    if v0 < 0:
        return (1e3 * v0 - v0) / s, (1e-3 * v0 - v0) / s
    return -1e3, 1e3


# ---------------------------------------------------------------------------------------------
# Steady-state files
# ---------------------------------------------------------------------------------------------
@dataclass
class SteadyCase:
    label: str
    seed_argument: str
    overrides: list
    measured: dict   # quantity -> (value, sigma)


def parse_steady_file(path, default_seed: str) -> list:
    """Read a ``--steady`` YAML file (format in docs/fit.md); one-line ValueError on bad input."""
    from dynamics.safe_io import load_yaml_file

    where = str(path)
    doc = load_yaml_file(path, limit=1 << 20, where=where)
    if not isinstance(doc, dict) or "seeds" not in doc:
        raise InvalidInput(f"{where}: expected a mapping with a 'seeds' list (see docs/fit.md)")
    seeds = doc["seeds"]
    if not isinstance(seeds, list) or not seeds:
        raise InvalidInput(f"{where}: 'seeds' must be a non-empty list")
    unknown_top = set(doc) - {"seeds", "source", "notes"}
    if unknown_top:
        raise InvalidInput(f"{where}: unknown key {sorted(unknown_top)[0]!r}; allowed: seeds, "
                         f"source, notes")
    cases, labels = [], set()
    for i, s in enumerate(seeds):
        at = f"{where}: seeds[{i}]"
        if not isinstance(s, dict):
            raise InvalidInput(f"{at}: expected a mapping")
        allowed = {"label", "seed", "set", "source"} | set(STEADY_QUANTITIES)
        bad = set(s) - allowed
        if bad:
            raise InvalidInput(f"{at}: unknown key {sorted(bad)[0]!r}; allowed: "
                             f"{', '.join(sorted(allowed))}")
        seed_arg = str(s.get("seed", default_seed))
        label = str(s.get("label", f"{seed_arg}#{i}" if len(seeds) > 1 else seed_arg))
        if label in labels:
            raise InvalidInput(f"{at}: label {label!r} used twice")
        labels.add(label)
        sets = s.get("set", []) or []
        if isinstance(sets, str):
            sets = [sets]
        if not isinstance(sets, list) or not all(isinstance(x, str) for x in sets):
            raise InvalidInput(f"{at}.set: expected a list of FIELD=VALUE strings")
        meas = {}
        for q in STEADY_QUANTITIES:
            if q not in s:
                continue
            v = s[q]
            if isinstance(v, dict):
                if set(v) != {"value", "sigma"}:
                    raise InvalidInput(f"{at}.{q}: expected {{value: V, sigma: S}} or [V, S]")
                v = [v["value"], v["sigma"]]
            if (not isinstance(v, list) or len(v) != 2
                    or not all(isinstance(a, (int, float)) and not isinstance(a, bool)
                               for a in v)):
                raise InvalidInput(f"{at}.{q}: expected [value, sigma] in "
                                 f"{STEADY_QUANTITIES[q][0]}, got {v!r}")
            val, sig = float(v[0]), float(v[1])
            if not (math.isfinite(val) and math.isfinite(sig) and sig > 0):
                raise InvalidInput(f"{at}.{q}: value must be finite and sigma positive, got "
                                 f"[{v[0]}, {v[1]}]")
            if q == "descent_m_s" and val <= 0:
                raise InvalidInput(f"{at}.{q}: a descent speed must be positive, got {val:g}")
            meas[q] = (val, sig)
        if not meas:
            raise InvalidInput(f"{at}: no measured quantity; give any of "
                             f"{', '.join(STEADY_QUANTITIES)} as [value, sigma]")
        cases.append(SteadyCase(label, seed_arg, list(sets), meas))
    return cases


# ---------------------------------------------------------------------------------------------
# Steady fit
# ---------------------------------------------------------------------------------------------
@dataclass
class SteadyBlock:
    case: SteadyCase
    model: SamaraModel
    prob: EquilibriumProblem
    start: object          # Equilibrium the block started from
    vary_local: list       # parameter names of this model that vary
    theta_index: list      # their positions in the global theta


@dataclass
class FitResult:
    kind: str                       # "steady" or "trajectory"
    success: bool
    status: str
    iterations: int
    names: list                     # fitted parameter names (global)
    estimates: dict
    statistics: Statistics
    residuals: list                 # dicts: case/column, quantity, measured, model, sigma, r
    equilibria: list = field(default_factory=list)    # (label, Equilibrium) at the optimum
    start_values: dict = field(default_factory=dict)
    wall_time_s: float = 0.0
    trajectory: dict | None = None  # for trajectory fits: t, model columns, release state
    warnings: list = field(default_factory=list)

    def summary_json(self) -> dict:
        return {"kind": self.kind, "success": self.success, "status": self.status,
                "iterations": self.iterations, "wall_time_s": self.wall_time_s,
                "start_values": self.start_values,
                "statistics": self.statistics.to_json(self.names),
                "residuals": self.residuals, "warnings": self.warnings}


def _model_quantities(prob: EquilibriumProblem, u):
    """Symbolic steady quantities of scaled equilibrium unknowns u."""
    v = u[0:3] * prob.V_s
    Om = u[3] * prob.Om_s
    beta, theta = u[4], u[5]
    nup = ca.vertcat(*n_up_of(beta, theta))
    return {"descent_m_s": -ca.dot(v, nup), "spin_rad_s": Om,
            "coning_deg": beta * 180.0 / math.pi,
            "pitch_deg": ca.asin(ca.sin(theta) * ca.cos(beta)) * 180.0 / math.pi}


def _distance(eq, meas) -> float:
    vals = {"descent_m_s": eq.descent_speed_m_s, "spin_rad_s": abs(eq.spin_rate_rad_s),
            "coning_deg": eq.coning_angle_deg, "pitch_deg": eq.pitch_angle_deg}
    return float(sum(((vals[q] - y) / s) ** 2 for q, (y, s) in meas.items()))


def build_steady_blocks(cases, vary, physics="default", panels=None, load=None):
    """Models, equilibrium problems and start roots of each case; the global parameter list.
    ``load(seed_argument, overrides)`` returns a Seed (the CLI's loader with its warnings)."""
    from dynamics.seed import apply_overrides, load_seed

    if load is None:
        def load(arg, sets):
            return apply_overrides(load_seed(arg), sets)
    blocks, names, first = [], [], {}
    many = len(cases) > 1
    for case in cases:
        seed = load(case.seed_argument, case.overrides)
        if panels is not None:
            seed = dataclasses.replace(seed, panels=int(panels))
        model = SamaraModel(seed, physics)
        local = expand_vary(model, vary)
        idx = []
        for n in local:
            key = n if (n.startswith("physics.") or not many) else f"{n}@{case.label}"
            if key not in first:
                first[key] = len(names)
                names.append(key)
            idx.append(first[key])
        prob = EquilibriumProblem(model)
        res = prob.solve()
        cands = [e for e in res.equilibria if e.classification == "autorotation"] or \
            list(res.equilibria)
        if not cands:
            raise FitError(f"seed {case.label!r}: no equilibrium to start the fit from "
                           f"({res.status})", "no start")
        stable = [e for e in cands if e.stable]
        pool = stable or cands
        start = min(pool, key=lambda e: _distance(e, case.measured))
        blocks.append(SteadyBlock(case, model, prob, start, local, idx))
    return blocks, names


def fit_steady(cases, vary, *, physics="default", panels=None, load=None, tol=1e-10,
               max_iter=200, prebuilt=None) -> FitResult:
    """Fit ``vary`` to the measured steady states of ``cases`` (see the module docstring).
    ``prebuilt``: the (blocks, names) of :func:`build_steady_blocks` for the same seeds (their
    start roots reused; the measurements are taken from ``cases``)."""
    t0 = time.perf_counter()
    if prebuilt is None:
        blocks, names = build_steady_blocks(cases, vary, physics, panels, load)
    else:
        blocks, names = prebuilt
        blocks = [dataclasses.replace(b, case=c) for b, c in zip(blocks, cases)]
    # global theta: value at the first model that has it
    theta0 = np.zeros(len(names))
    seen = set()
    for b in blocks:
        for n, j in zip(b.vary_local, b.theta_index):
            if j not in seen:
                theta0[j] = b.model.p0[b.model.param_index(n)]
                seen.add(j)
    for b in blocks:  # a shared physics constant must start equal in every model
        for n, j in zip(b.vary_local, b.theta_index):
            v = b.model.p0[b.model.param_index(n)]
            if abs(v - theta0[j]) > 1e-12 * max(1.0, abs(v)):
                raise InvalidInput(f"{names[j]} differs between the seeds ({theta0[j]:g} and "
                                 f"{v:g}); a shared physics constant must start equal")
    sc = np.array([_scale_of(v) for v in theta0])
    d = ca.SX.sym("d", len(names))
    theta = ca.DM(theta0) + ca.DM(sc) * d
    xs, x0, lbx, ubx = [d], [np.zeros(len(names))], [], []
    for v, s in zip(theta0, sc):
        lo, hi = _bounds_of(v, s)
        lbx.append(lo)
        ubx.append(hi)
    lbx, ubx = [np.array(lbx)], [np.array(ubx)]
    g, lbg, ubg, r, rows = [], [], [], [], []
    us = []
    for b in blocks:
        prob = b.prob
        u = ca.SX.sym(f"u_{len(us)}", 6 + prob.n)
        us.append(u)
        pe = [ca.SX(float(v)) for v in b.model.p0]
        for n, j in zip(b.vary_local, b.theta_index):
            pe[b.model.param_index(n)] = theta[j]
        p = ca.vertcat(*pe)
        F = prob._r(u, p, 1.0)
        q = _model_quantities(prob, u)
        sign = 1.0 if b.start.spin_rate_rad_s >= 0 else -1.0
        g += [F, q["descent_m_s"]]
        lbg += [np.zeros(F.numel()), [V_MIN]]
        ubg += [np.zeros(F.numel()), [V_MAX]]
        for qn, (y, s) in b.case.measured.items():
            mq = sign * q[qn] if qn == "spin_rad_s" else q[qn]
            r.append((mq - y) / s)
            rows.append((b, qn, y, s))
        xs.append(u)
        x0.append(np.asarray(b.start.unknowns, float))
        lbx.append(prob.lbx)
        ubx.append(prob.ubx)
    X = ca.vertcat(*xs)
    R = ca.vertcat(*r)
    G = ca.vertcat(*g)
    nlp = {"x": X, "f": 0.5 * ca.dot(R, R), "g": G}
    opts = {"ipopt.print_level": 0, "print_time": False, "ipopt.sb": "yes",
            "ipopt.tol": tol, "ipopt.max_iter": max_iter, "error_on_fail": False}
    solver = ca.nlpsol("fit_steady", "ipopt", nlp, opts)
    sol = solver(x0=np.concatenate(x0), lbx=np.concatenate(lbx), ubx=np.concatenate(ubx),
                 lbg=np.concatenate([np.ravel(a) for a in lbg]),
                 ubg=np.concatenate([np.ravel(a) for a in ubg]))
    st = solver.stats()
    status = st.get("return_status", "unknown")
    if status not in ("Solve_Succeeded", "Solved_To_Acceptable_Level"):
        raise FitError(f"the steady fit did not converge: IPOPT status {status} after "
                       f"{st.get('iter_count', 0)} iterations", status)
    xopt = np.array(sol["x"]).ravel()
    dopt = xopt[:len(names)]
    theta_hat = theta0 + sc * dopt
    # reduced Jacobian dr/dtheta with the equilibrium equations held
    Jf = ca.Function("jf", [X], [ca.jacobian(R, X), ca.jacobian(G, X), R])
    JR, JG, Rv = (np.array(ca.DM(o)) for o in Jf(xopt))
    nd = len(names)
    # equality rows: every F block (not the descent bound rows)
    eq_rows, k = [], 0
    for b in blocks:
        nF = 6 + b.prob.n
        eq_rows += list(range(k, k + nF))
        k += nF + 1
    A = JG[eq_rows]
    Au, Ad = A[:, nd:], A[:, :nd]
    dU = -np.linalg.solve(Au, Ad)
    Jd = JR[:, :nd] + JR[:, nd:] @ dU
    J = Jd / sc[None, :]
    stats = gauss_newton_statistics(J, Rv.ravel(), names, theta_hat)
    # equilibria at the optimum, with stability
    from .equilibrium import classify_detail
    from .stability import linear_stability

    eqs, residuals = [], []
    off = nd
    for b in blocks:
        n_u = 6 + b.prob.n
        u = xopt[off:off + n_u]
        off += n_u
        p = b.model.p0.copy()
        for n, j in zip(b.vary_local, b.theta_index):
            p[b.model.param_index(n)] = theta_hat[j]
        eq = b.prob.describe(u, p)
        eq = dataclasses.replace(eq, stability=linear_stability(b.model, eq, p))
        c = classify_detail(eq)
        eq = dataclasses.replace(eq, classification=c.value, classified=c)
        eqs.append((b.case.label, eq))
    for (b, qn, y, s), rv in zip(rows, Rv.ravel()):
        residuals.append({"case": b.case.label, "quantity": qn, "unit": STEADY_QUANTITIES[qn][0],
                          "measured": y, "sigma": s, "model": y + s * float(rv),
                          "normalised_residual": float(rv)})
    warnings = list(stats.warnings) + _at_bounds(names, dopt, lbx[0], ubx[0])
    for label, eq in eqs:
        if not eq.stable or eq.classification != "autorotation":
            warnings.append(f"the fitted equilibrium of {label!r} is "
                            f"{'an unstable' if not eq.stable else 'a stable'} "
                            f"{eq.classification} (max Re eigenvalue "
                            f"{eq.stability.max_real:+.3g} 1/s), not a stable autorotation")
    return FitResult(kind="steady", success=True, status=status,
                     iterations=int(st.get("iter_count", 0)), names=names,
                     estimates=dict(zip(names, theta_hat.tolist())), statistics=stats,
                     residuals=residuals, equilibria=eqs,
                     start_values=dict(zip(names, theta0.tolist())),
                     wall_time_s=time.perf_counter() - t0, warnings=warnings)


# ---------------------------------------------------------------------------------------------
# Trajectory files
# ---------------------------------------------------------------------------------------------
#: measurable columns of a drop: name -> (SI unit, description)
TRAJECTORY_COLUMNS = {
    "height": ("m", "height Z of the centre of mass above the ground (up positive)"),
    "x": ("m", "horizontal position X of the centre of mass"),
    "y": ("m", "horizontal position Y of the centre of mass"),
    "descent": ("m/s", "descent speed -dZ/dt"),
    "spin": ("rad/s", "spin rate omega . n_up (anticlockwise seen from above positive)"),
    "coning": ("deg", "coning angle asin(n_up . y_b)"),
    "pitch": ("deg", "pitch angle asin(-n_up . x_b)"),
}
#: accepted units and their factor to the SI unit of each kind
UNITS = {
    "s": {"s": 1.0, "ms": 1e-3},
    "m": {"m": 1.0, "cm": 1e-2, "mm": 1e-3},
    "m/s": {"m/s": 1.0, "cm/s": 1e-2, "mm/s": 1e-3},
    "rad/s": {"rad/s": 1.0, "rev/s": 2 * math.pi, "hz": 2 * math.pi, "rpm": 2 * math.pi / 60},
    "deg": {"deg": 1.0, "rad": 180.0 / math.pi},
}
_HEADER = re.compile(r"^\s*([A-Za-z_]+)\s*\[\s*([^\]]+?)\s*\]\s*(?:\+-\s*([-+0-9.eE]+))?\s*$")


@dataclass
class DropData:
    t: np.ndarray                   # s, starting at 0 (the release)
    columns: dict                   # name -> (values SI (NaN missing), sigma SI array)
    source: str = ""

    @property
    def duration(self) -> float:
        return float(self.t[-1])


def parse_trajectory_csv(path) -> DropData:
    """Read a ``--trajectory`` CSV (format in docs/fit.md); one-line ValueError on bad input."""
    from dynamics.safe_io import read_text

    where = str(path)
    text = read_text(path, where=where, limit=16 << 20)
    lines = [ln for ln in text.splitlines() if ln.strip() and not ln.lstrip().startswith("#")]
    if len(lines) < 3:
        raise InvalidInput(f"{where}: expected a header and at least two rows of samples")
    rows = list(csv.reader(io.StringIO("\n".join(lines))))
    header = [h.strip() for h in rows[0]]
    specs = []  # (kind, name, factor, const_sigma)
    for c, h in enumerate(header):
        mt = _HEADER.match(h)
        if not mt:
            raise InvalidInput(f"{where}: column {c + 1} header {h!r}: expected NAME [UNIT] "
                             f"(optionally '+- SIGMA'), e.g. 'height [m] +- 0.005' or "
                             f"'height_sigma [m]'")
        name, unit, sig = mt.group(1).lower(), mt.group(2).strip().lower(), mt.group(3)
        base = name[:-6] if name.endswith("_sigma") else name
        if base in ("time", "t"):
            kind = "s"
        elif base in TRAJECTORY_COLUMNS:
            kind = TRAJECTORY_COLUMNS[base][0]
        else:
            raise InvalidInput(f"{where}: column {h!r}: unknown quantity {base!r}; allowed: time, "
                             f"{', '.join(TRAJECTORY_COLUMNS)} (and NAME_sigma)")
        if unit not in UNITS[kind]:
            raise InvalidInput(f"{where}: column {h!r}: unit {unit!r} is not one of "
                             f"{', '.join(UNITS[kind])}")
        f = UNITS[kind][unit]
        cs = None
        if sig is not None:
            try:
                cs = float(sig) * f
            except ValueError:
                raise InvalidInput(f"{where}: column {h!r}: '+- {sig}' is not a number") from None
            if not (cs > 0 and math.isfinite(cs)):
                raise InvalidInput(f"{where}: column {h!r}: the uncertainty must be positive")
        specs.append((base, name.endswith("_sigma"), f, cs, h))
    names = [(b, s) for b, s, *_ in specs]
    if len(set(names)) != len(names):
        raise InvalidInput(f"{where}: a column appears twice")
    if ("time", False) not in names and ("t", False) not in names:
        raise InvalidInput(f"{where}: no time column (header 'time [s]')")
    data = np.full((len(rows) - 1, len(header)), np.nan)
    for i, row in enumerate(rows[1:], start=2):
        if len(row) != len(header):
            raise InvalidInput(f"{where}: line {i}: {len(row)} fields, the header has "
                             f"{len(header)}")
        for c, v in enumerate(row):
            v = v.strip()
            if v == "" or v.lower() == "nan":
                continue
            try:
                data[i - 2, c] = float(v)
            except ValueError:
                raise InvalidInput(f"{where}: line {i}, column {header[c]!r}: {v!r} is not a "
                                 f"number") from None
            if not math.isfinite(data[i - 2, c]):
                raise InvalidInput(f"{where}: line {i}, column {header[c]!r}: not finite")
    cols, sig_cols, t = {}, {}, None
    for c, (base, is_sig, f, cs, h) in enumerate(specs):
        vals = data[:, c] * f
        if base in ("time", "t"):
            if is_sig:
                raise InvalidInput(f"{where}: time is taken as exact; remove {h!r}")
            if np.any(np.isnan(vals)):
                raise InvalidInput(f"{where}: the time column has an empty cell")
            t = vals
        elif is_sig:
            if np.any(vals[~np.isnan(vals)] <= 0):
                raise InvalidInput(f"{where}: column {h!r}: uncertainties must be positive")
            sig_cols[base] = vals
        else:
            cols[base] = (vals, cs, h)
    if np.any(np.diff(t) <= 0):
        raise InvalidInput(f"{where}: time must increase strictly")
    if abs(t[0]) > 1e-12:
        raise InvalidInput(f"{where}: time must start at 0 (the release), got {t[0]:g} s")
    if not cols:
        raise InvalidInput(f"{where}: no measured column; give any of "
                         f"{', '.join(TRAJECTORY_COLUMNS)}")
    out = {}
    for base, (vals, cs, h) in cols.items():
        if base in sig_cols and cs is not None:
            raise InvalidInput(f"{where}: {base} has both '+-' in its header and a "
                             f"{base}_sigma column")
        if base in sig_cols:
            sg = sig_cols.pop(base)
            if np.any(np.isnan(sg) & ~np.isnan(vals)):
                raise InvalidInput(f"{where}: {base}_sigma is empty where {base} has a value")
        elif cs is not None:
            sg = np.full_like(vals, cs)
        else:
            raise InvalidInput(f"{where}: column {h!r} has no uncertainty: write "
                             f"'{base} [unit] +- SIGMA' or add a '{base}_sigma [unit]' column")
        if np.all(np.isnan(vals)):
            raise InvalidInput(f"{where}: column {h!r} is empty")
        out[base] = (vals, sg)
    if sig_cols:
        raise InvalidInput(f"{where}: {next(iter(sig_cols))}_sigma has no measured column")
    return DropData(t=t, columns=out, source=where)


def write_trajectory_csv(path, t, columns, sigmas):
    """Write a drop in the documented format (SI units, '+- sigma' headers)."""
    names = list(columns)
    with open(path, "w", newline="") as fh:
        w = csv.writer(fh)
        w.writerow(["time [s]"] + [f"{n} [{TRAJECTORY_COLUMNS[n][0]}] +- {sigmas[n]:.6g}"
                                   for n in names])
        for k in range(len(t)):
            w.writerow([f"{t[k]:.9g}"] + [f"{columns[n][k]:.10g}" for n in names])


# ---------------------------------------------------------------------------------------------
# Trajectory fit
# ---------------------------------------------------------------------------------------------
def measurement_functions(x):
    """Symbolic measurable quantities of the 13-state x (see :data:`TRAJECTORY_COLUMNS`)."""
    q = tuple(x[3 + i] for i in range(4))
    R = quat_to_rotation(q)
    v = [x[7], x[8], x[9]]
    om = [x[10], x[11], x[12]]
    vz = R[2][0] * v[0] + R[2][1] * v[1] + R[2][2] * v[2]
    nup = (R[2][0], R[2][1], R[2][2])   # R^T e_Z: the third row of R
    spin = om[0] * nup[0] + om[1] * nup[1] + om[2] * nup[2]
    deg = 180.0 / math.pi
    return {"height": x[2], "x": x[0], "y": x[1], "descent": -vz, "spin": spin,
            "coning": ca.asin(nup[1]) * deg, "pitch": ca.asin(-nup[0]) * deg}


def model_columns(X):
    """Numeric measurable quantities of states X (n x 13)."""
    xs = ca.SX.sym("x", 13)
    mf = measurement_functions(xs)
    f = ca.Function("meas", [xs], [ca.vertcat(*mf.values())])
    vals = np.array(f.map(X.shape[0])(np.asarray(X, float).T))
    return {k: vals[i] for i, k in enumerate(mf)}


def fit_trajectory(model: SamaraModel, data: DropData, vary, *, release_guess=None,
                   x0_guess=None, method="gauss-newton", intervals=None, rtol=1e-8, atol=1e-10,
                   tol=1e-10, max_iter=100, theta_guess=None) -> FitResult:
    """Fit ``vary`` and the release state to a recorded drop (see the module docstring).

    ``release_guess``: a release for :func:`eqsolve.simulate.release_state` (default: the
    paper's vertical release, tilted 5 deg), its height the first measured height; or
    ``x0_guess``, a 13-vector.  ``theta_guess``: start values of the parameters (default the
    seed's).  ``method``: ``"gauss-newton"`` (default), ``"collocation"`` or ``"shooting"``
    (the module docstring); ``intervals`` and ``tol`` apply to the last two."""
    from .simulate import release_state

    t0w = time.perf_counter()
    names = expand_vary(model, vary)
    idx = [model.param_index(n) for n in names]
    p_full = model.p0.copy()
    theta0 = p_full[idx].copy() if theta_guess is None else np.asarray(theta_guess, float)
    cols = data.columns
    T = data.duration
    # the release guess
    if x0_guess is None:
        h0 = float(cols["height"][0][0]) if "height" in cols and np.isfinite(
            cols["height"][0][0]) else 0.0
        rel = release_guess or {"kind": "vertical", "tilt_deg": 5.0}
        p_g = p_full.copy()
        p_g[idx] = theta0
        x0g, _ = release_state(model, rel, height=h0, p=p_g)
        for k, c in (("x", 0), ("y", 1)):
            if k in cols and np.isfinite(cols[k][0][0]):
                x0g[c] = cols[k][0][0]
    else:
        x0g = np.asarray(x0_guess, float).copy()
    x0g[3:7] /= np.linalg.norm(x0g[3:7])
    p_g = p_full.copy()
    p_g[idx] = theta0
    dt = float(np.min(np.diff(data.t)))
    used = list(cols)
    masks = {c: np.flatnonzero(np.isfinite(cols[c][0])) for c in used}
    horiz = ("x" in cols) or ("y" in cols)
    lb = np.full(13, -np.inf)
    ub = np.full(13, np.inf)
    for c, k in (("x", 0), ("y", 1), ("height", 2)):
        if c not in cols:
            lb[k] = ub[k] = x0g[k]
    free_x0 = [i for i in range(13) if ub[i] > lb[i]]
    if method == "gauss-newton":
        res = _fit_trajectory_gn(model, data, idx, theta0, x0g, free_x0, used, masks, horiz,
                                 rtol=rtol, atol=atol, max_iter=max_iter)
    else:
        res = _fit_trajectory_nlp(model, data, names, idx, theta0, x0g, p_g, used, masks,
                                  horiz, lb, ub, dt, method=method, intervals=intervals,
                                  rtol=rtol, atol=atol, tol=tol, max_iter=max_iter)
    return _trajectory_result(model, data, names, idx, theta0, res, free_x0, used, masks, horiz,
                              dt, t0w)


def _fit_trajectory_nlp(model, data, names, idx, theta0, x0g, p_g, used, masks, horiz, lb, ub,
                        dt, *, method, intervals, rtol, atol, tol, max_iter):
    """The collocation or multiple-shooting NLP (IPOPT) of a drop fit."""
    from .simulate import simulate
    from .trajopt import dae_functions

    cols = data.columns
    T = data.duration
    sim = simulate(model, T, x0=x0g, p=p_g, t_out=dt if _uniform(data.t) else min(dt, 0.005),
                   rtol=min(rtol * 100, 1e-6))
    if not sim.success:
        raise FitError(f"the release guess cannot be integrated for the drop's {T:g} s: "
                       f"{sim.message}", "guess failed")
    f, g = dae_functions(model, names)
    s = data.t / T
    # measurement residuals
    hfun = _measurement_function(used)
    ns = len(s)

    def least_squares(V):
        H = hfun.map(ns)(V.xs)          # (ncol, ns)
        parts = []
        for i, c in enumerate(used):
            k = masks[c]
            y, sg = cols[c][0][k], cols[c][1][k]
            parts.append((H[i, list(k)].T - y) / sg)
        return ca.vertcat(*parts)

    def boundary(V):
        q = V.x0[3:7]
        out = [(ca.dot(q, q), 1.0, 1.0)]
        if not horiz:
            out.append((q[1] * q[2] + q[0] * q[3], 0.0, 0.0))  # R_YX = 0: heading gauge
        return out

    sc = np.array([_scale_of(v) for v in theta0])
    p_lb, p_ub = [], []
    for v, s_ in zip(theta0, sc):
        lo, hi = _bounds_of(v, s_)
        p_lb.append(v + s_ * lo)
        p_ub.append(v + s_ * hi)
    x_scale = np.concatenate([[1.0, 1.0, max(1.0, abs(x0g[2]))], np.ones(4),
                              np.full(3, 1.0), np.full(3, 50.0)])
    prob = TrajectoryProblem(f, g, nx=13, nz=model.n, np=len(names), T=T, sample_fractions=s,
                             x0_bounds=(lb, ub), p_bounds=(np.array(p_lb), np.array(p_ub)),
                             least_squares=least_squares, boundary=boundary, x_scale=x_scale,
                             z_scale=np.full(model.n, 0.3), p_scale=sc, p0=theta0, x0=x0g)
    guess = Guess(t=np.asarray(sim.t), x=np.asarray(sim.x), z=np.asarray(sim.z), p=theta0, T=T)
    M = intervals or (max(1, int(round(T / 0.25))) if method == "shooting" else
                      max(10, int(round(T / MESH_STEP_S))))
    try:
        return prob.solve(method=method, N=M, guess=guess, rtol=rtol, atol=atol, tol=tol,
                          max_iter=max_iter)
    except TrajectoryError as exc:
        raise FitError(f"the trajectory fit did not converge: IPOPT status {exc.status} after "
                       f"{exc.result.iterations if exc.result else '?'} iterations",
                       exc.status) from None


def _measurement_function(used):
    """h(x): the measured columns ``used`` of a 13-state (an SX Function)."""
    xsym = ca.SX.sym("x", 13)
    mf = measurement_functions(xsym)
    return ca.Function("h", [xsym], [ca.vertcat(*[mf[c] for c in used])])


def _release_constraint_jac(x0, free_x0, horiz, n_par):
    """Jacobian of the release's equality constraints, |q|^2 = 1 and (when no horizontal
    position is measured) the heading gauge R_YX = q1 q2 + q0 q3 = 0, with respect to the
    unknowns (the free x0 components, then ``n_par`` parameters)."""
    q = np.asarray(x0, float)[3:7]
    cj = np.zeros((1 if horiz else 2, len(free_x0) + n_par))
    for a, i in enumerate(free_x0):
        if 3 <= i < 7:
            cj[0, a] = 2 * q[i - 3]
            if not horiz:
                cj[1, a] = {3: q[3], 4: q[2], 5: q[1], 6: q[0]}[i]
    return cj


def _fit_trajectory_gn(model, data, idx, theta0, x0g, free_x0, used, masks, horiz, *, rtol,
                       atol, max_iter):
    """The drop fit by Levenberg-Marquardt on single shooting with IDAS forward sensitivities
    (:mod:`eqsolve.fit_gn`)."""
    from .fit_gn import GaussNewtonError, Propagator, levenberg_marquardt

    cols = data.columns
    hfun = _measurement_function(used)
    xs = ca.SX.sym("x", 13)
    hjac = ca.Function("hx", [xs], [ca.jacobian(hfun(xs), xs)])
    ns = data.t.size
    hmap, hjmap = hfun.map(ns), hjac.map(ns)
    ys = [cols[c][0][masks[c]] for c in used]
    sgs = [cols[c][1][masks[c]] for c in used]

    def residual(X):
        H = np.array(hmap(X.T))
        return np.concatenate([(H[i, masks[c]] - ys[i]) / sgs[i] for i, c in enumerate(used)])

    def jacobian(X, S):
        Hx = np.array(hjmap(X.T)).reshape(len(used), ns, 13)      # (ncol, ns, 13)
        JS = np.einsum("cki,kij->ckj", Hx, S)                       # (ncol, ns, nv)
        return np.vstack([JS[i, masks[c], :] / sgs[i][:, None] for i, c in enumerate(used)])

    qpos = [a for a, i in enumerate(free_x0) if 3 <= i < 7]
    npar = len(idx)

    def constraints(v):
        x0 = x0g.copy()
        x0[free_x0] = v[:len(free_x0)]
        return _release_constraint_jac(x0, free_x0, horiz, npar)

    def project(v):
        # minimum-norm Newton steps onto |q| = 1 (and the heading gauge)
        v = v.copy()
        for _ in range(20):
            q = v[qpos]
            c = [q @ q - 1.0] + ([] if horiz else [q[1] * q[2] + q[0] * q[3]])
            if max(abs(ci) for ci in c) < 1e-14:
                break
            C = constraints(v)[:, qpos]
            v[qpos] = q - C.T @ np.linalg.solve(C @ C.T, np.asarray(c))
        return v

    x_scale = np.concatenate([[1.0, 1.0, max(1.0, abs(x0g[2]))], np.ones(4), np.ones(3),
                              np.full(3, 50.0)])
    scales = np.concatenate([x_scale[free_x0], [_scale_of(v) for v in theta0]])
    try:
        prop = Propagator(model, np.asarray(data.t, float), idx, free_x0, rtol=rtol, atol=atol,
                          sens_atol=1e6, sens_rtol=max(rtol, SENS_RTOL),
                          sens_rtol_loose=max(rtol, SENS_RTOL_LOOSE))
        res = levenberg_marquardt(prop, model.p0, idx, x0g, theta0, residual, jacobian,
                                  constraints=constraints, project=project, scales=scales,
                                  max_iter=max_iter)
    except GaussNewtonError as exc:
        raise FitError(f"the trajectory fit (Gauss-Newton) failed: {exc}", exc.status) from None
    if not res.success:
        raise FitError(f"the trajectory fit (Gauss-Newton) did not converge: status "
                       f"{res.status} after {res.iterations} iterations", res.status)
    names = [model.param_names[k] for k in idx]
    for n, v, v0 in zip(names, res.p, theta0):
        lo, hi = sorted((1e-3 * v0, 1e3 * v0)) if v0 != 0 else (-math.inf, math.inf)
        if not lo <= v <= hi:
            # the collocation NLP's search box (sign kept, 1e-3..1e3 x the start): outside it
            # the estimate is not a physical value of the parameter
            raise FitError(f"the trajectory fit (Gauss-Newton) ran {n} to {v:.6g}, outside "
                           f"1e-3..1e3 x its start value {v0:.6g}", "Parameter_Out_Of_Range")
    return res


def _trajectory_result(model, data, names, idx, theta0, res, free_x0, used, masks, horiz, dt,
                       t0w):
    """Statistics, residual table and the independent re-simulation of a drop fit."""
    from .simulate import simulate

    T = data.duration
    p_full = model.p0.copy()
    x0_names = [f"release.{_STATE_LABELS[i]}" for i in free_x0]
    all_names = x0_names + names
    vals = np.concatenate([res.x0[free_x0], res.p])
    cj = _release_constraint_jac(res.x0, free_x0, horiz, len(names))
    stats = gauss_newton_statistics(res.jac_r, res.r, all_names, vals, constraint_jac=cj,
                                    report=names)
    # residual table
    residuals = []
    r_all, off = res.r, 0
    mc = model_columns(res.xs)
    for c in used:
        k = masks[c]
        rr = r_all[off:off + k.size]
        off += k.size
        residuals.append({"column": c, "unit": TRAJECTORY_COLUMNS[c][0], "samples": int(k.size),
                          "rms_normalised_residual": float(np.sqrt(np.mean(rr ** 2))),
                          "max_abs_normalised_residual": float(np.max(np.abs(rr)))})
    theta_hat = res.p
    p_hat = p_full.copy()
    p_hat[idx] = theta_hat
    # independent check: the fitted release re-simulated with the fitted parameters
    chk = simulate(model, T, x0=res.x0, p=p_hat, t_out=dt if _uniform(data.t) else 0.005,
                   rtol=1e-9, atol=1e-11)
    check = {"success": chk.success}
    if chk.success and _uniform(data.t):
        mc2 = model_columns(np.asarray(chk.x)[:len(data.t)])
        check["max_abs_difference"] = {c: float(np.max(np.abs(mc2[c][:len(data.t)] - mc[c])))
                                       for c in used}
    traj = {"t": res.t_samples, "model": mc, "x0": res.x0, "p": p_hat, "columns": used,
            "resimulation": check, "result": res, "simulation": chk}
    return FitResult(kind="trajectory", success=True, status=res.status,
                     iterations=res.iterations, names=names,
                     estimates=dict(zip(names, theta_hat.tolist())), statistics=stats,
                     residuals=residuals, start_values=dict(zip(names, theta0.tolist())),
                     wall_time_s=time.perf_counter() - t0w, trajectory=traj,
                     warnings=list(stats.warnings))


#: default collocation mesh step (s): Radau IIA degree 3 at 2.5 ms recovers exact synthetic
#: parameters to ~5e-7 relative on a spinning-up mahogany drop (tests/test_fit_trajectory.py)
MESH_STEP_S = 0.0025

_STATE_LABELS = ["X_m", "Y_m", "Z_m", "q0", "q1", "q2", "q3", "u_b_m_s", "v_b_m_s", "w_b_m_s",
                 "p_b_rad_s", "q_b_rad_s", "r_b_rad_s"]


def _uniform(t) -> bool:
    d = np.diff(t)
    return bool(np.max(np.abs(d - d[0])) <= 1e-9 * max(d[0], 1e-12))

#: Gauss-Newton: IDAS rtol of the sensitivity integrations (at least; the residuals use
#: ``rtol``).  J only steers the iteration and gives the covariance, where ~1e-5 relative is
#: ample: on the 0.3 s test drop the estimates move by 1e-5 relative (2e-4 standard errors)
#: against rtol 1e-8, and the exact-data recovery stays below 1e-6
SENS_RTOL = 1e-6

#: Gauss-Newton: IDAS rtol of the sensitivity integrations that only steer the iteration, far
#: from the minimum (:func:`eqsolve.fit_gn.levenberg_marquardt`; convergence and the covariance
#: use ``SENS_RTOL``).  On the issue's drop (3 s, 41 strips) J at 1e-4 is 4e-3 relative from J at
#: 1e-6 (1.5e-2 in the worst column): a step on it lands ~1e-2 of the step from the Gauss-Newton
#: step, while the iteration itself converges at 0.03..0.005 per step there, so it costs no
#: iterations; the integration takes 1218 steps instead of 2811 (benchmarks/bench_fit.py)
SENS_RTOL_LOOSE = 1e-4
