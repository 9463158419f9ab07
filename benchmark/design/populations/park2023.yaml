# Park et al. 2023's antecubital anatomy (n = 461): vein depth 4.81 +- 2.17 mm and diameter
# 3.01 +- 1.10 mm (normal, truncated to the ranges below; the depth is taken as the centre depth).
# Skin type and BMI are ASSUMPTIONS (the cohort's are not in the stored sources): Fitzpatrick
# II-IV, BMI ~ N(24, 3.5). Dermis 1.2 mm as the antecubital preset (assumption). The fat is at
# least deep enough to hold the vein with a 0.25 mm margin (veins lie in the fat).
name: park2023-antecubital
description: Park et al. 2023 antecubital veins (depth 4.81 +- 2.17 mm, diameter 3.01 +- 1.10 mm)
kind: distributions
size: 120
seed: 0
fitzpatrick: {values: [2, 3, 4], weights: [0.25, 0.5, 0.25]}
bmi: {mean: 24.0, sd: 3.5, range: [17.0, 40.0]}
vein_depth_mm: {mean: 4.81, sd: 2.17, range: [1.5, 12.0]}
vein_diameter_mm: {mean: 3.01, sd: 1.10, range: [1.0, 6.0]}
veins_per_member: 1
dermis_mm: 1.2
