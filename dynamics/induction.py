"""Induced velocity: the WT_PERF blade-element momentum balance, one annulus per strip.

The rotor disc
--------------
The seed is treated as a one-bladed rotor whose disc is normal to the *vertical* ``n_up`` (the
direction opposite to gravity, known in the body frame at every instant and well defined at rest;
in steady autorotation the spin axis is vertical).  The spin axis is the vertical line through the
centre of the COM's circular path, at body offset

    d = Omega (n_up X v_air) / (Omega^2 + Omega_eps^2),     Omega = omega . n_up,

(exact for steady helical motion; the regularisation Omega_eps = 1 rad/s puts the axis through the
COM when the seed does not spin).  Strip k, at quarter-chord point r_k, has radius
r_k = |(r_k - d)_perp| about that axis and sweeps the annulus

    dA_k = 2 pi r_eff dr_k,   r_eff = (r_k^8 + (b_k/2)^8)^(1/8),   dr_k = |y_perp| dy = cos(beta) dy

i.e. the strip's horizontal span width as the annulus width, and a radius that never falls below
the half chord: a strip whose quarter-chord point passes near the axis still sweeps a disc of the
order of its own chord (the plain 2 pi r dr would vanish there and put an unbounded loading on the
strips at the axis).  For the outboard strips (r >> b) this is the usual 2 pi r dr: the floor
(a generalised mean of order p = 8, :data:`FLOOR_POWER`) differs from r by the factor
(1 + x^8)^(1/8) - 1 ~ x^8 / 8, x = b / (2 r): at most 0.5 % where x^8 <= 1.005^8 - 1, i.e.
for r >= 1.49 b/2, which every strip outside 0.3 R_d of the bundled seeds' operating points
satisfies (``tests/test_ccblade_check.py``).  Up to 0.2.0 the floor was the quadratic
mean sqrt(r^2 + (b/2)^2), which is x^2/2 away from r (+16 % at 0.3 R_d on the reference seed,
+2.5 % of outboard thrust at the issue-15 candidate root); ``bem_regularisation="0.2"`` keeps it.
Why the order-8 form keeps the solvers sane: r_eff is C-infinity in r (even powers, b > 0),
never below b/2 (so 1/dA stays bounded at the axis, as before), and its slope
dr_eff/dr = (r / r_eff)^7 lies in [0, 1) (the residual's derivative with respect to the body
state through dA is bounded by the plain 2 pi dr one); only its curvature grows, to at most
~7 / (b/2) near r = b/2, a length scale of the chord, which the Newton steps of the equilibrium
solver (steps in the scaled unknowns of ~1e-2 of the chord) and IDAS resolve.
The disc radius R_d is the radius of the tip.  Each strip is its own annulus: where the axis
crosses the wing, the root part and the outboard part sweep overlapping annuli whose momentum
balances are kept separate (a simplification; see the physics-fidelity notes).  Tangential
induction is not modelled.

The balance (Buhl 2005, NREL/TP-500-36834)
------------------------------------------
With U = -v_air . n_up the speed at which the air rises through the disc (descent positive) and
w_k the strip's induced velocity (axial induction a = w/U), the momentum thrust of the annulus is
T_mom = rho/2 dA U^2 C_T(a), written as a polynomial in (U, w) so that it stays defined at U = 0:

    windmill      (a <= 0.4):  U^2 C_T = 4 F w (U - w)                         (eq. 5 / eq. 8)
    Buhl          (a >  0.4):  U^2 C_T = 8/9 U^2 + (4F - 40/9) w U + (50/9 - 4F) w^2

(Buhl's eq. 11 times U^2).  The two branches meet at a = 0.4 with equal value and slope; a tanh
blend of half-width ~0.02 in a, driven by the scale-free (a - 0.4)/sqrt(1 + a^2), makes the join
C-infinity (it differs from the piecewise curve by < 0.3 % of C_T, inside the band only).
Prandtl's tip loss for B = 1 blade: F = (2/pi) acos(exp(-(B/2)(R_d - r)/(r sin phi))), with phi
the inflow angle of the *undisturbed* flow, sin phi = U / sqrt(U^2 + (Omega r)^2) (WT_PERF uses the
induced inflow angle; with it F depends on w and the balance of a strip near the spin axis becomes
non-monotone near a = 1, so that the strip's induction jumps between roots; with the free-stream
angle the momentum side is strictly increasing in w).  That makes the root unique only while the
blade side falls with w: past a section's angle of maximum lift a larger w (a smaller angle of
attack) raises the lift and the thrust, and the strip's balance can have three roots.  The
reference seed's quasi-steady flat spinning release meets such a fold at a strip near the spin axis
working at 9.6 deg, past the flat plate's 8.5 deg (``eqsolve.simulate.diagnose_induction_fold``
names it; ``tests/test_spinning_release.py``).  A smooth positive distance replaces R_d - r.

The residual of strip k (units m^2/s^2, order one at seed speeds) is

    res_k = phi(lambda) T_k / (rho/2 dA_k) - U^2 C_T(w_k, U)

with T_k the section force of the strip along n_up *computed with w_k included*.  The fade
phi = lambda^16 / (lambda^16 + lambda_0^16) of the tip-speed ratio lambda = |Omega| R_d / U
switches the rotor-disc picture off where it does not hold (a blade that does not go round sweeps
no disc) and gives w -> 0 smoothly as the spin goes to zero, e.g. at release from rest.
lambda_0 = ``physics.disc_fade_tsr`` = 0.5: phi > 0.995 above lambda = 0.70 and > 0.9999 above
lambda = 0.89; phi < 0.03 below lambda = 0.4.  The slowest autorotation root of the bundled seeds
is maple_like's under ``default``, lambda = 0.72 (phi = 0.9971); the others lie at 1.2-4.1
(41 panels), so the fade is inert at operating points.
Up to 0.2.0 it was lambda^4 / (lambda^4 + 1), 0.853 at the 0.2.0 default root (lambda = 1.55),
where it cut the induction by 7.6 % (``bem_regularisation="0.2"`` keeps it).
Why these two numbers, and why the solvers stay sane:

* lambda_0 = 0.5 is what the time integration needs: with the balance active down to
  lambda ~ 0.3 (lambda_0 = 0.3, with the power 4 or 8), maple_like's tumbling vertical release
  (31 panels, ``tests/test_classification.py``) fails in IDAS at t = 1.12 s (step-size
  collapse); with lambda_0 = 0.5 it integrates, as with 0.2.0's fade.  The power n = 16 is then
  the smallest power of two that leaves the slowest bundled root within 0.5 % (n = 8 would give
  0.947 there).
* lambda does not depend on w, so d(res_k)/dw_k is phi dT/dw - d(U^2 C_T)/dw as before: the fade
  adds no fold of its own (the stall's, above, is the section's).
* phi is C-infinity in (Omega, U) (Omega enters through smooth_abs, U through U_abs >= U_eps);
  its largest slope, d phi / d lambda = n / (4 lambda_0) = 8 at lambda = lambda_0 (1 for 0.2.0's
  fade), is crossed only in the spin-up of a release or a tumble (phi goes from 0.1 to 0.9 while
  lambda goes from 0.44 to 0.57), where IDAS resolves it.
"""

