"""The assembled samara model: symbolic body-frame DAE and its named CasADi Functions.

State order (differential, 13)::

    x = [x_i (3, m, inertial COM position), q (4, attitude quaternion, scalar first),
         v_b (3, m/s, body COM velocity), omega_b (3, rad/s, body angular velocity)]

Algebraic states (N, one per strip): ``w`` the induced velocity (m/s) of each strip, positive when
it slows the air rising through the descending disc (:mod:`dynamics.induction`); with
``physics.induction = none`` the algebraic equations are simply w = 0.

Parameters ``p``: every numeric seed field by name (:mod:`dynamics.parameters`).

Functions (all SX, expandable, code-generable)::

    ode(x, z, p) -> xdot        alg(x, z, p) -> res (N)
    core(v_b, v_air_b, omega_b, n_up_b, z, p) -> (vdot_b, omegadot_b, res)
        the body-frame equations with the attitude entering only through the upward vertical
        n_up_b = -g_b/|g_b| (used by the equilibrium and the linearisation)
    loads(x, z, p) -> (F_b, T_b, alpha_deg (N), cl, cd, thrust)   aero loads only, for inspection
    mass(p) -> (M, com (3), I (3x3))

Compact graph (issue 14): ``compact_functions()`` gives the same DAE and its chain-rule Jacobian
over the mapped strip kernel (MX), of (x, z, p) and, as ``dae_g``/``jac_g``, of (x, z, pg) with
pg = [p; geometry(p)] (:meth:`SamaraModel.geometry_function`, :meth:`SamaraModel.extended_params`)
so that the parameter-only geometry is computed once per parameter value.

Why this module is long: the three layers, the inlined SX graph every solver uses and the compact
graph with its hand-written chain rule must agree to rounding, so they are built side by side from
the same layer Functions; the code-generation cache that compiles them sits beside them.
"""

from __future__ import annotations

import hashlib
import logging
import math
import os
import subprocess
import tempfile
from dataclasses import dataclass
from pathlib import Path

import casadi as ca
import numpy as np

from . import _math as m
from .blade_element import _interface_difference, nut_drag
from .geometry import strips
from .induction import disc_axis
from .layout import (NX, SL_OMEGA, SL_POS, SL_QUAT, SL_VEL, STATE_NAMES,  # noqa: F401
                     pack_state, unpack_state)
from .mass_properties import mass_properties
from .parameters import ParamView, seed_parameters, structure_of
from .physics import PhysicsOptions, get_physics
from .quantities import tip_point_b
from .rigid_body import (
    accelerations,
    added_mass_matrix,
    body_to_inertial,
    inertial_to_body,
    quat_derivative,
    quat_to_rotation,
)
from .section_aero import bind_section_parameters, load_airfoil, section_parameters
from .spin_disc import aero_disc_normal
from .seed import Seed
from .strip_terms import (
    BODY_FIELDS,
    DIAG_FIELDS,
    NB,
    NOUT,
    OUT_FIELDS,
    STRIP_FIELDS,
    SUM_ROWS,
    body_vector,
    strip_terms,
)
from .wind import UniformWind

log = logging.getLogger(__name__)

# the state layout lives in dynamics.layout; these names stay importable from here


@dataclass
class _Expr:
    vdot: tuple
    wdot: tuple
    res: object
    F: tuple
    T: tuple
    loads: object
    disc_radius: object = None


