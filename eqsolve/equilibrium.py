"""Steady autorotation equilibria by IPOPT, with a documented multistart.

Steady autorotation
-------------------
The seed spins at a constant rate about the vertical while its COM descends on a helix at constant
speed; in the body frame v_b, omega_b and the upward vertical n_up are constant and
omega_b = Omega n_up.  The vertical is placed in the body frame by two angles::

    n_up(beta, theta) = (-sin(theta) cos(beta), sin(beta), cos(theta) cos(beta))

so that ``beta`` is the **coning angle** (span axis y above the horizontal, tip up positive:
sin(beta) = y . n_up) and the **pitch angle** (chord line against the horizontal, leading edge up
positive; the LE is at -x) is asin(-x . n_up) = asin(sin(theta) cos(beta)).

Unknowns (each scaled to order one): v_b / V_s (3), Omega / Omega_s, beta, theta (rad), w / W_s (N
induced velocities).  Equations: dv_b/dt = 0, domega_b/dt = 0 (the Newton-Euler equations; the
attitude equation holds identically because omega is parallel to the vertical) and the N induction
residuals, scaled by g, g/R and 1 m^2/s^2: a square system, solved as an IPOPT feasibility problem
(zero objective) with exact derivatives, then polished by at most a few Newton steps on the same
equations (the reported ``residual_norm`` is the max-norm of the scaled residual).

Normalisation and bounds
------------------------
A flat plate flipped over (a rotation by pi about the chord axis) spins the other way at the same
speeds: the mirror-image root.  Restricting |theta| < 90 deg (the wing's +z face has an upward
component) reports it once.  Bounds keep out non-physical roots: descent speed
V = -v_b . n_up in [0.005, 60] m/s, |beta| < 89 deg, |Omega| <= 2000 rad/s, |w| <= 30 m/s.

Sign of the spin
----------------
``spin_rate_rad_s`` = Omega = omega_b . n_up: positive is anticlockwise seen from above (right-hand
rule about the upward vertical).  With the +z face up, Omega > 0 moves the outboard wing leading
edge first (the natural autorotation of a seed whose nut is at the root of a wing with its leading
edge on the -x side); Omega < 0 with the +z face up is a trailing-edge-first spin.

Multistart
----------
Crude starts fail often: the equations are strongly nonlinear (stall) and their roots sit in narrow
valleys of attitude.  Two families of starts are used, both documented and deterministic:

1. *Momentum theory*: the Azuma-Yasuda estimate (descent V_mt, spin V_tip,mt / R_d, induced velocity
   V_mt / 4) at coning {5, 20, 40, 65} deg, pitch 0, descent x {1, 1, 1, 4}, leading edge first;
   each solved by IPOPT on the full system.
2. *Attitude map with an induction homotopy*: the full residual is embedded in
   r_s = (Newton-Euler(w), s res_BEM(w) - (1 - s) w / W_s), s in [0, 1]; at s = 0 the induced
   velocity is zero and, at fixed attitude (beta, theta), the force balance and the spin-torque
   balance are four equations in (v_b, Omega).  They are solved by a batched Newton iteration on a
   grid of coning (-30..80 deg) x pitch (-60..60 deg), 10 deg apart, for both spin signs.  The two
   remaining equations (the torque components across the vertical) are then known on the grid;
   a grid cell whose four corners lie on one branch (descent and spin within a factor 3) and where both
   change sign brackets an equilibrium.  It is located by a damped two-dimensional Newton iteration
   in (beta, theta) (the inner system re-solved at each trial attitude), then carried from s = 0
   to s = 1 by Newton steps in s (halved on failure), and finished by IPOPT at s = 1.

3. *Coarse attitude grid* (``GRID_*``, 96 starts): batched damped Newton at the seed's own panel
   count (up to 41 strips; above, on the map's 25-strip model, each converged root then carried
   to the full model), from descent {1, 4} x spin {1, -1, 0.02} (in the momentum-theory scales)
   x coning {-30, 0, 30, 60} deg x pitch {-60, -20, 20, 60} deg.  The momentum starts try Newton first and IPOPT only when Newton
   finds no root inside the bounds: on maple-type seeds IPOPT's restoration phase declared
   "Infeasible_Problem_Detected" from starts where Newton converges in a few steps (0.2.0 then
   reported no root at all).
4. *Deflation* (Farrell, Birkisson & Funke 2015): from every momentum and map start that
   converged and every grid start that found a new root, Newton on the residual multiplied by
   prod_r (1/||u - r||^2 + 1) over the roots known so far, repeated while it finds new ones
   (:meth:`EquilibriumProblem.newton_deflated`).
5. *Edge-on dart pairs*: a non-spinning root with the wing plane vertical has the flow in the wing
   plane, where the strip loads are odd in the velocity; Newton from the reversed state (v_b and
   n_up_b negated) finds its partner, whose basin the grid rarely reaches.
6. *Edge-on starts* (:meth:`EquilibriumProblem.edge_on_starts`, 16 starts): the wing plane
   vertical (theta = -90 deg, beyond the grid's |theta| <= 60 deg) at the grid's conings; no
   spin at the grid's descents (8 starts, with the grid: the darts lie on this plane) and spin
   +-1 x the momentum-theory spin at the grid's fast descent (8 starts, always on the full
   model: steep dives lie near the plane,
   e.g. the reference seed's 8.75 m/s dive at theta = -85.6 deg, and their narrow basins move
   with the strip count).  0.4.0's grid reached a dart from 1 of its 96 starts at 21 strips,
   from none at 25 (the coarse model of a 101-strip seed), and the dive from none.

``solve(thorough=True)`` (``samara solve --thorough``) adds 1568 dense starts (descent x spin x
coning x pitch); it is the reference the default multistart's recall is measured against
(tests/test_root_finding.py, slow).

Acceptance of a root
--------------------
Newton is not held by IPOPT's box, so a converged point is first put in its canonical form
(:meth:`EquilibriumProblem.canonical`: coning within +-90 deg; a +z-face-down root becomes its mirror
twin on a reflection-symmetric model, else is outside the parametrisation), then must lie inside
the documented bounds above (:meth:`EquilibriumProblem.bounds_violation`; a root outside them is
kept in ``SolveResult.rejected`` with the bound it breaks, never reported), and must pass an
independent check: the DAE residual at the reported state recomputed from the model's ``ode`` and
``alg`` functions (:meth:`EquilibriumProblem.independent_residual`, <= ``CHECK_TOL``).  Roots are
merged when descent, spin, coning and pitch agree to 1e-5 relative.  The map cannot see roots that
lie inside one cell together with a second root (a fold); continuation (``samara continue``) is
the tool for those.


Why this module is long: the multistart, deflation, the dense search and the acceptance checks
all work on one scaled problem (its unknowns, scales, bounds and compiled Functions); a split is
planned once the performance work on it (issue 14) has landed.
"""

from __future__ import annotations

import dataclasses
import math
import time
from dataclasses import dataclass, field

import casadi as ca
import numpy as np

from dynamics.geometry import strips
from dynamics.induction import annulus_area, disc_geometry, induction_from_ct
from dynamics.layout import N_ATTITUDE_UNKNOWNS, U_W, n_up_of, unpack_unknowns  # noqa: F401
from dynamics.mass_properties import mass_properties
from dynamics.model import SamaraModel
from dynamics.momentum_theory import summary as mt_summary
from dynamics.parameters import ParamView
from dynamics.quantities import com_m, tip_point_b, tip_speed_m_s

from ._threads import single_threaded
from .classification import RANK, Classification, SeedClass, classify_state

CONING_STARTS_DEG = (5.0, 20.0, 40.0, 65.0)
PITCH_STARTS_DEG = (-15.0, 0.0, 15.0)
SPIN_SIGNS = (1.0, -1.0)
DESCENT_FACTORS = (1.0, 1.0, 1.0, 4.0)
V_MIN, V_MAX = 0.005, 60.0
#: documented bounds of a reported root (docs/commands.md): |coning| < 89 deg, |spin| <= 2000
#: rad/s, |w| <= 30 m/s, each body velocity component within V_MAX, |theta| <= 90 deg
ANGLE_MAX_DEG, SPIN_MAX, W_MAX = 89.0, 2000.0, 30.0
#: coarse attitude grid of the default multistart, 96 starts: descent (x the momentum-theory
#: descent) x spin (x the momentum-theory spin; 0.02 ~ no spin, the darts) x coning x pitch, by
#: batched Newton at the seed's own panel count up to GRID_PANELS strips (above: on the
#: attitude map's MAP_PANELS-strip model, each converged root carried to the full model by Newton)
GRID_DESCENT_FACTORS = (1.0, 4.0)
GRID_SPIN_FACTORS = (1.0, -1.0, 0.02)
GRID_CONING_DEG = (-30.0, 0.0, 30.0, 60.0)
GRID_PITCH_DEG = (-60.0, -20.0, 20.0, 60.0)
GRID_PANELS = 41
#: theta of the edge-on starts (:meth:`EquilibriumProblem.edge_on_starts`): the wing plane
#: vertical, where the darts lie (their mirror twins at +90 deg are the same states)
EDGE_ON_THETA_DEG = -90.0
#: spins of the spinning edge-on starts (x the momentum-theory spin), for the steep dives
EDGE_ON_SPIN_FACTORS = (1.0, -1.0)
#: the exhaustive search (``thorough=True``, ``samara solve --thorough``): descent x spin (in
#: units of the momentum-theory scales; 0.02 ~ no spin) x coning x pitch, every start deflated
DENSE_DESCENT_FACTORS = (0.5, 1.0, 2.0, 4.0)
DENSE_SPIN_FACTORS = (1.0, -1.0, 0.5, -0.5, 2.0, -2.0, 0.02)
DENSE_CONING_DEG = tuple(float(c) for c in range(-30, 81, 15))
DENSE_PITCH_DEG = tuple(float(t) for t in range(-60, 61, 20))
#: deflation operator M(u; r) = 1 / ||u - r||^p + sigma (Farrell, Birkisson & Funke 2015, SIAM
#: J. Sci. Comput. 37(4) A2026, eq. 2.4) per known root, in the scaled unknowns
DEFLATION_POWER, DEFLATION_SHIFT = 2.0, 1.0
#: spin (rad/s) below which a root with the wing plane vertical is tried for its reversed partner
IMAGE_SPIN = 1.0
#: new roots sought by deflation from one start before giving up on it
DEFLATION_ROUNDS = 3
#: independent check of a reported root: the DAE residual recomputed from ``model.ode`` and
#: ``model.alg`` (scaled by g, g/R, 1 m^2/s^2 as the solver's own); looser than the solver's
#: 1e-9 only by the rounding of the different evaluation path (quaternion, inertial frame)
CHECK_TOL = 1e-8
#: strips of the coarse model used for the attitude map (brackets only)
MAP_PANELS = 25


