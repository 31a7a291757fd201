"""Time integration of the samara DAE: releases, fall to the ground, steady autorotation.

What is integrated
------------------
The model's semi-explicit index-1 DAE (:mod:`dynamics.model`)::

    dx/dt = ode(x, z, p),    0 = alg(x, z, p)

with x = [x_i (3, m, inertial COM, Z up), q (4, scalar first, body -> inertial), v_b (3, m/s),
omega_b (3, rad/s)] and z the N strip induced velocities (m/s), by SUNDIALS IDAS through CasADi
(variable-order BDF, exact sparse Jacobians of the SX graph).

* **Consistent start.** Before the first step the algebraic states are solved from
  alg(x0, z, p) = 0 by a CasADi Newton rootfinder (start z = 0 or the given guess); IDAS's own
  ``calc_ic`` then only polishes.  A start with no algebraic solution is reported, not integrated.
* **One run.** The whole output grid (default 200 Hz) is one IDAS run: no restart, so the step
  size and order IDAS has built up are kept (restarting every simulated second cost 3-4x in
  wall time at 101 panels).  One integrator object per (model, tolerances, output spacing, grid
  length, code generation) is built on first use and reused: the DAE is autonomous, so every
  run is the same call with new (x0, z0).  The model's own norm stabilisation keeps the
  quaternion's norm within ~100 rtol over a run.  Exceptions: with ``height`` a run lasts as long
  as falling the remaining height at 0.5 m/s (``SLOW_DESCENT_M_S``, in powers of two of 1 s),
  then the next run starts from its end; ``steady.stop`` checks every 1 s; ``chunk`` restarts
  IDAS every chunk (the behaviour of 0.2.0).  The quaternion is renormalised between runs.
* **Newton matrix.**  IDAS solves cj [I 0; 0 0] - [fx fz; gx D] at every Newton iteration, with
  fx, fz, gx, D the blocks of d(ode, alg)/d(x, z) and D diagonal (each strip's balance depends on
  its own induced velocity).  Factorised in IDAS's natural order (x first) the dense coupling
  rows and columns fill the whole (13 + N)^2 matrix: at 101 panels the sparse QR and its solves
  took ~40 % of a compiled run (perf).  The compiled DAE therefore hands IDAS its Jacobian in the
  block form [fx - fz D^-1 gx, 0; gx, D] (:func:`_schur_jacobian`): block lower triangular, it
  factorises without fill, and its x block is the exact Schur complement, so a Newton step
  differs from the exact one only by the term fz D^-1 r_z of the algebraic residual r_z, which
  the first iteration's exact z update makes second order.  The Newton iterates converge to
  the same corrector (IDAS's convergence test is unchanged); measured at 101 panels, 10 s of
  the tilted release at rtol 1e-6: ~13 % more residuals, twice the Jacobian updates, 1.5-1.8x
  less CPU in all, and the same error against a tight reference (median over 9 starts 1e-12
  rad/s apart: 2.0e-4 against 2.8e-4 with the exact matrix).  The plain path keeps CasADi's
  exact AD Jacobian.
* **Reduced ODE.** Without induction (``no_induction``) the algebraic equations are z = 0
  exactly (checked on the SX graph).  With ``codegen`` the ODE at z = 0 then goes to CVODES (BDF,
  Newton, the compiled ODE and its compiled Jacobian d(ode)/dx): the same BDF method on 13
  states instead of 13 + N, whose error norm is not diluted by N algebraic components that carry
  no error (IDAS's weighted RMS norm divides by 13 + N).  Measured at 101 panels, 3 s of the
  tilted vertical release: 1.5-2.5x less CPU than IDAS on the same compiled functions at equal
  final-state error (rtol 1e-4 to 1e-9), 4x less than plain IDAS (``bench_simulate.py``).  The
  plain path stays on IDAS (its trajectories unchanged).
* **Failures.** IDAS may take at most ``max_num_steps`` steps per output interval (by default a
  mean step of 5 us, ``MIN_MEAN_STEP_S``): a step-size collapse (a runaway spin, a singular
  state) fails after ~1,000 steps per sample instead of grinding through 100,000.  An IDAS error
  is located to the output spacing by re-integrating the run in 1 s chunks and the failing chunk
  one sample at a time; non-finite values, |v_b| > 200 m/s or |omega_b| > 1e4 rad/s (a blow-up
  no seed can reach) stop the run too.  A failed run has ``success = False``, the time of the
  failure, a one-line message with the last good state, and its ``t``/``x`` arrays hold only the
  good part.
* **Ground.** With ``height`` the release is at Z = height and the run stops when Z reaches 0.  The
  crossing is located by cubic Hermite interpolation between the two bracketing samples using the
  states and their derivatives from the ODE, so the ground time and state carry an O(dt^4)
  interpolation error (dt the output spacing; ~1e-9 m at 200 Hz and seed accelerations), not the
  O(dt) of stopping at the first sample below ground.  The final sample of the result is that
  interpolated ground state.
* **Steady states** (:class:`SteadyDetector`): descent speed -v_i,Z and spin rate
  Omega = omega_b . n_up both constant to a relative tolerance (1e-3, floors 1e-4 m/s and
  1e-2 rad/s) over a sliding window (1 s); consecutive steady windows join into one steady
  interval (:class:`SteadyInterval`).  Each interval reports the mean, min and max of descent,
  spin, coning, pitch, air-relative horizontal speed and spin-axis distance over it, whether the
  state stayed there to the end of the run or when it left, and its class from
  :mod:`eqsolve.classification` (a non-spinning interval is a ``dart``, never an autorotation).
  ``end_state`` is the class of an interval that lasts to the end, otherwise ``tumbling`` or
  ``unsteady`` from the trailing window.  ``steady_time`` is the *start* of the interval that
  lasts to the end (None if the run does not end steady), ``steady_height`` the height fallen by
  then.  Optionally the run stops once the trailing window is steady.

Release attitudes (:func:`release_state`)
-----------------------------------------
``flat``
    q = (1, 0, 0, 0): wing horizontal, +z face up, span along +Y.
``vertical``
    The paper's release: span vertical, nut (root) down, zero angle of attack.  A rotation by +90 deg
    about body x from ``flat``: R = [[1,0,0],[0,0,-1],[0,1,0]], so body y (root -> tip) maps to +Z,
    chord x stays along +X and the wing normal z points along -Y.  ``tilt_deg`` rotates it further
    about the inertial ``tilt_axis`` (``"x"``, default: the span leans towards the wing normal, which
    gives the falling flow an angle of attack; ``"y"``: it leans along the chord, still edge-on).

    **What the exact vertical release does in this model.**  Falling with the span vertical, the air
    seen by every strip runs along the span.  Strip theory drops the spanwise component
    (:mod:`dynamics.blade_element`), so the strips feel no force at all, and the rotor-disc fade
    switches the induction off (no spin): with the paper's terms (presets ``paper``,
    ``quasi_steady``, ``no_induction``) the seed falls freely, z = H - g t^2/2 with no rotation,
    until something breaks the symmetry.  Measured (mahogany_reference, rtol 1e-6): after 1 s the
    fall differs from g t^2/2 only by the integrator's error (4e-15 m), |omega| stays below 1e-15 rad/s
    and there is no horizontal drift; round-off does not grow because the strip forces vanish as
    |u_perp|^2.  With the ``default`` preset the spanwise
    friction and the nut drag *do* act on an edge-on fall and, since the nut sits off the chord
    line's COM axis, they also torque the seed: it departs from free fall at once (4.1 m fallen in
    1 s instead of 4.9 m).  A small ``tilt_deg`` is the deterministic way to break the symmetry.
``angles``
    ``roll_deg``, ``pitch_deg``, ``yaw_deg``: R = Rz(yaw) Ry(pitch) Rx(roll) about the *inertial*
    axes applied in the order roll, pitch, yaw to the flat attitude (the aerospace Z-Y-X
    convention).
``quaternion``
    ``q``: any quaternion (normalised here).
``equilibrium``
    Start on (or near) a steady state given as ``v_b``, ``omega_b``, ``n_up_b`` and ``w``
    (an :class:`eqsolve.equilibrium.Equilibrium` or a dict); the attitude is built so that
    R^T (0, 0, 1) = n_up_b (yaw: body x projected on the horizontal points along +X).  v_b is the
    equilibrium's air-relative velocity; the wind's body components are added.  ``perturbation`` is
    a dict of additions to ``v_b``, ``omega_b`` (body) or ``position_i``.

Every kind accepts ``velocity_i`` (inertial COM velocity, m/s; default 0 or the equilibrium's) and
``omega_b`` (body angular velocity, rad/s).

Derived outputs (per sample)
----------------------------
Inertial velocity v_i = R v_b; wing-tip point (quarter chord of the outermost strip at the span, :func:`dynamics.quantities.tip_point_b`) in the
inertial frame; coning angle asin(n_up . y_b); pitch angle asin(-n_up . x_b); spin rate
omega_b . n_up (rad/s, positive anticlockwise seen from above); descent speed -v_i,Z; vertical
acceleration a_i,Z with a_i = R (dv_b/dt + omega_b x v_b) from the ODE at each sample (not a finite
difference); drift, the horizontal distance of the COM from the release point.


Why this module is long: the Simulator (IDAS/CVODES objects and their cache), the run loop with
its ground crossing and runaway checks, and the diagnosis of a failed run share the integrator's
state.  Release states (:mod:`eqsolve.release`), steady detection (:mod:`eqsolve.steady`), the
output files (:mod:`eqsolve.simulate_output`) and the progress bar (:mod:`eqsolve._progress`)
live in their own modules; the figures are leaving for the figures module (issue 16).
"""

