# Allied Vision Goldeye P-032 SWIR (InGaAs) camera, as used by Fernández & Armada 2017.
# Sourced: 636 x 508 px (Goldeye G-032 Cool tables, research/sensors.md §1), 14-bit A/D (the paper),
# 900-1700 nm response of standard InGaAs with a 1.7 um cut-off and "> 80 %" QE (generic InGaAs).
# Every other number is an ASSUMPTION (not in the stored sources) and is marked so.
kind: camera
name: goldeye_p032
camera:
  width: 636
  height: 508
  # ASSUMPTION: a 25 mm lens on 25 um pixels -> fx = fy = 1000 px, centred principal point,
  # no distortion (the paper's Matlab calibration values are not published).
  fx: 1000.0
  fy: 1000.0
  cx: 317.5
  cy: 253.5
optics:
  f_number: 1.4            # ASSUMPTION: typical fast SWIR lens
  lens_transmission: 0.9   # ASSUMPTION: AR-coated SWIR glass
  pixel_pitch_um: 25.0     # ASSUMPTION: pixel pitch "not verified" in research/sensors.md
  cos4_falloff: true
emva:
  qe:
    # ASSUMPTION: generic InGaAs QE shape (InP-substrate onset near 900 nm, ~80 % plateau,
    # 0.73 eV band-gap cut-off at 1.7 um); the Goldeye curve exists only as a datasheet figure.
    wavelength_nm: [850, 900, 950, 1000, 1100, 1200, 1300, 1400, 1500, 1600, 1650, 1700, 1720]
    values: [0.0, 0.25, 0.65, 0.75, 0.80, 0.82, 0.83, 0.83, 0.82, 0.75, 0.55, 0.15, 0.0]
  bit_depth: 14
  full_well_e: 200000      # ASSUMPTION: saturation capacity (medium-gain InGaAs ROIC class)
  system_gain_dn_per_e: 0.08  # ASSUMPTION: chosen so the full well (16000 DN + offset) fits 14 bits
  read_noise_e: 120.0      # ASSUMPTION: temporal dark noise of an InGaAs ROIC
  offset_dn: 200.0         # ASSUMPTION: black level, > 20 sigma of the dark noise
  dark_current_e_per_s: 50000.0  # ASSUMPTION: ~1 nA/cm2 class InGaAs at 25 C on a 25 um pixel
  dark_reference_c: 25.0
  dark_doubling_k: 8.0     # ASSUMPTION: InGaAs dark current doubles every ~8 K
  temperature_c: 20.0      # ASSUMPTION: "Cool" model, Peltier-stabilised sensor
  prnu_fraction: 0.005     # ASSUMPTION: residual after the factory two-point NUC
  dsnu_e: 30.0             # ASSUMPTION: residual after the factory two-point NUC
  pattern_seed: 1032
  gain_min: 1.0
  gain_max: 1.0
  exposure_min_s: 1.0e-6   # ASSUMPTION: exposure range
  exposure_max_s: 1.0
