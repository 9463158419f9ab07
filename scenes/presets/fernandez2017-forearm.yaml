# Fernandez & Armada 2017 (Sensors), test 3: veins of the anterior forearm, with the same rig as
# test 1 (cameras, LEDs and render settings come from the preset named in `extends`).
# Numbers marked "assumption" are plausible choices, not from the paper.
extends: fernandez2017-hand-dorsum
name: fernandez2017-forearm
description: Fernandez & Armada 2017 test 3 (anterior forearm), SWIR + TOF cameras, 2 x 48 LEDs at 940 nm.
site:
  kind: forearm
  region: forearm_anterior # layer defaults: epidermis 0.075 mm (Sandby-Moller 2003), dermis 1.2 mm (assumption)
  radius_mm: 40.0          # assumption: circular section matching the curvature of an adult forearm
  length_mm: 200.0         # assumption: the imaged part of the forearm
demographics:
  fitzpatrick: 3           # assumption: not reported
  bmi: 23.0                # assumption: not reported; fat 4.1 mm from the materials BMI model
veins:
  # Diameters: forearm cephalic 2.9 mm and basilic 2.2 mm (ultrasound mapping, vein_geometry.csv,
  # secondary); median antebrachial 2.0 mm is an assumption. Depth 3 mm: assumption (no per-vein
  # depth published), inside the 0.5-4 mm window of Chen et al. 2013.
  - name: cephalic
    points: [[24.0, -100.0, 3.0], [22.0, 0.0, 3.0], [20.0, 100.0, 3.0]]
    radius_mm: 1.45
    spline: true
    step_mm: 5.0           # 5 mm capsules: within 0.01 mm of the spline sampled every 0.25 mm
  - name: median_antebrachial
    points: [[2.0, -100.0, 3.0], [-2.0, 0.0, 3.0], [0.0, 100.0, 3.0]]
    radius_mm: 1.0
    spline: true
    step_mm: 5.0
  - name: basilic
    points: [[-22.0, -100.0, 3.0], [-24.0, 0.0, 3.0], [-20.0, 100.0, 3.0]]
    radius_mm: 1.1
    spline: true
    step_mm: 5.0