from __future__ import annotations

import functools
import logging
import math
import time
import weakref
from dataclasses import dataclass, field
from pathlib import Path

import casadi as ca
import numpy as np

from dynamics.geometry import strips
from dynamics.model import NX, SL_OMEGA, SL_QUAT, SL_VEL, STATE_NAMES, SamaraModel
from dynamics.parameters import ParamView
from dynamics.quantities import tip_point_b
from dynamics.rigid_body import quat_to_rotation

from ._io import atomic_output_dir
from ._progress import ProgressBar
from .errors import InvalidInput
from .release import (quat_from_up_vector, release_quaternion,  # noqa: F401 (re-exported)
                      release_state, rotation_matrix)
from .simulate_output import (FAILURE_CAUSES, _failure_cause,  # noqa: F401 (re-exported)
                              short_failure)
from .simulate_output import (CSV_COLUMNS, trajectory_table,  # noqa: F401 (re-exported)
                              write_summary_json, write_trajectory_csv)
from .steady import SteadyDetector, SteadyInterval, _steady_analysis  # noqa: F401 (re-exported)
from ._threads import single_threaded

log = logging.getLogger(__name__)

#: blow-up limits: far beyond any seed (terminal speeds ~1-15 m/s, spins ~100 rad/s)
MAX_SPEED_M_S = 200.0
MAX_SPIN_RAD_S = 1.0e4

TOLERANCES = {"default": (1.0e-6, 1.0e-8), "paper": (1.0e-3, 1.0e-6)}

#: a step-size collapse: IDAS needing a mean step below this over one output interval (s)
MIN_MEAN_STEP_S = 5.0e-6
#: slowest descent assumed when sizing an integration run towards the ground (m/s; real seeds
#: descend at 0.5-1.5 m/s): a run ends on the ground within its first such stretch, or goes on
SLOW_DESCENT_M_S = 0.5

DEFAULT_OUTPUT_SPACING_S = 1.0 / 200.0


