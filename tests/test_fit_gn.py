"""eqsolve.fit_gn: the IDAS forward sensitivities of the augmented DAE against central finite
differences of plain integrations (AD vs FD), on a short drop of a small model."""

import dataclasses

import numpy as np
import pytest

from dynamics.model import SamaraModel
from dynamics.seed import load_seed
from eqsolve.fit_gn import Propagator
from eqsolve.simulate import release_state

VARY = ["physics.spanwise_cf", "mass"]


def test_sensitivities_match_finite_differences():
    """dx(t)/d(x0, theta) from the sensitivity DAE equals central differences of the plain
    integrations for every direction: the release height (exactly 1 on Z), the attitude, the
    velocities and both parameters.  Step 1e-5 (1e-3 relative for the parameters), rtol 1e-11 with
    the sensitivities in IDAS's error test: truncation ~1e-10, integration noise
    ~rtol |x| / h ~ 1e-5 of the largest sensitivity; the bound is 10x that."""
    seed = dataclasses.replace(load_seed("mahogany_reference"), panels=5)
    m = SamaraModel(seed, "default")
    idx = [m.param_index(n) for n in VARY]
    p = m.p0.copy()
    x0, _ = release_state(m, {"kind": "vertical", "tilt_deg": 20.0, "omega_b": [0, 0, -5.0]},
                          height=10.0, p=p)
    t = np.linspace(0.0, 0.05, 6)
    dirs = list(range(2, 13))
    prop = Propagator(m, t, idx, dirs, rtol=1e-11, atol=1e-13, codegen=False)
    z0 = prop.z0(x0, p)
    X, S = prop.sensitivities(x0, p, z0)
    assert S.shape == (t.size, 13, len(dirs) + len(idx))
    Xp = prop.plain(x0, p, z0)
    assert np.max(np.abs(X - Xp)) < 1e-8
    h = 1e-5
    for j in range(len(dirs) + len(idx)):
        x1, x2, p1, p2 = x0.copy(), x0.copy(), p.copy(), p.copy()
        if j < len(dirs):
            step = h
            x1[dirs[j]] += h
            x2[dirs[j]] -= h
        else:
            k = idx[j - len(dirs)]
            step = 1e2 * h * abs(p[k])  # the parameters: 1e-3 relative (spanwise_cf ~ 0.04)
            p1[k] += step
            p2[k] -= step
        fd = (prop.plain(x1, p1, prop.z0(x1, p1, z0))
              - prop.plain(x2, p2, prop.z0(x2, p2, z0))) / (2 * step)
        scale = np.max(np.abs(S[:, :, j]))
        assert scale > 0
        err = np.max(np.abs(fd - S[:, :, j])) / scale
        assert err <= 1e-4, (j, err)


def test_fit_covariance_jacobian_matches_finite_differences():
    """The J behind a drop fit's covariance (the default fit: loose sensitivities steer it, the
    last ones are tight) against central differences of the residuals at the estimate, plain
    integrations at rtol 1e-11: every column to 1e-4 of its largest entry (100 x the tight
    sensitivities' rtol, eqsolve.fit.SENS_RTOL: a BDF global error is 10-100 x its local
    tolerance; the differences, steps 1e-4 of each unknown's scale, are good to ~1e-5), and so
    the parameters' standard errors to 1e-4.  J from the loose sensitivities (rtol
    SENS_RTOL_LOOSE) is ~1e-3 off here, so a covariance built on it fails this."""
    from eqsolve.fit import (DropData, _release_constraint_jac, fit_trajectory,
                             gauss_newton_statistics, model_columns)
    from eqsolve.simulate import simulate

    sig = {"height": 0.002, "descent": 0.02, "spin": 0.5, "coning": 0.5, "pitch": 0.5}
    seed = dataclasses.replace(load_seed("mahogany_reference"), panels=7)
    m = SamaraModel(seed, "default")
    idx = [m.param_index(n) for n in VARY]
    p = m.p0.copy()
    p[idx] *= np.array([1.3, 1.1])
    x0, _ = release_state(m, {"kind": "vertical", "tilt_deg": 20.0, "omega_b": [0, 0, -5.0]},
                          height=10.0, p=p)
    r = simulate(m, 0.3, x0=x0, p=p, t_out=0.01, rtol=1e-10, atol=1e-12)
    t, mc = np.asarray(r.t), model_columns(np.asarray(r.x))
    rng = np.random.default_rng(3)
    d = DropData(t=t, columns={k: (mc[k] + rng.normal(0.0, s, t.size), np.full(t.size, s))
                               for k, s in sig.items()})
    x0g, _ = release_state(m, {"kind": "vertical", "tilt_deg": 18.0, "omega_b": [0, 0, -4.0]},
                           height=10.0)
    f = fit_trajectory(m, d, VARY, x0_guess=x0g, theta_guess=p[idx] * np.array([0.9, 1.05]))
    res = f.trajectory["result"]
    assert res.n_sens > res.n_sens_loose > 0   # both kinds were used
    dirs = list(range(2, 13))
    prop = Propagator(m, t, idx, dirs, rtol=1e-11, atol=1e-13)
    ph = m.p0.copy()
    ph[idx] = res.p

    def resid(xx, pp):
        c = model_columns(prop.plain(xx, pp, prop.z0(xx, pp)))
        return np.concatenate([(c[k] - d.columns[k][0]) / d.columns[k][1] for k in sig])

    scale = np.array([1.0] * 10 + [50.0] * 3)   # the rates: rad/s, ~50 in the drop
    cols = []
    for j in range(len(dirs) + len(idx)):
        x1, x2, p1, p2 = res.x0.copy(), res.x0.copy(), ph.copy(), ph.copy()
        if j < len(dirs):
            step = 1e-4 * scale[dirs[j]]
            x1[dirs[j]] += step
            x2[dirs[j]] -= step
        else:
            k = idx[j - len(dirs)]
            step = 1e-3 * abs(ph[k])
            p1[k] += step
            p2[k] -= step
        cols.append((resid(x1, p1) - resid(x2, p2)) / (2 * step))
    fd = np.array(cols).T
    for j in range(fd.shape[1]):
        big = np.max(np.abs(fd[:, j]))
        assert big > 0
        assert np.max(np.abs(res.jac_r[:, j] - fd[:, j])) <= 1e-4 * big, j
    st = f.statistics
    cj = _release_constraint_jac(res.x0, dirs, False, len(idx))   # |q| = 1, the heading
    st_fd = gauss_newton_statistics(fd, res.r, st.names, st.values, constraint_jac=cj,
                                    report=VARY)
    for n in VARY:
        j = st.names.index(n)
        assert st.std_errors[j] == pytest.approx(st_fd.std_errors[j], rel=1e-4), n
