"""Design optimisation: one IPOPT problem over the design and the equilibrium together.

Unknowns: the scaled design parameters d (any numeric seed fields, each scaled by its range),
the scaled equilibrium unknowns u of :mod:`eqsolve.equilibrium`, and, with a stability requirement,
the lower-triangular factor L of a Lyapunov matrix.  Constraints: the equilibrium equations
F(u, p(d)) = 0 (not a solve inside a loop), the design bounds, the user's constraints, and:

Stability requirement (all eigenvalues' real parts <= -margin), expressed smoothly
---------------------------------------------------------------------------------
Each eigenvalue that matters enters the NLP as unknowns: an eigenpair (x_r + i x_i, sigma + i omega)
of the reduced 8-state Jacobian A (written in scaled state coordinates S^-1 J8 S / (10 1/s): a
similarity transform and a time scale, which leave the eigenvalues' signs unchanged) with

    A x_r = sigma x_r - omega x_i,   A x_i = omega x_r + sigma x_i,   x_r[j] = 1,   x_i[j] = 0

(j the eigenvector's largest component at the start, which pins scale and phase), and the
constraint sigma <= -margin.  The real part of a simple eigenvalue is a smooth function of the
design, so IPOPT sees the condition and its exact derivatives.  Which eigenvalues matter is decided
by an outer step: every mode of the stable start enters (one block per complex pair; a mode that
is far from the margin there can still reach it at the optimum, and starting with fewer modes
left IPOPT to restart from an unstable iterate, which failed); after each solve every eigenvalue of
the optimum is checked, and a violating mode the NLP did not carry (two real eigenvalues merging
into a pair) is added and the NLP solved again (at most five rounds).  A stable start is found first when the seed's own
equilibrium violates the margin (a start grid over the design box, :meth:`stable_start`).

Eigenvalue collisions
---------------------
A carried real mode's eigenpair exists only while its eigenvalue is real: where two real
eigenvalues collide and become a complex pair (a double eigenvalue), its equations are singular
and their solution ceases to exist beyond, so IPOPT can stop there with no constraint active, at
a stationary point of the formulation rather than of the design.  On the reference seed with
nut.com = [0.002, 0.023], varying nut.position[1] at 101 panels, the optimum of 0.4.1 (0.8036098
m/s at 23.542 mm, max Re -0.237 1/s) was such a point: the real modes at -15.717 1/s had just
collided, and the descent speed still fell beyond it, to 0.80330 m/s near 23.60 mm.  So after
each round the carried eigenvalues are checked for a collision (:meth:`DesignProblem.collisions`)
and, if one is found, the round is solved again from its end point carrying only that point's
complex pairs (the lightly damped modes; a real mode's block, started at -5.73 1/s, was seen to
slide onto the double eigenvalue and stop there again); the check after each round adds back any
mode that then violates the margin, and an end point that still sits at a collision is a
failure.  On that case the re-solve ends at 0.8032946 m/s (23.607 mm, max Re -0.210 1/s), an
interior minimum of the descent along the branch.  :meth:`DesignProblem.limit` says what limits the optimum
(``DesignResult.limited_by``): an active constraint or bound, a fold of the equilibrium branch, a
collision, or none (an interior optimum, stationary along the branch).

A shifted-Lyapunov form (P = L L^T positive definite, (A + m I)^T P + P (A + m I) = -I) was tried
first: it is the textbook smooth condition, but with the seed's lightly damped, fast oscillatory
modes (Re ~ -0.2 1/s at Im ~ 90 rad/s) P is badly conditioned and IPOPT hit its iteration limit
(400) from stable starts in every case tried; the eigenpair blocks converge in tens of iterations.

IPOPT runs with a limited-memory Hessian by default: building the exact Hessian of the Lagrangian
cost ~10 s of a 14 s optimisation at 41 strips, and the quasi-Newton run reaches the same optimum
(0.9953 m/s at margin 2 on the reference seed) in 21 iterations and 4.4 s; where it does not
converge, :func:`optimise` retries the round with the exact Hessian.  The problem is not
convex: different starts can end in different local optima, so :func:`optimise` optimises from
the seed's own root and from the best valid cell of each feasible window of a start grid (valid
cells that are grid neighbours form one window; at most :data:`MAX_START_WINDOWS`, best first)
and keeps the best optimum; ``DesignResult.multistart`` says from how many starts.  It is the best
of those local optima, not a proven global one (on the reference seed at margin 0.5 the seed's
start alone stopped 0.10 m/s above the 25 x 25 grid's best cell; with nut.com = [0.002, 0.023]
over nut.position[1] the old 5-cell grid's one start ended at 1.24 m/s while a second stable
window of the same branch reaches 0.80 m/s).

Requirements applied by default (:func:`optimise`)
--------------------------------------------------
A user asking for the slowest descent wants a seed that autorotates, not the slowest root of the
equations.  Without them the NLP slid off the seed's stable 1.71 m/s autorotation to an 8.5 m/s
non-spinning dart (IPOPT: infeasible), or "succeeded" at an unstable or non-spinning root.  So,
unless the caller says otherwise:

* **stable**: when no ``stability_margin`` constraint is given, ``stability_margin>=0.1`` 1/s
  (:data:`DEFAULT_MARGIN`) is added: every eigenvalue's real part <= -0.1 1/s, a disturbance
  decays e-fold within 10 s (about the fall time from 10 m).  A margin of exactly zero would leave
  the optimum on the stability boundary (the old runs with ``stability_margin>=0`` ended at
  max Re = +0.0000 1/s), where the linearisation cannot tell stable from unstable.  A caller who
  wants unstable designs says so with ``stability_margin>=-M``.
* **of the start's class, autorotation** (:data:`DEFAULT_CLASS`): the NLP carries the smooth
  inequalities of that class as :mod:`eqsolve.classification` defines it -- leading edge first
  with a tip speed ratio Omega R_d / V >= 1.01 x ``DART_TIP_SPEED_RATIO`` (R_d the reported disc
  radius, :mod:`dynamics.quantities`), descent <= ``DIVE_SPEED_M_S``, |coning| <
  ``STEEP_CONING_DEG``, and the spin axis through the seed (|v_h|^2 <= (``AXIS_DISTANCE_SPANS``
  span Omega)^2: the COM is at most a span from the axis); the end point is then classified by
  the project's one classifier (:func:`classify_point`, the single call site) and must come out
  in the class.

Which requirements were applied, and whether by default, is in ``DesignResult.requirements``.

End-point checks
----------------
IPOPT's end point is an optimum only if it is at least as good as the start it came from.
:func:`optimise` reports a **failure with its reasons** (``DesignResult.reasons``) when the end
point has an IPOPT status other than success, is not an equilibrium (residual > 1e-9), has a
worse objective than its start (or than the best valid start), is of another class than the start,
or is unstable when stability was required.  The failed end point is kept apart
(``DesignResult`` itself, ``success=False``); the best valid start is returned as
``DesignResult.best_known``, never as the optimum.

Numerical warnings
------------------
CasADi reports each NaN or Inf met while IPOPT evaluates a trial point as a line on stderr
(``nlp_g failed: NaN detected for output g, at (row 18, col 0)``), often a dozen per run.
:func:`optimise` captures them (CasADi writes through Python's ``sys.stdout``/``sys.stderr``) and
turns them into one message, ``DesignResult.numerical_message``, that names where the NaN came
from: the constraint row (e.g. "induction balance of strip 12") and, for derivatives, the unknown
(e.g. "nut.position[1]").  The raw lines are kept in ``DesignResult.solver_messages``.

Objectives: ``descent_speed`` (minimise), ``spin_rate`` (maximise), ``descent_speed`` with a
constraint ``wing_area_m2=...`` for "minimum descent at fixed wing area", ``drift`` (maximise the
horizontal drift U H / V in a wind U from a height H once steady: the same optimum as minimum
descent, reported in metres).  The wind does not enter the NLP: in a uniform wind the steady
state is the still-air one carried along with the air (a Galilean shift, which the model keeps
since the apparent-mass terms use the air-relative acceleration; tested in test_simulate.py).


Why this module is long: the NLP (:class:`DesignProblem`) and the checks of its end points
(start, end, NaN messages) share the problem's row names, scales and requirements; splitting
them would pass that state across a module boundary.  A split (the NLP in one module, the
driver and its checks in another) is the next step if it grows.
"""

