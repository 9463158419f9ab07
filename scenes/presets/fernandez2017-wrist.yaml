# Fernandez & Armada 2017 (Sensors), test 2: veins of the anterior wrist, with the same rig as
# test 1 (cameras, LEDs and render settings come from the preset named in `extends`).
# Numbers marked "assumption" are plausible choices, not from the paper.
extends: fernandez2017-hand-dorsum
name: fernandez2017-wrist
description: Fernandez & Armada 2017 test 2 (anterior wrist), SWIR + TOF cameras, 2 x 48 LEDs at 940 nm.
site:
  kind: forearm
  region: wrist_anterior   # layer defaults: epidermis 0.075 mm (Sandby-Moller 2003), dermis 1.0 mm (assumption)
  radius_mm: 30.0          # assumption: circular section matching the curvature of an adult wrist
  length_mm: 80.0          # assumption: the imaged part of the wrist and distal forearm
demographics:
  fitzpatrick: 3           # assumption: not reported
  bmi: 23.0                # assumption: not reported
veins:
  # Diameters: assumption, below the forearm means (cephalic 2.9, basilic 2.2 mm; vein_geometry.csv),
  # since 25 % of wrist cephalic veins are < 2 mm (van Bemmelen). Depths: assumption (no data).
  - name: cephalic
    points: [[14.0, -40.0, 2.5], [13.0, 0.0, 2.5], [12.0, 40.0, 2.6]]
    radius_mm: 1.0
    spline: true
    step_mm: 5.0           # 5 mm capsules: within 0.01 mm of the spline sampled every 0.25 mm
  - name: median_antebrachial
    points: [[1.0, -40.0, 2.2], [-1.0, 0.0, 2.2], [0.0, 40.0, 2.3]]
    radius_mm: 0.8
    spline: true
    step_mm: 5.0
  - name: basilic
    points: [[-14.0, -40.0, 2.5], [-13.0, 0.0, 2.5], [-12.0, 40.0, 2.6]]
    radius_mm: 0.9
    spline: true
    step_mm: 5.0