# ---------------------------------------------------------------------------------------------
# Result
# ---------------------------------------------------------------------------------------------
@dataclass(frozen=True)
class SimulationResult:
    """A simulated fall.  Arrays are per output sample; ``x`` columns follow ``STATE_NAMES``.

    A failed run (the contract the outputs rely on): ``success`` False, ``status`` "failed",
    ``message`` one line "integration failed between t = a s and b s: <why>" (also
    ``failure_reason``), ``failure_time``, ``last_good_time`` / ``last_good_state``, the good part
    of the run in ``t``/``x``/``z``, and ``stats["failure_cause"]``, a key of
    :data:`FAILURE_CAUSES` (set by whatever detected the failure; otherwise inferred from the
    message).  ``summary()`` writes ``success: false``, ``failure_reason`` and
    ``failure_cause``; the figures (:mod:`eqsolve.figures.trajectory`) carry a banner with
    :func:`short_failure`.
    """

    success: bool
    message: str
    status: str  # "completed", "ground", "steady" or "failed"
    t: np.ndarray = field(repr=False)
    x: np.ndarray = field(repr=False)  # (n_t, 13)
    z: np.ndarray = field(repr=False)  # (n_t, N) induced velocities, m/s
    failure_time: float | None
    last_good_state: np.ndarray | None = field(repr=False)
    last_good_time: float | None
    reached_ground: bool
    ground_time: float | None
    steady_time: float | None
    steady_height: float | None  # height fallen by steady_time, m
    wall_time_s: float
    rtol: float
    atol: float
    # derived (see the module docstring)
    v_i: np.ndarray = field(repr=False)
    tip_i: np.ndarray = field(repr=False)
    coning_deg: np.ndarray = field(repr=False)
    pitch_deg: np.ndarray = field(repr=False)
    spin_rad_s: np.ndarray = field(repr=False)
    descent_m_s: np.ndarray = field(repr=False)
    drift_m: np.ndarray = field(repr=False)
    stats: dict = field(default_factory=dict, repr=False)
    #: every steady interval found (:class:`SteadyInterval`), in time order
    steady_intervals: tuple = ()
    #: what the seed does at the end of the run (eqsolve.classification.Classification): the class
    #: of a steady interval that lasts to the end, else ``tumbling`` or ``unsteady``; None when the
    #: run failed or no detector was given
    end_state: object = None
    #: computes :attr:`az_i_m_s2` on first use (:class:`_VerticalAcceleration`)
    az_source: object = field(default=None, repr=False, compare=False)

    @functools.cached_property
    def az_i_m_s2(self) -> np.ndarray:
        """Vertical acceleration a_i,Z (m/s^2) at every sample, from the ODE (module docstring).
        Computed on first use: it is one model evaluation per sample, which costs as much as
        the integration itself and is needed only by the outputs."""
        return self.az_source()

    def __getstate__(self):
        # a pickled result (worker processes, copies) carries the numbers, not the model
        d = dict(self.__dict__)
        d["az_i_m_s2"] = self.az_i_m_s2
        d["az_source"] = None
        return d

    @property
    def steady_interval(self):
        """The steady interval that lasts to the end of the run, or None."""
        if self.steady_intervals and self.steady_intervals[-1].to_end:
            return self.steady_intervals[-1]
        return None

    @property
    def failure_reason(self) -> str | None:
        return None if self.success else self.message

    @property
    def position_i(self) -> np.ndarray:
        return self.x[:, 0:3]

    def summary(self) -> dict:
        """The run as plain JSON-able data.  ``steady`` holds the statistics (mean, min, max) of
        the steady interval that lasts to the end of the run, never a single sample; ``final`` is
        the last sample; a failed run has ``success: false`` and ``failure_reason``."""
        d = {
            "success": self.success, "status": self.status, "message": self.message,
            "failure_reason": self.failure_reason,
            "failure_cause": self.stats.get("failure_cause") if not self.success else None,
            "duration_s": float(self.t[-1]) if len(self.t) else 0.0,
            "failure_time_s": self.failure_time,
            "reached_ground": self.reached_ground, "ground_time_s": self.ground_time,
            "steady_time_s": self.steady_time, "steady_height_fallen_m": self.steady_height,
            "end_state": None if self.end_state is None else self.end_state.value,
            "end_state_detail": None if self.end_state is None else self.end_state.to_json(),
            "wall_time_s": self.wall_time_s, "rtol": self.rtol, "atol": self.atol,
        }
        if len(self.t):
            d["final"] = _values_at(self, -1)
            d["drift_m"] = float(self.drift_m[-1])
            d["height_fallen_m"] = float(self.x[0, 2] - self.x[-1, 2])
        si = self.steady_interval
        if si is not None:
            d["steady"] = si.to_json()
        d["steady_intervals"] = [w.to_json() for w in self.steady_intervals]
        if self.last_good_state is not None and not self.success:
            d["last_good_time_s"] = self.last_good_time
            d["last_good_state"] = dict(zip(STATE_NAMES, self.last_good_state.tolist()))
        d["stats"] = self.stats
        return d


def _values_at(r: SimulationResult, k: int) -> dict:
    return {
        "t_s": float(r.t[k]),
        "position_i_m": r.x[k, 0:3].tolist(),
        "velocity_i_m_s": r.v_i[k].tolist(),
        "descent_speed_m_s": float(r.descent_m_s[k]),
        "spin_rate_rad_s": float(r.spin_rad_s[k]),
        "coning_angle_deg": float(r.coning_deg[k]),
        "pitch_angle_deg": float(r.pitch_deg[k]),
        "vertical_acceleration_m_s2": float(r.az_i_m_s2[k]),
        "drift_m": float(r.drift_m[k]),
    }


# ---------------------------------------------------------------------------------------------
# The integrator, built once per (model, tolerances, grid)
# ---------------------------------------------------------------------------------------------
#: simulators per model, weakly keyed: a Simulator refers to its model only weakly, so the entry
#: goes when the caller drops the model; at most MAX_CACHED_MODELS models are kept besides (a
#: process simulating many seeds in turn stays bounded; tests/test_simulate_cache.py)
_SIMULATORS: "weakref.WeakKeyDictionary[SamaraModel, dict]" = weakref.WeakKeyDictionary()
MAX_CACHED_MODELS = 8


