"""The device layer: hardware abstraction (`hal`), simulated and replayed backends chosen by
configuration (`config`, `backends`, `mock`, `replay`), fault injection (`faults`), the
venipuncture procedure of Chen et al. 2013 (`procedure`, with `localise`, `needle_vision`,
`robot`, `safety`) and its report (`run`, `report`, `evaluate`, `campaign`), and the vein
localisation of Fernández & Armada 2017 (`localisation`, with `registration`, `calibrate` and
`localisation_report`); `veinbench device ...`."""
