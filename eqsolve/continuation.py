"""Pseudo-arclength continuation of equilibrium branches, with fold, Hopf and branch points.

The engine is generic: it continues the zeros of F(u, lam) = 0, F: R^n x R -> R^n, given as a
CasADi Function, with an optional ``eigenvalues(u, lam)`` callback for the stability of each point
(for the samara model, the reduced 8-state linearisation of :mod:`eqsolve.stability`).  The same
engine therefore runs on the samara equilibrium equations and on the scalar normal forms that test
it (fold x^2 - mu, Hopf).

Algorithm (Keller's pseudo-arclength; Allgower & Georg 1990, Numerical Continuation Methods)
-----------------------------------------------------------------------------------------------
* tangent t = unit null vector of the n x (n+1) Jacobian [F_u F_lam], oriented along the previous
  tangent (first: towards increasing lam, or as asked);
* predictor y_pred = y + h t;
* corrector: Newton on the bordered system  F(y) = 0,  t . (y - y_pred) = 0, at most 8 iterations
  to a max-norm residual of 1e-10;
* step control: h grows by 1.5 after a corrector of <= 3 iterations, is halved on failure (down to
  h_min, then the continuation stops and says so);
* test functions along the branch, evaluated at every accepted point:
  - fold (limit point): the lam-component of the tangent changes sign;
  - branch point: the determinant of the bordered Jacobian [[F_u, F_lam], [t^T]] changes sign
    (it does not at a fold);
  - Hopf: the number of unstable complex eigenvalues (|Im| > 1e-6 max|lambda|) changes by two
    while the number of unstable real eigenvalues does not (a complex pair crosses the imaginary
    axis; a pair that turns real on one side of the axis is not a Hopf point);
  each located on the arclength step from the point before it (re-correcting at each trial,
  and keeping the bracket by the side on which the indicator equals the start's): folds and
  Hopf points by regula falsi (Illinois) on a continuous test function, the tangent's
  lam-component and the real part of the crossing pair, to 1e-10 relative in lam; branch points
  (and any trial where the test function disagrees with the indicator) by bisection to the same
  tolerance or 60 halvings.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, field

import casadi as ca
import numpy as np

from ._dense import NumpyFunction
from ._threads import single_threaded


@dataclass
class BranchPoint:
    """One accepted point of a branch."""

    u: np.ndarray
    lam: float
    tangent: np.ndarray
    eigenvalues: np.ndarray | None = None
    newton_iterations: int = 0
    residual: float = 0.0

    @property
    def max_real(self) -> float:
        if self.eigenvalues is None or len(self.eigenvalues) == 0:
            return math.nan
        return float(np.max(np.real(self.eigenvalues)))

    @property
    def stable(self) -> bool | None:
        if self.eigenvalues is None:
            return None
        return bool(self.max_real < 0)


@dataclass
class SpecialPoint:
    kind: str  # "fold" | "hopf" | "branch_point" | "end"
    lam: float
    u: np.ndarray
    index: int  # index of the branch point before it
    info: dict = field(default_factory=dict)


@dataclass
class Branch:
    points: list
    special: list
    message: str
    wall_time_s: float

    @property
    def lam(self) -> np.ndarray:
        return np.array([p.lam for p in self.points])

    @property
    def u(self) -> np.ndarray:
        return np.array([p.u for p in self.points])


def _complex_mask(eigs: np.ndarray) -> np.ndarray:
    """Which eigenvalues count as complex: |Im| > 1e-6 max(1, max |lambda|)."""
    scale = max(1.0, float(np.max(np.abs(eigs))))
    return np.abs(eigs.imag) > 1e-6 * scale


def _unstable_counts(eigs):
    """(number of unstable complex eigenvalues, number of unstable real eigenvalues)."""
    if eigs is None or len(eigs) == 0:
        return None
    eigs = np.asarray(eigs)
    cpx = _complex_mask(eigs)
    return int(np.sum(cpx & (eigs.real > 0))), int(np.sum(~cpx & (eigs.real > 0)))


def _diagonal_tail_start(sp) -> int | None:
    """Smallest c such that the block [c:, c:] of the sparsity ``sp`` is diagonal, or None when
    that block would be small (a dense solve is as good)."""
    n = sp.size1()
    rows, cols = sp.get_triplet()
    c = 0
    for i, j in zip(rows, cols):
        if i != j:
            c = max(c, min(i, j) + 1)
    return c if n - c >= 8 and n - c > c else None


def _blocks(Ju, Jl, t, c):
    """The blocks of the bordered matrix [[F_u, F_lam], [t^T]] split at c: A_ss (rows F[:c], t;
    unknowns u[:c], lam), A_sw and A_ws (assembled into preallocated arrays: np.block and the
    stacks cost more than the arithmetic at this size)."""
    n = Ju.shape[0]
    A_ss = np.empty((c + 1, c + 1))
    A_ss[:c, :c] = Ju[:c, :c]
    A_ss[:c, c] = Jl[:c]
    A_ss[c, :c] = t[:c]
    A_ss[c, c] = t[-1]
    A_sw = np.empty((c + 1, n - c))
    A_sw[:c] = Ju[:c, c:]
    A_sw[c] = t[c:-1]
    A_ws = np.empty((n - c, c + 1))
    A_ws[:, :c] = Ju[c:, :c]
    A_ws[:, c] = Jl[c:]
    return A_ss, A_sw, A_ws


def _schur(Ju, Jl, t, c, d, blocks=None):
    """Schur complement of the diagonal block D = diag(d) = F_u[c:, c:] in the bordered matrix,
    on the unknowns (u[:c], lam) and the rows (F[:c], t): S = A_ss - A_sw D^-1 A_ws."""
    A_ss, A_sw, A_ws = _blocks(Ju, Jl, t, c) if blocks is None else blocks
    return A_ss - A_sw @ (A_ws / d[:, None])


def _schur_solve(Ju, Jl, t, rhs, c, d):
    n = Ju.shape[0]
    b_s = np.concatenate([rhs[:c], rhs[-1:]])
    b_w = rhs[c:n]
    blocks = _blocks(Ju, Jl, t, c)
    _, A_sw, A_ws = blocks
    x_s = np.linalg.solve(_schur(Ju, Jl, t, c, d, blocks), b_s - A_sw @ (b_w / d))
    x_w = (b_w - A_ws @ x_s) / d
    return np.concatenate([x_s[:c], x_w, x_s[-1:]])


class Continuation:
    """Pseudo-arclength continuation of F(u, lam) = 0.

    Parameters
    ----------
    F : casadi.Function
        (u, lam) -> residual (n).  Its Jacobian is formed once by AD, unless ``jacobians``
        ((u, lam) -> (F, F_u, F_lam), the same values) is given.
    eigenvalues : callable, optional
        (u, lam) -> complex eigenvalues of the linearised dynamics at the point.
    u_bounds : (lo, hi) arrays, optional
        The continuation stops when a point leaves them.
    """

    def __init__(self, F: ca.Function, eigenvalues=None, u_bounds=None, compile=False,
                 jacobians: ca.Function | None = None):
        self.F = F
        n = F.size1_in(0)
        self.n = n
        if jacobians is not None:
            # given (u, lam) -> (F, F_u, F_lam), e.g. on the samara model's compact graph
            # (eqsolve.branches): the same values as the AD ones below, to rounding
            self._FJ = jacobians
        else:
            u = ca.SX.sym("u", n) if F.is_a("SXFunction") else ca.MX.sym("u", n)
            lam = ca.SX.sym("lam") if F.is_a("SXFunction") else ca.MX.sym("lam")
            r = F(u, lam)
            # (no common subexpression elimination here: it is superlinear in the graph size,
            # and the boundary tracer's extended systems took 75 s to build with it)
            self._FJ = ca.Function("FJ", [u, lam], [r, ca.jacobian(r, u), ca.jacobian(r, lam)])
        self._c = _diagonal_tail_start(self._FJ.sparsity_out(1))
        if compile:
            # generated C, compiled once and cached on disk: the corrector's evaluations then
            # run at compiled speed (the first use compiles for tens of seconds)
            from dynamics.model import compile_function

            self._FJ = compile_function(self._FJ)
        self._FJ_np = NumpyFunction(self._FJ, vectors=(0, 2))
        self.eigenvalues = eigenvalues
        self.u_bounds = u_bounds

    # -- linear algebra -------------------------------------------------------------------------
    def _solve(self, Ju, Jl, t, rhs):
        """Solve the bordered system [[F_u, F_lam], [t^T]] y = rhs.  When the Jacobian's trailing
        block is diagonal (the samara equations: strip k's induction balance involves only w_k),
        by its Schur complement on the leading unknowns and lam (7 x 7 for the samara model,
        whatever the panel count) instead of a dense (n + 1)^2 LU."""
        c = self._c
        if c is not None:
            d = np.diag(Ju)[c:]
            if np.all(d != 0):
                return _schur_solve(Ju, Jl, t, rhs, c, d)
        B = np.vstack([np.hstack([Ju, Jl[:, None]]), t[None, :]])
        return np.linalg.solve(B, rhs)

    def _eval(self, u, lam):
        return self._FJ_np(u, lam)

    def tangent(self, u, lam, prev=None, jac=None):
        _, Ju, Jl = self._eval(u, lam) if jac is None else (None, *jac)
        A = np.hstack([Ju, Jl[:, None]])
        if prev is None:
            prev = np.zeros(self.n + 1)
            prev[-1] = 1.0
        rhs = np.zeros(self.n + 1)
        rhs[-1] = 1.0
        try:
            t = self._solve(Ju, Jl, prev, rhs)
        except np.linalg.LinAlgError:
            _, _, vt = np.linalg.svd(A)
            t = vt[-1]
        t /= np.linalg.norm(t)
        if prev is not None and np.dot(t, prev) < 0:
            t = -t
        return t

    def bordered_det_sign(self, u, lam, t, jac=None):
        _, Ju, Jl = self._eval(u, lam) if jac is None else (None, *jac)
        c = self._c
        if c is not None:
            d = np.diag(Ju)[c:]
            if np.all(d != 0):
                sign, _ = np.linalg.slogdet(_schur(Ju, Jl, t, c, d))
                return sign * np.prod(np.sign(d))
        B = np.vstack([np.hstack([Ju, Jl[:, None]]), t[None, :]])
        sign, _ = np.linalg.slogdet(B)
        return sign

    def correct(self, y_pred, t, max_iter=8, tol=None):
        """Newton on F(y) = 0, t.(y - y_pred) = 0; returns (y, iterations, residual, (F_u, F_lam)
        at y) or None."""
        tol = getattr(self, "_tol", 1e-10) if tol is None else tol
        y = y_pred.copy()
        for it in range(1, max_iter + 1):
            r, Ju, Jl = self._eval(y[:-1], y[-1])
            G = np.concatenate([r, [np.dot(t, y - y_pred)]])
            if not np.all(np.isfinite(G)):
                return None
            if np.max(np.abs(G)) < tol:
                return y, it - 1, float(np.max(np.abs(G))), (Ju, Jl)
            try:
                dy = self._solve(Ju, Jl, t, -G)
            except np.linalg.LinAlgError:
                return None
            y = y + dy
        r, Ju, Jl = self._eval(y[:-1], y[-1])
        G = np.concatenate([r, [np.dot(t, y - y_pred)]])
        if np.max(np.abs(G)) < tol:
            return y, max_iter, float(np.max(np.abs(G))), (Ju, Jl)
        return None

    def _point(self, y, t, its=0, res=0.0):
        eig = None
        if self.eigenvalues is not None:
            eig = np.asarray(self.eigenvalues(y[:-1], y[-1]))
        return BranchPoint(u=y[:-1].copy(), lam=float(y[-1]), tangent=t.copy(), eigenvalues=eig,
                           newton_iterations=its, residual=res)

    # -- the branch -------------------------------------------------------------------------------
    @single_threaded
    def run(self, u0, lam0, lam_min, lam_max, *, h0=0.01, h_min=1e-6, h_max=0.2,
            max_points=500, direction=1.0, progress=None, locate=True, tol=1e-10,
            stop=None) -> Branch:
        """Trace the branch through (u0, lam0) between lam_min and lam_max; ``tol`` is the
        corrector's max-norm residual tolerance; ``stop(u, lam)`` may end the branch (returns a
        message or None)."""
        t0 = time.perf_counter()
        self._tol = tol
        y = np.concatenate([np.asarray(u0, float), [lam0]])
        corr = self.correct(y, np.eye(self.n + 1)[-1])  # fix lam, solve for u
        if corr is None:
            return Branch([], [], "the start is not (near) a root: corrector failed",
                          time.perf_counter() - t0)
        y = corr[0]
        prev = np.zeros(self.n + 1)
        prev[-1] = direction
        t = self.tangent(y[:-1], y[-1], prev, jac=corr[3])
        pts = [self._point(y, t)]
        special = []
        h = h0
        det_prev = self.bordered_det_sign(y[:-1], y[-1], t, jac=corr[3])
        message = f"reached max_points = {max_points}"
        while len(pts) < max_points:
            cur = pts[-1]
            yc = np.concatenate([cur.u, [cur.lam]])
            res = self.correct(yc + h * cur.tangent, cur.tangent)
            if res is None:
                h *= 0.5
                if h < h_min:
                    message = f"step size fell below h_min = {h_min:g} at lam = {cur.lam:.6g}"
                    break
                continue
            y_new, its, rn, jac = res
            if self.u_bounds is not None and (np.any(y_new[:-1] < self.u_bounds[0]) or
                                              np.any(y_new[:-1] > self.u_bounds[1])):
                message = f"left the unknowns' bounds at lam = {y_new[-1]:.6g}"
                break
            t_new = self.tangent(y_new[:-1], y_new[-1], cur.tangent, jac=jac)
            new = self._point(y_new, t_new, its, rn)
            det_new = self.bordered_det_sign(y_new[:-1], y_new[-1], t_new, jac=jac)
            k = len(pts) - 1
            if cur.tangent[-1] * t_new[-1] < 0:
                s0 = np.sign(cur.tangent[-1])
                special.append(self._locate(
                    "fold", cur, h, lambda p: np.sign(p.tangent[-1]) == s0, k,
                    g=lambda p, s: float(p.tangent[-1]), g_ends=(cur.tangent[-1], t_new[-1]))
                    if locate else SpecialPoint("fold", new.lam, new.u, k))
            elif det_prev * det_new < 0:
                special.append(self._locate(
                    "branch_point", cur, h,
                    lambda p: self.bordered_det_sign(p.u, p.lam, p.tangent) == det_prev, k)
                    if locate else SpecialPoint("branch_point", new.lam, new.u, k))
            if self.eigenvalues is not None:
                a, b = _unstable_counts(cur.eigenvalues), _unstable_counts(new.eigenvalues)
                if a is not None and b is not None and abs(a[0] - b[0]) == 2 and a[1] == b[1]:
                    g, g_ends = _hopf_test_function(cur.eigenvalues, new.eigenvalues, h)
                    special.append(self._locate(
                        "hopf", cur, h,
                        lambda p: _unstable_counts(p.eigenvalues)[0] == a[0], k, g=g,
                        g_ends=g_ends)
                        if locate else SpecialPoint("hopf", new.lam, new.u, k))
            det_prev = det_new
            pts.append(new)
            if progress is not None:
                progress(len(pts), new.lam)
            if not (lam_min <= new.lam <= lam_max):
                message = f"reached the parameter bound at lam = {new.lam:.6g}"
                break
            if stop is not None:
                why = stop(new.u, new.lam)
                if why:
                    message = why
                    break
            if its <= 3:
                h = min(h_max, 1.5 * h)
        return Branch(pts, special, message, time.perf_counter() - t0)

    def _locate(self, kind, cur, h, same_side, k, g=None, g_ends=None, tol=1e-10,
                max_steps=60) -> SpecialPoint:
        """Locate the special point between ``cur`` (arclength step 0) and the accepted point at
        step ``h``: ``same_side(point)`` is True while the indicator still has its value at
        ``cur``; it keeps the bracket [lo, hi] (the module doc).

        With a test function ``g(point, s)`` (continuous along the branch, of one sign on each
        side; ``g_ends`` its values at steps 0 and h), the trial steps are regula falsi with the
        Illinois modification (Dowell & Jarratt 1971: the end that stays has its value halved),
        converging superlinearly: 8 corrector solves a point where bisection to 1e-8 took 25.
        It stops when the bracket or the last step is below ``tol`` relative in lam (the last
        step bounds the error of the iterate before it, and superlinear convergence leaves the
        last iterate far closer: on the 101-panel benchmark branch the five Hopf points agree
        with a bisection to 1e-13 to 1e-14 relative, where the former bisection to 1e-8 was off
        by up to 1.9e-9).  Without ``g``, or once a trial's g disagrees with the indicator, it
        bisects."""
        yc = np.concatenate([cur.u, [cur.lam]])
        tmax = np.max(np.abs(cur.tangent))
        lo, hi = 0.0, h
        glo, ghi = g_ends if g is not None else (None, None)
        if g is not None and not (np.isfinite(glo) and np.isfinite(ghi) and glo * ghi < 0):
            g = None
        side = 0  # -1: lo moved last, 1: hi moved last (Illinois)
        best, s_prev = None, None
        for _ in range(max_steps):
            if g is not None:
                s = hi - ghi * (hi - lo) / (ghi - glo)
                if not lo < s < hi:
                    s = 0.5 * (lo + hi)
            else:
                s = 0.5 * (lo + hi)
            res = self.correct(yc + s * cur.tangent, cur.tangent, max_iter=12,
                               tol=min(1e-12, 1e-2 * self._tol))
            if res is None:
                break
            ym = res[0]
            tm = self.tangent(ym[:-1], ym[-1], cur.tangent, jac=res[3])
            pm = self._point(ym, tm)
            best = pm
            lo_side = same_side(pm)
            if g is not None:
                gm = g(pm, s)
                if not np.isfinite(gm) or (gm * glo > 0) != lo_side or gm == 0.0:
                    g = None  # the test function lost the crossing: bisect from here
            if lo_side:
                lo = s
                if g is not None:
                    glo = gm
                    if side == -1:
                        ghi *= 0.5
                side = -1
            else:
                hi = s
                if g is not None:
                    ghi = gm
                    if side == 1:
                        glo *= 0.5
                side = 1
            scale = tol * max(1.0, abs(cur.lam))
            if (hi - lo) * tmax < scale:
                break
            if g is not None and s_prev is not None and abs(s - s_prev) * tmax < scale:
                break
            s_prev = s
        if best is None:
            return SpecialPoint(kind, cur.lam, cur.u, k, {"located": False})
        info = {"located": True}
        if kind == "hopf" and best.eigenvalues is not None:
            e = np.asarray(best.eigenvalues)
            cpx = e[np.abs(e.imag) > 0]
            if len(cpx):
                j = int(np.argmin(np.abs(cpx.real)))
                info["frequency_rad_s"] = float(abs(cpx[j].imag))
        return SpecialPoint(kind, best.lam, best.u, k, info)


def _upper_complex(eigs):
    """The complex eigenvalues (:func:`_complex_mask`) with Im > 0: one of each pair."""
    eigs = np.asarray(eigs)
    return eigs[_complex_mask(eigs) & (eigs.imag > 0)]


def _hopf_test_function(e0, e1, h):
    """g(point, s) = the real part of the crossing pair, followed from the eigenvalues e0 at step
    0 to e1 at step h: the pair of e0 whose nearest partner in e1 has the other sign of real part
    (None unless exactly one pair does); at step s, the eigenvalue nearest to the straight line
    between the two.  Returns (g, (g(0), g(h))) or (None, None)."""
    a, b = _upper_complex(e0), _upper_complex(e1)
    if len(a) == 0 or len(b) == 0:
        return None, None
    pairs = []
    for x in a:
        y = b[int(np.argmin(np.abs(b - x)))]
        if x.real * y.real < 0:
            pairs.append((x, y))
    if len(pairs) != 1:
        return None, None
    x, y = pairs[0]

    def g(p, s):
        c = _upper_complex(p.eigenvalues)
        if len(c) == 0:
            return math.nan
        target = x + (y - x) * (s / h)
        return float(c[int(np.argmin(np.abs(c - target)))].real)

    return g, (float(x.real), float(y.real))