class Simulator:
    """IDAS integrators over output grids dt, 2 dt, ..., n dt for one model and tolerance.

    The DAE is autonomous, so one integrator object per grid length ``n`` serves every start
    (x0, z0) and every release; objects are built on first use (0.3-1.3 s at 101 panels: CasADi
    forms the DAE's Jacobian) and kept, at most ``MAX_GRIDS`` lengths per simulator.

    IDAS may take at most ``max_num_steps`` steps per output interval (SUNDIALS counts them per
    output time).  The default allows a mean step of ``MIN_MEAN_STEP_S`` (5 us) at rtol >= 1e-6,
    (1e-6 / rtol)^(1/4) times more steps below: far below any seed's dynamics (spins ~100 rad/s
    need ~1e-4 s steps), but a step-size collapse of a runaway integration stops after ~1,000
    steps per sample instead of 100,000.

    ``codegen=True`` integrates generated C of the DAE and its Jacobian (gcc,
    :func:`dynamics.model.compile_function`), compiled once per model and options and cached on
    disk; the compile (or cache load) time is in
    ``compile_time_s``.
    """

    MAX_GRIDS = 8

    def __init__(self, model: SamaraModel, rtol: float, atol: float, dt: float, n_chunk: int,
                 codegen: bool = False, max_num_steps: int | None = None):
        self._model = weakref.ref(model)  # weak: the cache entry must not keep its key alive
        self.rtol, self.atol, self.dt, self.n_chunk = rtol, atol, dt, n_chunk
        self.codegen = codegen
        if max_num_steps is None:
            # tighter tolerances need more steps, ~rtol^(-1/(q+1)) for a BDF of order q: allow
            # the order-3 rate below the default rtol (measured: a legitimate BEM transient at
            # rtol 1e-10 needs ~2,000 steps in one 5 ms interval, 10,000 are allowed there)
            factor = max(1.0, (1.0e-6 / rtol) ** 0.25)
            max_num_steps = max(500, int(math.ceil(dt / MIN_MEAN_STEP_S * factor)))
        self.max_num_steps = int(max_num_steps)
        # a DAE (quasi-steady inflow) goes to IDAS; with dynamic inflow the system is an ODE
        # and goes to CVODES (BDF, Newton)
        self._plugin = "idas" if model.dae_dynamic_inflow is None else "cvodes"
        self._opts = {"reltol": rtol, "abstol": atol, "max_num_steps": self.max_num_steps}
        if self._plugin == "idas":
            self._opts["calc_ic"] = True
        self._integrators: dict[int, ca.Function] = {}
        self.compile_time_s = 0.0
        self._extended = False  # the integrator's parameter is pg (SamaraModel.extended_params)
        self._dae = model.dae_dynamic_inflow or model.dae
        if codegen:
            # the DAE and its Jacobian as generated C, compiled once and cached on disk
            # (dynamics.model.compile_function): every integrator built on it, for any grid, then
            # costs milliseconds and runs at compiled speed (the same numbers: the same operations)
            t0 = time.perf_counter()
            self._dae, extended = _compiled_dae(self._dae, model)
            self.compile_time_s = time.perf_counter() - t0
            # the compiled compact DAE takes pg = [p; geometry(p)]: the parameter-only
            # geometry once per integration, not at every residual
            self._extended = extended
        # compiled, with algebraic equations that are z = 0 identically (no induction): the ODE
        # at z = 0 goes to CVODES (module docstring, *Reduced ODE*); the plain path stays IDAS
        self.reduced = codegen and self._plugin == "idas" and _alg_is_identity(model)
        self._ivp = self._dae
        if self.reduced:
            self._plugin = "cvodes"
            self._opts.pop("calc_ic", None)
            self._ivp = _reduced_ode(self._dae, model)
        zs = ca.SX.sym("z", model.n)
        xs = ca.SX.sym("x", NX)
        ps = ca.SX.sym("p", len(model.param_names))
        res = model.alg(xs, zs, ps)
        g = ca.Function("g_alg", [zs, ca.vertcat(xs, ps)], [res])
        self.rootfinder = ca.rootfinder("consistent_z", "newton", g,
                                        {"abstol": 1e-12, "max_iter": 50,
                                         "error_on_fail": False})
        self._ode_map: dict[int, ca.Function] = {}

    @property
    def plugin(self) -> str:
        """The SUNDIALS integrator used: ``"idas"``, or ``"cvodes"`` (dynamic inflow; the
        reduced ODE of a compiled model without induction)."""
        return self._plugin

    @property
    def model(self) -> SamaraModel:
        m = self._model()
        if m is None:
            raise ReferenceError("the Simulator's model no longer exists")
        return m

    def chunk_integrator(self, n: int) -> ca.Function:
        """Integrator from t = 0 over the grid dt, 2 dt, ..., n dt (autonomous: reused).  With
        ``physics.inflow = "dynamic"`` the induced velocities are states of an ODE."""
        F = self._integrators.pop(n, None)
        if F is None:
            grid = self.dt * np.arange(1, n + 1)
            F = ca.integrator(f"sim{n}", self._plugin, self._ivp, 0.0, grid, self._opts)
            while len(self._integrators) >= self.MAX_GRIDS:
                self._integrators.pop(next(iter(self._integrators)))  # least recently used
        self._integrators[n] = F  # (re)inserted last: the dict's order is the use order
        return F

    def integrate(self, n, x0, z0, p):
        """n output samples from (x0, z0): arrays (n, 13) and (n, N).  Raises RuntimeError."""
        F = self.chunk_integrator(n)
        p = self._p_of(p)
        if self.model.dae_dynamic_inflow is not None:
            r = F(x0=np.concatenate([x0, z0]), p=p)
            XW = np.array(r["xf"]).T.reshape(n, NX + self.model.n)
            return XW[:, :NX], XW[:, NX:]
        if self.reduced:
            r = F(x0=x0, p=p)
            return np.array(r["xf"]).T.reshape(n, NX), np.zeros((n, self.model.n))
        r = F(x0=x0, z0=z0, p=p)
        return (np.array(r["xf"]).T.reshape(n, NX),
                np.array(r["zf"]).T.reshape(n, self.model.n))

    def _p_of(self, p):
        """The integrator's parameter vector: ``p``, or ``pg`` = [p; geometry(p)] for the
        compiled compact DAE."""
        return self.model.extended_params(p) if self._extended else p

    def consistent_z(self, x0, p, z_guess=None):
        """Solve alg(x0, z, p) = 0 for z by Newton; returns (z, residual max-norm)."""
        zg = np.zeros(self.model.n) if z_guess is None else np.asarray(z_guess, float)
        try:
            z = np.array(self.rootfinder(zg, np.concatenate([x0, p]))).ravel()
        except RuntimeError as exc:
            log.debug("consistent induced velocities: Newton failed (%s); keeping the guess", exc)
            z = zg
        res = np.array(self.model.alg(x0, z, p)).ravel()
        ok = np.all(np.isfinite(res))
        return z, float(np.max(np.abs(res))) if ok and res.size else (0.0 if ok else math.inf)

    def ode_samples(self, X, Z, p):
        """xdot at many samples (rows of X, Z) in one mapped call."""
        n = X.shape[0]
        if n not in self._ode_map:
            if self.codegen and self.model.dae_dynamic_inflow is None:
                # the compiled DAE (t, x, z, p, u -> ode, alg, ...): compiled speed here too
                f = self._dae.map(n)
                self._ode_map[n] = lambda X_, Z_, p_: f(0.0, X_, Z_, self._p_of(p_),
                                                        ca.DM(0, 1))[0]
            else:
                self._ode_map[n] = self.model.ode.map(n)
        return np.array(self._ode_map[n](X.T, Z.T, p)).T


def _compiled_dae(dae: dict, model: SamaraModel | None = None):
    """The DAE dict as a compiled ``casadi.external`` with the integrators' signature, and
    whether its parameter is the extended ``pg`` (:meth:`SamaraModel.extended_params`).

    For the quasi-steady DAE the model's compact graph is compiled (the strip kernel once, its
    Jacobian by the chain rule through the layers, the parameter-only geometry passed in:
    :meth:`SamaraModel.integrator_functions`), which compiles in seconds at any panel count;
    otherwise the SX DAE and its AD Jacobian of p."""
    from dynamics.model import compile_function

    compact = model.integrator_functions(extended=True) if model is not None else None
    if compact is not None:
        return compile_function(compact[0], jacobian=_schur_jacobian(compact[1])), True

    x = dae["x"]
    z = dae.get("z", ca.SX(0, 1))
    alg = dae.get("alg", ca.SX(0, 1))
    t = ca.SX.sym("t")
    u = ca.SX.sym("u", 0)
    f = ca.Function("samara_dae", [t, x, z, dae["p"], u], [dae["ode"], alg, ca.SX(0, 1),
                                                            ca.SX(0, 1)],
                    ca.dyn_in(), ca.dyn_out())
    return compile_function(f, with_jacobian=True), False


def _schur_jacobian(jac: ca.Function) -> ca.Function:
    """The DAE Jacobian (signature of ``Function.jacobian()``) in the form whose Newton matrix
    factorises without fill (module docstring, *Newton matrix*): d(ode)/dx replaced by the Schur
    complement fx - fz D^-1 gx, d(ode)/dz by a structural zero; gx = d(alg)/dx and the diagonal
    D = d(alg)/dz unchanged.  Returned unchanged when d(alg)/dz is not diagonal."""
    names = jac.name_out()
    k = {nm: i for i, nm in enumerate(names)}
    if not jac.sparsity_out(k["jac_alg_z"]).is_diag():
        return jac
    ins = jac.mx_in()
    outs = jac.call(ins)
    fx, fz, gx, gz = (outs[k[nm]] for nm in ("jac_ode_x", "jac_ode_z", "jac_alg_x", "jac_alg_z"))
    outs[k["jac_ode_x"]] = fx - ca.mtimes(fz, gx / ca.repmat(ca.diag(gz), 1, gx.size2()))
    outs[k["jac_ode_z"]] = ca.MX(*fz.shape)
    return ca.Function(jac.name(), ins, outs, jac.name_in(), names)


