"""Reproductions of the two specification papers on synthetic data (`veinbench papers`).

- `paper1`, `paper1_tables`: Fernández & Armada 2017, Table 1 (vein detection, eqs. 5-7) and
  Table 2 (TOF→SWIR registration, per-axis position error).
- `population`, `paper2`, `vein_detection`, `paper2_tables`: Chen et al. 2013, NIR 940 nm vs visible
  470 nm detection of the three major forearm veins over a virtual population, trends with BMI and
  Fitzpatrick type.
- `twin_render`, `frames`: low-noise expected images (a vein-free twin with common random numbers)
  and their sensor frames; `figures`, `report`, `reproduce`: the output folder.
"""