class SamaraModel:
    """A seed + physics options turned into CasADi Functions.

    Parameters
    ----------
    seed : Seed
    physics : str or PhysicsOptions
        A preset name (``default``, ``paper``, ...) or options.
    """

    def __init__(self, seed: Seed, physics="default", wind=(0.0, 0.0), wind_field=None):
        self.seed = seed
        # issue 19: the wind field (dynamics.wind); None is the uniform wind (wind[0], wind[1])
        self.wind_field = wind_field if wind_field is not None else UniformWind()
        self.physics: PhysicsOptions = get_physics(physics)
        self.structure = structure_of(seed)
        self.polar = load_airfoil(self.physics.airfoil or seed.airfoil)
        if self.physics.nut_drag and seed.nut.size is None:
            # a point nut has no frontal area; the term is simply absent (documented)
            self._nut_drag = False
        else:
            self._nut_drag = self.physics.nut_drag
        self.p_dict = seed_parameters(seed, self._coefficients(), wind)
        self.p_dict.update(self.wind_field.parameters())  # empty for the uniform wind
        self.param_names = list(self.p_dict)
        self.n = seed.panels
        self.p0 = np.array(list(self.p_dict.values()), dtype=float)
        self._build()

    @property
    def reflection_symmetric(self) -> bool:
        """True when the equations are equivariant under the reflection z_b -> -z_b through the
        wing plane (v_b, n_up_b -> S v, S n; omega_b -> -S omega): a planar body of a symmetric
        section (:attr:`SectionPolar.is_symmetric`), untwisted, in still air.  Every equilibrium
        then has a *mirror twin* with the other face up, the same descent speed, coning and pitch
        and the opposite spin sign: physically the same state of the same seed."""
        pf = self.seed.planform
        twist = pf.twist_deg.values if pf.twist_deg is not None else ()
        wind = (self.p_dict["wind[0]"], self.p_dict["wind[1]"])
        return bool(self.polar.is_symmetric and not any(twist) and not any(wind)
                    and self.wind_field.uniform)

    # -- parameters ----------------------------------------------------------------------------
    def _coefficients(self) -> dict:
        """The physics coefficients and the section's own parameters (``revolving`` sections
        expose their constants, :func:`dynamics.section_aero.section_parameters`)."""
        return {**self.physics.coefficient_values(), **section_parameters(self.polar)}

    def param_index(self, name: str) -> int:
        try:
            return self.param_names.index(name)
        except ValueError:
            raise KeyError(f"no model parameter {name!r}; parameters: "
                           f"{', '.join(self.param_names)}") from None

    def params(self, seed: Seed | None = None, wind=None) -> np.ndarray:
        """Parameter vector for another seed of the same structure (e.g. after --set)."""
        if seed is None and wind is None:
            return self.p0.copy()
        seed = seed or self.seed
        if structure_of(seed) != self.structure:
            raise ValueError("the seed's structure (panels, planform kind, table stations) "
                             "differs from the model's: build a new SamaraModel")
        w = wind if wind is not None else (self.p_dict["wind[0]"], self.p_dict["wind[1]"])
        d = seed_parameters(seed, self._coefficients(), w)
        d.update(self.wind_field.parameters())
        return np.array(list(d.values()), dtype=float)

    # -- symbolic assembly ---------------------------------------------------------------------
    # Three layers (dynamics.strip_terms): the body layer (strip geometry, mass properties, disc
    # axis), the per-strip kernel mapped over the strips (casadi Function.map) and the coupling
    # layer (sums, slender-body differences, nut, gravity, rigid body).  Called on SX symbols the
    # three Functions inline into one SX graph (``ode``, ``alg``, ``core``: what every solver
    # uses); called on MX symbols they stay three call nodes, so generated C holds the kernel
    # once and loops over the strips (``compact_functions``).
    def _geometry_expr(self, P):
        """Parameter-only layer (SX or MX ``P``): the strip table S (STRIP_FIELDS x N), the
        mass vector [M, I (3x3, column-major), added mass (6x6, column-major)], the COM (x1, y1)
        and the tip's quarter-chord point from the COM (3).  Vectorised over the strips, so on
        MX every operation is one node over all strips (a loop in generated C)."""
        st = self.structure
        geo = strips(P, st)
        mp = mass_properties(P, st, geo)
        r_tip = ca.vertcat(*tip_point_b(geo, mp.com, P["span"]))  # dynamics.quantities
        S = ca.horzcat(geo.le, geo.y, geo.chord, geo.twist).T
        added = (added_mass_matrix(geo, mp.com, P["air.density"]) if self.physics.added_mass
                 else ca.DM.zeros(6, 6))
        mass_v = ca.vertcat(mp.mass, ca.reshape(ca.blockcat([list(r) for r in mp.inertia]), 9, 1),
                            ca.reshape(added, 36, 1))
        return S, mass_v, ca.vertcat(mp.com[0], mp.com[1]), r_tip

    def _build_layers(self):
        n = self.n
        p = ca.SX.sym("p", len(self.param_names))
        P = ParamView(self.param_names, p)
        va, om, nu = (ca.SX.sym(s, 3) for s in ("v_air", "omega_b", "n_up"))
        tup = lambda s: (s[0], s[1], s[2])  # noqa: E731
        v_air, omega, n_up = tup(va), tup(om), tup(nu)
        # body vector: O(1) work on the state, the COM and the tip
        g5 = ca.SX.sym("com_tip", 5)
        r_tip = (g5[2], g5[3], g5[4])
        # the aerodynamic disc normal: n_up, or the spin axis (physics.disc_axis; spin_disc)
        n_aero = aero_disc_normal(self.physics.disc_axis, omega, n_up)
        d, R_d, U, Omega = disc_axis(r_tip, n_aero, v_air, omega)
        bv = ca.vertcat(*body_vector((g5[0], g5[1]), P["air.density"], v_air, omega, n_aero,
                                     P["span"] / n, d, R_d, U, Omega))
        self.body_vector_fn = ca.Function("samara_bodyvec", [va, om, nu, p, g5], [bv],
                                          ["v_air", "omega_b", "n_up", "p", "com_tip"], ["b"])
        S, mass_v, com, r_tip_v = self._geometry_expr(P)
        b = self.body_vector_fn(va, om, nu, p, ca.vertcat(com, r_tip_v))
        self.body_layer = ca.Function("samara_body", [va, om, nu, p], [S, b, mass_v],
                                      ["v_air", "omega_b", "n_up", "p"], ["S", "b", "mass"])
        # per-strip kernel
        sk = ca.SX.sym("s", len(STRIP_FIELDS) + 1)
        bk = ca.SX.sym("b", NB)
        polar = bind_section_parameters(self.polar, P)
        out, diag = strip_terms(P, self.physics, polar, tuple(sk[i] for i in range(4)), sk[4],
                                tuple(bk[i] for i in range(NB)))
        self.strip_kernel = ca.Function("samara_strip", [sk, bk, p],
                                        [ca.vertcat(*out), ca.vertcat(*diag)],
                                        ["s", "b", "p"], ["out", "diag"])
        self.strip_map = self.strip_kernel.map(n, "serial")
        # coupling layer: the strip sums (vectorised) and the O(1) rigid body
        vb = ca.SX.sym("v_b", 3)
        bc, mc, ft = ca.SX.sym("b", NB), ca.SX.sym("mass", 46), ca.SX.sym("FT", 7)
        wr = ca.SX.sym("wind_rate_b", 3)
        vdot, wdot, F_a, T_a = self._rigid(P, tup(vb), v_air, omega, n_up, bc, mc, ft, wr)
        self.rigid_layer = ca.Function(
            "samara_rigid", [vb, va, om, nu, p, bc, mc, ft, wr],
            [ca.vertcat(*vdot, *wdot), ca.vertcat(*F_a, *T_a)],
            ["v_b", "v_air", "omega_b", "n_up", "p", "b", "mass", "FT", "wind_rate_b"],
            ["acc", "FT_all"])
        Sc, Oc = ca.SX.sym("S", len(STRIP_FIELDS), n), ca.SX.sym("O", NOUT, n)
        FT = self._strip_sums(Sc, bc, Oc)
        acc, FTn = self.rigid_layer(vb, va, om, nu, p, bc, mc, FT, wr)
        self.couple_layer = ca.Function(
            "samara_couple", [vb, va, om, nu, p, Sc, bc, mc, Oc, wr],
            [acc[0:3], acc[3:6], FTn[0:3], FTn[3:6]],
            ["v_b", "v_air", "omega_b", "n_up", "p", "S", "b", "mass", "O", "wind_rate_b"],
            ["vdot", "omegadot", "F_b", "T_b"])

    def _slender_weights(self, S, b):
        """Spanwise stations of the slender-body load: 1, y (for T_x) and -x0 (for T_y) at the
        mid-chord points, as columns (SX or MX)."""
        com_x, com_y = b[BODY_FIELDS.index("com_x")], b[BODY_FIELDS.index("com_y")]
        x0 = (S[0, :] - com_x + 0.5 * S[2, :]).T
        y = (S[1, :] - com_y).T
        return y, x0

    def _strip_sums(self, S, b, O):
        """Aerodynamic force and torque about the COM from the strips, without the nut:
        [F_b (3), T_b (3), sum of M_y] (SX or MX), each component summed group by group
        (section loads, other strip terms, slender-body interface terms f_z = u_y (D G))."""
        FT = [ca.sum2(O[i, :]) + ca.sum2(O[j, :]) for i, j in SUM_ROWS]
        if self.physics.slender_body:
            u_y = O[OUT_FIELDS.index("sb_u_y"), :].T
            G = O[OUT_FIELDS.index("sb_G"), :].T
            f_z = u_y * ca.mtimes(_sparse_interface_difference(self.n), G)
            y, x0 = self._slender_weights(S, b)
            FT[2] = FT[2] + ca.sum1(f_z)
            FT[3] = FT[3] + ca.sum1(y * f_z)
            FT[4] = FT[4] - ca.sum1(x0 * f_z)
        return ca.vertcat(*FT, ca.sum2(O[OUT_FIELDS.index("M_y"), :]))

    def _rigid(self, P, v_b, v_air, omega, n_up, b, mass_v, FT, wind_rate_b):
        """Nut, gravity and the rigid-body accelerations from the strip sums (O(1))."""
        com = (b[BODY_FIELDS.index("com_x")], b[BODY_FIELDS.index("com_y")])
        rho = b[BODY_FIELDS.index("rho")]
        F = [FT[i] for i in range(3)]
        T = [FT[3 + i] for i in range(3)]
        if self._nut_drag:
            r_n = (P["nut.position[0]"] - com[0], P["nut.position[1]"] - com[1], 0.0)
            size = (P["nut.size[0]"], P["nut.size[1]"], P["nut.size[2]"])
            f_n = nut_drag(rho, r_n, size, v_air, omega, P["physics.nut_cd"])
            t_n = m.cross(r_n, f_n)
            F = [F[i] + f_n[i] for i in range(3)]
            T = [T[i] + t_n[i] for i in range(3)]
        T[1] = T[1] + FT[6]  # the pitching moments join last, as in blade_element.sum_loads
        M = mass_v[0]
        inertia = tuple(tuple(mass_v[1 + 3 * j + i] for j in range(3)) for i in range(3))
        added = ca.reshape(mass_v[10:46], 6, 6) if self.physics.added_mass else None
        Fg = m.add(tuple(F), m.scale(-M * P["gravity"], n_up))
        # the apparent mass reacts to the air-relative acceleration (see ``accelerations``)
        wind_b = m.sub(v_b, v_air)
        T = tuple(T)
        if not self.wind_field.uniform and added is not None:
            # a wind that varies along the path (issue 19): d(v_air)/dt = dv_b/dt + omega x
            # wind_b - R^T dW_i/dt; folded into the term ``accelerations`` subtracts,
            # M_a (omega x wind_b - R^T dW_i/dt, 0), as the equivalent extra force below
            Fg = m.add(Fg, tuple(ca.mtimes(added[0:3, 0:3], wind_rate_b)[i] for i in range(3)))
            T = m.add(T, tuple(ca.mtimes(added[3:6, 0:3], wind_rate_b)[i] for i in range(3)))
        vdot, wdot = accelerations(M, inertia, Fg, T, v_b, omega, added, wind_b=wind_b)
        return vdot, wdot, tuple(F), tuple(T)

    def _core_expr(self, v_b, v_air, omega, n_up, w_ind, p, wind_rate_b=None) -> _Expr:
        """The body-frame equations through the three layers (SX or MX arguments)."""
        S, b, mass_v = self.body_layer(v_air, omega, n_up, p)
        O, D = self.strip_map(ca.vertcat(S, w_ind.T), b, p)
        if wind_rate_b is None:
            wind_rate_b = ca.DM.zeros(3, 1)
        vdot, wdot, F_a, T_a = self.couple_layer(v_b, v_air, omega, n_up, p, S, b, mass_v, O,
                                                 wind_rate_b)
        res = O[0, :].T
        R_d = b[BODY_FIELDS.index("R_d")] if self.physics.induction == "bem" else None
        return _Expr(vdot=vdot, wdot=wdot, res=res, F=F_a, T=T_a, loads=D, disc_radius=R_d)

    def _build(self):
        n = self.n
        self._build_layers()
        x = ca.SX.sym("x", NX)
        z = ca.SX.sym("w", n)
        p = ca.SX.sym("p", len(self.param_names))
        P = ParamView(self.param_names, p)
        self.sym_x, self.sym_z, self.sym_p = x, z, p
        xdot, e = self._state_equations(x, z, p, P)
        opts = {}
        self.ode = ca.Function("ode", [x, z, p], [xdot], ["x", "z", "p"], ["xdot"], opts)
        self.alg = ca.Function("alg", [x, z, p], [e.res], ["x", "z", "p"], ["res"], opts)
        self.dae = {"x": x, "z": z, "p": p, "ode": xdot, "alg": e.res}
        self.dae_dynamic_inflow = None
        if self.physics.inflow == "dynamic" and e.disc_radius is not None:
            xw = ca.vertcat(x, z)
            self.dae_dynamic_inflow = {"x": xw, "p": p,
                                       "ode": ca.vertcat(xdot, self._inflow_rate(e))}
        D = e.loads
        sin_a, cos_a = D[DIAG_FIELDS.index("sin_a"), :].T, D[DIAG_FIELDS.index("cos_a"), :].T
        alpha = 180.0 / np.pi * ca.atan2(sin_a, cos_a)  # diagnostics only, never in the RHS
        self.loads = ca.Function(
            "loads", [x, z, p],
            [e.F, e.T, alpha, D[DIAG_FIELDS.index("cl"), :].T, D[DIAG_FIELDS.index("cd"), :].T,
             D[DIAG_FIELDS.index("thrust"), :].T],
            ["x", "z", "p"], ["F_b", "T_b", "alpha_deg", "cl", "cd", "thrust"])
        # reduced body-frame core
        vb = ca.SX.sym("v_b", 3)
        va = ca.SX.sym("v_air", 3)
        om = ca.SX.sym("omega_b", 3)
        nu = ca.SX.sym("n_up", 3)
        e2 = self._core_expr(vb, va, om, nu, z, p)
        self.core = ca.Function(
            "core", [vb, va, om, nu, z, p], [e2.vdot, e2.wdot, e2.res],
            ["v_b", "v_air", "omega_b", "n_up", "z", "p"], ["vdot", "omegadot", "res"])
        mp = mass_properties(P, self.structure)
        self.mass = ca.Function(
            "mass", [p],
            [mp.mass, ca.vertcat(*mp.com), ca.blockcat([list(r) for r in mp.inertia]),
             mp.wing_area],
            ["p"], ["M", "com", "I", "wing_area"])
        self._compact = None
        self._geometry_fn = None
        self._geometry_call = None
        self._pg_last = None

    @staticmethod
    def _inflow_rate(e):
        # Pitt & Peters (1981) apparent mass of the air of a uniformly loaded disc,
        # (8/3) rho R^3 = rho (pi R^2) L with L = 8 R / (3 pi), shared by every annulus:
        # rho dA L dw/dt = (blade thrust - momentum thrust) = rho dA res / 2
        L = 8.0 / (3.0 * math.pi) * e.disc_radius
        return e.res / (2.0 * L)

    def _state_equations(self, x, z, p, P):
        """xdot of the full state (SX or MX x, z, p) and the core expressions."""
        q = tuple(x[SL_QUAT.start + i] for i in range(4))
        v_b = tuple(x[SL_VEL.start + i] for i in range(3))
        omega = tuple(x[SL_OMEGA.start + i] for i in range(3))
        R = quat_to_rotation(q)
        n_up = inertial_to_body(R, (0.0, 0.0, 1.0))
        # --- wind hook (issue 19, dynamics/wind.py): the inertial wind at the COM -------------
        pos_i = tuple(x[i] for i in range(3))
        wind_i = self.wind_field.velocity_i(pos_i, P)
        wind_rate_b = None
        if not self.wind_field.uniform:  # dW/dt along the path, R^T (dW/dx_i) v_i
            Wv = ca.vertcat(*wind_i)
            rate_i = ca.mtimes(ca.jacobian(Wv, x[0:3]), ca.vertcat(*body_to_inertial(R, v_b)))
            wind_rate_b = ca.vertcat(*inertial_to_body(R, tuple(rate_i[i] for i in range(3))))
        if isinstance(x, ca.SX):
            self.wind = ca.Function("wind", [x, p], [ca.vertcat(*wind_i)], ["x", "p"],
                                    ["wind_i"])
        # --- end of the wind hook --------------------------------------------------------------
        wind_b = inertial_to_body(R, wind_i)
        v_air = m.sub(v_b, wind_b)
        e = self._core_expr(ca.vertcat(*v_b), ca.vertcat(*v_air), x[10:13], ca.vertcat(*n_up),
                            z, p, wind_rate_b)
        xdot = ca.vertcat(*body_to_inertial(R, v_b),
                          *quat_derivative(q, omega, P["physics.quat_stab"]), e.vdot, e.wdot)
        return xdot, e

    def geometry_function(self) -> ca.Function:
        """The parameter-only layer as one SX Function ``p -> pg = [p; g]``: the parameters
        followed by the strip table S (STRIP_FIELDS x N, column-major), the mass vector (46),
        the COM (x1, y1) and the tip point (3) of :meth:`_geometry_expr`.

        The ``*_g`` Functions of :meth:`compact_functions` take ``pg`` in place of ``p``: the
        geometry (strip positions, chords, mass properties: a third of a residual evaluation)
        is then computed once per parameter value, not once per call.  ``pg`` is what IDAS
        receives as its parameter vector (:meth:`integrator_functions`)."""
        if getattr(self, "_geometry_fn", None) is None:
            p = ca.SX.sym("p", len(self.param_names))
            S, mass_v, com, r_tip = self._geometry_expr(ParamView(self.param_names, p))
            self._geometry_fn = ca.Function(
                "samara_geometry", [p],
                [ca.vertcat(p, ca.reshape(S, S.numel(), 1), mass_v, com, r_tip)], ["p"], ["pg"])
        return self._geometry_fn

    def extended_params(self, p=None) -> np.ndarray:
        """``pg`` = [p; geometry(p)] (numeric) for the ``*_g`` compact Functions; the last value
        is kept, so repeated calls at one parameter vector cost a comparison."""
        p = self.p0 if p is None else np.asarray(p, float).ravel()
        last = getattr(self, "_pg_last", None)
        if last is not None and last[0].shape == p.shape and np.array_equal(last[0], p):
            return last[1]
        if getattr(self, "_geometry_call", None) is None:
            self._geometry_call = NumpyCall(self.geometry_function())  # 25 us, not 95
        pg = self._geometry_call(p)[0]
        self._pg_last = (p.copy(), pg)
        return pg

    def air_frame_params(self, pg):
        """A symbolic ``pg`` with the wind parameters (``wind[...]``) zeroed: the linearisations
        of the equilibrium and stability paths are taken in the air frame (the geometry does not
        depend on the wind, so only the leading parameter block changes)."""
        npar = len(self.param_names)
        mask = np.array([0.0 if nm.startswith("wind[") else 1.0 for nm in self.param_names])
        return ca.vertcat(pg[:npar] * ca.DM(mask), pg[npar:])

    def _split_extended(self, pg):
        """(p, S, mass_v, com, r_tip) of a symbolic ``pg`` (:meth:`geometry_function`)."""
        npar, n, ns = len(self.param_names), self.n, len(STRIP_FIELDS)
        o = npar + ns * n
        return (pg[:npar], ca.reshape(pg[npar:o], ns, n), pg[o:o + 46], pg[o + 46:o + 48],
                pg[o + 48:o + 51])

    def compact_functions(self) -> dict:
        """The DAE and its Jacobian as MX Functions over the mapped strip kernel.

        The same numbers as ``ode``/``alg``/``jacobian_functions`` (to rounding: the same
        operations), but the graph holds the per-strip kernel and its Jacobian once and every
        other strip operation as one vectorised node, so generated C (and its compile time)
        stays nearly constant in the panel count.  The Jacobian is the chain rule through the
        layers written out: the kernel's own Jacobian per strip (mapped), the strip sums'
        derivatives (vectorised), and the O(1) Jacobians of the body vector and the rigid body;
        its cost is linear in the panel count.  Keys ``ode``, ``alg``, ``dae`` (x, z, p -> xdot,
        res) and ``jac`` (x, z, p -> J of (xdot, res) w.r.t. (x, z)); ``dae_g`` and ``jac_g``
        the same of (x, z, pg) with the parameter-only geometry precomputed
        (:meth:`geometry_function`, :meth:`extended_params`): only state-dependent work per call.
        """
        if self._compact is not None:
            return self._compact
        if not self.wind_field.uniform:
            # the chain rule below has no position dependence of the wind: callers fall back
            # to the SX graph (simulate) for a wind that varies along the path
            return None
        n = self.n
        L = self._jacobian_layers()
        x, z = ca.MX.sym("x", NX), ca.MX.sym("z", n)
        p = ca.MX.sym("p", len(self.param_names))
        xdot, res, J = self._compact_graph(L, x, z, p,
                                           self._geometry_expr(ParamView(self.param_names, p)))
        pg = ca.MX.sym("pg", self.geometry_function().size1_out(0))
        parts = self._split_extended(pg)
        xdot_g, res_g, J_g = self._compact_graph(L, x, z, parts[0], parts[1:])
        names = ["x", "z", "p"]
        self._compact = {
            "ode": ca.Function("ode_c", [x, z, p], [xdot], names, ["xdot"]),
            "alg": ca.Function("alg_c", [x, z, p], [res], names, ["res"]),
            "dae": ca.Function("dae_c", [x, z, p], [xdot, res], names, ["xdot", "res"]),
            "jac": ca.Function("jac_xz_c", [x, z, p], [J], names, ["J"]),
            "dae_g": ca.Function("dae_g", [x, z, pg], [xdot_g, res_g], ["x", "z", "pg"],
                                 ["xdot", "res"]),
            "jac_g": ca.Function("jac_xz_g", [x, z, pg], [J_g], ["x", "z", "pg"], ["J"]),
        }
        return self._compact

    def _compact_graph(self, L, x, z, p, geo):
        """xdot, res and d(xdot, res)/d(x, z) (MX) through the layers, with the geometry
        ``geo`` = (S, mass_v, com, r_tip) given (computed in the graph or passed in)."""
        n = self.n
        k7, vb, y, dy_dx = L["front"](x, p)
        va, om, nu = y[0:3], y[3:6], y[6:9]
        S, mass_v, com, r_tip = geo
        g5 = ca.vertcat(com, r_tip)
        b = self.body_vector_fn(va, om, nu, p, g5)
        # only the state-dependent body entries (_BODY_STATE) carry a state derivative
        db_dy = L["bodyvec_jac"](va, om, nu, p, g5)[list(_BODY_STATE), :]
        Sz = ca.vertcat(S, z.T)
        O_r, _ = self.strip_map(Sz, b, p)
        acc = L["rigid_acc"](vb, va, om, nu, p, b, mass_v, self._strip_sums(S, b, O_r))
        # the Jacobian's own pass over the strips: the kernel's outputs O (bit-identical to O_r:
        # xdot and res do not call this map, J does not call strip_map), NOUT x N, d O / d w,
        # and len(_BODY_STATE) x (len(_KERNEL_JAC_ROWS) N): the kernel's Jacobian rows
        # d(group sums, res, u_y, G)/d b of every strip (_KERNEL_JAC_ROWS)
        O, dO_dw, dO_db_T = L["kernel_jac_map"](Sz, b, p)
        FT = self._strip_sums(S, b, O)
        _, _, C_vb, C_y, C_b, C_FT = L["rigid_jac"](vb, va, om, nu, p, b, mass_v, FT)
        C_b = C_b[:, list(_BODY_STATE)]
        nj = len(_KERNEL_JAC_ROWS)

        def rows(r):  # d(kernel Jacobian row r)_k / d b_state for every strip k, nb_s x N
            return dO_db_T[:, list(range(r, nj * n, nj))]

        groups = [list(ij) for ij in SUM_ROWS] + [[OUT_FIELDS.index("M_y")]]
        dFT_dz = [sum(dO_dw[r, :] for r in g) for g in groups]
        # the seven group sums over the strips of d(row j)/d b as one product with a 0/1
        # summation matrix (the same additions in the same order as rows(j) times ones)
        ng = len(groups)
        sum_j = ca.DM(ca.Sparsity.triplet(nj * n, ng,
                                          [k * nj + j for j in range(ng) for k in range(n)],
                                          [j for j in range(ng) for _ in range(n)]), 1.0)
        dFT_sum = ca.mtimes(dO_db_T, sum_j).T
        dFT_db = [dFT_sum[j, :] for j in range(ng)]
        if self.physics.slender_body:
            iu, ig = OUT_FIELDS.index("sb_u_y"), OUT_FIELDS.index("sb_G")
            D = _sparse_interface_difference(n)
            u_y, G = O[iu, :].T, O[ig, :].T
            DG = ca.mtimes(D, G)
            ys, x0 = self._slender_weights(S, b)  # p-only: no state derivative
            for j, c in ((2, 1.0), (3, ys), (4, -x0)):
                wu = c * DG  # d(sum c f_z)/d u_y,k
                wg = ca.mtimes(D.T, u_y * c)  # d(sum c f_z)/d G_k
                dFT_dz[j] = dFT_dz[j] + (wu * dO_dw[iu, :].T + wg * dO_dw[ig, :].T).T
                dFT_db[j] = dFT_db[j] + (ca.mtimes(rows(_JR_U_Y), wu)
                                         + ca.mtimes(rows(_JR_G), wg)).T
        dFT_dz, dFT_db = ca.vertcat(*dFT_dz), ca.vertcat(*dFT_db)
        db_dx = ca.mtimes(db_dy, dy_dx)
        dvb_dx = ca.DM(ca.Sparsity.triplet(3, NX, [0, 1, 2], [7, 8, 9]), 1.0)
        dacc_dx = (ca.mtimes(C_vb, dvb_dx) + ca.mtimes(C_y, dy_dx)
                   + ca.mtimes(C_b + ca.mtimes(C_FT, dFT_db), db_dx))
        dacc_dz = ca.mtimes(C_FT, dFT_dz)
        res = O_r[0, :].T
        J = ca.blockcat([[L["front_jac"](x, p), ca.MX(7, n)],
                         [dacc_dx, dacc_dz],
                         [ca.mtimes(rows(_JR_RES).T, db_dx), ca.diag(dO_dw[0, :].T)]])
        return ca.vertcat(k7, acc), res, J

    def integrator_functions(self, extended: bool = False):
        """The quasi-steady DAE in CasADi's integrator signature, ``samara_dae`` (t, x, z, p, u
        -> ode, alg, quad, zero), and its Jacobian ``jac_samara_dae`` in the signature of
        ``Function.jacobian()``, both over the compact graph (:meth:`compact_functions`), to be
        compiled together (:func:`compile_function` with ``jacobian=``) for IDAS.

        ``extended=True``: the integrator's parameter is ``pg`` = :meth:`extended_params` (p),
        so the parameter-only geometry is computed once per integration, not at every step
        (the functions are named ``samara_dae_g`` / ``jac_samara_dae_g``).

        Only the blocks a forward integration uses are computed: d/dx and d/dz exactly, d/dt = 0
        (autonomous); the parameter blocks d/dp are *not* provided and are filled with NaN, so a
        caller that asks for parameter sensitivities gets NaN, never a silently wrong zero.
        Returns None with dynamic inflow (an ODE with the induced velocities as states).
        """
        c = self.compact_functions()
        if self.dae_dynamic_inflow is not None or c is None:
            return None
        n = self.n
        npar = self.geometry_function().size1_out(0) if extended else len(self.param_names)
        dae, jac_xz = (c["dae_g"], c["jac_g"]) if extended else (c["dae"], c["jac"])
        name = "samara_dae_g" if extended else "samara_dae"
        t, u = ca.MX.sym("t"), ca.MX.sym("u", 0)
        x, z, p = ca.MX.sym("x", NX), ca.MX.sym("z", n), ca.MX.sym("p", npar)
        xdot, res = dae(x, z, p)
        empty = ca.MX(0, 1)
        f = ca.Function(name, [t, x, z, p, u], [xdot, res, empty, empty],
                        ca.dyn_in(), ca.dyn_out())
        J = jac_xz(x, z, p)
        rows = {"ode": (0, NX), "alg": (NX, NX + n)}
        cols = {"x": (0, NX), "z": (NX, NX + n)}
        nrow = {"ode": NX, "alg": n, "quad": 0, "zero": 0}
        ncol = {"t": 1, "x": NX, "z": n, "p": npar, "u": 0}
        outs, names = [], []
        for o in ("ode", "alg", "quad", "zero"):
            for i in ("t", "x", "z", "p", "u"):
                names.append(f"jac_{o}_{i}")
                if o in rows and i in cols:
                    outs.append(J[rows[o][0]:rows[o][1], cols[i][0]:cols[i][1]])
                elif i == "p" and nrow[o] > 0:
                    outs.append(ca.MX(ca.DM.nan(nrow[o], ncol[i])))
                else:
                    outs.append(ca.MX(nrow[o], ncol[i]))
        outs_nom = [ca.MX.sym(f"out_{o}", nrow[o], 1) for o in ("ode", "alg", "quad", "zero")]
        jac = ca.Function("jac_" + name, [t, x, z, p, u, *outs_nom], outs,
                          ["t", "x", "z", "p", "u", "out_ode", "out_alg", "out_quad",
                           "out_zero"], names)
        return f, jac

    def _jacobian_layers(self) -> dict:
        """SX Functions of the layers' own (O(1) or per-strip) Jacobians."""
        x = ca.SX.sym("x", NX)
        p = ca.SX.sym("p", len(self.param_names))
        P = ParamView(self.param_names, p)
        q = tuple(x[SL_QUAT.start + i] for i in range(4))
        v_b = tuple(x[SL_VEL.start + i] for i in range(3))
        omega = tuple(x[SL_OMEGA.start + i] for i in range(3))
        R = quat_to_rotation(q)
        n_up = inertial_to_body(R, (0.0, 0.0, 1.0))
        wind_b = inertial_to_body(R, self.wind_field.velocity_i(tuple(x[i] for i in range(3)),
                                                                P))
        v_air = m.sub(v_b, wind_b)
        k7 = ca.vertcat(*body_to_inertial(R, v_b),
                        *quat_derivative(q, omega, P["physics.quat_stab"]))
        y = ca.vertcat(*v_air, *omega, *n_up)
        front = ca.Function("samara_front", [x, p], [k7, x[7:10], y, ca.jacobian(y, x)])
        front_jac = ca.Function("samara_front_jac", [x, p], [ca.jacobian(k7, x)])
        va, om, nu = (ca.SX.sym(s_, 3) for s_ in ("v_air", "omega_b", "n_up"))
        g5 = ca.SX.sym("com_tip", 5)
        bb = self.body_vector_fn(va, om, nu, p, g5)
        bodyvec_jac = ca.Function("samara_bodyvec_jac", [va, om, nu, p, g5],
                                  [ca.jacobian(bb, ca.vertcat(va, om, nu))])
        sk = ca.SX.sym("s", len(STRIP_FIELDS) + 1)
        bk = ca.SX.sym("b", NB)
        out, _ = self.strip_kernel(sk, bk, p)
        # d/db only of what the chain rule uses (_KERNEL_JAC_ROWS: each force/torque group
        # summed as one row, the residual, u_y, G) and only for the state-dependent body
        # entries: 10 x 15 per strip instead of 16 x 19
        sel = ca.vertcat(*[sum(out[r] for r in g) for g in _KERNEL_JAC_ROWS])
        b_state = ca.vertcat(*[bk[i] for i in _BODY_STATE])
        # The kernel's outputs come out of the same Function as its Jacobian (one pass over the
        # strip's forward operations instead of two: the Jacobian graph calls no separate
        # kernel map), d sel / d b by reverse mode (10 adjoint sweeps over the 15 inputs:
        # 1,186 SX operations against 1,610 for the forward mode jacobian() chose, 68 divisions
        # against 118), and common subexpressions merged ("cse": the same values, fewer
        # operations).  The outputs are the kernel's own expressions, bit-identical to
        # ``strip_map``'s; the Jacobian agrees with the forward-mode one to rounding (4e-16).
        dsel_db_T = ca.jtimes(sel, b_state, ca.DM.eye(sel.numel()), True)
        kernel_jac = ca.Function("samara_strip_jac", [sk, bk, p],
                                 [out, ca.jacobian(out, sk[4]), dsel_db_T], {"cse": True})
        vb = ca.SX.sym("v_b", 3)
        bc, mc, ft = ca.SX.sym("b", NB), ca.SX.sym("mass", 46), ca.SX.sym("FT", 7)
        acc, FTn = self.rigid_layer(vb, va, om, nu, p, bc, mc, ft, ca.DM.zeros(3, 1))
        rigid_jac = ca.Function(
            "samara_rigid_jac", [vb, va, om, nu, p, bc, mc, ft],
            [acc, FTn, ca.jacobian(acc, vb), ca.jacobian(acc, ca.vertcat(va, om, nu)),
             ca.jacobian(acc, bc), ca.jacobian(acc, ft)])
        # the accelerations alone (the same expressions): the RHS graph does not evaluate the
        # rigid body's Jacobians
        rigid_acc = ca.Function("samara_rigid_acc", [vb, va, om, nu, p, bc, mc, ft], [acc])
        return {"front": front, "front_jac": front_jac, "bodyvec_jac": bodyvec_jac,
                "kernel_jac_map": kernel_jac.map(self.n, "serial"), "rigid_jac": rigid_jac,
                "rigid_acc": rigid_acc}

    # -- numeric conveniences --------------------------------------------------------------------
    def rhs(self, x, z, p=None):
        p = self.p0 if p is None else p
        return np.array(self.ode(x, z, p)).ravel(), np.array(self.alg(x, z, p)).ravel()

    def mass_numeric(self, p=None):
        p = self.p0 if p is None else p
        M, com, inertia, S = self.mass(p)
        return float(M), np.array(com).ravel(), np.array(inertia), float(S)

    def jacobian_functions(self):
        """ode/alg Jacobians with respect to (x, z)."""
        xz = ca.vertcat(self.sym_x, self.sym_z)
        f = ca.vertcat(self.dae["ode"], self.dae["alg"])
        return ca.Function("jac_xz", [self.sym_x, self.sym_z, self.sym_p],
                           [ca.jacobian(f, xz)], ["x", "z", "p"], ["J"])