from __future__ import annotations

import contextlib
import dataclasses
import io
import math
import re
import time
import warnings
from dataclasses import dataclass, field

import casadi as ca
import numpy as np

from dynamics.geometry import elliptic_chord, strips
from dynamics.layout import unpack_unknowns
from dynamics.parameters import ParamView
from dynamics.quantities import disc_radius_m, tip_point_b, tip_speed_m_s

from .boundary import march_root, reduced_jacobian_expr
from .classification import (AXIS_DISTANCE_SPANS, DART_TIP_SPEED_RATIO, DIVE_SPEED_M_S,
                             STEEP_CONING_DEG)
from .equilibrium import EquilibriumProblem
from .errors import InvalidInput

RATE_SCALE = 10.0  # 1/s, time scale of the eigenvalue equations
MODE_WINDOW = math.inf  # 1/s: modes within this of the margin enter the NLP at the start (all)
#: cells of the start grid (:meth:`DesignProblem.stable_start`): 64 in 1-D, 8 x 8 in 2-D,
#: 4 x 4 x 4 in 3-D.  On the reference seed (nut.com = [0.002, 0.023], nut.position[1]) the
#: stable window that holds the slowest autorotation is 0.05 of the box wide; the 5 cells the grid
#: had in 1-D missed it (issue: optimiser local optimum), 64 put 3 cells in it.
START_GRID_POINTS = 64
#: at most this many feasible windows of the start grid are optimised from (best first)
MAX_START_WINDOWS = 4

#: stability margin (1/s) required when the caller gives no ``stability_margin`` constraint
DEFAULT_MARGIN = 0.1
#: class the end point must have (the start's class) unless the caller says otherwise
DEFAULT_CLASS = "autorotation"
#: relative tolerance of "worse than the start" (IPOPT converges to 1e-10 on the scaled problem)
WORSE_RTOL = 1e-7
#: residual (max-norm, scaled) above which an end point is not an equilibrium
RESIDUAL_TOL = 1e-9
#: two eigenvalues closer than this (relative to their size, at least 1 1/s) have collided.  At
#: a collision (a double eigenvalue, where two real eigenvalues become a complex pair) the pair
#: splits as the square root of the distance from it, so an end point within IPOPT's tolerance
#: (1e-10) of one leaves a split of order sqrt(1e-10) = 1e-5; away from collisions the closest
#: eigenvalues of the reference seed's 8 states are 1 1/s apart or more (the pairs near -0.2 and
#: -0.8 1/s at 100-110 rad/s, the real modes at -5 to -75 1/s)
COLLISION_RTOL = 1e-4
#: an end point whose equilibrium Jacobian has smallest / largest singular value below this is at
#: a fold of the branch (the root ceases to exist beyond it): there the smallest singular value
#: falls as the square root of the distance, so IPOPT's 1e-10 puts it below sqrt(1e-10)
FOLD_SV_RATIO = 1e-5


def classify_point(eq) -> str:
    """The project's classification of an equilibrium: the optimiser's one call site (the
    classifier of :mod:`eqsolve.equilibrium` today; swap it here for a new one)."""
    from .equilibrium import classify

    return classify(eq)


QUANTITY_NAMES = ("descent_speed_m_s", "spin_rate_rad_s", "coning_angle_deg", "pitch_angle_deg",
                  "stability_margin", "wing_area_m2", "tip_speed_m_s", "disc_radius_m")


@dataclass
class DesignResult:
    success: bool
    status: str
    design: dict
    equilibrium: object
    objective: float
    active: list
    iterations: int
    wall_time_s: float
    unknowns: np.ndarray = field(repr=False)
    p: np.ndarray = field(repr=False)
    #: the NLP objective at this point (minimised: descent, descent for drift, -spin, custom)
    merit: float = math.nan
    #: why this end point is not an optimum (empty on success); see "End-point checks"
    reasons: list = field(default_factory=list)
    #: the start this end point was reached from, and the best valid start (a DesignResult)
    start: object = field(default=None, repr=False)
    best_known: object = field(default=None, repr=False)
    #: the requirements applied: (text, "default" | "caller")
    requirements: list = field(default_factory=list)
    #: one message for the NaN/Inf warnings of the solver ("" if none), and the raw lines
    numerical_message: str = ""
    solver_messages: list = field(default_factory=list, repr=False)
    #: the starts optimised from (the optimum is the best of their local optima, module doc):
    #: ``starts``, ``start_names``, ``grid_windows_found``/``_used``, ``end_points_passing_checks``
    multistart: dict = field(default_factory=dict)
    #: what limits this optimum (an active constraint or bound, a fold of the equilibrium
    #: branch, a collision of the NLP's eigenvalues, or none: a stationary interior optimum),
    #: one sentence, and the numbers behind it (:meth:`DesignProblem.limit`)
    limited_by: str = ""
    limit: dict = field(default_factory=dict)
    #: the eigenvalues (1/s) of the modes the NLP carried, at this end point
    carried_eigenvalues: list = field(default_factory=list, repr=False)

    @property
    def classification(self) -> str:
        return getattr(self.equilibrium, "classification", "")

    def summary_json(self) -> dict:
        """Design, objective, class and equilibrium of this point (for outputs)."""
        return {"design": self.design, "objective_value": self.objective,
                "classification": self.classification, "status": self.status,
                "equilibrium": None if self.equilibrium is None else self.equilibrium.to_json()}


def parse_constraint(text: str):
    """'name>=value', 'name<=value' or 'name=value' -> (name, op, value)."""
    mt = re.fullmatch(r"\s*([\w.\[\]]+)\s*(>=|<=|==|=)\s*([-+0-9.eE]+)\s*", text)
    if not mt:
        raise InvalidInput(f"--constraint {text!r}: expected NAME>=VALUE, NAME<=VALUE or "
                         f"NAME=VALUE, e.g. 'stability_margin>=2' or 'mass=0.0004'")
    name, op, val = mt.group(1), mt.group(2), float(mt.group(3))
    return name, {"==": "=", "=": "="}.get(op, op), val


