"""Design studies for imaging scientists: parameter sweeps (which band and geometry give the best
vein contrast for a skin type and depth) and paper 2's orthogonal Taguchi design.

`parameters` (what may vary, value lists), `study_scene` (the scene), `contrast` (IC and SNR),
`evaluate` (one setting -> one `Measurement`), `sweep`, `taguchi` (arrays, SN, main effects,
ANOVA), `taguchi_report`, `plots`, `output` (atomic writers), `cli` (`veinbench study ...`).
"""
