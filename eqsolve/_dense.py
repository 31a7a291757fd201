"""Fast CasADi DM -> NumPy conversion, and Functions evaluated straight into NumPy arrays.

``numpy.array(dm)`` walks every element through Python (0.37 ms for a 107 x 107 Jacobian with 1,248
non-zeros); scattering ``dm.nonzeros()`` into the sparsity's triplets costs 0.05 ms.  The triplets
are cached per sparsity pattern.

:class:`NumpyFunction` skips the DM objects altogether for a Function called many times with
dense inputs (a continuation's corrector, the stability blocks at every point): it evaluates
through CasADi's ``Function.buffer()`` with preallocated input and non-zero output arrays and
scatters the non-zeros into fresh dense arrays with cached triplets (same evaluation, same
numbers; issue 14 measured the DM path at ~30 % of a compiled corrector call).
"""

from __future__ import annotations

import numpy as np

_TRIPLETS: dict = {}


def _triplets(sp):
    key = (sp.hash(), sp.size1(), sp.size2(), sp.nnz())
    trip = _TRIPLETS.get(key)
    if trip is None:
        r, c = sp.get_triplet()
        trip = (np.asarray(r, dtype=np.intp), np.asarray(c, dtype=np.intp))
        if len(_TRIPLETS) > 256:
            _TRIPLETS.clear()
        _TRIPLETS[key] = trip
    return trip


def dense(dm) -> np.ndarray:
    sp = dm.sparsity()
    trip = _triplets(sp)
    out = np.zeros((sp.size1(), sp.size2()))
    if trip[0].size:
        out[trip[0], trip[1]] = dm.nonzeros()
    return out


def vector(dm) -> np.ndarray:
    return dense(dm).ravel()


class NumpyFunction:
    """``f`` called with NumPy (or float) inputs, returning dense NumPy outputs: those numbered in
    ``vectors`` as 1-D arrays (default: every output with one column), the others as 2-D
    arrays (fresh arrays each call, so callers may keep them).
    Inputs must be dense in ``f``'s signature; otherwise (or without ``Function.buffer``) the
    ordinary call and :func:`dense` are used."""

    def __init__(self, f, vectors=None):
        self.f = f
        self._buf = None
        if all(f.sparsity_in(i).is_dense() for i in range(f.n_in())) and hasattr(f, "buffer"):
            self._buf, self._eval = f.buffer()
            self._args = [np.zeros(f.nnz_in(i)) for i in range(f.n_in())]
            self._res = [np.zeros(f.nnz_out(i)) for i in range(f.n_out())]
            for i, a in enumerate(self._args):
                self._buf.set_arg(i, memoryview(a))
            for i, r in enumerate(self._res):
                self._buf.set_res(i, memoryview(r))
        self._out = []
        for i in range(f.n_out()):
            sp = f.sparsity_out(i)
            vec = sp.size2() == 1 if vectors is None else i in vectors
            trip = None if sp.is_dense() else _triplets(sp)
            self._out.append((sp.size1(), sp.size2(), vec, trip))

    def __call__(self, *args):
        if self._buf is None:
            outs = self.f(*args)
            outs = outs if isinstance(outs, (list, tuple)) else [outs]
            return tuple(d.ravel() if vec else d
                         for d, (_, _, vec, _) in zip(map(dense, outs), self._out))
        for a, x in zip(self._args, args):
            a[:] = np.ravel(x)
        self._eval()
        out = []
        for r, (n1, n2, vec, trip) in zip(self._res, self._out):
            if trip is None:
                d = r.copy() if vec else r.reshape(n2, n1).T.copy()  # column-major
            else:
                d = np.zeros(n1) if vec else np.zeros((n1, n2))
                if vec:
                    d[trip[0]] = r
                else:
                    d[trip[0], trip[1]] = r
            out.append(d)
        return tuple(out)