def expand_vary(model, names) -> list:
    """Parameter names of ``--vary`` (a family such as ``nut.position`` expanded to its
    components); :class:`InvalidInput` naming an unknown field and the parameters allowed.
    Shared by ``samara optimise`` and ``samara fit``."""
    out = []
    for n in names:
        if n in model.param_names:
            out.append(n)
            continue
        fam = [p for p in model.param_names if p.startswith(n + "[")]
        if not fam:
            raise InvalidInput(f"--vary {n!r}: not a model parameter (parameters: "
                             f"{', '.join(model.param_names)})")
        out.extend(fam)
    return out


class DesignProblem:
    """Build and solve the design NLP on an :class:`EquilibriumProblem`."""

    def __init__(self, prob: EquilibriumProblem, vary, *, objective="descent_speed",
                 bounds=None, constraints=(), custom_objective=None, wind=1.0, height=10.0,
                 hessian="limited-memory", modes=None, require_class=None, build_solver=True):
        """``build_solver=False`` defers building IPOPT's problem (its derivatives: most of the
        build time) to the first :meth:`solve`; :func:`optimise`'s mode-free problem, used only
        for the start grid and eigenvalues, is never solved and so never builds it."""
        self.prob = prob
        self.require_class = require_class
        model = prob.model
        self.vary = expand_vary(model, vary)
        self.idx = [model.param_index(n) for n in self.vary]
        p0 = model.p0.copy()
        self.p0 = p0
        bounds = dict(bounds or {})
        lo, hi = [], []
        for n, k in zip(self.vary, self.idx):
            if n in bounds:
                b = bounds[n]
            else:
                b = _default_bounds(model.seed, n, p0[k])
            lo.append(b[0])
            hi.append(b[1])
        self.lo, self.hi = np.array(lo), np.array(hi)
        self.scale = np.maximum(self.hi - self.lo, 1e-12)
        nd = len(self.vary)
        d = ca.SX.sym("d", nd)
        u = ca.SX.sym("u", 6 + prob.n)
        pe = [ca.DM(float(x)) for x in p0]
        for j, k in enumerate(self.idx):
            pe[k] = self.lo[j] + self.scale[j] * d[j]
        p = ca.vertcat(*pe)
        self._d, self._u, self._p = d, u, p
        F = prob._r(u, p, 1.0)
        q = self._quantities(u, p)
        g, lbg, ubg, self.g_names = [F], [0.0] * F.numel(), [0.0] * F.numel(), ["equilibrium"]
        x_parts = [d, u]
        lbx = [np.zeros(nd), prob.lbx]
        ubx = [np.ones(nd), prob.ubx]
        self.margin = None
        self.user_constraints = []
        for c in constraints:
            name, op, val = parse_constraint(c) if isinstance(c, str) else c
            self.user_constraints.append((name, op, val))
            if name == "stability_margin":
                if op == "<=":
                    raise InvalidInput(f"--constraint {c!r}: a stability margin can only be "
                                     f"required from below, e.g. 'stability_margin>=2'")
                self.margin = val
                continue
            expr = self._named(name, q, p)
            g.append(expr)
            lbg.append(val if op in (">=", "=") else -np.inf)
            ubg.append(val if op in ("<=", "=") else np.inf)
            self.g_names.append(c if isinstance(c, str) else f"{name}{op}{val}")
        # a steady descent, and an autorotation rather than a steep dive (the classification of
        # eqsolve.classification: |coning| < STEEP_CONING_DEG)
        g += [q["descent_speed_m_s"], q["coning_angle_deg"]]
        lbg += [0.005, -STEEP_CONING_DEG]
        ubg += [np.inf, STEEP_CONING_DEG]
        self.g_names += ["descent_speed_m_s>=0.005", f"|coning_angle_deg|<={STEEP_CONING_DEG:g}"]
        if require_class == "autorotation":
            # the class's inequalities (eqsolve.classification), strictly inside its thresholds
            # so that the classifier agrees at an active bound (module doc).  The tip speed
            # ratio is the reported one, Omega R_d / V (dynamics.quantities), signed so that
            # the spin is leading edge first.
            span = p[model.param_index("span")]
            g += [(q["signed_tip_speed_m_s"] - 1.01 * DART_TIP_SPEED_RATIO * q["descent_speed_m_s"])
                  / prob.V_s,
                  q["descent_speed_m_s"], q["coning_angle_deg"],
                  (q["horizontal_speed_sq"]
                   - (AXIS_DISTANCE_SPANS * span * q["spin_rate_rad_s"]) ** 2) / prob.V_s ** 2]
            lbg += [0.0, -np.inf, -(STEEP_CONING_DEG - 0.01), -np.inf]
            ubg += [np.inf, 0.999 * DIVE_SPEED_M_S, STEEP_CONING_DEG - 0.01, 0.0]
            self.g_names += [f"spin leading edge first, tip speed ratio >= "
                             f"{1.01 * DART_TIP_SPEED_RATIO:g} (autorotation)",
                             f"descent_speed_m_s<={0.999 * DIVE_SPEED_M_S:g} (autorotation)",
                             f"|coning_angle_deg|<{STEEP_CONING_DEG:g} (autorotation)",
                             f"spin axis within {AXIS_DISTANCE_SPANS:g} span of the COM "
                             f"(autorotation)"]
        elif require_class is not None:
            raise InvalidInput(f"require_class={require_class!r}: only 'autorotation' (or None)")
        # the nut must stay on the wing when its position is designed
        if any(n.startswith("nut.position") for n in self.vary) and \
                model.seed.planform.shape == "elliptic":
            P = ParamView(model.param_names, p)
            eta = P["nut.position[1]"] / P["span"]
            chord = elliptic_chord(eta, P["planform.max_chord"], P["planform.widest_at"],
                                   P["planform.min_chord"])
            x_n = P["nut.position[0]"]
            g += [x_n, chord - x_n, eta]
            lbg += [0.0, 0.0, 1e-3]
            ubg += [np.inf, np.inf, 1.0 - 1e-3]
            self.g_names += ["nut behind the leading edge", "nut ahead of the trailing edge",
                             "nut within the span"]
        self.nL = 0
        self.modes = list(modes or [])
        if self.margin is not None and self.modes:
            J8 = reduced_jacobian_expr(prob, u, p)
            S = np.array([prob.V_s] * 3 + [prob.Om_s] * 3 + [1.0, 1.0])
            A = ca.mtimes([ca.DM(np.diag(1 / S)), J8, ca.DM(np.diag(S))]) / RATE_SCALE
            for (jpin, _) in self.modes:
                xr = ca.SX.sym("xr", 8)
                xi = ca.SX.sym("xi", 8)
                sg = ca.SX.sym("sigma")
                om = ca.SX.sym("omega")
                g.append(ca.vertcat(ca.mtimes(A, xr) - sg * xr + om * xi,
                                    ca.mtimes(A, xi) - om * xr - sg * xi, xr[jpin] - 1.0,
                                    xi[jpin]))
                lbg += [0.0] * 18
                ubg += [0.0] * 18
                self.g_names.append("eigenpair")
                g.append(sg)
                lbg.append(-np.inf)
                ubg.append(-self.margin / RATE_SCALE)
                self.g_names.append(f"stability_margin>={self.margin:g}")
                x_parts.append(ca.vertcat(xr, xi, sg, om))
                lbx.append(np.full(18, -np.inf))
                ubx.append(np.full(18, np.inf))
                self.nL += 18
            self._A = ca.Function("A", [u, d], [A])
        elif self.margin is not None:
            J8 = reduced_jacobian_expr(prob, u, p)
            S = np.array([prob.V_s] * 3 + [prob.Om_s] * 3 + [1.0, 1.0])
            A = ca.mtimes([ca.DM(np.diag(1 / S)), J8, ca.DM(np.diag(S))]) / RATE_SCALE
            self._A = ca.Function("A", [u, d], [A])
        if custom_objective is not None:
            f = custom_objective(self, d, u, p, q)
            self.objective_name = "custom"
            self._sign = 1.0
        elif objective in ("descent_speed", "drift"):
            f = q["descent_speed_m_s"]
            self.objective_name = objective
            self._sign = 1.0
        elif objective == "spin_rate":
            f = -q["spin_rate_rad_s"]
            self.objective_name = objective
            self._sign = -1.0
        else:
            raise InvalidInput(f"--minimise/--maximise {objective!r}: one of descent_speed, "
                             f"spin_rate, drift")
        self.wind, self.height = wind, height
        x = ca.vertcat(*x_parts)
        self._x = x
        self.g_rows = self._row_names(g)
        self.x_names = (list(self.vary) + ["v_b[0]", "v_b[1]", "v_b[2]", "spin", "coning",
                                           "pitch parameter"]
                        + [f"w[{k}] (strip {k + 1})" for k in range(prob.n)]
                        + [f"eigenpair unknown {k}" for k in range(x.numel() - nd - 6 - prob.n)])
        self._f = ca.Function("f", [d, u], [f])
        self._grad_f = None  # built by limit() on first use
        self.lbx, self.ubx = np.concatenate(lbx), np.concatenate(ubx)
        self.lbg, self.ubg = np.array(lbg, float), np.array(ubg, float)
        self.nd, self.nu = nd, 6 + prob.n
        opts = {"ipopt.print_level": 0, "print_time": False, "ipopt.sb": "yes",
                "ipopt.tol": 1e-10, "ipopt.constr_viol_tol": 1e-10, "ipopt.max_iter": 400,
                "error_on_fail": False}
        if hessian == "limited-memory":
            opts["ipopt.hessian_approximation"] = "limited-memory"
        self._nlp, self._opts, self._solver = {"x": x, "f": f, "g": ca.vertcat(*g)}, opts, None
        if build_solver:
            self._solver = ca.nlpsol("design", "ipopt", self._nlp, opts)
        self._qf = ca.Function("q", [d, u], [ca.vertcat(*[q[k] for k in q])])
        self._qnames = list(q)
        self._pf = ca.Function("p", [d], [p])

    @property
    def solver(self):
        """IPOPT on the design NLP (built here on first use with ``build_solver=False``)."""
        if self._solver is None:
            self._solver = ca.nlpsol("design", "ipopt", self._nlp, self._opts)
        return self._solver

    def _row_names(self, g) -> list:
        """A name for every row of the constraint vector (for the NaN messages)."""
        rows = []
        for name, expr in zip(self.g_names, g):
            k = expr.numel()
            if name == "equilibrium":
                rows += [f"force balance {c} (dv_b/dt)" for c in "xyz"]
                rows += [f"moment balance {c} (domega_b/dt)" for c in "xyz"]
                rows += [f"induction balance of strip {j + 1}" for j in range(k - 6)]
            elif k == 1:
                rows.append(name)
            else:
                rows += [f"{name} row {j}" for j in range(k)]
        return rows

    def _quantities(self, u, p):
        prob = self.prob
        v, Om, beta, theta, _, nup = unpack_unknowns(u, prob.V_s, prob.Om_s, prob.W_s)
        model = prob.model
        _, com, _, S = model.mass(p)
        # the one definition of the tip point, disc radius and tip speed (dynamics.quantities),
        # the same numbers EquilibriumProblem.describe reports
        geo = strips(ParamView(model.param_names, p), model.structure)
        r_tip = tip_point_b(geo, (com[0], com[1]), p[model.param_index("span")])
        nup_t = tuple(nup[i] for i in range(3))
        R_d = disc_radius_m(r_tip, nup_t, tuple(v[i] for i in range(3)),
                            tuple(Om * c for c in nup_t))
        v_h = v + ca.dot(v, nup) * (-nup)
        return {"descent_speed_m_s": -ca.dot(v, nup), "spin_rate_rad_s": Om,
                "horizontal_speed_sq": ca.dot(v_h, v_h),
                "coning_angle_deg": beta * 180 / math.pi,
                "pitch_angle_deg": ca.asin(ca.sin(theta) * ca.cos(beta)) * 180 / math.pi,
                "wing_area_m2": S, "tip_speed_m_s": tip_speed_m_s(Om, R_d),
                "disc_radius_m": R_d,
                # signed: positive when spinning leading edge first (the class constraint)
                "signed_tip_speed_m_s": Om * R_d}

    def _named(self, name, q, p):
        if name in q and name not in ("horizontal_speed_sq", "signed_tip_speed_m_s"):
            return q[name]
        if name in self.prob.model.param_names:
            return p[self.prob.model.param_index(name)]
        raise InvalidInput(f"--constraint on {name!r}: not a quantity ({', '.join(QUANTITY_NAMES)})"
                         f" or a model parameter")

    def initial_guess(self, u0):
        d0 = (self.p0[self.idx] - self.lo) / self.scale
        return self._x0(np.clip(d0, 0, 1), u0)

    def _x0(self, d0, u0):
        parts = [d0, u0]
        for (_, eig) in self.modes:
            parts.append(self._eigen_guess(u0, d0, eig))
        return np.concatenate(parts)

    def eigen_modes(self, u, d, window):
        """(pinned index, eigenvalue) of the modes with Re > -margin - window (one per pair)."""
        A = np.array(self._A(u, d))
        lam, Q = np.linalg.eig(A)
        out = []
        for k in np.argsort(-lam.real):
            if lam[k].imag < -1e-9:
                continue
            if lam[k].real * RATE_SCALE > -(self.margin + window):
                out.append((int(np.argmax(np.abs(Q[:, k]))), complex(lam[k])))
        return out

    def _eigen_guess(self, u0, d0, eig):
        A = np.array(self._A(u0, d0))
        lam, Q = np.linalg.eig(A)
        k = int(np.argmin(np.abs(lam - eig)))
        if lam[k].imag < 0:
            k = int(np.argmin(np.abs(lam - np.conj(lam[k]))))
        q = Q[:, k]
        j = int(np.argmax(np.abs(q)))
        q = q / q[j]
        return np.concatenate([q.real, q.imag, [lam[k].real, lam[k].imag]])

    def collisions(self, r) -> list:
        """The eigenvalues (1/s) that the NLP carried at end point ``r`` and that have collided
        with another eigenvalue there (:data:`COLLISION_RTOL`).  At such a double eigenvalue the
        carried eigenpair's equations are singular: a real mode's eigenpair ceases to exist
        beyond it (the two real eigenvalues become a complex pair), so IPOPT can stop there,
        at a stationary point of the formulation rather than of the design, with no constraint
        active (module doc, "Eigenvalue collisions")."""
        if r.equilibrium is None or not r.carried_eigenvalues:
            return []
        lam = np.asarray(r.equilibrium.stability.eigenvalues)
        out = []
        for mu in r.carried_eigenvalues:
            near = np.abs(lam - mu) <= COLLISION_RTOL * max(1.0, abs(mu))
            if np.count_nonzero(near) >= 2:
                out.append(mu)
        return out

    def limit(self, r) -> tuple[str, dict]:
        """What limits end point ``r``: (one sentence, the numbers).  An active constraint or
        bound (``r.active``); else a collision of carried eigenvalues (:meth:`collisions`);
        else a fold of the equilibrium branch (the equilibrium Jacobian dF/du singular,
        :data:`FOLD_SV_RATIO`); else none: an interior optimum, where the objective's derivative
        along the equilibrium branch, df/dd = f_d - f_u (dF/du)^-1 dF/dd (the implicit-function
        theorem; dF/dd by central differences), is zero to IPOPT's tolerance."""
        prob = self.prob
        d = np.clip((r.p[self.idx] - self.lo) / self.scale, 0.0, 1.0)
        u = r.unknowns
        J = prob.jacobian(u, r.p)
        sv = np.linalg.svd(J, compute_uv=False)
        info = {"equilibrium_jacobian_singular_values": [float(sv[-1]), float(sv[0])],
                "active": list(r.active)}
        col = self.collisions(r)
        if col:
            info["colliding_eigenvalues_1_s"] = [[c.real, c.imag] for c in col]
        if self._grad_f is None:
            self._grad_f = ca.Function("grad_f", [self._d, self._u],
                                       [ca.gradient(self._f(self._d, self._u), self._d),
                                        ca.gradient(self._f(self._d, self._u), self._u)])
        fd, fu = (np.array(v).ravel() for v in self._grad_f(d, u))
        h = 1e-6
        Fd = np.column_stack([(prob.residual(u, self.p_of_d(d + h * e))
                               - prob.residual(u, self.p_of_d(d - h * e))) / (2 * h)
                              for e in np.eye(self.nd)])
        grad = fd - Fd.T @ np.linalg.solve(J.T, fu)
        info["objective_derivative_along_branch"] = [float(g) for g in grad]
        if r.active:
            text = "the active constraint(s): " + "; ".join(r.active)
        elif col:
            text = (f"a collision of eigenvalues ({', '.join(f'{c.real:.4g} 1/s' for c in col)}"
                    f": two real eigenvalues becoming a complex pair), where the NLP's eigenpair "
                    f"equations are singular -- not a limit of the design: the objective still "
                    f"changes along the branch there (df/dd = "
                    f"{', '.join(f'{g:.3g}' for g in grad)} per unit of the scaled box)")
        elif sv[-1] <= FOLD_SV_RATIO * sv[0]:
            text = (f"a fold of the equilibrium branch: the root ceases to exist beyond this "
                    f"design (the equilibrium Jacobian's smallest singular value "
                    f"{sv[-1]:.2g}, largest {sv[0]:.3g})")
        else:
            text = (f"no constraint: an interior optimum, where the objective is stationary "
                    f"along the equilibrium branch (df/dd = {', '.join(f'{g:.2g}' for g in grad)}"
                    f" per unit of the scaled box; the branch is regular there, no fold: the "
                    f"equilibrium Jacobian's smallest singular value {sv[-1]:.2g}, largest "
                    f"{sv[0]:.3g})")
        return text, info

    def p_of_d(self, d) -> np.ndarray:
        return np.array(self._pf(d)).ravel()

    def stable_start(self, u0, n_per_dim=None, max_points=START_GRID_POINTS, record=None,
                     windows=None):
        """A start that satisfies the stability requirement: a grid over the design box (0.02 ..
        0.98 of each scaled range; ``n_per_dim`` cells a dimension, by default as many as
        ``max_points`` allows, at least 2), each point's root carried by warm-started Newton
        marches from the nearest point already reached (the seed's root first); the point with the best objective among those with margin
        >= the required one (and, with ``require_class``, of that class) -- None if none.
        Returns (merit, d, u).

        ``record``, a list, receives one dict per grid cell in order: ``d`` (scaled design),
        ``u`` (the root reached, or None) and ``stability`` (its
        :class:`~eqsolve.stability.StabilityResult`, or None where the cell was filtered out
        before the eigenvalues).  ``windows``, a list, receives the grid's feasible windows
        (valid cells that are grid neighbours -- one index apart along one axis -- form one
        window), each as the (merit, d, u) of its best cell, best window first."""
        from .stability import linear_stability

        nd = self.nd
        n1 = (int(n_per_dim) if n_per_dim is not None
              else max(2, int(round(max_points ** (1.0 / nd)))))
        idx = np.array(np.meshgrid(*[np.arange(n1)] * nd, indexing="ij")).reshape(nd, -1).T
        grid = np.linspace(0.02, 0.98, n1)[idx]  # the cells' scaled designs, in index order
        self.start_grid_cells = len(grid)
        d0 = np.clip((self.p0[self.idx] - self.lo) / self.scale, 0, 1)
        valid = {}  # grid index tuple -> (merit, d, u)
        # cells nearest the seed first, each root carried from the nearest point already reached
        # (the seed's root or a cell), so that a march is about one grid spacing long and may
        # give up after 4 halvings (a step of 1/16 spacing): the failed marches of cells without
        # a root cost 90 % of the grid when each cell was marched from the seed (8 halvings)
        src_d, src_u = [d0], [u0]
        cells = [None] * len(grid)
        for k in np.argsort(np.linalg.norm(grid - d0, axis=1), kind="stable"):
            ij, dd = idx[k], grid[k]
            j = int(np.argmin(np.linalg.norm(np.array(src_d) - dd, axis=1)))
            u = march_root(self.prob, lambda *x: self.p_of_d(np.array(x)), src_u[j], src_d[j],
                           dd, max_halvings=4 if j > 0 else 8)
            cell = cells[k] = {"d": np.array(dd, float), "u": u, "stability": None}
            if u is None:
                continue
            src_d.append(np.array(dd, float))
            src_u.append(u)
            p = self.p_of_d(dd)
            eq = self.prob.describe(u, p)
            if abs(eq.coning_angle_deg) >= STEEP_CONING_DEG or eq.descent_speed_m_s <= 0.005:
                continue
            if self.require_class is not None and classify_point(eq) != self.require_class:
                continue
            if self.margin is not None:
                st = cell["stability"] = linear_stability(self.prob.model, eq, p)
                if st.max_real > -self.margin:
                    continue
            val = self.merit(dd, u)
            if not math.isfinite(val):
                continue
            valid[tuple(int(i) for i in ij)] = (val, dd, u)
        if record is not None:
            record.extend(cells)  # in grid order
        found = _windows(valid)
        if windows is not None:
            windows.extend(found)
        return found[0] if found else None

    def merit(self, d, u) -> float:
        """The NLP objective (minimised) at scaled design ``d`` and unknowns ``u``."""
        return float(self._f(d, u))

    def point(self, d, u, status="start", success=True, iterations=0, wall_time_s=0.0
              ) -> DesignResult:
        """Design, equilibrium (with stability and class) and objective at (d, u)."""
        from .stability import linear_stability

        prob = self.prob
        d = np.asarray(d, float)
        p = self.p_of_d(d)
        eq = prob.describe(u, p)
        stab = linear_stability(prob.model, eq, p)
        eq = dataclasses.replace(eq, stability=stab)
        eq = dataclasses.replace(eq, classification=classify_point(eq))
        design = {n: float(p[k]) for n, k in zip(self.vary, self.idx)}
        if self.objective_name == "drift":
            obj = self.wind * self.height / eq.descent_speed_m_s
        elif self.objective_name == "spin_rate":
            obj = eq.spin_rate_rad_s
        elif self.objective_name == "descent_speed":
            obj = eq.descent_speed_m_s
        else:
            obj = self.merit(d, u)
        return DesignResult(success=success, status=status, design=design, equilibrium=eq,
                            objective=obj, active=[], iterations=iterations,
                            wall_time_s=wall_time_s, unknowns=np.asarray(u, float), p=p,
                            merit=self.merit(d, u))

    def solve(self, u0, d0=None) -> DesignResult:
        t0 = time.perf_counter()
        x0 = self.initial_guess(u0) if d0 is None else self._x0(d0, u0)
        sol = self.solver(x0=x0, lbx=self.lbx, ubx=self.ubx, lbg=self.lbg, ubg=self.ubg)
        st = self.solver.stats()
        x = np.array(sol["x"]).ravel()
        d, u = x[: self.nd], x[self.nd: self.nd + self.nu]
        prob = self.prob
        # IPOPT meets bounds to its tolerance (e.g. -1e-12): clip onto the box and re-polish the
        # equilibrium there, so the design is a valid seed and the root exact
        d = np.clip(d, 0.0, 1.0)
        p = np.array(self._pf(d)).ravel()
        status, iters = st.get("return_status", "?"), int(st.get("iter_count", 0))
        if not (np.all(np.isfinite(u)) and np.all(np.isfinite(d))):
            # IPOPT stopped at a NaN: there is no end point to describe
            return DesignResult(success=False, status=status, design={}, equilibrium=None,
                                objective=math.nan, active=[], iterations=iters,
                                wall_time_s=time.perf_counter() - t0, unknowns=u, p=p)
        _, u, _ = prob.solve_warm(u, p, tol=1e-12)
        rn = prob.residual_norm(u, p) if np.all(np.isfinite(u)) else math.inf
        if not np.all(np.isfinite(u)):
            return DesignResult(success=False, status=status + " (the Newton polish diverged)",
                                design={}, equilibrium=None, objective=math.nan, active=[],
                                iterations=iters, wall_time_s=time.perf_counter() - t0,
                                unknowns=u, p=p)
        r = self.point(d, u, status=status, iterations=iters)
        active = []
        tol = 1e-6
        for j, n in enumerate(self.vary):
            if d[j] <= tol:
                active.append(f"{n} at its lower bound {self.lo[j]:g}")
            elif d[j] >= 1 - tol:
                active.append(f"{n} at its upper bound {self.hi[j]:g}")
        gval = np.array(sol["g"]).ravel()
        k = 6 + prob.n
        for name in self.g_names[1:]:
            size = 18 if name == "eigenpair" else 1
            if k >= len(gval):
                break
            if name != "eigenpair":
                lo_, hi_ = self.lbg[k], self.ubg[k]
                if abs(gval[k] - lo_) < 1e-6 * max(1, abs(lo_)) or \
                        abs(gval[k] - hi_) < 1e-6 * max(1, abs(hi_)):
                    if name not in active:
                        active.append(name)
            k += size
        o = self.nd + self.nu
        r.carried_eigenvalues = [complex(x[o + 18 * k + 16], x[o + 18 * k + 17]) * RATE_SCALE
                                 for k in range(len(self.modes))]
        ok = bool(st.get("success", False)) and rn <= RESIDUAL_TOL
        if self.margin is not None:
            ok = ok and r.equilibrium.stability.max_real <= -self.margin + 1e-6
        r.success, r.active = ok, active
        r.wall_time_s = time.perf_counter() - t0
        return r