from __future__ import annotations

import math

from . import _math as m

OMEGA_EPS = 1.0  # rad/s, axis regularisation
U_EPS = 1.0e-2  # m/s, |U| regularisation: keeps d(res)/dw = 4 F U_eps > 0 at rest
R_EPS = 1.0e-4  # m, radius regularisation near the axis
BUHL_A = 0.4
BLEND_K = 50.0
FADE_POWER = 16  # power n of the tip-speed-ratio fade lambda^n / (lambda^n + lambda_0^n)
FLOOR_POWER = 8  # order p of the annulus floor r_eff = (r^p + (b/2)^p)^(1/p)
#: the regularisations of the momentum balance: ``vanishing`` (since 0.3.0, inert at operating
#: points) or ``0.2`` (0.2.0's fade lambda^4 / (lambda^4 + lambda_0^4) and floor
#: sqrt(r^2 + (b/2)^2), kept for the ``paper`` and ``default_0.2`` presets)
REGULARISATIONS = ("vanishing", "0.2")


def ct_times_u2(w, U, F):
    """Smooth U^2 C_T(a = w/U) of the momentum balance with Buhl's correction."""
    windmill = 4.0 * F * w * (U - w)
    buhl = 8.0 / 9.0 * U * U + (4.0 * F - 40.0 / 9.0) * w * U + (50.0 / 9.0 - 4.0 * F) * w * w
    arg = (w - BUHL_A * U) / m.sqrt(U * U + w * w + 1e-12)
    s = 0.5 * (1.0 + m.tanh(BLEND_K * arg))
    return (1.0 - s) * windmill + s * buhl


def ct_exact(a, F=1.0):
    """Reference piecewise C_T(a) (Buhl 2005 eq. 11 for a > 0.4, momentum theory below)."""
    if a <= BUHL_A:
        return 4.0 * F * a * (1.0 - a)
    return 8.0 / 9.0 + (4.0 * F - 40.0 / 9.0) * a + (50.0 / 9.0 - 4.0 * F) * a * a


def induction_from_ct(ct, F=1.0):
    """Axial induction a from a thrust coefficient: momentum branch (C_T <= 0.96 F) or Buhl's
    turbulent-windmill branch above (the inverse of :func:`ct_exact`)."""
    if ct <= 0.96 * F:
        return 0.5 * (1.0 - math.sqrt(max(0.0, 1.0 - ct / F)))
    a2, a1, a0 = 50.0 / 9.0 - 4.0 * F, 4.0 * F - 40.0 / 9.0, 8.0 / 9.0 - ct
    return (-a1 + math.sqrt(a1 * a1 - 4.0 * a2 * a0)) / (2.0 * a2)


