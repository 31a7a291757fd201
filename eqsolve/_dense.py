"""Fast CasADi DM -> NumPy conversion, and Functions evaluated straight into NumPy arrays.

``numpy.array(dm)`` walks every element through Python (0.37 ms for a 107 x 107 Jacobian with 1,248
non-zeros); scattering ``dm.nonzeros()`` into the sparsity's triplets costs 0.05 ms.  The triplets
are cached per sparsity pattern.

:class:`NumpyFunction` skips the DM objects altogether for a Function called many times with
dense inputs (a continuation's corrector, the stability blocks at every point): it is
:class:`dynamics.model.NumpyCall` (CasADi's ``Function.buffer()``, preallocated arrays) with its
outputs shaped as the caller asks (same evaluation, same numbers; issue 14 measured the DM path
at ~30 % of a compiled corrector call).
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

    The evaluation is :class:`dynamics.model.NumpyCall` (CasADi's buffers, no DM objects), the
    one buffer evaluator of the package; this class only shapes its outputs.  A Function with a
    sparse input falls back to the ordinary call and :func:`dense`.  Not re-entrant (one per
    caller), as ``NumpyCall``."""

    def __init__(self, f, vectors=None):
        from dynamics.model import NumpyCall

        self.f = f
        try:
            self._call = NumpyCall(f)
        except ValueError:  # a sparse input: NumpyCall refuses it
            self._call = None
        self._out = [(f.size1_out(i), f.size2_out(i),
                      f.size2_out(i) == 1 if vectors is None else i in vectors)
                     for i in range(f.n_out())]

    def __call__(self, *args):
        if self._call is None:
            outs = self.f(*args)
            outs = [dense(o) for o in (outs if isinstance(outs, (list, tuple)) else [outs])]
        else:
            outs = self._call(*args)
        return tuple(np.ravel(o, order="F") if vec else np.reshape(o, (n1, n2), order="F")
                     for o, (n1, n2, vec) in zip(outs, self._out))