def _windows(valid: dict) -> list:
    """The best cell (merit, d, u) of each connected set of valid grid cells (``valid``: grid
    index tuple -> (merit, d, u); neighbours are one index apart along one axis), best first."""
    seen, out = set(), []
    for start in valid:
        if start in seen:
            continue
        seen.add(start)
        todo, best = [start], valid[start]
        while todo:
            c = todo.pop()
            if valid[c][0] < best[0]:
                best = valid[c]
            for ax in range(len(c)):
                for step in (-1, 1):
                    nb = c[:ax] + (c[ax] + step,) + c[ax + 1:]
                    if nb in valid and nb not in seen:
                        seen.add(nb)
                        todo.append(nb)
        out.append(best)
    return sorted(out, key=lambda w: w[0])


def _default_bounds(seed, name, v0):
    if name == "nut.position[0]":
        return (0.0, seed.planform.max_chord)
    if name == "nut.position[1]":
        return (0.0, 0.5 * seed.span)
    if name == "nut.mass_fraction":
        return (0.5, 0.95)
    return (0.5 * v0, 1.5 * v0) if v0 > 0 else (v0 - 1.0, v0 + 1.0)


def parse_bounds(items) -> dict:
    out = {}
    for it in items or []:
        mt = re.fullmatch(r"\s*([\w.\[\]]+)\s*=\s*([-+0-9.eE]+)\s*:\s*([-+0-9.eE]+)\s*", it)
        if not mt:
            raise InvalidInput(f"--bounds {it!r}: expected NAME=LO:HI, e.g. "
                             f"'nut.position[0]=0:0.01'")
        lo, hi = float(mt.group(2)), float(mt.group(3))
        if not lo < hi:
            raise InvalidInput(f"--bounds {it!r}: LO must be below HI")
        out[mt.group(1)] = (lo, hi)
    return out


