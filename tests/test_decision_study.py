"""Issue 15 (0.4.x): the assumed-anatomy seed ``mahogany_le_vein`` and the ``physics_terms.decision`` study.

The seed's anatomy is checked against what its header derives it from: the reference seed's mass,
span, planform and nut share; a vein share that puts the blade sections' COM inside Norberg's
(1973) 26-38 % of the chord; a nut whose forward side is on the leading edge; the paper's 17 mm
COM station; and the pitch-axis fractions ``samara describe`` reports, against the closed form
x_cm / c(y) of a straight leading edge.  The study is run as CI runs the studies (a subprocess
from the repository root, ``--quick``) and its table is checked against its own rows.
"""
from __future__ import annotations

import csv
import json
import math
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from dynamics.mass_properties import numeric_mass_properties, pitch_axis_chord_fraction
from dynamics.seed import load_seed

REPO = Path(__file__).resolve().parents[1]
#: Norberg 1973 (Biol. Rev. 48:561): blade-section COM 26-38 % of the chord behind the LE
NORBERG_SECTION_COM = (0.26, 0.38)
#: issue 15's hypothesis: pitch axis at 0.15-0.2 of the local chord over the outer span
HYPOTHESIS_BAND = (0.15, 0.20)


@pytest.fixture(scope="module")
def seeds():
    return load_seed("mahogany_le_vein"), load_seed("mahogany_reference")


def test_le_vein_changes_only_the_mass_distribution(seeds):
    s, ref = seeds
    assert (s.mass, s.span, s.planform, s.nut.mass_fraction, s.airfoil, s.panels) == (
        ref.mass, ref.span, ref.planform, ref.nut.mass_fraction, ref.airfoil, ref.panels)
    # the seed's COM station is the paper's 17 mm, as in the reference seed
    com = numeric_mass_properties(s).com
    assert float(com[1]) == pytest.approx(float(numeric_mass_properties(ref).com[1]), abs=1e-9)
    assert float(com[1]) == pytest.approx(0.017, abs=1e-7)


def test_le_vein_sections_carry_norbergs_com(seeds):
    """The vein share was derived from Norberg's 1/3-chord section COM: the strip-mass-weighted
    section COM of the wing lies inside his 26-38 % (and a uniform wing's at exactly 50 %)."""
    s, ref = seeds
    for seed, lo, hi in ((s, *NORBERG_SECTION_COM), (ref, 0.5 - 1e-12, 0.5 + 1e-12)):
        mp = numeric_mass_properties(seed)
        n = seed.panels
        y = (np.arange(n) + 0.5) * seed.span / n
        c = np.array([float(seed.chord_at(v)) for v in y])
        le = np.array([float(seed.leading_edge_at(v)) for v in y])
        mk = np.asarray(mp.strip_mass, float).ravel()
        frac = (np.asarray(mp.strip_centroid_x, float).ravel() - le) / c
        mean = float(np.sum(mk * frac) / np.sum(mk))
        assert lo <= mean <= hi, (seed.name, mean)


def test_le_vein_nut_is_on_the_leading_edge(seeds):
    s, _ = seeds
    x_n, y_n = s.nut.position
    # its forward side (half its chordwise size ahead of the centre) touches the leading edge
    assert x_n - 0.5 * s.nut.size[0] == pytest.approx(float(s.leading_edge_at(y_n)), abs=1e-12)


def test_le_vein_pitch_axis_and_why_90_percent_is_outside_the_band(seeds):
    """Pitch axis at 50 and 75 % span inside the hypothesis band; at 90 % it is aft of it, and
    must be: with a straight leading edge the fraction is x_cm / c(y), and the ellipse's chord
    ratio c(50 %) / c(90 %) = 1 / sqrt(1 - 0.8^2) = 5/3 exceeds the band's 0.20 / 0.15."""
    s, _ = seeds
    pa = pitch_axis_chord_fraction(s)
    x_cm = float(numeric_mass_properties(s).com[0])
    for eta, f in pa.items():
        assert f == pytest.approx(x_cm / float(s.chord_at(eta * s.span)), rel=1e-12)
    assert HYPOTHESIS_BAND[0] <= pa[0.5] <= HYPOTHESIS_BAND[1]
    assert HYPOTHESIS_BAND[0] <= pa[0.75] <= HYPOTHESIS_BAND[1]
    assert pa[0.9] > HYPOTHESIS_BAND[1]
    ratio = float(s.chord_at(0.5 * s.span) / s.chord_at(0.9 * s.span))
    assert ratio == pytest.approx(5.0 / 3.0, rel=1e-9)
    assert ratio > HYPOTHESIS_BAND[1] / HYPOTHESIS_BAND[0]


def _rows(path):
    with open(path, newline="") as f:
        return list(csv.DictReader(ln for ln in f if not ln.startswith("#")))


def _run(out, *extra):
    env = dict(os.environ, PYTHONPATH=str(REPO), MPLBACKEND="Agg")
    proc = subprocess.run([sys.executable, "-m", "studies.physics_terms.decision",
                           "--quick", "--out", str(out), *extra], cwd=REPO, env=env,
                          capture_output=True, text=True, timeout=300)
    assert proc.returncode == 0, proc.stderr[-3000:]
    return proc


@pytest.mark.skipif(not (REPO / "studies" / "physics_terms" / "decision.py").exists(),
                    reason="the studies are not here (tests run outside the repository)")
def test_decision_quick(tmp_path):
    """--decision --quick: the base case and the COM moved 0.5 mm aft.  The shift moves the COM
    by exactly 0.5 mm along the chord and not along the span, the pitch axis follows x_cm / c,
    the checks agree with the recorded numbers, and re-assembling from the cached cases gives
    the same table."""
    out = tmp_path / "dec"
    _run(out)
    rows = _rows(out / "decision_summary.csv")
    assert (out / "decision_summary.csv").read_text().startswith("#")
    assert len(rows) == 2
    base, aft = sorted(rows, key=lambda r: float(r["com_shift_mm"]))
    assert float(aft["com_x_mm"]) - float(base["com_x_mm"]) == pytest.approx(0.5, abs=2e-5)  # CSV: 6 digits
    assert float(aft["com_y_mm"]) == pytest.approx(float(base["com_y_mm"]), abs=1e-5)
    seed = load_seed("mahogany_le_vein")
    for r in rows:
        c75 = float(seed.chord_at(0.75 * seed.span)) * 1e3
        assert float(r["pitch_axis_75"]) == pytest.approx(float(r["com_x_mm"]) / c75, rel=2e-5)
        auto = r["classification"] == "autorotation" and r["stable"] == "true"
        V = float(r["descent_speed_m_s"]) if r["descent_speed_m_s"] else math.nan
        b = float(r["coning_angle_deg"]) if r["coning_angle_deg"] else math.nan
        in_box = 0.5 <= V <= 1.0 and 5.0 <= b <= 30.0 and abs(float(r["pitch_angle_deg"])) <= 10
        assert (r["check_eq"] == "true") == (auto and in_box)
        # the quick run has 2 releases: fewer than the 4 the release check needs
        assert r["check_rel"] == "false"
    case = json.loads(next((out / "cases").glob("*+0.0mm.json")).read_text())
    assert case["inputs"]["panels"] == 15 and "versions" not in case["summary"]
    table = (out / "decision.md").read_text()
    assert table.startswith("### Base") and "Robustness" in table
    _run(out, "--assemble")
    assert (out / "decision.md").read_text() == table