def _as_is(p):
    return p


@dataclass(frozen=True)
class Equilibrium:
    """One steady autorotation state (SI; angles in degrees only where named)."""

    v_b: np.ndarray
    omega_b: np.ndarray
    n_up_b: np.ndarray
    w: np.ndarray
    unknowns: np.ndarray  # scaled solver unknowns (for warm starts)
    descent_speed_m_s: float
    spin_rate_rad_s: float
    coning_angle_deg: float
    pitch_angle_deg: float
    disc_radius_m: float
    tip_speed_m_s: float
    tip_speed_ratio: float
    thrust_coefficient: float
    axial_induction: float
    bem_mean_axial_induction: float
    flow_state: str
    residual_norm: float
    horizontal_speed_m_s: float
    stability: object = None  # eqsolve.stability.StabilityResult
    classification: str = ""
    # for the classification (eqsolve.classification): the seed's span and the COM-to-tip distance
    span_m: float = math.nan
    tip_radius_m: float = math.nan
    classified: object = None  # eqsolve.classification.Classification (what decided the class)

    @property
    def spin_rate_rev_s(self) -> float:
        return self.spin_rate_rad_s / (2.0 * math.pi)

    @property
    def stable(self) -> bool:
        return bool(self.stability is not None and self.stability.stable)

    @property
    def axis_distance_m(self) -> float:
        """Distance from the COM to the spin axis, |v_h| / |Omega| (m; inf without spin)."""
        om = abs(self.spin_rate_rad_s)
        return self.horizontal_speed_m_s / om if om > 0 else math.inf

    def to_json(self) -> dict:
        d = {
            "classification": self.classification,
            "descent_speed_m_s": self.descent_speed_m_s,
            "spin_rate_rad_s": self.spin_rate_rad_s,
            "spin_rate_rev_s": self.spin_rate_rev_s,
            "coning_angle_deg": self.coning_angle_deg,
            "pitch_angle_deg": self.pitch_angle_deg,
            "tip_speed_m_s": self.tip_speed_m_s,
            "disc_radius_m": self.disc_radius_m,
            "tip_speed_ratio": self.tip_speed_ratio,
            "thrust_coefficient": self.thrust_coefficient,
            "axial_induction": self.axial_induction,
            "bem_mean_axial_induction": self.bem_mean_axial_induction,
            "flow_state": self.flow_state,
            "horizontal_speed_m_s": self.horizontal_speed_m_s,
            # a state that does not spin (a dart) has no spin axis: |v_h| / |Omega| with
            # |Omega| ~ 1e-20 rad/s would be a number without meaning
            "axis_distance_m": (self.axis_distance_m if math.isfinite(self.axis_distance_m)
                                and self.classification != "dart" else None),
            "stable": self.stable,
            "residual_norm": self.residual_norm,
            "v_b_m_s": self.v_b.tolist(),
            "omega_b_rad_s": self.omega_b.tolist(),
            "n_up_b": self.n_up_b.tolist(),
            "w_m_s": self.w.tolist(),
        }
        if self.classified is not None:
            d["classification_detail"] = self.classified.to_json()
        if self.stability is not None:
            d.update(self.stability.to_json())
        return d


@dataclass(frozen=True)
class SolveResult:
    success: bool
    equilibria: list
    status: str
    iterations: int
    wall_time_s: float
    starts: int
    failed_starts: int
    non_converged: list = field(default_factory=list)  # (status, scaled unknowns) of failures
    #: (reason, scaled unknowns) of converged roots not reported: outside the documented bounds,
    #: the +z face down on an asymmetric model, or failing the independent DAE check
    rejected: list = field(default_factory=list)
    search: str = "default"  # "default" or "thorough" (the dense start set)