def D_hessian(kw) -> str:
    return kw.get("hessian", "limited-memory")


def optimise(prob: EquilibriumProblem, u0, vary, *, grid_start=True,
             default_margin=DEFAULT_MARGIN, require_class=DEFAULT_CLASS, **kw
             ) -> tuple[DesignResult, list]:
    """The design NLP with the default requirements, the stability requirement enforced by the
    outer step, and the end-point checks (module doc).

    ``default_margin`` (1/s) is required when ``constraints`` has no ``stability_margin`` (None:
    no stability requirement); ``require_class`` is the class the start and the end point must
    have (None: no class requirement).  Starts: the seed's own root ``u0`` when it meets the
    requirements, and (with a stability requirement, ``grid_start``, and always when the seed's
    root does not meet them) the best valid cell of each feasible window (at most
    :data:`MAX_START_WINDOWS`) of the grid of :meth:`DesignProblem.stable_start`.  The problem is not convex, so each start is optimised
    and the best end point that passes the checks is returned; when none passes, the returned
    result has ``success=False``, its ``reasons``, and the best valid start as ``best_known``.
    Raises RuntimeError when there is no valid start.  Returns the result and a log of the
    rounds (start, modes in the NLP, status, max Re)."""
    kw = dict(kw)
    constraints = list(kw.pop("constraints", ()) or ())
    requirements = []
    names = [(parse_constraint(c) if isinstance(c, str) else c)[0] for c in constraints]
    if "stability_margin" in names:
        requirements.append((next(c if isinstance(c, str) else f"{c[0]}{c[1]}{c[2]}"
                                  for c, n in zip(constraints, names)
                                  if n == "stability_margin") + " 1/s", "caller"))
    elif default_margin is not None:
        constraints.append(("stability_margin", ">=", float(default_margin)))
        requirements.append((f"stability_margin>={default_margin:g} 1/s", "default"))
    if require_class is not None:
        requirements.append((f"class {require_class}",
                             "default" if require_class == DEFAULT_CLASS else "caller"))
    kw.update(constraints=constraints, require_class=require_class)
    log = []
    with capture_solver_output() as captured:
        r, D = _optimise_checked(prob, u0, vary, grid_start, kw, log)
    r.requirements = requirements
    r.solver_messages = list(captured)
    r.numerical_message = (summarise_solver_messages(captured, D, r.status) if captured
                           else "")
    return r, log


