"""The integration loop of eqsolve.simulate (issue 14): one IDAS run instead of a restart every
simulated second, with the failure, ground and runaway behaviour kept."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from dynamics.model import SL_OMEGA, SamaraModel
from dynamics.seed import load_seed
from eqsolve.simulate import MIN_MEAN_STEP_S, simulate

TILTED = {"kind": "vertical", "tilt_deg": 5.0}


@pytest.fixture(scope="module")
def model21():
    return SamaraModel(dataclasses.replace(load_seed("mahogany_reference"), panels=21),
                       "default")


def _tol_units(a, b, rtol, atol):
    return float(np.max(np.abs(a - b) / (atol + rtol * np.abs(a))))


def test_one_run_agrees_with_restarted_runs(model21):
    # same trajectory in the integrator's own error scale: restarting every 0.5 s changes only
    # the step sequence (a spin-up amplifies step-level differences; the 1e-10 runs make both
    # close to the exact trajectory, so their difference measures integration error only)
    one = simulate(model21, 2.0, release=TILTED, rtol=1e-10, atol=1e-12)
    many = simulate(model21, 2.0, release=TILTED, rtol=1e-10, atol=1e-12, chunk=0.5)
    assert one.success and many.success
    assert one.stats["idas_runs"] == 1 and many.stats["idas_runs"] == 4
    np.testing.assert_allclose(one.t, many.t, rtol=0, atol=1e-12)
    # measured 0.17 units (of rtol 1e-6); a change of the physics moves it >> 1e3 units
    assert _tol_units(many.x, one.x, 1e-6, 1e-8) < 1.0


def test_one_run_keeps_the_quaternion_normalised(model21):
    r = simulate(model21, 4.0, release=TILTED)
    assert r.success and r.stats["idas_runs"] == 1
    assert np.max(np.abs(r.spin_rad_s)) > 10.0  # it spins
    # the model's norm stabilisation alone (no renormalisation between runs)
    assert np.max(np.abs(np.linalg.norm(r.x[:, 3:7], axis=1) - 1.0)) < 100 * r.rtol


def test_ground_run_is_sized_to_the_height_and_located(model21):
    # 3 m at >= 0.5 m/s: one run of 8 s (powers of two of 1 s) reaches the ground
    r = simulate(model21, 30.0, release=TILTED, height=3.0)
    assert r.reached_ground and r.success and r.stats["idas_runs"] == 1
    assert r.x[-1, 2] == 0.0 and 0.0 < r.ground_time < 8.0
    assert r.t[-1] == r.ground_time and np.all(r.x[:-1, 2] > 0.0)


def test_runaway_fails_early_in_one_line():
    # issue 12 item 7: the paper's model, tilted vertical release: the spin runs away and the
    # step size collapses; 0.2 used 100,000 steps per sample (265 s at 101 panels) before failing
    mdl = SamaraModel(dataclasses.replace(load_seed("mahogany_reference"), panels=11), "paper")
    r = simulate(mdl, 3.0, release=TILTED)
    assert not r.success and r.status == "failed"
    assert "step-size collapse" in r.message and "\n" not in r.message
    assert "|omega_b| =" in r.message and "Z =" in r.message
    assert 0.5 < r.failure_time < 3.0
    assert r.t[-1] == r.last_good_time < r.failure_time
    assert np.linalg.norm(r.last_good_state[10:13]) > 500.0  # it is a runaway spin
    assert r.stats["max_steps_per_output_interval"] == int(np.ceil(0.005 / MIN_MEAN_STEP_S))


@pytest.mark.slow  # a real gcc compile (a few s at any panel count; more on a busy machine)
@pytest.mark.parametrize("physics", ["default", "default_0.2", "no_induction"])
def test_compiled_dae_integrates_the_same_numbers(tmp_path, monkeypatch, physics):
    # generated C of the compact graph (the mapped strip kernel, its Jacobian by the chain rule),
    # the same IDAS.  Its residual is the SX one bit for bit and its Jacobian the AD one to
    # ~1e-15 (tests/test_strip_kernel.py), but the sparse linear solves round differently: the
    # two runs part at 1e-16 after the first step and then at the first step-size or order
    # decision that flips, each with its own local errors.  On this tumbling release (the spin
    # reverses at ~0.27 s) the local errors are amplified: the global error of an rtol 1e-6 run
    # is a draw spread over ~100-5000 tolerance units by starts 1e-12 rad/s apart (which move
    # the tight reference by < 0.1 unit), for either DAE; a single pair of runs compares two
    # draws (0.4.0's xfail: compiled 3557 against plain 537).  So the errors against a tight
    # reference are compared as medians over such starts: measured 0.84-1.25 apart
    # (15 starts, six spacings of the starts, both physics); a compiled DAE that integrated
    # another model, parameters or tolerances moves them by far more than a factor 2.  Without
    # induction the compiled model integrates its ODE at z = 0 with CVODES (eqsolve.simulate,
    # *Reduced ODE*), not IDAS: another integrator of the same equations, so the same test.  The
    # compile is cached on disk, so a second simulator (another grid) loads it
    monkeypatch.setenv("SAMARA_CACHE", str(tmp_path))
    mdl = SamaraModel(dataclasses.replace(load_seed("mahogany_reference"), panels=7), physics)
    tight = simulate(mdl, 1.0, release=TILTED, rtol=1e-10, atol=1e-12)
    own, comp = [], []
    for k in range(-7, 8):
        x0 = tight.x[0].copy()
        x0[SL_OMEGA.stop - 1] += 1e-12 * k
        plain = simulate(mdl, 1.0, x0=x0)
        compiled = simulate(mdl, 1.0, x0=x0, codegen=True)
        assert plain.success and compiled.success and compiled.stats["codegen"]
        # without induction (alg = z) the compiled model integrates its ODE at z = 0 (CVODES)
        assert compiled.stats["reduced_ode"] == (physics == "no_induction")
        own.append(_tol_units(tight.x, plain.x, 1e-6, 1e-8))
        comp.append(_tol_units(tight.x, compiled.x, 1e-6, 1e-8))
    assert compiled.stats["compile_time_s"] > 0
    assert list(tmp_path.glob("samara_dae_*.so"))
    ratio = float(np.median(comp) / np.median(own))
    assert 0.5 <= ratio <= 2.0, (np.median(comp), np.median(own))
    again = simulate(mdl, 0.5, release=TILTED, codegen=True, t_out=0.01)  # another grid
    assert again.success
