"""Equilibrium branches of the samara model in one seed parameter: ``samara continue``.

The continued system is the equilibrium residual of :class:`eqsolve.equilibrium.EquilibriumProblem`
(scaled unknowns u, homotopy level s = 1) with one entry of the parameter vector ``p`` free.  The
parameter is scaled to lam = (value - value_0) / scale with scale = |to - from| so that a unit
arclength spans the requested range.  Stability along the branch comes from the reduced
linearisation (:mod:`eqsolve.stability`); the continuation engine is :mod:`eqsolve.continuation`.
"""

from __future__ import annotations

import csv
import json
from dataclasses import dataclass
from pathlib import Path

import casadi as ca
import numpy as np

from .continuation import Continuation
from .equilibrium import EquilibriumProblem, classify
from .stability import reduced_jacobian
from ._threads import single_threaded
from ._io import atomic_output_dir, json_default


@dataclass
class BranchResult:
    param: str
    values: np.ndarray  # parameter value per point
    rows: list  # one dict per point (the quantities of samara solve + stability)
    special: list  # dicts
    message: str
    wall_time_s: float
    n_points: int
    #: the parameter's value at the start (the seed's own value)
    start_value: float | None = None


class EquilibriumContinuation:
    """Continue equilibria of ``prob`` in the named parameter ``param``."""

    def __init__(self, prob: EquilibriumProblem, param: str, p=None, scale=1.0, compile=False):
        self.prob = prob
        model = prob.model
        self.param = param
        self.k = model.param_index(param)
        self.p0 = np.array(model.p0 if p is None else p, float)
        self.v0 = float(self.p0[self.k])
        self.scale = float(scale) if scale else 1.0
        u = ca.SX.sym("u", 6 + prob.n)
        lam = ca.SX.sym("lam")
        pe = [ca.DM(float(v)) for v in self.p0]
        pe[self.k] = self.v0 + self.scale * lam
        p_expr = ca.vertcat(*pe)
        r = prob._r(u, p_expr, 1.0)
        self.F = ca.Function("F_cont", [u, lam], [r])
        if compile:
            # the eigenvalues of every point from the compiled compact Jacobian too (3.5x
            # cheaper than the SX graph at 101 panels; J8 equal to 1e-16, tests/test_compiled_paths)
            from .stability import compile_reduced_jacobian

            compile_reduced_jacobian(model)
        self.engine = Continuation(self.F, eigenvalues=self.eigenvalues,
                                   u_bounds=(prob.lbx, prob.ubx), compile=compile,
                                   jacobians=self._compact_jacobians() if compile else None)

    def _compact_jacobians(self):
        """(u, lam) -> (r, dr/du, dr/dlam) on the model's compact graph (issue 14), or None
        without one: the residual and its chain-rule Jacobian of
        :meth:`EquilibriumProblem._compact_residual_functions`, at pg = [p(lam); geometry], and
        dr/dlam as one forward derivative through them.  Compiled (``compile=True``), this
        compiles in seconds at any panel count, where the inlined SX Jacobian takes minutes."""
        prob, model = self.prob, self.prob.model
        fns = prob._compact_residual_functions()
        if fns is None:
            return None
        fr, fj = fns
        u, lam = ca.MX.sym("u", 6 + prob.n), ca.MX.sym("lam")
        pe = [ca.MX(float(v)) for v in self.p0]
        pe[self.k] = self.v0 + self.scale * lam
        pg = model.geometry_function()(ca.vertcat(*pe))
        r = fr(u, pg, 1.0)
        return ca.Function("FJ_compact", [u, lam],
                           [r, fj(u, pg, 1.0), ca.jtimes(r, lam, ca.DM.ones(1, 1))])

    def p_of(self, lam) -> np.ndarray:
        p = self.p0.copy()
        p[self.k] = self.v0 + self.scale * lam
        return p

    def value(self, lam) -> float:
        return self.v0 + self.scale * lam

    def eigenvalues(self, u, lam):
        v, Om, beta, theta, w, nup = self.prob.unpack(u)
        J8, _ = reduced_jacobian(self.prob.model, v, Om * nup, nup, w, self.p_of(lam), beta,
                                 theta)
        return np.linalg.eigvals(J8)

    @single_threaded
    def run(self, u0, lo, hi, *, h0=0.01, max_points=400, progress=None) -> BranchResult:
        """Both directions from the root ``u0`` (scaled unknowns at the current parameter value)
        between parameter values ``lo`` and ``hi``."""
        lam_lo, lam_hi = (lo - self.v0) / self.scale, (hi - self.v0) / self.scale
        fwd = self.engine.run(u0, 0.0, lam_lo, lam_hi, h0=h0, direction=1.0,
                              max_points=max_points, progress=progress)
        bwd = self.engine.run(u0, 0.0, lam_lo, lam_hi, h0=h0, direction=-1.0,
                              max_points=max_points, progress=progress)
        pts = list(reversed(bwd.points[1:])) + fwd.points
        nb = len(bwd.points) - 1
        special = []
        for br, offset, rev in ((bwd, 0, True), (fwd, nb, False)):
            for sp in br.special:
                special.append(self._special(sp))
        # the last point of each direction is the one that crossed the bound: keep the range
        pts = [pt for pt in pts if lo - 1e-12 <= self.value(pt.lam) <= hi + 1e-12]
        rows = [self.row(pt) for pt in pts]
        msg = f"forward: {fwd.message}; backward: {bwd.message}"
        return BranchResult(param=self.param, values=np.array([r[self.param] for r in rows]),
                            rows=rows, special=special, message=msg,
                            wall_time_s=fwd.wall_time_s + bwd.wall_time_s, n_points=len(pts),
                            start_value=self.v0)

    def row(self, pt) -> dict:
        p = self.p_of(pt.lam)
        eq = self.prob.describe(pt.u, p)
        eig = np.asarray(pt.eigenvalues)
        j = int(np.argmax(eig.real))
        d = {self.param: self.value(pt.lam)}
        d.update({
            "descent_speed_m_s": eq.descent_speed_m_s, "spin_rate_rad_s": eq.spin_rate_rad_s,
            "spin_rate_rev_s": eq.spin_rate_rev_s, "coning_angle_deg": eq.coning_angle_deg,
            "pitch_angle_deg": eq.pitch_angle_deg, "tip_speed_m_s": eq.tip_speed_m_s,
            "disc_radius_m": eq.disc_radius_m, "tip_speed_ratio": eq.tip_speed_ratio,
            "thrust_coefficient": eq.thrust_coefficient, "axial_induction": eq.axial_induction,
            "flow_state": eq.flow_state, "classification": classify(eq),
            "stable": bool(eig.real.max() < 0), "max_real_eigenvalue_1_s": float(eig[j].real),
            "max_real_eigenvalue_imag_1_s": float(eig[j].imag),
            "residual_norm": eq.residual_norm,
        })
        return d

    def _special(self, sp) -> dict:
        p = self.p_of(sp.lam)
        eq = self.prob.describe(sp.u, p)
        kind = sp.kind
        info = dict(sp.info)
        if kind == "fold":
            # a fold of a single strip's momentum balance (stall non-uniqueness of BEM) rather
            # than of the flight dynamics: that strip's d(res)/dw is (nearly) zero there
            D = np.abs(np.diag(self.prob.jacobian(sp.u, p))[6:])
            j = int(np.argmin(D))
            if D[j] < 0.05 * np.median(D):
                kind = "induction_fold"
                info["strip"] = j
        d = {"kind": kind, self.param: self.value(sp.lam), "parameter": self.param,
             "descent_speed_m_s": eq.descent_speed_m_s, "spin_rate_rad_s": eq.spin_rate_rad_s,
             "coning_angle_deg": eq.coning_angle_deg, "pitch_angle_deg": eq.pitch_angle_deg,
             "unknowns": sp.u.tolist()}
        d.update(info)
        return d


def write_branch(result: BranchResult, out: Path, inputs: dict):
    out = Path(out)
    with atomic_output_dir(out, ".continue-") as tmp:
        cols = list(result.rows[0].keys()) if result.rows else [result.param]
        units = {result.param: result.param}
        with open(tmp / "branch.csv", "w", newline="") as fh:
            fh.write(f"# samara continue in {result.param}; inputs and versions in "
                     f"special_points.json\n")
            w = csv.DictWriter(fh, fieldnames=cols)
            w.writeheader()
            for r in result.rows:
                w.writerow(r)
        del units
        (tmp / "special_points.json").write_text(json.dumps(
            {"parameter": result.param, "special_points": result.special,
             "message": result.message, "points": result.n_points,
             "wall_time_s": result.wall_time_s, **inputs}, indent=2, default=json_default))
        from .figures.bifurcation import bifurcation_diagram
        from .figures.common import provenance

        bifurcation_diagram(result, tmp / "bifurcation", provenance(
            "samara continue", dict(inputs, parameter=result.param)),
            seed_value=result.start_value, start=inputs.get("start_equilibrium"))