def _optimise_checked(prob, u0, vary, grid_start, kw, log) -> tuple[DesignResult, DesignProblem]:
    # the mode-free problem: with a stability requirement only its start grid, eigenvalues and
    # end-point checks are used (each start's NLP carries its own modes), so IPOPT's problem is
    # built only if it is solved (no stability requirement)
    D = DesignProblem(prob, vary, build_solver=False, **kw)
    d_seed = np.clip((D.p0[D.idx] - D.lo) / D.scale, 0, 1)
    seed_pt = D.point(d_seed, u0, status="start: the seed's own root")
    starts = []
    why_not = start_failures(D, seed_pt)
    if not why_not:
        starts.append(("seed", seed_pt, d_seed))
    else:
        log.append({"round": "seed start rejected", "reasons": why_not})
    windows = []
    if (D.margin is not None and grid_start) or not starts:
        D.stable_start(u0, windows=windows)
        for k, (_, dw, uw) in enumerate(windows[:MAX_START_WINDOWS]):
            grid_name = f"the {D.start_grid_cells}-cell start grid"
            gpt = D.point(dw, uw, status=f"start: best valid cell of {grid_name}" if k == 0
                          else f"start: best valid cell of window {k + 1} of {grid_name}")
            starts.append(("grid" if k == 0 else f"grid window {k + 1}", gpt, dw))
            log.append({"round": "stable start", "window": k + 1, "windows": len(windows),
                        "design_scaled": np.asarray(dw).tolist(), "objective": gpt.objective})
    if not starts:
        raise RuntimeError("no valid start: the seed's own root is not one ("
                           + "; ".join(why_not) + ") and no cell of the start grid over the "
                           "design box meets the requirements")
    results = []
    for name, start, d0 in starts:
        if D.margin is None:
            r = D.solve(start.unknowns, d0=d0)
            log.append({"start": name, "round": 1, "modes": 0, "status": r.status,
                        "objective": r.objective,
                        "max_real_1_s": r.equilibrium.stability.max_real
                        if r.equilibrium is not None else None})
        else:
            r = _optimise_from(prob, vary, d0, start.unknowns, log, name, kw, D0=D)
        r.start = start
        r.reasons = end_point_failures(D, r, start)
        r.success = not r.reasons
        results.append(r)
    best_start = min((st for _, st, _ in starts), key=lambda x: x.merit)
    good = [r for r in results if r.success]
    if good:
        best = min(good, key=lambda x: x.merit)
        if best.merit > best_start.merit + WORSE_RTOL * max(1.0, abs(best_start.merit)):
            best.reasons.append(f"worse than the best start ({_objective_text(D, best)} "
                                f"against {_objective_text(D, best_start)})")
            best.success = False
    else:
        # report the end point reached from the best start
        best = next(r for r in results if r.start is best_start)
    best.best_known = best if best.success else best_start
    if best.equilibrium is not None and np.all(np.isfinite(best.unknowns)):
        best.limited_by, best.limit = D.limit(best)
    best.multistart = {"starts": len(starts), "start_names": [n for n, _, _ in starts],
                       "grid_windows_found": len(windows),
                       "grid_windows_used": min(len(windows), MAX_START_WINDOWS),
                       "end_points_passing_checks": len(good)}
    return best, D


