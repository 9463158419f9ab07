# MESA Imaging SwissRanger SR4000 AMCW time-of-flight camera (Fernández & Armada 2017).
# Sourced (research/sensors.md §2): 176 x 144 px; calibrated intrinsics and distortion of one SR4000
# (MRPT driver); modulation frequencies and d_max = c/(2f); integration time 0.300 ms + N x 0.100 ms;
# uint16 distance encoding 0..0xFFFF -> 0..d_max; repeatability ~4.0 mm at ~1.3 m on a white wall
# with IT = 8.5 ms (Chiabrando et al.).
# Every other number is an ASSUMPTION (not in the stored sources) and is marked so.
kind: tof
name: sr4000
camera:
  width: 176
  height: 144
  fx: 262.92
  fy: 262.92
  cx: 88.0
  cy: 69.0
  k1: -0.8259
  k2: 0.6561
  p1: 2.70e-6
  p2: -3.26e-5
  k3: 0.0
optics:
  f_number: 1.4            # ASSUMPTION
  lens_transmission: 0.9   # ASSUMPTION
  pixel_pitch_um: 40.0     # ASSUMPTION: fx x pitch = 10.5 mm focal length
  cos4_falloff: true
emva:
  qe:
    # ASSUMPTION: silicon lock-in pixel QE (no curve in the stored sources).
    wavelength_nm: [600, 700, 800, 850, 900, 950, 1000, 1100]
    values: [0.50, 0.45, 0.32, 0.25, 0.17, 0.09, 0.04, 0.0]
  bit_depth: 16            # ASSUMPTION: tap ADC resolution
  full_well_e: 200000      # ASSUMPTION: per tap
  system_gain_dn_per_e: 0.3  # ASSUMPTION: full well (60000 DN + offset) fits 16 bits
  read_noise_e: 60.0       # ASSUMPTION
  offset_dn: 500.0         # ASSUMPTION
  dark_current_e_per_s: 2000.0  # ASSUMPTION
  dark_reference_c: 25.0
  dark_doubling_k: 6.0     # ASSUMPTION
  temperature_c: 40.0      # ASSUMPTION: the camera runs warm
  prnu_fraction: 0.01      # ASSUMPTION
  dsnu_e: 50.0             # ASSUMPTION
  pattern_seed: 4000
  exposure_min_s: 3.0e-4   # 0.300 ms + N x 0.100 ms, N = 0..255
  exposure_max_s: 2.58e-2
filter:
  # ASSUMPTION: an 850 nm interference filter in front of the lens (no stored source).
  cwl_nm: 850.0
  fwhm_nm: 60.0
  shape: flat_top
  peak_transmission: 0.9
  blocking_od: 4.0
  edge_nm: 10.0
illumination:
  spectrum:
    peak_nm: 850.0         # ASSUMPTION: illumination wavelength "not found" in the stored text
    fwhm_nm: 40.0          # ASSUMPTION: Epitex SMC870 half width as the template
  # CALIBRATED (not a datasheet number): the on-axis radiant intensity that reproduces the published
  # 4.0 mm repeatability on a white (reflectance 0.9) wall at 1.3 m with IT = 8.5 ms.
  radiant_intensity_w_sr: 0.253
  half_angle_deg: 30.0     # ASSUMPTION: beam wide enough to light the field of view
modulation_frequency_mhz: 30.0
allowed_modulation_mhz: [10.0, 14.5, 15.0, 15.5, 29.0, 30.0, 31.0, 60.0]
demodulation_contrast: 0.45  # ASSUMPTION
max_integration_register: 255
confidence_sigma_mm: 10.0  # sigma at which confidence = 0.5; the MRPT driver's default range sigma 0.01 m