#: body-vector entries that depend on the state (the others, the COM, the air density and the
#: strip width, are parameters only: no state derivative)
_BODY_STATE = tuple(i for i, nm in enumerate(BODY_FIELDS)
                    if nm not in ("com_x", "com_y", "rho", "dy"))
#: rows of the kernel whose body derivative the compact Jacobian needs: the seven force/torque
#: groups of the strip sums (SUM_ROWS, then M_y) each as one row, the residual, u_y and G
_KERNEL_JAC_ROWS = tuple(tuple(g) for g in SUM_ROWS) + tuple(
    (OUT_FIELDS.index(k),) for k in ("M_y", "res", "sb_u_y", "sb_G"))
_JR_RES, _JR_U_Y, _JR_G = 7, 8, 9


def _sparse_interface_difference(n: int) -> ca.DM:
    """:func:`dynamics.blade_element._interface_difference` as a sparse DM (3 n entries)."""
    D = _interface_difference(n)
    r, c = np.nonzero(D)
    return ca.DM.triplet(r.tolist(), c.tolist(), ca.DM(D[r, c]), n, n)


class NumpyCall:
    """``f`` called on NumPy arrays through CasADi's buffers (``Function.buffer``): the inputs
    are copied into preallocated arrays the Function reads in place and the outputs come back as
    NumPy arrays (sparse ones scattered into dense zeros), so a call costs no ``DM`` conversion
    either way.  At 101 panels a compiled residual called on NumPy arguments spent ~150 of its
    ~230 us converting them (a 478-entry ``pg`` alone ~95 us) and a 107 x 107 Jacobian another
    ~150 us coming back; the numbers are the same (the same evaluation).

    Inputs must be dense (vectors or matrices, column-major as CasADi stores them).  One
    instance is not re-entrant (its buffers are shared between calls): one per object that
    calls it, as the solvers here do.  Pickles as its Function (the buffers are rebuilt)."""

    def __init__(self, f: ca.Function):
        self.f = f
        self._setup()

    def _setup(self):
        f = self.f
        self._buf, self._eval = f.buffer()
        self._args = []
        for i in range(f.n_in()):
            if not f.sparsity_in(i).is_dense():
                raise ValueError(f"NumpyCall: input {f.name_in(i)!r} of {f.name()!r} is sparse")
            self._args.append(np.zeros(f.nnz_in(i)))
            self._buf.set_arg(i, memoryview(self._args[-1]))
        self._res, self._outs = [], []
        for i in range(f.n_out()):
            sp = f.sparsity_out(i)
            self._res.append(np.zeros(sp.nnz()))
            self._buf.set_res(i, memoryview(self._res[-1]))
            if sp.is_dense():
                shape = (sp.size1(),) if sp.size2() == 1 else (sp.size1(), sp.size2())
                self._outs.append((shape, None))
            else:
                r, c = sp.get_triplet()
                self._outs.append(((sp.size1(), sp.size2()),
                                   (np.asarray(r, dtype=np.intp), np.asarray(c, dtype=np.intp))))

    def __getstate__(self):
        return {"f": self.f}

    def __setstate__(self, state):
        self.f = state["f"]
        self._setup()

    def __call__(self, *args) -> list:
        for a, x in zip(self._args, args, strict=True):
            a[:] = np.ravel(np.asarray(x, dtype=float), order="F")
        self._eval()
        if self._buf.ret() != 0:
            raise RuntimeError(f"evaluating {self.f.name()!r} failed (status {self._buf.ret()})")
        out = []
        for res, (shape, trip) in zip(self._res, self._outs):
            if trip is None:
                out.append(res.reshape(shape, order="F").copy())
            else:
                o = np.zeros(shape)
                o[trip] = res
                out.append(o)
        return out