class EquilibriumProblem:
    """The equilibrium equations of a :class:`SamaraModel` and the solvers on them."""

    def __init__(self, model: SamaraModel, ipopt_options: dict | None = None,
                 compile: bool = False):
        self.model = model
        seed = model.seed
        self.n = n = model.n
        M, com, _, _ = model.mass_numeric()
        self.R_d0 = seed.span - com[1]
        self.mt0 = mt_summary(seed.mass, self.R_d0, seed.planform.max_chord, seed.span,
                              seed.air_density, seed.gravity)
        # nominal scales: every unknown and residual of order one
        self.V_s = max(self.mt0["descent_speed_m_s"], 0.1)
        self.Om_s = max(self.mt0["tip_speed_m_s"] / self.R_d0, 1.0)
        self.W_s = 0.25 * self.V_s
        self.a_s = seed.gravity
        self.al_s = seed.gravity / seed.span
        u, p, s_h, r, descent = self._residual_graph(model)
        self._r = ca.Function("eq_residual_h", [u, p, s_h], [r])
        nlp = {"x": u, "p": ca.vertcat(p, s_h), "f": 0, "g": ca.vertcat(r, descent)}
        opts = {
            "ipopt.print_level": 0, "print_time": False, "ipopt.sb": "yes",
            "ipopt.tol": 1e-10, "ipopt.constr_viol_tol": 1e-10, "ipopt.max_iter": 80,
            "ipopt.nlp_scaling_method": "none", "error_on_fail": False,
            # square system: the step is fixed by the (exact) constraint Jacobian and the
            # Lagrangian Hessian acts only on its empty null space, so a quasi-Newton Hessian
            # loses nothing and saves building second derivatives
            "ipopt.hessian_approximation": "limited-memory",
        }
        if ipopt_options:
            opts.update(ipopt_options)
        # IPOPT is built on first use (:attr:`solver`): the multistart tries Newton first and a
        # cold ``samara solve`` often never calls IPOPT, whose build took ~1 s of it at 101
        # panels beyond the constraint Jacobian Newton needs anyway.  That Jacobian is the same
        # SX Function nlpsol forms (``nlp_jac_g``: the same AD, bit-identical values)
        self._solver = None
        self._solver_spec = (nlp, opts, None)  # (SX NLP, options, compact functions)
        # the SX constraint Jacobian (0.7 s of AD at 101 panels) is built on first use: with
        # compile=True and a compact graph Newton uses the compiled chain-rule Jacobian instead
        self._jac_g_fn = None
        self._jac_g_sym = (u, nlp["p"], nlp["g"])
        #: with compile=True and a compact graph: (u, pg, s) -> d r / d u, (6 + N) x (6 + N)
        self._jac_u = None
        self._p_of = _as_is  # the residual's parameter input of p (pg on the compact graph)
        if compile:
            # generated C, compiled once and cached on disk (dynamics.model.compile_function):
            # the Newton steps of warm starts and continuation then run at compiled speed.  The
            # compact residual (the mapped strip kernel, chain-rule Jacobian) compiles in seconds
            # at any panel count; the inlined SX one (the fallback: a wind varying along the
            # path has no compact graph) takes minutes at 101 panels.
            from dynamics.model import compile_function

            compact = self._compact_residual_functions()
            if compact is not None:
                self._r = compile_function(compact[0])
                self._jac_u = compile_function(compact[1])
                # both take pg = [p; geometry(p)] (SamaraModel.extended_params): the
                # parameter-only geometry once per parameter value, not per Newton step
                self._p_of = model.extended_params
                # IPOPT on the same compiled functions, built once (the parameters are an NLP
                # parameter): see _compiled_nlp
                self._solver_spec = (None, opts, compact)
                # the stability Jacobian of this model on the compiled compact graph too
                from .stability import compile_reduced_jacobian

                compile_reduced_jacobian(model)
            else:
                self._r = compile_function(self._r)
                self._jac_g = compile_function(self._jac_g)
        # the residual and Jacobian on NumPy arrays without DM conversions (the same values):
        # on the compiled path the conversions were ~2/3 of a warm Newton solve
        from dynamics.model import NumpyCall

        self._r_np = NumpyCall(self._r)
        self._jac_np = NumpyCall(self._jac_u if self._jac_u is not None else self._jac_g)
        self.lbx = np.concatenate([[-V_MAX / self.V_s] * 3, [-2000.0 / self.Om_s],
                                   [-math.radians(89)] * 2, [-30.0 / self.W_s] * n])
        self.ubx = -self.lbx
        self.lbg = np.concatenate([np.zeros(6 + n), [V_MIN]])
        self.ubg = np.concatenate([np.zeros(6 + n), [V_MAX]])
        self._build_inner()

    def _residual_graph(self, model):
        """The scaled residual of ``model`` at homotopy level s (symbols u, p, s; r; descent)."""
        u = ca.SX.sym("u", N_ATTITUDE_UNKNOWNS + model.n)
        s_h = ca.SX.sym("s")
        p = model.sym_p
        v, Om, beta, theta, w, nup = unpack_unknowns(u, self.V_s, self.Om_s, self.W_s)
        vdot, wdot, res = model.core(v, v, Om * nup, nup, w, p)
        # the homotopy term has the sign of d(res)/dw (< 0) so that no turning point is created
        r = ca.vertcat(vdot / self.a_s, wdot / self.al_s, s_h * res - (1 - s_h) * u[U_W])
        return u, p, s_h, r, -ca.dot(v, nup)

    @property
    def _jac_g(self):
        """(u, [p; s]) -> (g, d g / d u) of the SX NLP (``nlp_jac_g``), built on first use."""
        if self._jac_g_fn is None:
            u, ps, g = self._jac_g_sym
            self._jac_g_fn = ca.Function("nlp_jac_g", [u, ps], [g, ca.jacobian(g, u)],
                                         ["x", "p"], ["g", "jac_g_x"])
        return self._jac_g_fn

    @_jac_g.setter
    def _jac_g(self, f):
        self._jac_g_fn = f

    def _compact_residual_functions(self, model: SamaraModel | None = None):
        """The scaled residual (u, p, s) -> r and its Jacobian d r / d u as MX Functions over the
        model's compact graph (:meth:`SamaraModel.compact_functions`), or None without one.
        ``model`` (default this problem's) may be another panel count of the same seed, with this
        problem's scales (the attitude map's coarse model); the scales do not depend on it.

        The parameter input is ``pg`` (:meth:`SamaraModel.extended_params`): the parameters
        and the parameter-only geometry, computed once per parameter value.
        The unknowns map to a DAE state x(u) (position 0, a quaternion whose upward vertical is
        n_up(beta, theta), v, omega = Omega n_up) and z = w; the DAE's accelerations and BEM
        residuals at that state are ``core``'s (the DAE calls the same core with n_up from the
        quaternion), and the Jacobian is the DAE's compact one times d(x, z)/du.  The
        equilibrium is taken in the air frame (``core(v, v, ...)``), so the wind parameters are
        set to zero inside."""
        mdl = self.model if model is None else model
        c = mdl.compact_functions()
        if c is None:
            return None
        n = mdl.n
        u_s = ca.SX.sym("u", N_ATTITUDE_UNKNOWNS + n)
        v, Om, _, _, _, nup = unpack_unknowns(u_s, self.V_s, self.Om_s, self.W_s)
        # R n_up = e_z for R of q = (1 + n_z, n x e_z) (not unit; quat_to_rotation normalises)
        q = ca.vertcat(1 + nup[2], nup[1], -nup[0], 0)
        x_s = ca.vertcat(0, 0, 0, q, v, Om * nup)
        X = ca.Function("eq_state_of_u", [u_s], [x_s, ca.jacobian(x_s, u_s)])
        u = ca.MX.sym("u", N_ATTITUDE_UNKNOWNS + n)
        p = ca.MX.sym("pg", mdl.geometry_function().size1_out(0))
        s_h = ca.MX.sym("s")
        p_air = mdl.air_frame_params(p)
        x, dx_du = X(u)
        xdot, res = c["dae_g"](x, u[U_W] * self.W_s, p_air)
        J = c["jac_g"](x, u[U_W] * self.W_s, p_air)
        sc = ca.DM(np.r_[[1.0 / self.a_s] * 3, [1.0 / self.al_s] * 3])
        r = ca.vertcat(xdot[7:13] * sc, s_h * res - (1 - s_h) * u[U_W])
        # d(x, z)/du: x depends on the six attitude unknowns only, z = W_s w; so the chain
        # rule is one small product (6 + N) x 13 times 13 x 6 and a scaled copy of the z block
        # (the same products as the full (6 + N) x (13 + N) times (13 + N) x (6 + N) one, not
        # its sparse traversal of every column: ~1/3 of this Jacobian's cost at 101 panels)
        nx = x.size1()
        Jr = ca.horzcat(ca.mtimes(J[7:, 0:nx], dx_du[:, 0:N_ATTITUDE_UNKNOWNS]),
                        J[7:, nx:] * self.W_s)
        eye_w = ca.horzcat(ca.MX(n, N_ATTITUDE_UNKNOWNS), ca.MX.eye(n))
        Jr = ca.vertcat(Jr[0:6, :] * ca.repmat(sc, 1, N_ATTITUDE_UNKNOWNS + n),
                        s_h * Jr[6:, :] - (1 - s_h) * eye_w)
        return (ca.Function("eq_residual_c", [u, p, s_h], [r]),
                ca.Function("eq_residual_jac_c", [u, p, s_h], [Jr]))

    @property
    def solver(self):
        """The IPOPT ``nlpsol`` of the equilibrium problem, built on first use."""
        if self._solver is None:
            nlp, opts, compact = self._solver_spec
            self._solver = (ca.nlpsol("equilibrium", "ipopt", nlp, opts) if compact is None
                            else self._compiled_nlp(opts, *compact))
        return self._solver

    def _compiled_nlp(self, opts, f_r, f_j):
        """The IPOPT feasibility problem over the compiled compact residual (``compile=True``;
        ``f_r``, ``f_j`` of :meth:`_compact_residual_functions`): x = u, NLP parameter [pg; s],
        g = (r(u, pg, s), descent(u)).  Its constraint Jacobian is the compiled chain-rule one
        (``jac_g`` given to ``nlpsol``) and its Lagrangian Hessian the structural zero: the
        objective is zero and the system is square (with the descent bound's slack), so the
        Newton step is fixed by the constraint Jacobian alone and any Hessian acts on an empty
        null space (the SX problem's limited-memory Hessian does the same work slower: IPOPT's
        low-rank update costs extra back-solves every iteration).  IPOPT's other options are
        the SX problem's.

        ``nlpsol`` also forms the gradient of the Lagrangian (for multipliers this class never
        asks for), which needs derivatives of the residual: the residual in the NLP's graph is
        compiled with its Jacobian (d/du the chain-rule one, d/ds exact, d/dpg NaN: never
        evaluated here, and NaN rather than a silently wrong number if it ever were)."""
        m = N_ATTITUDE_UNKNOWNS + self.n
        npg = self.model.geometry_function().size1_out(0)
        from dynamics.model import compile_function

        u, pg, s_h = ca.MX.sym("u", m), ca.MX.sym("pg", npg), ca.MX.sym("s")
        out = ca.MX.sym("out_r", m)
        r1 = f_r(u, pg, 1.0)
        # r = (NE, s res - (1 - s) w): d r / d s = (0, res + w), res = r at s = 1
        dr_ds = ca.vertcat(ca.MX(N_ATTITUDE_UNKNOWNS, 1), r1[N_ATTITUDE_UNKNOWNS:]
                           + u[N_ATTITUDE_UNKNOWNS:])
        r_nlp = ca.Function("eq_residual_nlp", [u, pg, s_h], [f_r(u, pg, s_h)])
        jac_r = ca.Function("jac_eq_residual_nlp", [u, pg, s_h, out],
                            [f_j(u, pg, s_h), ca.MX(ca.DM.nan(m, npg)), dr_ds],
                            ["i0", "i1", "i2", "out_o0"], ["jac_o0_i0", "jac_o0_i1", "jac_o0_i2"])
        r_nlp = compile_function(r_nlp, jacobian=jac_r)
        u = ca.MX.sym("x", m)
        ps = ca.MX.sym("p", npg + 1)
        pg, s_h = ps[:npg], ps[npg]
        v, _, _, _, _, nup = unpack_unknowns(u, self.V_s, self.Om_s, self.W_s)
        descent = -ca.dot(v, nup)
        g = ca.vertcat(r_nlp(u, pg, s_h), descent)
        jac_g = ca.Function("nlp_jac_g", [u, ps],
                            [g, ca.vertcat(self._jac_u(u, pg, s_h), ca.jacobian(descent, u))],
                            ["x", "p"], ["g", "jac_g_x"])
        lam_f, lam_g = ca.MX.sym("lam_f"), ca.MX.sym("lam_g", m + 1)
        hess = ca.Function("nlp_hess_l", [u, ps, lam_f, lam_g], [ca.MX(m, m)],
                           ["x", "p", "lam_f", "lam_g"], ["triu_hess_gamma_x_x"])
        o = dict(opts, jac_g=jac_g, hess_lag=hess, calc_lam_p=False)
        o["ipopt.hessian_approximation"] = "exact"
        # MUMPS's own scaling of the KKT matrix is redundant for these equations (unknowns and
        # residuals are scaled to order one, module doc) and took ~30 % of a warm solve
        # (benchmarks/bench_equilibrium.py --compile); the iterates agree to rounding
        for k in ("ipopt.mumps_scaling", "ipopt.mumps_permuting_scaling"):
            o.setdefault(k, 0)
        return ca.nlpsol("equilibrium_c", "ipopt", {"x": u, "p": ps, "f": 0, "g": g}, o)

    def _nlp_p(self, p):
        """The NLP parameter vector at s = 1 for the parameters ``p``."""
        return np.concatenate([self._p_of(np.asarray(p, float)), [1.0]])

    @staticmethod
    def resample(u, n_to: int) -> np.ndarray:
        """Scaled unknowns ``u`` with the induced velocities interpolated (linearly, over the
        strips' mid-span fractions) onto ``n_to`` strips."""
        u = np.asarray(u, float)
        n_from = u.size - 6
        if n_from == n_to:
            return u.copy()
        y_from = (np.arange(n_from) + 0.5) / n_from
        y_to = (np.arange(n_to) + 0.5) / n_to
        return np.concatenate([u[:6], np.interp(y_to, y_from, u[6:])])

    # -- residuals -------------------------------------------------------------------------------
    def residual(self, u, p=None, s=1.0) -> np.ndarray:
        p = self.model.p0 if p is None else p
        return self._r_np(u, self._p_of(p), s)[0]

    def jacobian(self, u, p=None, s=1.0) -> np.ndarray:
        p = self.model.p0 if p is None else p
        if self._jac_u is not None:
            return self._jac_np(u, self._p_of(p), s)[0]
        _, J = self._jac_np(u, np.concatenate([np.asarray(p, float), [s]]))
        return J[: 6 + self.n, :]

    def _lin_solve(self, J, r):
        """Solve J du = -r using the structure of the equations: the induction block is diagonal
        (strip k's momentum balance involves only w_k), so a 6x6 Schur complement suffices.
        Falls back to a dense solve if a physics term ever couples the strips."""
        D = J.diagonal()[6:]
        # with every D_k != 0, the block is diagonal iff it has exactly n non-zeros (one pass,
        # no n x n temporaries)
        if np.all(D != 0) and np.count_nonzero(J[6:, 6:]) == D.size:
            A, B, C = J[:6, :6], J[:6, 6:], J[6:, :6]
            Dinv = 1.0 / D
            S = A - B @ (Dinv[:, None] * C)
            x1 = np.linalg.solve(S, -r[:6] + B @ (Dinv * r[6:]))
            x2 = Dinv * (-r[6:] - C @ x1)
            return np.concatenate([x1, x2])
        return np.linalg.solve(J, -r)

    def residual_norm(self, u, p=None) -> float:
        return float(np.max(np.abs(self.residual(u, p))))

    # -- starts ---------------------------------------------------------------------------------
    def guess(self, descent, spin, coning_deg, pitch_deg, w=None) -> np.ndarray:
        beta, theta = math.radians(coning_deg), math.radians(pitch_deg)
        nup = np.array(n_up_of(beta, theta))
        v = -descent * nup
        wv = np.full(self.n, 0.25 * descent if w is None else w)
        return np.concatenate([v / self.V_s, [spin / self.Om_s, beta, theta], wv / self.W_s])

    def momentum_starts(self) -> list:
        return [self.guess(fac * self.V_s, self.Om_s, cone, 0.0)
                for cone, fac in zip(CONING_STARTS_DEG, DESCENT_FACTORS)]

    # -- the inner system at s = 0 (no induction), fixed attitude ---------------------------------
    def _build_inner(self):
        self._inner_f = self._inner_function(self.model)
        if self.n > MAP_PANELS:
            # the map only brackets roots 10 deg apart: a coarse strip model does that as well
            # and four times faster; the brackets are refined on the full model
            coarse = SamaraModel(dataclasses.replace(self.model.seed, panels=MAP_PANELS),
                                 self.model.physics)
            self._map_model = coarse
            self._map_f = self._inner_function(coarse)
        else:
            self._map_model, self._map_f = self.model, self._inner_f

    def _map_function(self):
        """The attitude map's inner Function; with compile=True (a compact graph) generated C,
        compiled on first use once per model structure (disk cache), as the map makes ~1,600
        calls in a cold solve; the parameters stay an input."""
        if self._jac_u is not None and not getattr(self, "_map_f_compiled", False):
            from dynamics.model import compile_function

            self._map_f = compile_function(self._map_f)  # itself without a C compiler
            self._map_f_compiled = True
        return self._map_f

    def _inner_function(self, model):
        y = ca.SX.sym("y", 4)
        bt = ca.SX.sym("bt", 2)
        p = model.sym_p
        v = y[0:3] * self.V_s
        Om = y[3] * self.Om_s
        b, t = bt[0], bt[1]
        nup = ca.vertcat(*n_up_of(b, t))
        vd, wd, _ = model.core(v, v, Om * nup, nup, ca.DM.zeros(model.n), p)
        e_b = ca.vertcat(ca.sin(t) * ca.sin(b), ca.cos(b), -ca.cos(t) * ca.sin(b))
        e_t = ca.vertcat(-ca.cos(t), 0, -ca.sin(t))
        r = ca.vertcat(vd / self.a_s, ca.dot(wd, nup) / self.al_s)
        att = ca.vertcat(ca.dot(wd, e_b), ca.dot(wd, e_t)) / self.al_s
        return ca.Function("inner", [y, bt, p], [r, ca.jacobian(r, y), att, -ca.dot(v, nup)])

    def _inner_fixed(self, fun, p, K):
        """The inner Function ``fun`` (y, bt, p) at the parameters ``p`` as numbers, (y, bt) ->
        the same outputs, mapped over K columns.  An SX graph evaluated with p as constants
        folds the parameter-only work away (as :meth:`_batch_functions`; equal to rounding: the
        map's brackets agree to 1e-14), a compiled one gets p as a constant input; either way no
        parameter matrix is passed per call.  Built once per p (the last one kept) and per K."""
        key = np.asarray(p, float).tobytes()
        cache = self.__dict__.setdefault("_inner_cache", {})
        got = cache.get(fun.name() + str(id(fun)))
        if got is None or got[0] != key:
            # an SX Function is folded; a compiled one is called with p as a constant input
            sym = ca.SX if fun.is_a("SXFunction") else ca.MX
            y, bt = sym.sym("y", 4), sym.sym("bt", 2)
            out = fun(y, bt, ca.DM(np.asarray(p, float)))
            got = (key, ca.Function(fun.name() + "_p", [y, bt], list(out)), {})
            cache[fun.name() + str(id(fun))] = got
        _, f1, maps = got
        if K not in maps:
            maps[K] = f1.map(K) if K > 1 else f1
        return maps[K]

    def _inner_newton(self, Y, BT, p, iters=40, fun=None):
        """Batched damped Newton on the inner system: Y (4, K) starts, BT (2, K) attitudes."""
        K = Y.shape[1]
        f = self._inner_fixed(self._inner_f if fun is None else fun, p, K)
        Y = Y.copy()
        active = np.ones(K, bool)
        for _ in range(iters):
            R, J, _, _ = (np.array(o) for o in f(Y, BT))
            res = np.max(np.abs(R), axis=0)
            # converged points stay put; hopeless ones (diverged) are dropped early
            active &= ~(res < 1e-11) & np.all(np.abs(Y) < 1e3, axis=0)
            if not np.any(active):
                break
            J = J.reshape(4, K, 4).transpose(1, 0, 2)
            try:
                step = np.linalg.solve(J, -R.T[:, :, None])[:, :, 0].T
            except np.linalg.LinAlgError:
                step = np.zeros_like(Y)
                for k in range(K):
                    try:
                        step[:, k] = np.linalg.solve(J[k], -R[:, k])
                    except np.linalg.LinAlgError:
                        step[:, k] = np.nan
            nrm = np.linalg.norm(step, axis=0)
            step *= np.minimum(1.0, 0.5 / np.maximum(nrm, 1e-300))
            Y = Y + np.where(active, np.nan_to_num(step, nan=0.0), 0.0)
        R, _, A, V = (np.array(o) for o in f(Y, BT))
        ok = np.all(np.abs(R) < 1e-9, axis=0) & np.all(np.isfinite(Y), axis=0) & (
            V.ravel() > V_MIN)
        return Y, A, ok

    def attitude_map(self, p=None, spin_sign=1.0, coning_deg=None, pitch_deg=None):
        """Inner solves (s = 0) on the attitude grid: (coning, pitch, Y, A, ok) arrays."""
        p = self.model.p0 if p is None else np.asarray(p, float)
        p_map = p  # the coarse model has the same parameters (the panel count is structure)
        cones = np.arange(-30.0, 81.0, 10.0) if coning_deg is None else np.asarray(coning_deg)
        pitches = np.arange(-60.0, 61.0, 10.0) if pitch_deg is None else np.asarray(pitch_deg)
        CC, PP = np.meshgrid(np.radians(cones), np.radians(pitches), indexing="ij")
        nc, npch = CC.shape
        Y = np.full((4, nc, npch), np.nan)
        A = np.full((2, nc, npch), np.nan)
        ok = np.zeros((nc, npch), bool)

        def cold(bt, fv, fo):
            nu = np.array(n_up_of(bt[0], bt[1]))
            return np.vstack([-fv * nu, np.full(bt.shape[1], spin_sign * fo)])

        # march along the pitch axis, all coning rows at once: each column starts from its
        # neighbour's solution (warm start), cold momentum-like guesses only where that fails
        order = list(range(npch // 2, npch)) + list(range(npch // 2 - 1, -1, -1))
        for jj, j in enumerate(order):
            bt = np.vstack([CC[:, j], PP[:, j]])
            prev = None if jj == 0 else (order[jj - 1] if j != npch // 2 - 1 else npch // 2)
            todo = np.ones(nc, bool)
            guesses = []
            if prev is not None:
                guesses.append(("warm", Y[:, :, prev], ok[:, prev]))
            for fv, fo in ((1.0, 1.0), (3.0, 2.0)):
                guesses.append(("cold", cold(bt, fv, fo), np.ones(nc, bool)))
            for kind, Y0, usable in guesses:
                sel = todo & usable
                if not np.any(sel):
                    continue
                Yk, Ak, okk = self._inner_newton(Y0[:, sel], bt[:, sel], p_map,
                                                 iters=12 if kind == "warm" else 25,
                                                 fun=self._map_function())
                okk &= spin_sign * Yk[3] > 0
                idx = np.flatnonzero(sel)[okk]
                Y[:, idx, j], A[:, idx, j] = Yk[:, okk], Ak[:, okk]
                ok[idx, j] = True
                todo[idx] = False
                if not np.any(todo):
                    break
        return cones, pitches, Y.transpose(1, 2, 0), A.transpose(1, 2, 0), ok


    def map_roots(self, p=None) -> list:
        """Roots at s = 0 bracketed by the attitude map, as scaled full unknowns (w = 0)."""
        p = self.model.p0 if p is None else np.asarray(p, float)
        out = []
        for sgn in SPIN_SIGNS:
            cones, pitches, Y, A, ok = self.attitude_map(p, sgn)
            for i in range(len(cones) - 1):
                for j in range(len(pitches) - 1):
                    idx = [(i, j), (i + 1, j), (i, j + 1), (i + 1, j + 1)]
                    if not all(ok[k] for k in idx):
                        continue
                    spins = np.array([Y[k][3] for k in idx])
                    desc = np.array([np.linalg.norm(Y[k][0:3]) for k in idx])
                    if spins.max() > 3.0 * spins.min() or desc.max() > 3.0 * desc.min():
                        continue  # corners on different branches of the inner system
                    a = np.array([A[k] for k in idx])
                    if (a[:, 0].min() < 0 < a[:, 0].max()) and (a[:, 1].min() < 0 < a[:, 1].max()):
                        best = min(idx, key=lambda k: np.linalg.norm(A[k]))
                        b, t = math.radians(cones[best[0]]), math.radians(pitches[best[1]])
                        u = self.refine_attitude(b, t, Y[best], p)
                        if u is not None and not any(np.allclose(u[:6], o[:6], atol=1e-6)
                                                     for o in out):
                            out.append(u)
        return out

    def refine_attitude(self, beta, theta, y, p=None, max_iter=40):
        """Damped 2-D Newton on the attitude residual A(beta, theta) = 0 (s = 0), the inner system
        re-solved at each trial attitude; returns full scaled unknowns (w = 0) or None."""
        p = self.model.p0 if p is None else np.asarray(p, float)

        def inner(bt, y0):
            Y, A, ok = self._inner_newton(np.asarray(y0, float)[:, None], bt[:, None], p)
            if not ok[0]:
                return None, None
            return Y[:, 0], np.array(A).ravel()

        bt = np.array([beta, theta], float)
        y, a = inner(bt, y)
        if y is None:
            return None
        h = 1e-7
        for _ in range(max_iter):
            if np.max(np.abs(a)) < 1e-11:
                break
            J = np.zeros((2, 2))
            for k in range(2):
                e = np.zeros(2)
                e[k] = h
                yk, ak = inner(bt + e, y)
                if yk is None:
                    return None
                J[:, k] = (ak - a) / h
            try:
                step = np.linalg.solve(J, -a)
            except np.linalg.LinAlgError:
                return None
            step *= min(1.0, 0.15 / max(np.linalg.norm(step), 1e-300))  # <= ~9 deg a step
            lam = 1.0
            while lam > 1e-3:
                y_new, a_new = inner(bt + lam * step, y)
                if y_new is not None and np.linalg.norm(a_new) < np.linalg.norm(a):
                    break
                lam *= 0.5
            else:
                return None
            bt, y, a = bt + lam * step, y_new, a_new
        if np.max(np.abs(a)) > 1e-7:
            return None
        return np.concatenate([y[0:3], [y[3], bt[0], bt[1]], np.zeros(self.n)])

    # -- Newton and homotopy ----------------------------------------------------------------------
    @single_threaded
    def newton(self, u, p=None, s=1.0, max_iter=30, tol=1e-12):
        """Damped Newton on the full system at homotopy level s; returns (u, residual max-norm)."""
        p = self.model.p0 if p is None else np.asarray(p, float)
        u = np.array(u, float)
        r = self.residual(u, p, s)
        rn = float(np.linalg.norm(r))
        for _ in range(max_iter):
            if np.max(np.abs(r)) <= tol:
                break
            try:
                du = self._lin_solve(self.jacobian(u, p, s), r)
            except np.linalg.LinAlgError:
                break
            if not np.all(np.isfinite(du)):
                break
            lam = 1.0
            while lam > 1e-4:
                u_new = u + lam * du
                r_new = self.residual(u_new, p, s)
                rn_new = float(np.linalg.norm(r_new))
                if np.isfinite(rn_new) and rn_new < rn:
                    break
                lam *= 0.5
            else:
                break
            u, r, rn = u_new, r_new, rn_new
        return u, float(np.max(np.abs(r)))

    def _batch_functions(self, p, K, coarse=False):
        """Residual and (residual, Jacobian) at s = 1 for the parameters ``p``, mapped over K
        columns.  Built on first use for one ``p`` at a time, with ``p`` substituted as numbers:
        SX constant folding removes some 3/4 of the instructions, and the K evaluations run in
        CasADi's virtual machine without Python in the loop."""
        key = (np.asarray(p, float).tobytes(), coarse)
        if not hasattr(self, "_batch"):
            self._batch = {}
        compiled = self._compiled_residual(coarse) if self._jac_u is not None else None
        if key not in self._batch and compiled is not None:
            # compile=True: the compiled compact residual and chain-rule Jacobian at pg(p),
            # mapped (the K calls run in C); no SX graph to build or differentiate
            model, f_r, f_j = compiled
            u = ca.MX.sym("u", N_ATTITUDE_UNKNOWNS + model.n)
            pg = ca.DM(model.extended_params(np.asarray(p, float)))
            r, J = f_r(u, pg, 1.0), f_j(u, pg, 1.0)
            self._batch = {k: v for k, v in self._batch.items() if k[1] != coarse}
            # the induction block's structure is checked on the values (_batch_solve); the
            # Jacobian Function's residual output is never read (newton_batch takes the
            # residuals from its line search): a placeholder, not a second residual evaluation
            self._batch[key] = (ca.Function("eq_residual_1c", [u], [r]),
                                ca.Function("eq_residual_jac_1c", [u], [ca.MX(1, 1), J]),
                                None, {})
        if key not in self._batch:
            model = self._map_model if coarse else self.model
            u, ps, s_h, r, _ = self._residual_graph(model)
            r = ca.substitute(r, ca.vertcat(ps, s_h), ca.DM(np.r_[np.asarray(p, float), 1.0]))
            J = ca.jacobian(r, u)
            sp = J.sparsity()
            # strip k's momentum balance involves only w_k: the induction block is diagonal
            diag = all(i == j for i, j in zip(*sp.get_triplet()) if i >= 6 and j >= 6)
            self._batch = {k: v for k, v in self._batch.items() if k[1] != coarse}  # one p each
            self._batch[key] = (ca.Function("eq_residual_1", [u], [r]),
                                ca.Function("eq_residual_jac_1", [u], [r, J]), diag, {})
        f_r, f_rj, self._diag_w, maps = self._batch[key]
        if K not in maps:
            maps[K] = (f_r.map(K), f_rj.map(K))
        return maps[K]

    def _compiled_residual(self, coarse=False):
        """(model, residual, Jacobian) compiled on the compact graph (compile=True) for the
        full model (:attr:`_r`, :attr:`_jac_u`) or the attitude map's coarse one (compiled on
        first use, disk-cached like the full one), or None (no compact graph)."""
        if not coarse or self._map_model is self.model:
            return self.model, self._r, self._jac_u
        if not hasattr(self, "_coarse_compiled"):
            from dynamics.model import compile_function

            mdl = self._map_model
            # the same scaled residual on the coarse model: the scales are the seed's (the
            # panel count does not enter them)
            c = self._compact_residual_functions(mdl)
            self._coarse_compiled = (None if c is None else
                                     (mdl, compile_function(c[0]), compile_function(c[1])))
        return self._coarse_compiled

    def _batch_solve(self, J, R):
        """Newton steps -J_k^-1 r_k for a batch: J (K, m, m), R (K, m); by the 6 x 6 Schur
        complement of the diagonal induction block (as :meth:`_lin_solve`), NaN where singular."""
        K, m = R.shape
        out = np.full((K, m), np.nan)
        diag_w = self._diag_w
        if diag_w is None:  # structure not known from the graph: look at the values (a
            # start whose Jacobian is not finite is dropped below whichever the solve)
            Dm = np.nan_to_num(J[:, 6:, 6:], nan=0.0, posinf=0.0, neginf=0.0)
            diag_w = not np.any(Dm * (1.0 - np.eye(m - 6))[None])
        with np.errstate(all="ignore"):
            if diag_w and m > 6:
                D = np.einsum("kii->ki", J[:, 6:, 6:])
                ok = np.all(D != 0, axis=1)
                Dinv = 1.0 / np.where(D != 0, D, 1.0)
                A, B, C = J[:, :6, :6], J[:, :6, 6:], J[:, 6:, :6]
                S = A - np.einsum("kij,kj,kjl->kil", B, Dinv, C)
                rhs = -R[:, :6] + np.einsum("kij,kj->ki", B, Dinv * R[:, 6:])
            else:
                ok, S, rhs = np.ones(K, bool), J, -R
            ok &= np.all(np.isfinite(S), axis=(1, 2)) & np.all(np.isfinite(rhs), axis=1)
            ok &= np.abs(np.linalg.det(np.where(ok[:, None, None], S, np.eye(S.shape[1])))) > 0
            if not np.any(ok):
                return out
            x1 = np.linalg.solve(S[ok], rhs[ok][:, :, None])[:, :, 0]
            if diag_w and m > 6:
                x2 = Dinv[ok] * (-R[ok, 6:] - np.einsum("kij,kj->ki", C[ok], x1))
                out[ok] = np.concatenate([x1, x2], axis=1)
            else:
                out[ok] = x1
        return out

    @single_threaded
    def newton_batch(self, U0, p=None, max_iter=30, tol=1e-13, chunk=256, coarse=False):
        """Damped Newton (s = 1) from many starts at once: ``U0`` (K, 6 + N) scaled unknowns.
        The same iteration as :meth:`newton` (step, backtracking on ||r||, halved at most 10
        times), with the residuals and Jacobians of all active starts evaluated in one mapped
        call.  A start is dropped when its line search fails or it runs off (|u| > 1e3).
        Returns (U, max-norm of r) for every start."""
        p = self.model.p0 if p is None else np.asarray(p, float)
        U0 = np.atleast_2d(np.asarray(U0, float))
        if U0.shape[0] > chunk:
            parts = [self.newton_batch(U0[i:i + chunk], p, max_iter, tol, chunk, coarse)
                     for i in range(0, U0.shape[0], chunk)]
            return np.vstack([a for a, _ in parts]), np.concatenate([b for _, b in parts])
        K, m = U0.shape

        def res(U):
            # only the rows still searching are evaluated (padded to a power of two, so that
            # a handful of mapped functions serve every subset)
            out = np.full_like(U, np.nan)
            rows = np.flatnonzero(np.all(np.isfinite(U), axis=1))
            if rows.size == 0:
                return out
            k2 = 1 << int(rows.size - 1).bit_length()
            f2 = self._batch_functions(p, k2, coarse)[0]
            X = np.vstack([U[rows], np.repeat(U[rows[:1]], k2 - rows.size, axis=0)])
            with np.errstate(all="ignore"):
                out[rows] = np.array(f2(X.T)).T[: rows.size]
            return out

        U = U0.copy()
        R = res(U)
        rn = np.linalg.norm(R, axis=1)
        active = np.isfinite(rn)
        for _ in range(max_iter):
            active &= ~(np.max(np.abs(R), axis=1) <= tol)
            if not np.any(active):
                break
            idx = np.flatnonzero(active)
            k2 = 1 << int(idx.size - 1).bit_length()
            f2 = self._batch_functions(p, k2, coarse)[1]
            X = np.vstack([U[idx], np.repeat(U[idx[:1]], k2 - idx.size, axis=0)])
            with np.errstate(all="ignore"):
                _, Jk = f2(X.T)
            J = np.array(Jk).reshape(m, k2, m).transpose(1, 0, 2)[: idx.size]
            dU = np.zeros_like(U)
            dU[idx] = self._batch_solve(J, R[idx])
            active &= np.all(np.isfinite(dU), axis=1)
            lam = np.where(active, 1.0, 0.0)
            todo = active.copy()
            U_new, R_new, rn_new = U.copy(), R.copy(), rn.copy()
            for _ls in range(11):
                if not np.any(todo):
                    break
                trial = np.where(todo[:, None], U + lam[:, None] * dU, np.nan)
                Rt = res(trial)
                nt = np.linalg.norm(Rt, axis=1)
                good = todo & np.isfinite(nt) & (nt < rn)
                U_new[good], R_new[good], rn_new[good] = trial[good], Rt[good], nt[good]
                todo &= ~good
                lam = np.where(todo, 0.5 * lam, lam)
            active &= ~todo  # line search failed: this start is done
            U, R, rn = U_new, R_new, rn_new
            active &= np.max(np.abs(U), axis=1) < 1e3
        return U, np.max(np.abs(R), axis=1)

    def homotopy(self, u, p=None, ds0=0.25):
        """Carry a root from s = 0 to s = 1 with Newton corrector steps (step halved on failure)."""
        p = self.model.p0 if p is None else np.asarray(p, float)
        s, ds = 0.0, ds0
        while s < 1.0:
            s_new = min(1.0, s + ds)
            # predictor: secant-free, w from the induction equation's linear part
            u_new, rn = self.newton(u, p, s_new, max_iter=25, tol=1e-10)
            if rn <= 1e-10 and np.all(np.abs(u_new) < self.ubx):
                u, s = u_new, s_new
                ds = min(0.5, ds * 1.5)
            else:
                ds *= 0.5
                if ds < 1e-3:
                    return None
        return u

    # -- solving ----------------------------------------------------------------------------------
    @single_threaded
    def solve_from(self, u0, p=None, polish=True):
        """One IPOPT solve (s = 1) from scaled unknowns ``u0``: (ok, u, status, iterations)."""
        p = self.model.p0 if p is None else np.asarray(p, float)
        sol = self.solver(x0=u0, p=self._nlp_p(p), lbx=self.lbx, ubx=self.ubx,
                          lbg=self.lbg, ubg=self.ubg)
        st = self.solver.stats()
        u = np.array(sol["x"]).ravel()
        status = st.get("return_status", "unknown")
        it = int(st.get("iter_count", 0))
        ok = bool(st.get("success", False))
        if polish and np.all(np.isfinite(u)):
            u, rn = self.newton(u, p, 1.0, max_iter=6, tol=1e-13)
            if not ok and rn <= 1e-9:
                ok, status = True, status + " (then Newton-polished to convergence)"
        return ok, u, status, it

    @single_threaded
    def solve_warm(self, u0, p=None, tol=1e-10):
        """Newton from a nearby root (the continuation case); (ok, u, residual)."""
        u, rn = self.newton(u0, p, 1.0, max_iter=30, tol=min(tol, 1e-12))
        return rn <= tol, u, rn

    def unpack(self, u):
        return unpack_unknowns(np.asarray(u, float), self.V_s, self.Om_s, self.W_s)

    def describe(self, u, p=None) -> Equilibrium:
        """Physical quantities of a converged root (numeric, from the same pure functions)."""
        p = self.model.p0 if p is None else np.asarray(p, float)
        v, Om, beta, theta, w, nup = self.unpack(u)
        mdl = self.model
        P = ParamView(mdl.param_names, p)
        geo = strips(P, mdl.structure)
        mp = mass_properties(P, mdl.structure, geo)
        om = Om * nup
        com = tuple(float(c) for c in com_m(mp))
        r_tip = tuple(float(c) for c in tip_point_b(geo, com, P["span"]))
        x0 = geo.le - com[0] + 0.25 * geo.chord
        r_pts = (x0, geo.y - com[1], 0.0 * geo.y)
        radius, dr, R_d, U, _ = disc_geometry(r_pts, r_tip, tuple(nup), tuple(v), tuple(om),
                                              geo.dy)
        R_d = float(R_d)
        descent = float(-np.dot(v, nup))
        M, rho, g = float(P["mass"]), float(P["air.density"]), float(P["gravity"])
        S = math.pi * R_d ** 2
        ct = M * g / (0.5 * rho * S * descent ** 2)
        tip = tip_speed_m_s(float(Om), R_d)
        # area-weighted mean over the swept annuli of the BEM induction a_k = w_k / U
        dA = annulus_area(np.asarray(radius), np.asarray(dr), geo.chord,
                          mdl.physics.bem_regularisation)
        a_bem = float(np.sum(w * dA) / np.sum(dA) / descent)
        v_h = v - np.dot(v, nup) * nup
        return Equilibrium(
            v_b=v, omega_b=om, n_up_b=nup, w=w, unknowns=np.asarray(u, float),
            descent_speed_m_s=descent, spin_rate_rad_s=float(Om),
            coning_angle_deg=math.degrees(beta),
            pitch_angle_deg=math.degrees(math.asin(math.sin(theta) * math.cos(beta))),
            disc_radius_m=R_d, tip_speed_m_s=tip, tip_speed_ratio=tip / descent,
            thrust_coefficient=ct, axial_induction=induction_from_ct(ct),
            bem_mean_axial_induction=a_bem,
            flow_state="windmill" if ct <= 1.0 else "turbulent_windmill",
            residual_norm=self.residual_norm(u, p),
            horizontal_speed_m_s=float(np.linalg.norm(v_h)),
            span_m=float(P["span"]), tip_radius_m=float(math.hypot(r_tip[0], r_tip[1])),
        )

    # -- normal form, bounds and the independent check ------------------------------------------
    def canonical(self, u):
        """The same state with |coning| <= 90 deg and theta in (-180, 180] deg, or None.

        Newton is unbounded, so it may return the vertical in another parametrisation:
        n_up(pi - beta, theta + pi) = n_up(beta, theta) and angles repeat every 2 pi.  A root with
        the +z face down (|theta| > 90 deg) is replaced by its mirror twin when the model is
        reflection symmetric (``SamaraModel.reflection_symmetric``: z_b -> -z_b, v_b -> S v_b,
        Omega -> -Omega, theta -> pi - theta; the same physical state); without that symmetry it
        lies outside the parametrisation and None is returned."""
        u = np.array(u, float)
        b, t = _wrap(u[4]), _wrap(u[5])
        if abs(b) > 0.5 * math.pi:
            b, t = _wrap(math.pi - b), _wrap(t + math.pi)
        u[4], u[5] = b, t
        if abs(t) > 0.5 * math.pi + 1e-9:  # theta = +-90 deg (wing plane vertical): its own twin
            if not self.model.reflection_symmetric:
                return None
            u[2], u[3], u[5] = -u[2], -u[3], _wrap(math.pi - t)
        return u

    def _images(self, u):
        """Other parametrisations of the root ``u`` (canonical) that Newton may converge to: the
        (pi - beta, theta +- pi) vertical and, for a reflection-symmetric model, the mirror twin."""
        out = []
        for k in (1.0, -1.0):
            v = np.array(u, float)
            v[4], v[5] = math.pi - u[4], u[5] + k * math.pi
            out.append(v)
        if self.model.reflection_symmetric:
            tw = np.array(u, float)
            tw[2], tw[3], tw[5] = -u[2], -u[3], math.pi - u[5]
            out.append(tw)
        return out

    def bounds_violation(self, u) -> str:
        """'' if the root ``u`` lies inside the documented bounds (descent V_MIN..V_MAX, body
        velocity components within V_MAX, |coning| < 89 deg, |spin| <= 2000 rad/s, |w| <= 30
        m/s; |theta| <= 90 deg, the +z face not down), else the bound it breaks, in words.
        Within 0.1 deg of the 89 deg coning box counts as on it: IPOPT stops there when the root
        lies beyond.  (IPOPT's box also holds |theta| below 89 deg; Newton is not held, and a root
        with the wing plane vertical, theta = +-90 deg, e.g. an edge-on dart, is a root.)"""
        v, Om, beta, theta, w, nup = self.unpack(u)
        descent = float(-np.dot(v, nup))
        if not V_MIN <= descent <= V_MAX:
            return f"descent {descent:.4g} m/s outside the bounds {V_MIN:g} .. {V_MAX:g} m/s"
        if np.max(np.abs(v)) > V_MAX:
            return f"a body velocity component of {np.max(np.abs(v)):.4g} m/s above {V_MAX:g} m/s"
        if abs(math.degrees(beta)) >= ANGLE_MAX_DEG - 0.1:
            return f"|coning| {abs(math.degrees(beta)):.2f} deg not below {ANGLE_MAX_DEG:g} deg"
        if abs(theta) > 0.5 * math.pi + 1e-9:
            return f"|theta| {abs(math.degrees(theta)):.2f} deg above 90 deg (the +z face down)"
        if abs(Om) > SPIN_MAX:
            return f"|spin| {abs(Om):.4g} rad/s above {SPIN_MAX:g} rad/s"
        if w.size and np.max(np.abs(w)) > W_MAX:
            return f"an induced velocity of {np.max(np.abs(w)):.4g} m/s above {W_MAX:g} m/s"
        return ""

    def independent_residual(self, eq: Equilibrium, p=None) -> float:
        """Max-norm of the DAE residual at the reported state, from the model's own ``ode`` and
        ``alg`` functions (not the solver's unknowns): the seed placed with the reported vertical
        n_up_b, body velocity v_b, angular velocity omega_b and induced velocities w.

        Scaled as the solver's equations: dv_b/dt by g, domega_b/dt by g/R, the induction
        residuals as they are; plus the attitude equation (d n_up_b / dt = -omega_b x n_up_b,
        relative to |omega_b|) and the COM's vertical speed against the reported descent (by V)."""
        from dynamics.model import pack_state
        from dynamics.rigid_body import quat_from_n_up

        p = self.model.p0 if p is None else np.asarray(p, float)
        P = ParamView(self.model.param_names, p)
        g, R = float(P["gravity"]), float(P["span"])
        x = pack_state((0.0, 0.0, 0.0), quat_from_n_up(eq.n_up_b), eq.v_b, eq.omega_b)
        xdot, alg = self.model.rhs(x, eq.w, p)
        om = np.linalg.norm(eq.omega_b)
        parts = [np.max(np.abs(xdot[7:10])) / g, np.max(np.abs(xdot[10:13])) / (g / R),
                 np.max(np.abs(alg)) if alg.size else 0.0,
                 np.linalg.norm(np.cross(eq.omega_b, eq.n_up_b)) / max(om, 1e-300) * (om > 0),
                 abs(xdot[2] + eq.descent_speed_m_s) / max(eq.descent_speed_m_s, V_MIN)]
        return float(max(parts))

    # -- deflation ------------------------------------------------------------------------------
    @single_threaded
    def newton_deflated(self, u0, known, p=None, max_iter=40, tol=1e-12):
        """Deflated damped Newton (Farrell, Birkisson & Funke 2015, SIAM J. Sci. Comput. 37(4)
        A2026): Newton on G(u) = m(u) F(u) with m(u) = prod_r (1 / ||u - r||^p + sigma) over the
        ``known`` roots (scaled unknowns, with their other parametrisations; angle differences
        wrapped to (-pi, pi]), so that the known roots are no longer roots of G and Newton from
        the same start goes elsewhere.

        The deflated step is the undeflated one rescaled (their eq. 3.4, by Sherman-Morrison):
        d = delta / (1 - grad(log m) . delta), delta = -J^-1 F.  The line search is on ||G||;
        convergence is measured on F itself.  Returns (u, max-norm of F)."""
        p = self.model.p0 if p is None else np.asarray(p, float)
        pts = []
        for r in known:
            pts.append(np.asarray(r, float))
            pts.extend(self._images(r))
        pts = np.array(pts).reshape(-1, 6 + self.n)
        P, sig = DEFLATION_POWER, DEFLATION_SHIFT

        def logm(u):
            if not pts.size:
                return 0.0, np.zeros_like(u)
            d = u[None, :] - pts
            # angles repeat every 2 pi: the distance to the nearest copy of the root
            d[:, 4:6] = np.pi - (np.pi - d[:, 4:6]) % (2.0 * np.pi)
            nd = np.maximum(np.linalg.norm(d, axis=1), 1e-50)  # at a known root: m huge, finite
            a = nd ** -P
            gl = ((-P * a / nd ** 2) / (a + sig)) @ d
            return float(np.sum(np.log(a + sig))), gl

        u = np.array(u0, float)
        r = self.residual(u, p)
        lm, gl = logm(u)
        merit = math.exp(lm) * float(np.linalg.norm(r))
        for _ in range(max_iter):
            if np.max(np.abs(r)) <= tol:
                break
            try:
                du = self._lin_solve(self.jacobian(u, p), r)
            except np.linalg.LinAlgError:
                break
            den = 1.0 - float(gl @ du)
            if not np.all(np.isfinite(du)) or abs(den) < 1e-12:
                break
            d = du / den
            lam = 1.0
            while lam > 1e-4:
                u_new = u + lam * d
                r_new = self.residual(u_new, p)
                lm_new, gl_new = logm(u_new)
                m_new = math.exp(lm_new) * float(np.linalg.norm(r_new))
                if np.isfinite(m_new) and m_new < merit:
                    break
                lam *= 0.5
            else:
                break
            u, r, lm, gl, merit = u_new, r_new, lm_new, gl_new, m_new
            if np.max(np.abs(u)) > 1e4:
                break  # diverging (unbounded Newton): no root of this start
        return u, float(np.max(np.abs(r)))

    # -- the multistart -------------------------------------------------------------------------
    def grid_starts(self) -> list:
        """The coarse attitude grid (``GRID_*``): descent x spin x coning x pitch in units of
        the momentum-theory descent and spin, 96 starts."""
        return [self.guess(fv * self.V_s, fo * self.Om_s, c, t)
                for fv in GRID_DESCENT_FACTORS for fo in GRID_SPIN_FACTORS
                for c in GRID_CONING_DEG for t in GRID_PITCH_DEG]

    def edge_on_starts(self, spinning: bool) -> list:
        """Starts with the wing plane vertical (theta = ``EDGE_ON_THETA_DEG``, n_up_b . z_b = 0),
        a pitch the grid's |theta| <= 60 deg never reaches, at the grid's conings
        (``GRID_CONING_DEG``): no spin, at the grid's descents (``GRID_DESCENT_FACTORS``, 8
        starts), or, ``spinning``, spin ``EDGE_ON_SPIN_FACTORS`` at the grid's fast descent
        (its last factor, 4 starts each: a steep dive falls fast, above
        ``classification.DIVE_SPEED_M_S``).  The edge-on darts lie on this plane with no
        spin (the flow is in the wing plane and, on a model with mirror symmetry about it,
        v_z = 0 and omega = 0 stay zero under Newton, which then solves the dart's reduced
        system), and steep dives lie near it (0.4.0 reference seed: theta = -85.6 deg at
        8.75 m/s).  Of the 96 grid starts one reached a dart at 21 strips, none at 25, and none
        the dive at any strip count."""
        spins = EDGE_ON_SPIN_FACTORS if spinning else (0.0,)
        descents = GRID_DESCENT_FACTORS[-1:] if spinning else GRID_DESCENT_FACTORS
        return [self.guess(fv * self.V_s, fo * self.Om_s, c, EDGE_ON_THETA_DEG)
                for fv in descents for fo in spins for c in GRID_CONING_DEG]

    def dense_starts(self) -> list:
        """The exhaustive start set of ``solve(thorough=True)``: descent x spin x coning x pitch
        (``DENSE_*``), 1568 starts."""
        return [self.guess(fv * self.V_s, fo * self.Om_s, c, t)
                for fv in DENSE_DESCENT_FACTORS for fo in DENSE_SPIN_FACTORS
                for c in DENSE_CONING_DEG for t in DENSE_PITCH_DEG]

    @single_threaded
    def solve(self, p=None, stability=True, tol=1e-9, use_map=True, extra_starts=(),
              thorough=False) -> SolveResult:
        """Multistart solve: every distinct converged root inside the documented bounds that
        passes the independent DAE check, classified, realistic one first.

        Starts, in order: ``extra_starts`` and the momentum-theory starts (Newton, then IPOPT if
        Newton finds no root in the bounds), the coarse attitude grid with the non-spinning
        edge-on starts (Newton), the spinning edge-on starts (Newton), the attitude map's
        brackets carried through the induction homotopy (Newton, then IPOPT); the reversed
        partner of every edge-on dart; then deflation from every momentum, extra and map start
        that converged and every grid start that found a new root: Newton on the deflated
        residual from the same start, repeated while it finds new roots (at most
        ``DEFLATION_ROUNDS``).  ``thorough=True`` adds the
        dense start set (:meth:`dense_starts`), deflated likewise from each start that found a
        new root; it cost 5-7 times the default on 21-panel seeds (13-18 s), more at 101 panels
        where the dense starts run on the full model."""
        from .stability import linear_stability

        t0 = time.perf_counter()
        p = self.model.p0 if p is None else np.asarray(p, float)
        roots_u, roots_eq, deflate, failures, rejected = [], [], [], [], []
        converged_from = []
        iters, n_starts = 0, 0

        def accept(u):
            """True: a new root; False: a known one; None: no root in the bounds.  Every root
            that is not new and inside the bounds is still deflated (so that it is not found
            again)."""
            if not np.all(np.isfinite(u)) or self.residual_norm(u, p) > tol:
                return None
            uc = self.canonical(u)
            if uc is None:
                rejected.append(("the +z face down (|theta| > 90 deg) on a model without "
                                 "mirror symmetry", u))
                deflate.append(np.array(u, float))
                return None
            if not np.array_equal(uc[2:4], np.asarray(u)[2:4]):
                uc, _ = self.newton(uc, p, 1.0, max_iter=6, tol=1e-13)  # the mirror twin
            if self.residual_norm(uc, p) > tol:
                return None
            why = self.bounds_violation(uc)
            if why:
                rejected.append((why, uc))
                deflate.append(uc)
                return None
            eq = self.describe(uc, p)
            if any(_same_root(eq, r) for r in roots_eq):
                return False
            chk = self.independent_residual(eq, p)
            if not chk <= CHECK_TOL:
                rejected.append((f"independent DAE residual {chk:.1e} above {CHECK_TOL:g}", uc))
                return None
            roots_u.append(uc)
            roots_eq.append(eq)
            deflate.append(uc)
            return True

        def from_start(u0, ipopt=False, deflate_known=True):
            nonlocal iters, n_starts
            n_starts += 1
            u, rn = self.newton(u0, p, 1.0, max_iter=40, tol=1e-13)
            got = accept(u) if rn <= tol else None
            status = "Newton did not converge" if rn > tol else "root outside the bounds"
            if got is None and ipopt:
                ok, u, status, it = self.solve_from(u0, p)
                iters += it
                got = accept(u) if ok else None
            if got is None:
                failures.append((status, u))
            elif got or deflate_known:
                converged_from.append(np.asarray(u0, float))
            return got

        for u0 in list(extra_starts) + self.momentum_starts():
            from_start(u0, ipopt=True)
        def from_batch(starts, deflate_known=True, coarse=False):
            """Newton from many starts at once (:meth:`newton_batch`), then accepted in order.
            ``coarse``: on the map's coarse model, each distinct converged root then carried to
            the full model by Newton."""
            nonlocal n_starts
            if not starts:
                return
            U0 = np.array(starts)
            if coarse:
                nc = self._map_model.n
                Uc, rn = self.newton_batch([self.resample(u, nc) for u in U0], p, max_iter=40,
                                           coarse=True)
                U, carried = np.full((len(U0), 6 + self.n), np.nan), {}
                for k in np.flatnonzero(rn <= tol):
                    c = self.canonical(Uc[k])
                    key = None if c is None else tuple(np.round(c[:6], 6))
                    if key not in carried:
                        carried[key] = self.newton(self.resample(Uc[k], self.n), p, 1.0,
                                                   max_iter=20, tol=1e-13)
                    U[k], rn[k] = carried[key]
            else:
                U, rn = self.newton_batch(U0, p, max_iter=40)
            for u0, u, r in zip(U0, U, rn):
                n_starts += 1
                got = accept(u) if r <= tol else None
                if got is None:
                    failures.append(("Newton did not converge" if not r <= tol
                                     else "root outside the bounds", u))
                elif got or deflate_known:
                    converged_from.append(u0)

        # deflated again only where a new root was found (tens of grid starts reach each root)
        from_batch(self.grid_starts() + self.edge_on_starts(spinning=False),
                   deflate_known=False, coarse=self.n > GRID_PANELS)
        # on the full model at any strip count: the steep dive's basin moves with it (the
        # reference seed's dive is reached from these starts at 21, 41 and 101 strips, not
        # at the grid's coarse 25)
        from_batch(self.edge_on_starts(spinning=True), deflate_known=False)
        if use_map:
            for u_s0 in self.map_roots(p):
                u_h = self.homotopy(u_s0, p)
                if u_h is None:
                    n_starts += 1
                    failures.append(("homotopy in the induction failed", u_s0))
                else:
                    from_start(u_h, ipopt=True)
        if thorough:
            # deflated again only where a new root was found: hundreds of dense starts reach
            # each root
            from_batch(self.dense_starts(), deflate_known=False)
        # a non-spinning root with the wing plane vertical (an edge-on dart, n_up_b . z_b = 0)
        # has the flow in the wing plane, where the strip loads are odd in the velocity: the
        # state with v_b and n_up_b reversed (coning and theta negated) is then a root too,
        # with a small basin that the starts above rarely reach; Newton from that image
        for u in list(roots_u):
            v, Om, beta, theta, w, nup = self.unpack(u)
            if abs(Om) < IMAGE_SPIN and abs(nup[2]) < 1e-6:
                img = np.array(u, float)
                img[0:3], img[4], img[5] = -u[0:3], -u[4], -u[5]
                from_start(img)
        for u0 in converged_from:
            for _ in range(DEFLATION_ROUNDS):
                u, rn = self.newton_deflated(u0, deflate, p, max_iter=25)
                if rn > tol:
                    break
                n_before = len(deflate)
                accept(u)
                if len(deflate) == n_before:
                    break  # a known root again (numerically undeflated) or not a root
        out = []
        for eq in roots_eq:
            stab = linear_stability(self.model, eq, p) if stability else None
            eq = _replace(eq, stability=stab)
            c = classify_detail(eq)
            eq = _replace(eq, classification=c.value, classified=c)
            out.append(eq)
        out.sort(key=_rank)
        wall = time.perf_counter() - t0
        status = "converged" if out else (failures[0][0] if failures else "no starts")
        return SolveResult(success=bool(out), equilibria=out, status=status, iterations=iters,
                           wall_time_s=wall, starts=n_starts, failed_starts=len(failures),
                           non_converged=failures, rejected=rejected,
                           search="thorough" if thorough else "default")


def _wrap(a: float) -> float:
    """An angle (rad) in (-pi, pi]."""
    return float(math.pi - (math.pi - a) % (2.0 * math.pi))


def _replace(eq, **kw):
    import dataclasses

    return dataclasses.replace(eq, **kw)


def _same_root(a: Equilibrium, b: Equilibrium, rtol=1e-5) -> bool:
    pairs = [(a.descent_speed_m_s, b.descent_speed_m_s, 1.0),
             (a.spin_rate_rad_s, b.spin_rate_rad_s, 10.0),
             (a.coning_angle_deg, b.coning_angle_deg, 1.0),
             (a.pitch_angle_deg, b.pitch_angle_deg, 1.0)]
    return all(abs(x - y) <= rtol * (s + abs(x)) for x, y, s in pairs)


def classify_detail(eq: Equilibrium) -> Classification:
    """The class of an equilibrium and what decided it (:mod:`eqsolve.classification`: the one
    definition; the +z face is up in every root, |theta| < 90 deg)."""
    span = eq.span_m if math.isfinite(eq.span_m) else math.nan
    return classify_state(eq.descent_speed_m_s, eq.spin_rate_rad_s, eq.coning_angle_deg,
                          eq.horizontal_speed_m_s, span, eq.tip_radius_m,
                          face_up=float(eq.n_up_b[2]))


def classify(eq: Equilibrium) -> str:
    """The class name of an equilibrium (see :func:`classify_detail`)."""
    return classify_detail(eq).value


def _rank(eq: Equilibrium):
    try:
        order = RANK[SeedClass(eq.classification)]
    except ValueError:
        order = len(RANK)
    return (order, 0 if eq.stable else 1, eq.descent_speed_m_s)