def _objective_text(D, r) -> str:
    unit = {"descent_speed": "m/s descent", "drift": "m drift", "spin_rate": "rad/s spin"}
    return f"{r.objective:.6g} {unit.get(D.objective_name, '(custom objective)')}"


def start_failures(D: DesignProblem, pt: DesignResult) -> list:
    """Why a point is not a valid start (empty if it is one)."""
    out = []
    eq = pt.equilibrium
    if D.require_class is not None and pt.classification != D.require_class:
        out.append(f"it is {_a(pt.classification or 'unclassified state')}, not "
                   f"{_a(D.require_class)} ({_state_text(eq)})")
    if not math.isfinite(pt.merit):
        out.append(f"the objective is not finite there ({pt.merit})")
    rn = D.prob.residual_norm(pt.unknowns, pt.p)
    if not rn <= RESIDUAL_TOL:
        out.append(f"it is not an equilibrium of the design box's nearest point (residual "
                   f"{rn:.2g}: is the seed outside the --bounds box?)")
    if D.margin is not None and eq.stability.max_real > -D.margin:
        out.append(f"it does not meet the stability margin {D.margin:g} 1/s (max Re "
                   f"eigenvalue {eq.stability.max_real:+.4g} 1/s)")
    return out


def _ipopt_succeeded(status) -> bool:
    return str(status).startswith(("Solve_Succeeded", "Solved_To_Acceptable"))


def _a(word: str) -> str:
    return ("an " if word[:1].lower() in "aeiou" else "a ") + word


def _state_text(eq) -> str:
    return (f"descent {eq.descent_speed_m_s:.4g} m/s, spin {eq.spin_rate_rad_s:.3g} rad/s, "
            f"coning {eq.coning_angle_deg:.1f} deg")


def end_point_failures(D: DesignProblem, r: DesignResult, start: DesignResult) -> list:
    """The reasons an end point is not an optimum, against the start it came from (module doc:
    "End-point checks"); empty if it is one."""
    out = []
    if not _ipopt_succeeded(r.status):
        out.append(f"IPOPT ended with status {r.status}")
    if r.equilibrium is None or not np.all(np.isfinite(r.unknowns)):
        out.append("IPOPT's end point is not finite (NaN)")
        return out
    rn = D.prob.residual_norm(r.unknowns, r.p)
    if not rn <= RESIDUAL_TOL:
        out.append(f"the end point is not an equilibrium (residual {rn:.2g})")
    eq = r.equilibrium
    if r.classification != start.classification:
        out.append(f"the end point is {_a(r.classification or 'state without a class')} "
                   f"({_state_text(eq)}), the start {_a(start.classification)} "
                   f"({_state_text(start.equilibrium)})")
    if D.margin is not None and not eq.stability.max_real <= -D.margin + 1e-6:
        out.append(f"the end point is unstable for the required margin {D.margin:g} 1/s (max "
                   f"Re eigenvalue {eq.stability.max_real:+.4g} 1/s)")
    if not r.merit <= start.merit + WORSE_RTOL * max(1.0, abs(start.merit)):
        out.append(f"the end point is worse than its start ({_objective_text(D, r)} against "
                   f"{_objective_text(D, start)})")
    col = D.collisions(r)
    if col:
        out.append(f"the end point sits at a collision of the eigenvalues the NLP carried ("
                   + ", ".join(f"{c.real:.5g} 1/s" for c in col) + "), where its eigenpair "
                   f"equations are singular: a stationary point of the formulation, not an "
                   f"optimum of the design")
    return out


