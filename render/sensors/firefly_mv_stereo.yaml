# Point Grey Firefly MV stereo pair with 850-1060 nm bandpass filters and NIR polarisers
# (Chen et al. 2013). Sensor: Micron/Aptina MT9V022 (identity assumed, research/sensors.md §3).
# Sourced: 752 x 480 px (640 x 480 is the other Firefly MV format), 6.0 um pixels, 10-bit ADC,
# analog gain 1x-4x (MT9V022 datasheet); F2.8 fixed-focal lenses, 850-1060 nm filters (the paper).
# Every other number is an ASSUMPTION (not in the stored sources) and is marked so.
kind: stereo_pair
name: firefly_mv_stereo
baseline_mm: 70.0          # ASSUMPTION: not given in the paper
convergence_deg: 16.0      # ASSUMPTION: optical axes cross at ~249 mm, the forearm's distance
sensor:
  camera:
    width: 752
    height: 480
    # ASSUMPTION: 4 mm lens (wide field for "the entire forearm and elbow") -> 4 mm / 6 um = 666.7 px;
    # centred principal point, no distortion.
    fx: 666.667
    fy: 666.667
    cx: 375.5
    cy: 239.5
  optics:
    f_number: 2.8          # the paper: "F2.8 fixed focal lenses"
    lens_transmission: 0.9 # ASSUMPTION
    pixel_pitch_um: 6.0
    cos4_falloff: true
  emva:
    qe:
      # ASSUMPTION: MT9V022-class NIR-enhanced CMOS QE, falling past 940 nm with silicon's
      # absorption length (the datasheet gives the curve only as a figure).
      wavelength_nm: [400, 500, 550, 600, 700, 800, 850, 900, 940, 1000, 1060, 1100, 1150]
      values: [0.25, 0.45, 0.50, 0.48, 0.40, 0.30, 0.24, 0.16, 0.11, 0.05, 0.015, 0.005, 0.0]
    bit_depth: 10          # 10-bit ADC; for 8-bit output set 8 and divide system_gain_dn_per_e by 4
    full_well_e: 20000     # ASSUMPTION: with 25 e- read noise gives 58 dB, above the sourced > 55 dB
    system_gain_dn_per_e: 0.05  # ASSUMPTION: full well (1000 DN + offset) fits 10 bits at gain 1
    read_noise_e: 25.0     # ASSUMPTION
    offset_dn: 16.0        # ASSUMPTION: black level
    dark_current_e_per_s: 25.0  # ASSUMPTION
    dark_reference_c: 25.0
    dark_doubling_k: 6.0   # ASSUMPTION: silicon, doubles every ~6 K
    temperature_c: 35.0    # ASSUMPTION: uncooled board camera
    prnu_fraction: 0.01    # ASSUMPTION
    dsnu_e: 5.0            # ASSUMPTION
    pattern_seed: 22
    gain_min: 1.0          # MT9V022 analog gain 1x-4x
    gain_max: 4.0
    exposure_min_s: 1.0e-5 # ASSUMPTION: exposure range
    exposure_max_s: 0.5
  filter:
    # Edmund 850-1060 nm bandpass: CWL and FWHM from the band edges; the rest ASSUMED from the
    # Thorlabs hard-coated class (> 90 % in band, OD > 4-5 out of band).
    cwl_nm: 955.0
    fwhm_nm: 210.0
    shape: flat_top
    peak_transmission: 0.9
    blocking_od: 4.0
    edge_nm: 10.0          # ASSUMPTION: 10-90 % edge width
  polarizer:
    # ASSUMPTION: NIR sheet polariser, 1000:1 extinction (the guide's span is < 100:1 to 1e6:1).
    t1: 0.8
    t2: 0.0008
    angle_deg: 0.0         # camera polarisers; the LED polarisers are crossed to them (the rig's job)
