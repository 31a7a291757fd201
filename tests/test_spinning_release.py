"""Issue 13 point 7: a flat release spinning at >= 20 rad/s failed at t ~ 0.002 s on both bundled
seeds with a bare IDAS message.

Cause (eqsolve.simulate.diagnose_induction_fold): near hover (axial inflow ~0.01-0.05 m/s) the
quasi-steady momentum balance of a strip near the spin axis folds -- its induced velocity meets a
second root and would have to jump, which the index-1 DAE cannot do.  What bends the balance is
the section's stall: the strip works at 9-16 deg, past the flat plate's maximum lift (8.5 deg;
stall parameter 10 deg), where a larger induced velocity (a smaller angle of attack) raises its
lift and thrust, so that the blade-element side of the balance can rise with w faster than the
momentum side.  The failure is reported with that cause; with the stall moved beyond those angles
the same release integrates, and dynamic inflow (the induced velocities as states) integrates it
to the seed's autorotation.

With 0.4.0's annulus floor the reference seed's fold falls inside the last 0.1 ms sub-step before
the failure (at 5.6 ms the followed root's slope was 0.102 of the median, the threshold 0.1; the
second root appears 0.3 mm/s away by 5.69 ms): the diagnosis stopped at that sub-step and missed
it until it refined the failing sub-step."""

from __future__ import annotations

import dataclasses
import subprocess
import sys

import pytest
import yaml

from dynamics.model import SamaraModel
from dynamics.physics import get_physics, with_terms
from dynamics.section_aero import load_airfoil, polar_to_dict
from dynamics.seed import load_seed
from eqsolve.equilibrium import EquilibriumProblem
from eqsolve.simulate import simulate

FLAT_SPIN = {"kind": "flat", "omega_b": (0.0, 0.0, 50.0)}


@pytest.fixture(scope="module", params=["mahogany_reference", "maple_like"])
def seed31(request):
    return dataclasses.replace(load_seed(request.param), panels=31)


def test_quasi_steady_failure_names_the_induction_fold(seed31):
    r = simulate(SamaraModel(seed31, "default"), 0.2, release=FLAT_SPIN)
    assert not r.success and r.failure_time < 0.02
    assert r.stats.get("failure_cause") == "induction_fold"
    assert "folds" in r.message and "--inflow dynamic" in r.message
    assert "past the angle of maximum lift" in r.message and "(stall)" in r.message
    assert "\n" not in r.message


def test_the_fold_is_the_stall(seed31, tmp_path):
    # the cause named above, tested: the same seed, section and release with the section's stall
    # parameter moved from 10 deg to 20 deg (its maximum lift from 8.5 deg to 16.5 deg, so that
    # the lift slope stays positive over the 9-16 deg the near-axis strips work at) integrates
    # with quasi-steady inflow through the spin-up
    polar = load_airfoil(seed31.airfoil)
    assert polar.kind == "plate" and polar.alpha_stall_deg == 10.0
    later = {**polar_to_dict(polar), "alpha_stall_deg": 20.0, "name": "late_stall"}
    path = tmp_path / "late_stall.yaml"
    path.write_text(yaml.safe_dump(later))
    late = with_terms(get_physics("default"), airfoil=str(path))
    r = simulate(SamaraModel(seed31, late), 0.5, release=FLAT_SPIN)
    assert r.success and r.t[-1] == pytest.approx(0.5), r.message  # the default fails < 0.02 s


def test_dynamic_inflow_integrates_the_spinning_flat_release_to_the_root(seed31):
    dyn = with_terms(get_physics("default"), inflow="dynamic")
    r = simulate(SamaraModel(seed31, dyn), 1.0, release=FLAT_SPIN)
    assert r.success and r.t[-1] == pytest.approx(1.0)
    # it ends near the stable autorotation root of the (quasi-steady) equilibrium equations,
    # which dynamic inflow shares (tests/test_simulate.py::test_dynamic_inflow_has_the_...)
    eqs = EquilibriumProblem(SamaraModel(seed31, "default")).solve().equilibria
    stable = [e for e in eqs if e.stable and e.classification == "autorotation"]
    if not stable:
        pytest.skip("no stable autorotation root at 31 panels")
    e = stable[0]
    assert r.descent_m_s[-1] == pytest.approx(e.descent_speed_m_s, rel=0.05)
    assert abs(r.spin_rad_s[-1]) == pytest.approx(abs(e.spin_rate_rad_s), rel=0.05)


def test_cli_flat_spin_release(tmp_path):
    base = [sys.executable, "-m", "eqsolve.cli", "simulate", "--release", "flat", "--spin", "50",
            "--duration", "0.5", "--set", "panels=31", "--quiet"]
    bad = subprocess.run(base + ["--out", str(tmp_path / "a")], capture_output=True, text=True,
                         cwd=tmp_path, timeout=300)
    assert bad.returncode == 1 and "folds" in bad.stdout
    good = subprocess.run(base + ["--inflow", "dynamic", "--out", str(tmp_path / "b")],
                          capture_output=True, text=True, cwd=tmp_path, timeout=300)
    assert good.returncode == 0, good.stderr
    assert "inflow=dynamic" in (tmp_path / "b" / "summary.json").read_text()