# -- solver output ------------------------------------------------------------------------------
_NAN_RE = re.compile(r"(?P<fn>nlp_\w+) failed: (?P<kind>NaN|Inf) detected for output "
                     r"(?P<out>\w+), at \(row (?P<row>\d+), col (?P<col>\d+)\)")


@contextlib.contextmanager
def capture_solver_output():
    """Collect what CasADi and IPOPT print (CasADi writes through Python's sys.stdout and
    sys.stderr) and Python warnings, as a list of lines, instead of letting them reach the
    terminal."""
    lines = []
    out, err = io.StringIO(), io.StringIO()
    with warnings.catch_warnings(record=True) as wlist:
        warnings.simplefilter("always")
        try:
            with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
                yield lines
        finally:
            for buf in (out, err):
                lines.extend(ln for ln in buf.getvalue().splitlines() if ln.strip())
            lines.extend(f"{w.category.__name__}: {w.message}" for w in wlist)


def summarise_solver_messages(lines, D: DesignProblem | None, status: str = "") -> str:
    """One message for the captured solver lines: how many NaN/Inf evaluations, in which
    function, and where (constraint row, unknown) when the row and column can be named."""
    hits = [m_ for m_ in (_NAN_RE.search(ln) for ln in lines) if m_]
    other = len(lines) - len(hits)
    parts = []
    if hits:
        where = {}
        for h in hits:
            where.setdefault(_nan_site(h, D), 0)
            where[_nan_site(h, D)] += 1
        kinds = sorted({h.group("kind") for h in hits})
        sites = sorted(where.items(), key=lambda kv: -kv[1])
        shown = "; ".join(f"{site} ({n}x)" for site, n in sites[:3])
        more = f"; and {len(sites) - 3} other places" if len(sites) > 3 else ""
        then = ("IPOPT stopped there (Invalid_Number_Detected)"
                if "Invalid_Number" in str(status) else "IPOPT stepped back from each")
        parts.append(f"{'/'.join(kinds)} at {len(hits)} trial point(s) of IPOPT, in: "
                     f"{shown}{more}; {then}")
    if other:
        parts.append(f"{other} other solver message(s)")
    return ("; ".join(parts) + " (the raw lines: DesignResult.solver_messages, in "
            "optimum.json under 'numerical_warnings')"
            if parts else "")


def _nan_site(h, D) -> str:
    fn, out = h.group("fn"), h.group("out")
    row, col = int(h.group("row")), int(h.group("col"))
    rows = D.g_rows if D is not None else []
    xs = D.x_names if D is not None else []

    def rname(k):
        return rows[k] if k < len(rows) else f"constraint row {k}"

    def xname(k):
        return xs[k] if k < len(xs) else f"unknown {k}"

    if fn == "nlp_f" or out == "f":
        return "the objective"
    if fn == "nlp_grad_f" or out.startswith("grad_f"):
        return f"the objective's gradient with respect to {xname(row)}"
    if fn == "nlp_g" or out == "g":
        return f"the constraint '{rname(row)}'"
    if out.startswith("jac_g"):
        return f"the derivative of '{rname(row)}' with respect to {xname(col)}"
    if out.startswith("hess"):
        return f"the Hessian entry ({xname(row)}, {xname(col)})"
    return f"{fn} output {out} (row {row}, col {col})"


def _optimise_from(prob, vary, d0, u0, log, start_name, kw, D0=None) -> DesignResult:
    """The outer rounds of :func:`optimise` from one start (``D0``: the problem without modes,
    built once for all starts: only its eigenvalues are used here)."""
    D = D0 if D0 is not None else DesignProblem(prob, vary, **kw)
    modes = D.eigen_modes(u0, d0, MODE_WINDOW)
    r = None
    for rnd in range(1, 6):
        D = DesignProblem(prob, vary, modes=modes, **kw)
        r = D.solve(u0, d0=d0)
        if not r.success and D_hessian(kw) == "limited-memory":
            # the quasi-Newton run did not converge: the exact Hessian is slower to build but
            # more robust; retry this round with it
            log.append({"start": start_name, "round": rnd, "modes": len(modes),
                        "status": r.status,
                        "note": "limited-memory Hessian failed; retried with the exact one"})
            D = DesignProblem(prob, vary, modes=modes, **dict(kw, hessian="exact"))
            r = D.solve(u0, d0=d0)
        if r.equilibrium is None:
            log.append({"start": start_name, "round": rnd, "modes": len(modes),
                        "status": r.status, "note": "no finite end point"})
            break
        lam = r.equilibrium.stability.eigenvalues
        log.append({"start": start_name, "round": rnd, "modes": len(modes), "status": r.status,
                    "objective": r.objective, "max_real_1_s": float(np.max(lam.real))})
        col = D.collisions(r) if _ipopt_succeeded(r.status) else []
        if col and rnd < 5:
            # IPOPT stopped where carried eigenvalues collide (module doc, "Eigenvalue
            # collisions"): solve again from here carrying only this point's complex pairs away
            # from the collision (a real mode's block can slide onto the double eigenvalue: one
            # started at -5.73 1/s ended on the collision at -15.717 1/s); the check after each
            # round adds back any mode that then violates the margin
            d0 = np.clip((np.array([r.p[k] for k in D.idx]) - D.lo) / D.scale, 0, 1)
            u0 = r.unknowns
            modes = [m_ for m_ in D.eigen_modes(u0, d0, MODE_WINDOW)
                     if abs(m_[1].imag) * RATE_SCALE > COLLISION_RTOL * abs(m_[1]) * RATE_SCALE
                     and min(abs(m_[1] * RATE_SCALE - c) for c in col)
                     > COLLISION_RTOL * max(1.0, abs(m_[1] * RATE_SCALE))]
            log.append({"start": start_name, "round": rnd, "note": "IPOPT stopped at a collision "
                        "of carried eigenvalues (" + ", ".join(f"{c.real:.5g} 1/s" for c in col)
                        + "); solved again from there carrying its complex pairs only",
                        "modes_next": len(modes)})
            continue
        if np.max(lam.real) <= -D.margin + 1e-6:
            break
        if not _ipopt_succeeded(r.status):
            # adding modes cannot mend a round IPOPT did not solve: its end point is no base for
            # the next round (each further round failed again, at ~10x the cost)
            log.append({"start": start_name, "round": rnd, "note": "IPOPT failed with both "
                        "Hessians; no further rounds from this start"})
            break
        # a mode the NLP did not carry violates the margin: add it and solve again from here
        d0 = np.clip((np.array([r.p[k] for k in D.idx]) - D.lo) / D.scale, 0, 1)
        u0 = r.unknowns
        new = D.eigen_modes(u0, d0, 0.0)
        have = [e for _, e in modes]
        added = [m_ for m_ in new if min((abs(m_[1] - e) for e in have), default=1e9) > 1e-3]
        if not added:
            break
        modes = modes + added
    return r
