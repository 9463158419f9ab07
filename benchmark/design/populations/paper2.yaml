# Paper 2's population (Chen et al. 2013: 101 volunteers), drawn as benchmark.papers.population
# draws it (Fitzpatrick I-VI uniform, BMI ~ N(26, 5) in [17, 40], every vein of the chen2013
# forearm preset at a seeded fraction of the fat's room, so veins deepen with BMI). Each subject
# brings the preset's three veins (cephalic r 1.45 mm, basilic 1.1 mm, median cubital 1.5 mm).
name: paper2
description: Chen et al. 2013's 101 subjects (benchmark.papers.population), three veins each
kind: paper2
size: 101
seed: 0