def _alg_is_identity(model: SamaraModel) -> bool:
    """Whether the algebraic equations are alg(x, z, p) = z exactly (the ``no_induction``
    presets: the induced velocities are zero), checked on the SX graph, element by element."""
    alg, z = model.dae.get("alg"), model.sym_z
    if alg is None or model.n == 0 or alg.shape != z.shape:
        return False
    return all(ca.is_equal(alg[k], z[k]) for k in range(model.n))


def _reduced_ode(dae, model: SamaraModel):
    """The ODE dx/dt = ode(x, 0, p) for CVODES when alg = z (:func:`_alg_is_identity`): an MX
    call of the compiled DAE ``dae`` at z = 0, whose Jacobian d(ode)/dx CasADi takes from the
    compiled Jacobian in the same library (the d/dp blocks, NaN there, are not asked for: CVODES
    computes no sensitivities here).  That library's Jacobian is the Schur form of
    :func:`_schur_jacobian`, fx - fz D^-1 gx, which is d(ode)/dx exactly here only because
    alg = z makes gx = 0 and D = I."""
    x = ca.MX.sym("x", NX)
    p = ca.MX.sym("p", dae.size1_in(3))
    ode = dae(0.0, x, ca.DM.zeros(model.n), p, ca.DM(0, 1))[0]
    return {"x": x, "p": p, "ode": ode}


def get_simulator(model, rtol, atol, dt, n_chunk, codegen=False) -> Simulator:
    cache = _SIMULATORS.get(model)
    if cache is None:
        while len(_SIMULATORS) >= MAX_CACHED_MODELS:
            del _SIMULATORS[next(iter(_SIMULATORS.keys()))]  # the oldest model's simulators
        cache = _SIMULATORS[model] = {}
    key = (float(rtol), float(atol), float(dt), int(n_chunk), bool(codegen))
    if key not in cache:
        cache[key] = Simulator(model, rtol, atol, dt, n_chunk, codegen)
    return cache[key]


# ---------------------------------------------------------------------------------------------
# simulate
# ---------------------------------------------------------------------------------------------
def _bad_sample(x) -> str | None:
    if not np.all(np.isfinite(x)):
        return "non-finite state"
    if np.linalg.norm(x[SL_VEL]) > MAX_SPEED_M_S:
        return f"blow-up: |v_b| > {MAX_SPEED_M_S:g} m/s"
    if np.linalg.norm(x[SL_OMEGA]) > MAX_SPIN_RAD_S:
        return f"blow-up: |omega_b| > {MAX_SPIN_RAD_S:g} rad/s"
    return None


def _hermite(t0, t1, y0, y1, d0, d1, t):
    h = t1 - t0
    s = (t - t0) / h
    h00, h10 = 2 * s**3 - 3 * s**2 + 1, s**3 - 2 * s**2 + s
    h01, h11 = -2 * s**3 + 3 * s**2, s**3 - s**2
    return h00 * y0 + h10 * h * d0 + h01 * y1 + h11 * h * d1


def _ground_crossing(t0, t1, x0, x1, d0, d1):
    """Time and state where Z = 0 between two samples (cubic Hermite, bisection + secant)."""
    a, b = t0, t1
    za, zb = x0[2], x1[2]
    tc = b
    for _ in range(60):
        tc = a + (b - a) * za / (za - zb) if za != zb else 0.5 * (a + b)
        tc = min(max(tc, a + 1e-3 * (b - a)), b - 1e-3 * (b - a)) if b - a > 1e-15 else tc
        zc = _hermite(t0, t1, x0[2], x1[2], d0[2], d1[2], tc)
        if abs(zc) < 1e-12 or b - a < 1e-14:
            break
        if zc > 0:
            a, za = tc, zc
        else:
            b, zb = tc, zc
    xc = _hermite(t0, t1, x0, x1, d0, d1, tc)
    xc[2] = 0.0
    xc[SL_QUAT] /= np.linalg.norm(xc[SL_QUAT])
    return tc, xc


def diagnose_induction_fold(model: SamaraModel, sim: Simulator, x, z, p, dt,
                            t0: float = 0.0) -> str | None:
    """Why IDAS failed, when the cause is a fold of the quasi-steady induction balance.

    With quasi-steady inflow the N strip balances alg(x, z) = 0 are algebraic equations, and each
    strip's residual depends on its own induced velocity only.  Where a strip's balance has a
    second root next to the one being followed, the two are about to merge (a fold): beyond it
    the followed root no longer exists, the induced velocity would have to jump, and an index-1
    DAE cannot be integrated through it (IDAS's corrector fails at ever smaller steps).  This
    happens near hover (axial inflow U -> 0 with the seed spinning, e.g. a flat release with
    spin), at a strip near the spin axis.  What bends the balance there is the section's stall:
    the momentum side U^2 C_T rises with w (:mod:`dynamics.induction`), and so does the
    blade-element side where the strip works past the angle of maximum lift, where a larger
    induced velocity (a smaller angle of attack) *raises* the lift and the thrust; the balance of
    such a strip is not monotone in w and can have three roots, two of which merge.

    The check re-integrates the last output interval in 50 steps and the step that fails again in
    10 times finer steps, three times over (to ~0.1 us of the failure: the fold is approached
    as the square root of the distance, so the last state before a coarse step that fails can
    still be far from it), takes the last state reached and scans every strip's residual over
    z_k +- max(|z_k|, 0.02 m/s); a second root within that band, or a slope d(res_k)/dz_k at
    the root below 0.1 of the strips' median, is reported, with the strip's angle of attack and
    whether its thrust grows with w there (the stall, named).  Returns a sentence or None (no
    fold found: another cause).
    """
    if model.dae_dynamic_inflow is not None or model.n == 0:
        return None
    xs, zs, t_sub = np.asarray(x, float), np.asarray(z, float), 0.0
    h, n_steps = dt / 50, 50
    for _level in range(4):  # steps of dt/50, dt/500, dt/5000, dt/50000
        try:
            fine = Simulator(model, sim.rtol, sim.atol, h, 1)
        except RuntimeError:
            break
        failed = False
        for _k in range(n_steps):
            try:
                X1, Z1 = fine.integrate(1, xs, zs, p)
            except RuntimeError:
                failed = True
                break
            if not (np.all(np.isfinite(X1)) and np.all(np.isfinite(Z1))):
                break
            xs, zs, t_sub = X1[0], Z1[0], t_sub + h
        if not failed:
            break
        h, n_steps = h / 10, 10
    band = np.maximum(np.abs(zs), 0.02)
    grid = np.linspace(-1.0, 1.0, 801)
    res = np.array([np.array(model.alg(xs, zs + g * band, p)).ravel() for g in grid])  # (801, N)
    sgn = np.sign(res)
    found = []
    for k in range(model.n):
        roots = grid[np.flatnonzero(sgn[1:, k] != sgn[:-1, k])] * band[k] + zs[k]
        others = roots[np.abs(roots - zs[k]) > 2.0 * (grid[1] - grid[0]) * band[k]]
        if others.size:
            found.append((float(np.min(np.abs(others - zs[k]))), k, roots))
    # the fold itself: the followed root's slope d(res_k)/dz_k collapses against the others'
    eps = 1e-7 * np.maximum(np.abs(zs), 1e-3)
    slope = (np.array(model.alg(xs, zs + eps, p)).ravel()
             - np.array(model.alg(xs, zs - eps, p)).ravel()) / (2 * eps)
    ratio = np.abs(slope) / max(float(np.median(np.abs(slope))), 1e-300)
    if not found and float(np.min(ratio)) < 0.1:
        k = int(np.argmin(ratio))
        found.append((math.nan, k, np.array([zs[k]])))
    if not found:
        return None
    gap, k, roots = min(found, key=lambda f: (math.isnan(f[0]), f[0]))
    q = xs[SL_QUAT]
    R = rotation_matrix(q / np.linalg.norm(q))
    n_up = R[2]
    U = float(-np.dot(xs[SL_VEL], n_up))
    spin = float(np.dot(xs[SL_OMEGA], n_up))
    y_k = (k + 0.5) * float(model.seed.span) / model.n
    what = (f"a second root lies {gap:.2g} m/s from its induced velocity {zs[k]:.3g} m/s"
            if math.isfinite(gap) else
            f"the slope of its residual at its induced velocity {zs[k]:.3g} m/s has fallen to "
            f"{ratio[k]:.2g} of the other strips' median")
    return (f"the quasi-steady induction balance of strip {k + 1}/{model.n} (y1 = "
            f"{1e3 * y_k:.1f} mm) folds at t = {t0 + t_sub:.3g} s (axial inflow {U:.3g} m/s, spin "
            f"{spin:.3g} rad/s: near hover): {what}{_stall_text(model, xs, zs, p, k)}; the "
            f"induced velocity would have to jump, which an index-1 DAE cannot do.  Dynamic "
            f"inflow (--inflow dynamic) integrates it as a state and passes through")