# ---------------------------------------------------------------------------------------------
# Code generation with an on-disk cache
# ---------------------------------------------------------------------------------------------
def cache_dir() -> Path:
    d = Path(os.environ.get("SAMARA_CACHE", Path.home() / ".cache" / "samara-flight"))
    d.mkdir(parents=True, exist_ok=True)
    return d


#: gcc flags of :func:`compile_function` by default: -O2 for generated C of up to
#: ``_O2_MAX_STATEMENTS`` statements (';'), -O1 above.  The compact graphs of the default
#: physics have ~6,200 (Jacobian) and ~1,900 (RHS) whatever the panel count (IDAS's pair 7,800,
#: the equilibrium's residual with its Jacobian ~8,500): at 101 panels -O2
#: made the compiled Jacobian ~1.1-1.6x and the RHS ~1.1x faster than -O1 (A/B in one process,
#: benchmarks/bench_model.py), bit-identical, gcc CPU 2.0 -> 3.0 s.  Inlined SX graphs have far
#: more (26,000 for the SX Jacobian at 9 panels, growing with N) and -O2 costs them much more
#: compile time (8.5 -> 14.2 s CPU at 9 panels) for straight-line code; the ``paper`` physics'
#: compact Jacobian (~10,200) showed no gain either.  ``-ffp-contract=off`` forbids fusing
#: a*b+c into one FMA on targets that have it, so results stay bit-identical to the
#: uncompiled evaluation's IEEE operations whatever the compiler's default target; no
#: -ffast-math, no -march=native.
FLAGS_SMALL = ("-O2", "-ffp-contract=off")
FLAGS_LARGE = ("-O1", "-ffp-contract=off")
_O2_MAX_STATEMENTS = 9000


