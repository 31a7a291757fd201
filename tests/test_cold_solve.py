"""The cold ``samara solve`` on compiled code (issue 14): the multistart on the compiled compact
residual, the compiled coarse-model grid and the compiled attitude map must find the roots the
uncompiled (SX) multistart finds, with the same eigenvalues: two evaluation paths of the same
equations agreeing, to rounding (the issue's 1e-9 relative)."""

from __future__ import annotations

import dataclasses
import json

import numpy as np
import pytest

from dynamics.model import SamaraModel
from eqsolve.equilibrium import GRID_PANELS, EquilibriumProblem
from eqsolve.solve_cmd import COMPILE_ABOVE_PANELS, solve_report

REL = 1e-9


def _same(a, b, scale):
    return abs(a - b) <= REL * max(abs(a), abs(b), scale)


@pytest.mark.slow
def test_compiled_multistart_finds_the_uncompiled_roots(reference_seed, tmp_path, monkeypatch):
    monkeypatch.setenv("SAMARA_CACHE", str(tmp_path))
    # above GRID_PANELS: the grid runs on the coarse model, so every compiled path is used
    seed = dataclasses.replace(reference_seed, panels=GRID_PANELS + 4)
    plain = EquilibriumProblem(SamaraModel(seed, "default")).solve()
    prob = EquilibriumProblem(SamaraModel(seed, "default"), compile=True)
    comp = prob.solve()
    assert prob._r.is_a("External") and prob._map_function().is_a("External")
    assert prob._compiled_residual(coarse=True)[1].is_a("External")
    assert plain.success and len(comp.equilibria) == len(plain.equilibria)
    for a, b in zip(plain.equilibria, comp.equilibria):
        assert a.classification == b.classification and a.stable == b.stable
        for k, s in (("descent_speed_m_s", 1.0), ("spin_rate_rad_s", 1.0),
                     ("coning_angle_deg", 1.0), ("pitch_angle_deg", 1.0)):
            assert _same(getattr(a, k), getattr(b, k), s), (k, getattr(a, k), getattr(b, k))
        la = np.sort_complex(np.asarray(a.stability.eigenvalues))
        lb = np.sort_complex(np.asarray(b.stability.eigenvalues))
        assert np.max(np.abs(la - lb)) <= REL * np.max(np.abs(la))


def test_small_models_solve_uncompiled_as_before(reference_seed):
    # at or below COMPILE_ABOVE_PANELS samara solve keeps the SX path: the same numbers, bit
    # for bit, as the multistart called directly
    seed = dataclasses.replace(reference_seed, panels=min(13, COMPILE_ABOVE_PANELS))
    rep, res = solve_report(seed, "default")
    assert "not compiled" in rep["solver"]["code"]
    ref = EquilibriumProblem(SamaraModel(seed, "default")).solve()
    assert res.equilibria and (json.dumps([e.to_json() for e in res.equilibria])
                               == json.dumps([e.to_json() for e in ref.equilibria]))