def _stall_text(model, x, z, p, k) -> str:
    """Why strip k's balance bends (for :func:`diagnose_induction_fold`): its angle of attack
    and, when its section thrust grows with its induced velocity, the stall that makes it."""
    dw = 1e-4 * max(abs(float(z[k])), 1e-2)
    out = []
    for s in (-1.0, 1.0):
        zz = np.array(z, float)
        zz[k] += s * dw
        _, _, alpha, cl, _, thrust = model.loads(x, zz, p)
        out.append((float(alpha[k]), float(cl[k]), float(thrust[k])))
    (a0, c0, t0), (a1, c1, t1) = out
    alpha = 0.5 * (a0 + a1)
    if not (t1 > t0 and a1 != a0 and (c1 - c0) / (a1 - a0) < 0.0):
        return f" (angle of attack {alpha:.3g} deg)"
    return (f"; its section works past the angle of maximum lift (angle of attack {alpha:.3g} "
            f"deg, lift slope {(c1 - c0) / (a1 - a0) * 180 / math.pi:.2g} per rad), so its "
            f"thrust grows with its induced velocity and the balance has more than one root "
            f"(stall)")


@single_threaded
def simulate(model: SamaraModel, duration: float, *, x0=None, release=None, p=None, wind=None,
             height=None, t_out=None, rtol=None, atol=None, tolerances=None, chunk=None,
             steady=None, progress=False, z0=None, codegen=False) -> SimulationResult:
    """Integrate a release of ``model`` for up to ``duration`` seconds.

    Parameters
    ----------
    model : SamaraModel
    duration : float
        Longest simulated time (s).
    x0 : array (13,), optional
        Initial differential state; overrides ``release`` (its Z is replaced by ``height`` if given).
    release : str or dict, optional
        See :func:`release_state` (default: the paper's ``vertical``).
    p : array, optional
        Parameter vector (default ``model.p0``).
    wind : (2,) m/s, optional
        Uniform horizontal wind (inertial X, Y); None keeps ``p``'s.
    height : float, optional
        Release height Z (m); given, the run stops on the ground plane Z = 0.
    t_out : float or array, optional
        Output spacing (s) or a uniform grid starting at 0; default 200 Hz.
    rtol, atol : float
        IDAS tolerances (default 1e-6 / 1e-8); ``tolerances="paper"`` gives 1e-3 / 1e-6.
    chunk : float, optional
        None (default): one IDAS run over the whole duration (towards the ground, runs sized to
        the remaining height, see the module docstring).  A length (s, rounded to whole output
        samples) restarts IDAS every chunk, as 0.2.0 did.
    steady : SteadyDetector, optional
        Detect (and optionally stop at) steady autorotation.
    progress : bool or callable
        True draws a bar on stderr; a callable gets ``(t, duration)`` after each chunk.
    z0 : array (N,), optional
        Guess for the initial induced velocities (the quasi-steady balance is solved from it);
        with ``physics.inflow = "dynamic"`` they are states and ``z0`` is their initial value.
    codegen : bool
        JIT-compile the integrator (slow first call; see :class:`Simulator`).

    Returns
    -------
    SimulationResult
    """
    wall0 = time.perf_counter()
    base_r, base_a = TOLERANCES[tolerances or "default"]
    rtol = base_r if rtol is None else float(rtol)
    atol = base_a if atol is None else float(atol)
    p = np.array(model.p0 if p is None else p, dtype=float)
    if wind is not None:
        p[model.param_index("wind[0]")] = float(wind[0])
        p[model.param_index("wind[1]")] = float(wind[1])
    if t_out is None:
        dt = DEFAULT_OUTPUT_SPACING_S
    elif np.ndim(t_out) == 0:
        dt = float(t_out)
    else:
        g = np.asarray(t_out, float)
        dt = float(g[1] - g[0])
        if abs(g[0]) > 1e-12 or np.max(np.abs(np.diff(g) - dt)) > 1e-9 * dt:
            raise InvalidInput("t_out must be a spacing or a uniform grid starting at 0")
        duration = min(duration, float(g[-1]))
    if dt <= 0 or duration <= 0:
        raise InvalidInput("duration and output spacing must be positive")
    n_total = int(round(duration / dt))
    if abs(n_total * dt - duration) > 1e-9 * max(duration, 1.0):
        n_total = int(math.ceil(duration / dt - 1e-9))
    # one IDAS run over the whole duration unless ``chunk`` asks for restarts; the 1 s chunk is
    # what a failure is located with (and the steady-stop check's spacing)
    n_chunk = max(1, min(int(round((1.0 if chunk is None else chunk) / dt)), n_total))

    if x0 is None:
        x_init, zg = release_state(model, release, height=height or 0.0, p=p)
    else:
        x_init = np.array(x0, dtype=float).copy()
        zg = None
        if height is not None:
            x_init[2] = float(height)
    x_init[SL_QUAT] /= np.linalg.norm(x_init[SL_QUAT])
    if z0 is not None:
        zg = np.asarray(z0, float)

    sim = get_simulator(model, rtol, atol, dt, n_chunk, codegen)
    if model.dae_dynamic_inflow is not None and z0 is not None:
        # with dynamic inflow the induced velocities are states: start from the given ones
        z_init, res0 = np.asarray(z0, float).copy(), 0.0
    else:
        z_init, res0 = sim.consistent_z(x_init, p, zg)
    Ts, Xs, Zs = [np.array([0.0])], [x_init[None, :]], [z_init[None, :]]
    status, message, failure_time = "completed", "", None
    last_good_t, last_good = 0.0, x_init
    ground_time = None
    stats = {"chunks": 0, "idas_runs": 0, "initial_alg_residual": res0, "output_spacing_s": dt,
             "chunk_s": None if chunk is None else n_chunk * dt, "codegen": bool(codegen),
             "compile_time_s": sim.compile_time_s, "integrator": sim.plugin,
             "reduced_ode": sim.reduced,
             "max_steps_per_output_interval": sim.max_num_steps}
    bar = ProgressBar(duration) if progress is True else None
    t_now, x, z = 0.0, x_init.copy(), z_init

    def run_length(n_left, height_left):
        """Output samples of the next IDAS run (module docstring, *One run*)."""
        if chunk is not None or (steady is not None and steady.stop):
            return min(n_chunk, n_left)
        if height is None:
            return n_left
        # towards the ground: long enough to fall the remaining height at a slow seed's descent,
        # in whole powers of two of the 1 s chunk (so that the integrators built are reused)
        need = max(height_left, 0.0) / SLOW_DESCENT_M_S / (n_chunk * dt)
        return min(n_left, n_chunk * 2 ** max(0, math.ceil(math.log2(max(need, 1.0)))))

    if res0 > 1e-8 * max(1.0, float(np.max(np.abs(z_init))) if z_init.size else 1.0):
        status, failure_time = "failed", 0.0
        message = (f"no consistent initial induced velocity: Newton on alg(x0, z, p) = 0 left a "
                   f"residual {res0:.3g}")
    n_done = 0
    while status == "completed" and n_done < n_total:
        n = run_length(n_total - n_done, float(x[2]))
        X, Z, err, runs = _integrate_located(sim, n, n_chunk, x, z, p)
        stats["idas_runs"] += runs
        t_chunk = t_now + dt * np.arange(1, X.shape[0] + 1)
        # blow-up / NaN checks
        cut = X.shape[0]
        bad = None
        flags = (~np.all(np.isfinite(X), axis=1)
                 | (np.linalg.norm(X[:, SL_VEL], axis=1) > MAX_SPEED_M_S)
                 | (np.linalg.norm(X[:, SL_OMEGA], axis=1) > MAX_SPIN_RAD_S))
        if flags.any():
            cut = int(np.argmax(flags))
            bad = _bad_sample(X[cut])
        X, Z, t_chunk = X[:cut], Z[:cut], t_chunk[:cut]
        # ground (checked before a failure: a run that failed after landing has landed)
        if height is not None and X.shape[0]:
            below = np.flatnonzero(X[:, 2] <= 0.0)
            if below.size:
                k = int(below[0])
                xa = X[k - 1] if k > 0 else x
                za = Z[k - 1] if k > 0 else z
                ta = t_chunk[k - 1] if k > 0 else t_now
                d = sim.ode_samples(np.vstack([xa, X[k]]), np.vstack([za, Z[k]]), p)
                tc, xc = _ground_crossing(ta, t_chunk[k], xa, X[k], d[0], d[1])
                s = (tc - ta) / (t_chunk[k] - ta)
                zc = (1 - s) * za + s * Z[k]
                X = np.vstack([X[:k], xc])
                Z = np.vstack([Z[:k], zc])
                t_chunk = np.append(t_chunk[:k], tc)
                status, ground_time = "ground", float(tc)
                message = f"reached the ground (Z = 0) at t = {tc:.6g} s"
        Ts.append(t_chunk)
        Xs.append(X)
        Zs.append(Z)
        stats["chunks"] += 1
        if X.shape[0]:
            last_good_t, last_good = float(t_chunk[-1]), X[-1].copy()
        if status == "ground":
            break
        if err is not None or bad is not None:
            status = "failed"
            failure_time = float(t_now + dt * (cut + 1)) if bad else float(t_now + dt * (X.shape[0] + 1))
            why = bad if bad else _idas_failure_text(err, sim)
            failure_time = min(failure_time, duration)
            message = (f"integration failed between t = {last_good_t:.6g} s and "
                       f"{failure_time:.6g} s: {why}; last good state: {_state_text(last_good)}")
            break
        n_done += n
        t_now = float(t_chunk[-1])
        X[-1, SL_QUAT] /= np.linalg.norm(X[-1, SL_QUAT])  # renormalised between runs
        x = X[-1].copy()
        z = Z[-1].copy()
        if steady is not None and steady.stop:
            tt = np.concatenate(Ts)
            XX = np.vstack(Xs)
            desc, spin = _descent_spin(XX)
            if steady.steady_at_end(tt, desc, spin):
                status = "steady"
                message = "stopped at a steady state"
                break
        if bar is not None:
            bar.update(t_now)
        elif callable(progress):
            progress(t_now, duration)
    if bar is not None:
        bar.close()
    t = np.concatenate(Ts)
    X = np.vstack(Xs)
    Z = np.vstack(Zs)
    if (status == "failed" and ("IDAS error" in message or "step-size collapse" in message)
            and "failure_cause" not in stats):
        why = diagnose_induction_fold(model, sim, X[-1], Z[-1], p, dt, float(t[-1]))
        if why:
            message += f"; cause: {why}"
            stats["failure_cause"] = "induction_fold"
    if status == "failed" and "failure_cause" not in stats:
        stats["failure_cause"] = _failure_cause(message)
    if status == "completed":
        message = f"integrated {t[-1]:.6g} s"
    derived = _derived(model, sim, t, X, Z, p)
    steady_time = steady_height = None
    intervals, end_state = (), None
    if steady is not None and status != "failed":
        intervals, end_state = _steady_analysis(model, t, X, p, derived, steady)
        intervals = tuple(intervals)
        if intervals and intervals[-1].to_end:
            steady_time = intervals[-1].start_time_s
            steady_height = intervals[-1].height_fallen_at_start_m
            if status == "steady":
                message = f"stopped at a steady {intervals[-1].classification.value}"
    derived.pop("_tip_b")
    success = status != "failed"
    return SimulationResult(
        success=success, message=message, status=status, t=t, x=X, z=Z,
        failure_time=failure_time, last_good_state=None if success else last_good,
        last_good_time=None if success else last_good_t, reached_ground=status == "ground",
        ground_time=ground_time, steady_time=steady_time, steady_height=steady_height,
        wall_time_s=time.perf_counter() - wall0, rtol=rtol, atol=atol, stats=stats,
        steady_intervals=intervals, end_state=end_state, **derived)