def compile_function(f: ca.Function, flags=None, verbose=False,
                     with_jacobian=False, jacobian: ca.Function | None = None) -> ca.Function:
    """Generate C for ``f``, compile it to a shared library and load it (``casadi.external``).

    The library is cached under ``$SAMARA_CACHE`` (default ``~/.cache/samara-flight``) keyed by a
    hash of the function's serialisation and the compiler flags, so a second call costs a load,
    not a compile.  Returns ``f`` itself when no C compiler is available.  ``with_jacobian``
    also compiles ``f.jacobian()`` into the library (CasADi finds it as ``jac_<name>``), so that
    solvers built on the loaded function (e.g. an integrator) get exact compiled Jacobians;
    ``jacobian`` compiles a given Function (named ``jac_<name>``, in the signature of
    ``f.jacobian()``) in its place.  ``flags=None`` chooses by the size of the generated C
    (:data:`FLAGS_SMALL` / :data:`FLAGS_LARGE`; the choice is a function of ``f``, so the cache
    key holds "auto" and both flag sets).
    """
    if jacobian is not None and jacobian.name() != "jac_" + f.name():
        raise ValueError(f"the Jacobian of {f.name()!r} must be named 'jac_{f.name()}'")
    extra = (" jac" if with_jacobian else "") + (jacobian.serialize() if jacobian else "")
    key_flags = (f"auto {_O2_MAX_STATEMENTS}:" + " ".join(FLAGS_SMALL) + "|"
                 + " ".join(FLAGS_LARGE)) if flags is None else " ".join(flags)
    key = hashlib.sha256((f.serialize() + key_flags + ca.__version__
                          + extra).encode()).hexdigest()
    name = f"{f.name()}_{key[:16]}"
    so = cache_dir() / f"{name}.so"
    if not so.exists():
        with tempfile.TemporaryDirectory() as tmp:
            cg = ca.CodeGenerator(name + ".c", {"with_header": False})
            cg.add(f)
            if jacobian is not None:
                cg.add(jacobian)
            elif with_jacobian:
                cg.add(f.jacobian())
            cfile = cg.generate(tmp + os.sep)
            if flags is None:
                with open(cfile) as fh:
                    small = fh.read().count(";") <= _O2_MAX_STATEMENTS
                flags = FLAGS_SMALL if small else FLAGS_LARGE
            tmp_so = Path(tmp) / f"{name}.so"
            cmd = ["gcc", "-shared", "-fPIC", *flags, cfile, "-o", str(tmp_so), "-lm"]
            try:
                subprocess.run(cmd, check=True, capture_output=not verbose)
            except (OSError, subprocess.CalledProcessError) as exc:
                log.warning("compiling %s failed (%s): running it uncompiled (the same numbers, "
                            "slower)", f.name(), exc)
                return f
            os.replace(tmp_so, so)
    return ca.external(f.name(), str(so))
