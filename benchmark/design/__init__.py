"""The design optimiser (`veinbench design`): LED bands, geometry and polarisers for a population.

`population` (who is imaged), `space` (what may vary, the parts catalogue, one `Design`), `rig`
(a design as LEDs, skin surface and camera), `tables` (the Monte Carlo tables reused by every
design), `evaluate` (visible fraction and constraints of one design), `optimise` (CMA-ES, Adam
with Dr.Jit gradients), `study` (the whole study and its outputs), `plots`, `cli`.
"""
