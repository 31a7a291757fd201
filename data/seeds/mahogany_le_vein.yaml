# ASSUMED ANATOMY, NOT A MEASURED SEED (issue 15, fid3).  The reference mahogany seed
# (mahogany_reference.yaml: mass, span, planform, nut mass fraction and spanwise COM station as
# there) with its wing and nut mass moved towards the leading edge, to test the issue's hypothesis
# that real samaras carry their pitch axis at ~0.15-0.2 of the LOCAL chord over the outer span
# (../shared/notes/revolving-wing.md, section 3).  The anatomy was chosen before any descent was
# computed, as follows; the descent, spin and coning were then measured
# (studies/physics_terms/decision.py; docs/physics.md, "Choosing the default (0.4.x evidence)").
#  * Leading-edge vein: 40 % of the wing mass in a 2 mm band.  The share is DERIVED from
#    Norberg 1973 (Biol. Rev. 48:561): the COM of each blade section lies about 1/3 of the chord
#    behind the leading edge (26-38 %).  With a 2 mm band on this elliptic planform a 40 % vein
#    puts the strip-mass-weighted section COM at 0.327 c (0.344 c at mid-span); 30 % (the
#    mahogany_vein seed) gives 0.370 c, 50 % 0.284 c.  The width (2 mm, as mahogany_vein) is
#    ASSUMED: a thick marginal vein is reported (Ezra, Levavi & Bar-On 2023, Acta Biomater.
#    158:423) but no measured width was found.
#  * Nut: 82.5 % of the mass as in the reference (the paper: 80-85 %), an ellipsoid 6 mm along
#    the chord (ASSUMED: the physics probe's elongated 6 x 40 x 4 mm nut; the reference assumes
#    10 mm), 26 x 4 mm along span and thickness as in the reference, its forward side on the
#    leading edge (centre 3 mm aft of it), at the span station that keeps the seed's COM 17 mm
#    from the root (the paper's value): y1 = 12.12 mm.
#  * Result (samara describe): COM (3.53, 17.00) mm = 19.6 % of the local chord; pitch axis at
#    16.0 / 18.5 / 26.7 % of the local chord at 50 / 75 / 90 % span.  With a straight leading
#    edge the fraction is x_cm / c(y) and the ellipse's chord at 90 % span is 0.60 of the chord
#    at 50 %, so no COM puts all three stations inside 15-20 % (that would need
#    c(50 %) / c(90 %) <= 1.33); the 90 % station stays aft of the band.
name: mahogany_le_vein
description: >
  ASSUMED anatomy: the reference mahogany seed with 40 % of its wing mass in a 2 mm
  leading-edge vein (share derived from Norberg's 1/3-chord section COM) and a 6 mm-wide nut on
  the leading edge; COM 17 mm from the root, 19.6 % of the local chord.  Not a measured seed.
mass: 0.0004            # kg: as mahogany_reference (the paper's specimens weigh 0.3-0.5 g)
span: 0.080             # m: as mahogany_reference ("The length of this particular seed is 80 mm")
planform:
  shape: elliptic       # as mahogany_reference
  max_chord: 0.022      # m: as mahogany_reference
  widest_at: 0.5
  min_chord: 0.0
nut:
  mass_fraction: 0.825  # as mahogany_reference ("about 80-85 % of the total mass")
  # centre 3 mm aft of the leading edge (half the assumed 6 mm chordwise size: the nut's forward
  # side on the leading edge), 12.12 mm from the root so that the COM is 17 mm from the root
  position: [0.003, 0.0121212121]
  size: [0.006, 0.026, 0.004]   # m (chord, span, thickness): chord ASSUMED (see the header)
wing_mass:
  vein: {fraction: 0.4, width: 0.002}   # share derived from Norberg 1973, width ASSUMED (header)
airfoil: flat_plate     # as mahogany_reference
panels: 101
air:
  density: 1.225
  kinematic_viscosity: 1.5e-5
gravity: 9.81