def prandtl_tip_loss(r, R_d, sin_phi, blades=1):
    dist = m.sqrt((R_d - r) ** 2 + R_EPS ** 2)
    f = 0.5 * blades * dist / (r * (m.sqrt(sin_phi * sin_phi + 1e-6)))
    return 2.0 / math.pi * m.arccos(m.exp(-f))


def disc_axis(r_tip, n_up, v_air, omega):
    """Body-level part of the disc: axis offset d, disc radius R_d, axial inflow U and spin
    Omega (see module doc); shared by every strip."""
    Omega = m.dot(omega, n_up)
    d = m.scale(Omega / (Omega * Omega + OMEGA_EPS ** 2), m.cross(n_up, v_air))
    tp = _perp(r_tip, d, n_up)
    R_d = m.sqrt(m.dot(tp, tp) + R_EPS ** 2)
    U = -m.dot(v_air, n_up)
    return d, R_d, U, Omega


def strip_radius(r_pts, d, n_up, dy, y_hat=(0.0, 1.0, 0.0)):
    """Per-strip part of the disc: radius of the point(s) ``r_pts`` about the axis through ``d``
    and the annulus width of a strip of span width ``dy``."""
    rp = _perp(r_pts, d, n_up)
    radius = m.sqrt(m.dot(rp, rp) + R_EPS ** 2)
    yp = m.sub(y_hat, m.scale(m.dot(y_hat, n_up), n_up))
    dr = m.sqrt(m.dot(yp, yp)) * dy
    return radius, dr


def _perp(r, d, n_up):
    rr = m.sub(r, d)
    return m.sub(rr, m.scale(m.dot(rr, n_up), n_up))


def disc_geometry(r_pts, r_tip, n_up, v_air, omega, dy, y_hat=(0.0, 1.0, 0.0)):
    """Radius, annulus width, disc radius, axial inflow U and spin Omega (see module doc)."""
    d, R_d, U, Omega = disc_axis(r_tip, n_up, v_air, omega)
    radius, dr = strip_radius(r_pts, d, n_up, dy, y_hat)
    return radius, dr, R_d, U, Omega


def disc_radius(r_tip, n_up, v_air, omega):
    """Disc radius R_d (m): the tip point's distance from the spin axis, normal to n_up."""
    return disc_axis(r_tip, n_up, v_air, omega)[1]


def annulus_area(radius, dr, chord, regularisation="vanishing"):
    """Area swept by a strip: 2 pi r_eff dr with r_eff = (r^8 + (b/2)^8)^(1/8) (``vanishing``) or
    0.2.0's sqrt(r^2 + (b/2)^2) (``0.2``); see module doc."""
    if regularisation == "0.2":
        return 2.0 * math.pi * m.sqrt(radius * radius + 0.25 * chord * chord) * dr
    p = FLOOR_POWER
    r2, h2 = radius * radius, 0.25 * chord * chord
    return 2.0 * math.pi * (r2 ** (p // 2) + h2 ** (p // 2)) ** (1.0 / p) * dr


def disc_fade(lam, fade_tsr, regularisation="vanishing"):
    """The tip-speed-ratio fade phi(lambda) of the momentum balance (see module doc)."""
    n = 4 if regularisation == "0.2" else FADE_POWER
    x = (lam / fade_tsr) ** n
    return x / (x + 1.0)


def bem_residual(loads, r_tip, n_up, v_air, omega, w_ind, geo, rho, fade_tsr, tip_loss=True,
                 regularisation="vanishing"):
    """Residual of the momentum balance of every strip (m^2/s^2); zero at the induced velocity."""
    radius, dr, R_d, U, Omega = disc_geometry(loads.r_force, r_tip, n_up, v_air, omega, geo.dy)
    return annulus_residual(loads.thrust_per_rho, w_ind, radius, dr, geo.chord, R_d, U, Omega,
                            fade_tsr, tip_loss, regularisation)


def annulus_residual(thrust_per_rho, w_ind, radius, dr, chord, R_d, U, Omega, fade_tsr,
                     tip_loss=True, regularisation="vanishing"):
    """The momentum balance of one strip's annulus (or of every strip, vectorised), m^2/s^2,
    from its section thrust per unit density and the disc quantities of :func:`disc_geometry`."""
    U_abs = m.sqrt(U * U + U_EPS ** 2)
    dA = annulus_area(radius, dr, chord, regularisation)
    if tip_loss:
        # inflow angle of the undisturbed flow (axial U, tangential Omega r): with the induced
        # velocity in it, as WT_PERF does, F(w) makes the balance non-monotone near a = 1 (where
        # U - w changes sign) and single strips near the axis jump between induction roots
        sin_phi = U_abs / m.sqrt(U_abs * U_abs + (Omega * radius) ** 2)
        F = prandtl_tip_loss(radius, R_d, sin_phi)
    else:
        F = 1.0
    lam = m.smooth_abs(Omega, 1e-9) * R_d / U_abs
    phi = disc_fade(lam, fade_tsr, regularisation)
    return phi * thrust_per_rho / (0.5 * dA) - ct_times_u2(w_ind, U_abs, F)