def _integrate_located(sim, n, n_chunk, x, z, p):
    """n samples from (x, z) in one IDAS run: (X, Z, error text or None, IDAS runs made).

    On an IDAS error the run is redone from its start in chunks of ``n_chunk`` samples and the
    chunk that fails one sample at a time, so that the good part of the trajectory and the
    failure's location (to the output spacing) are kept.  If the redo gets through (a different
    step history), the error is dropped and the redone samples are returned."""
    try:
        X, Z = sim.integrate(n, x, z, p)
        return X, Z, None, 1
    except RuntimeError as exc:
        err = str(exc).strip().splitlines()[-1]
    runs = 1
    Xl, Zl = [], []
    xs, zs, left = x, z, n
    step = n_chunk if n_chunk < n else 1
    while left > 0:
        k = min(step, left)
        runs += 1
        try:
            X1, Z1 = sim.integrate(k, xs, zs, p)
        except RuntimeError:
            if k == 1:
                break
            step = 1  # this chunk fails: redo it one sample at a time
            continue
        Xl.append(X1)
        Zl.append(Z1)
        xs, zs, left = X1[-1], Z1[-1], left - k
    X = np.vstack(Xl) if Xl else np.zeros((0, NX))
    Z = np.vstack(Zl) if Zl else np.zeros((0, sim.model.n))
    return X, Z, (None if left == 0 else err), runs


def _idas_failure_text(err, sim) -> str:
    if err and "TOO_MUCH_WORK" in err:
        return (f"step-size collapse (IDAS needed more than {sim.max_num_steps} steps for one "
                f"{sim.dt:g} s output interval, a mean step below {sim.dt / sim.max_num_steps:.2g} s: "
                f"a runaway or a singular state)")
    return f"IDAS error ({err})"


def _state_text(x) -> str:
    x = np.asarray(x, float)
    return (f"Z = {x[2]:.4g} m, |v_b| = {np.linalg.norm(x[SL_VEL]):.4g} m/s, "
            f"|omega_b| = {np.linalg.norm(x[SL_OMEGA]):.4g} rad/s")


def _descent_spin(X):
    q = X[:, SL_QUAT]
    R = np.array(quat_to_rotation((q[:, 0], q[:, 1], q[:, 2], q[:, 3])))  # (3, 3, n)
    v_i = np.einsum("ijn,nj->ni", R, X[:, SL_VEL])
    n_up = R[2].T  # (n, 3): third row of R = R^T e_Z
    return -v_i[:, 2], np.sum(X[:, SL_OMEGA] * n_up, axis=1)


class _VerticalAcceleration:
    """a_i,Z = (R (dv_b/dt + omega_b x v_b))_Z at every sample, evaluated when called (the ODE
    at every sample: ``sim.ode_samples``).  Holds the model, so the result can be asked later."""

    def __init__(self, model, sim, X, Z, p):
        self._model, self._sim, self._X, self._Z = model, sim, X, Z
        self._p = np.asarray(p, float).copy()

    def __call__(self) -> np.ndarray:
        X = self._X
        if not len(X):
            return np.zeros(0)
        q = X[:, SL_QUAT]
        R = np.array(quat_to_rotation((q[:, 0], q[:, 1], q[:, 2], q[:, 3])))
        xdot = self._sim.ode_samples(X, self._Z, self._p)
        a_b = xdot[:, SL_VEL] + np.cross(X[:, SL_OMEGA], X[:, SL_VEL])
        return np.einsum("ijn,nj->ni", R, a_b)[:, 2]


def _derived(model, sim, t, X, Z, p) -> dict:
    q = X[:, SL_QUAT]
    R = np.array(quat_to_rotation((q[:, 0], q[:, 1], q[:, 2], q[:, 3])))  # R[i, j, n]
    v_b, om = X[:, SL_VEL], X[:, SL_OMEGA]
    v_i = np.einsum("ijn,nj->ni", R, v_b)
    n_up = R[2].T
    _, com, _, _ = model.mass_numeric(p)
    P = ParamView(model.param_names, np.asarray(p, float).ravel())
    # the tip point of dynamics.quantities: the one the disc radius and the BEM balance use
    tip_b = np.array([float(c) for c in tip_point_b(strips(P, model.structure), com, P["span"])])
    tip_i = X[:, 0:3] + np.einsum("ijn,j->ni", R, tip_b)
    return {
        "v_i": v_i,
        "tip_i": tip_i,
        "coning_deg": np.degrees(np.arcsin(np.clip(n_up[:, 1], -1, 1))),
        "pitch_deg": np.degrees(np.arcsin(np.clip(-n_up[:, 0], -1, 1))),
        "spin_rad_s": np.sum(om * n_up, axis=1),
        "descent_m_s": -v_i[:, 2],
        "az_source": _VerticalAcceleration(model, sim, X, Z, p),
        "drift_m": np.hypot(X[:, 0] - X[0, 0], X[:, 1] - X[0, 1]),
        "_tip_b": tip_b,
    }


# ---------------------------------------------------------------------------------------------
# Output files
# ---------------------------------------------------------------------------------------------
def write_outputs(result: SimulationResult, out_dir, model: SamaraModel, inputs: dict,
                  equilibria=()) -> Path:
    """Write ``trajectory.csv``, ``summary.json`` and figures (PNG + PDF) into ``out_dir``.

    ``equilibria`` (the model's roots, ``SolveResult.equilibria``) are drawn in the descent and
    spin figures (:mod:`eqsolve.figures.trajectory`).

    Everything is written into a hidden folder next to ``out_dir`` and swapped into place at the
    end (:func:`eqsolve._io.atomic_output_dir`), so a failure leaves no half-written result.  An
    existing ``out_dir`` is replaced only if samara wrote it (or it is empty).
    """
    out = Path(out_dir)
    with atomic_output_dir(out) as tmp:  # checks out, writes beside it, swaps atomically
        write_trajectory_csv(tmp / "trajectory.csv", result)
        summary = write_summary_json(tmp / "summary.json", result, model, inputs)
        from .figures.common import provenance
        from .figures.trajectory import simulation_figures

        simulation_figures(result, tmp, provenance(
            "samara simulate", summary["inputs"], success=result.success,
            failure_reason=result.failure_reason), equilibria=equilibria,
            mirror_symmetric=model.reflection_symmetric)
    return out


# FAILURE_CAUSES, _failure_cause and short_failure live in eqsolve.simulate_output (below the
# figures, which name a failure without importing this module); imported above.
