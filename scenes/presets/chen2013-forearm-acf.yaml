# Chen et al. 2013 (Technology): forearm and antecubital fossa (ACF) under 940 nm LED arrays with
# holographic diffusers and crossed NIR polarisers, seen by a Firefly MV NIR stereo pair through
# 850-1060 nm bandpass filters. From the paper: 12 LED arrays (Epitex SMC940, 940 nm), two
# diffuser layers, polarisers on LEDs orthogonal to those on the cameras, the filter band, the
# sweep ranges (LED distance 6-24 cm, angle 0-135 deg, 50-200 mW per diode, polariser 0-90 deg)
# and the three veins (basilic, cephalic, median cubital). Numbers marked "assumption" are
# plausible choices: the paper gives no layout, lens, baseline or optimum levels as text.
name: chen2013-forearm-acf
description: Chen et al. 2013 forearm + ACF, NIR stereo pair, 12 LED arrays at 940 nm, diffusers, crossed polarisers.
site:
  kind: forearm
  region: antecubital_fossa # layer defaults: epidermis 0.075 mm (Sandby-Moller 2003), dermis 1.2 mm (assumption)
  radius_mm: 40.0          # assumption: circular section matching the curvature of an adult forearm
  length_mm: 250.0         # assumption: wrist to elbow; the elbow crease is towards +y
demographics:
  fitzpatrick: 3           # assumption: the paper's noise levels are I-III and IV-VI
  bmi: 27.0                # assumption: the paper's levels are < 22 and >= 22; fat 6.0 mm (materials model)
veins:
  # Forearm diameters: cephalic 2.9 mm, basilic 2.2 mm (ultrasound mapping, vein_geometry.csv,
  # secondary); their depth, 3.5-4.5 mm, is an assumption (no per-vein depth published).
  # Median cubital: antecubital depth 4.81 mm and diameter 3.0 mm (Park et al. 2023, n = 461),
  # joining the cephalic (lateral, +x) to the basilic (medial, -x) across the ACF.
  - name: cephalic
    points: [[28.0, -120.0, 3.5], [24.0, 0.0, 3.5], [20.0, 120.0, 4.0]]
    radius_mm: 1.45
    spline: true
    step_mm: 5.0           # 5 mm capsules: within 0.01 mm of the spline sampled every 0.25 mm
  - name: basilic
    points: [[-22.0, -120.0, 3.5], [-24.0, 0.0, 3.8], [-20.0, 120.0, 4.5]]
    radius_mm: 1.1
    spline: true
    step_mm: 5.0
  - name: median_cubital
    points: [[21.5, 55.0, 4.0], [0.0, 75.0, 4.81], [-21.5, 95.0, 4.3]]
    radius_mm: 1.5
    spline: true
    junction_with: [cephalic, basilic]
stereo_pairs:
  # Pose, lens and sensor numbers follow the render/sensors/firefly_mv_stereo.yaml assumptions.
  - name: stereo
    baseline_mm: 70.0      # assumption: not given
    convergence_deg: 16.0  # assumption: the optical axes cross at 35 / tan(8 deg) = 249 mm, on the skin
    center_mm: [0.0, 0.0, 249.0]     # assumption: 249 mm above the top of the arm
    look_at_mm: [0.0, 0.0, 0.0]
    up: [0.0, 1.0, 0.0]    # baseline across the arm (x), image rows along the arm
    camera:
      kind: nir
      width_px: 752        # Firefly MV / MT9V022 active array 752 x 480, 6 um pixels (research/sensors.md)
      height_px: 480
      fx: 666.667          # assumption: 4 mm wide-angle lens (F2.8 in the paper, focal length not given)
      fy: 666.667
      cx: 375.5
      cy: 239.5
      sensor: firefly_mv_stereo
      filter: {cwl_nm: 955.0, fwhm_nm: 210.0}   # 850-1060 nm bandpass (paper, Methods; Results say "940 nm")
      polarizer_deg: 90.0  # crossed with the LED polarisers (paper)
      exposure_s: 0.003    # brightest 1 % of skin pixels at ~60 % of full well (measured with render.capture; 60 fps allows up to 16 ms)
leds:
  # 12 arrays (paper) of 6 diodes at 5 mm pitch (assumption) on a ring around the stereo axis,
  # each 120 mm from the aim point at 45 deg from the skin normal (assumption: the middle of the
  # paper's sweep ranges 6-24 cm and 0-135 deg).
  - &smc940
    name: array_00
    line: {start_mm: [84.85, -12.50, 84.85], end_mm: [84.85, 12.50, 84.85], count: 6}
    aim_point_mm: [0.0, 0.0, 0.0]
    peak_nm: 940.0         # Epitex SMC940 (paper)
    fwhm_nm: 40.0          # assumption: SMC870 template (research/sensors.md section 4)
    radiant_intensity_mW_sr: 20.0  # assumption: SMC870 at 100 mA (the sweep is in electrical mW)
    half_angle_deg: 55.0   # assumption: SMC870 template
    diffuser_deg: 40.0     # assumption: two holographic diffuser layers; the angle is not given
    polarizer_deg: 0.0
  - {<<: *smc940, name: array_01, line: {start_mm: [79.73, 31.60, 84.85], end_mm: [67.23, 53.25, 84.85], count: 6}}
  - {<<: *smc940, name: array_02, line: {start_mm: [53.25, 67.23, 84.85], end_mm: [31.60, 79.73, 84.85], count: 6}}
  - {<<: *smc940, name: array_03, line: {start_mm: [12.50, 84.85, 84.85], end_mm: [-12.50, 84.85, 84.85], count: 6}}
  - {<<: *smc940, name: array_04, line: {start_mm: [-31.60, 79.73, 84.85], end_mm: [-53.25, 67.23, 84.85], count: 6}}
  - {<<: *smc940, name: array_05, line: {start_mm: [-67.23, 53.25, 84.85], end_mm: [-79.73, 31.60, 84.85], count: 6}}
  - {<<: *smc940, name: array_06, line: {start_mm: [-84.85, 12.50, 84.85], end_mm: [-84.85, -12.50, 84.85], count: 6}}
  - {<<: *smc940, name: array_07, line: {start_mm: [-79.73, -31.60, 84.85], end_mm: [-67.23, -53.25, 84.85], count: 6}}
  - {<<: *smc940, name: array_08, line: {start_mm: [-53.25, -67.23, 84.85], end_mm: [-31.60, -79.73, 84.85], count: 6}}
  - {<<: *smc940, name: array_09, line: {start_mm: [-12.50, -84.85, 84.85], end_mm: [12.50, -84.85, 84.85], count: 6}}
  - {<<: *smc940, name: array_10, line: {start_mm: [31.60, -79.73, 84.85], end_mm: [53.25, -67.23, 84.85], count: 6}}
  - {<<: *smc940, name: array_11, line: {start_mm: [67.23, -53.25, 84.85], end_mm: [79.73, -31.60, 84.85], count: 6}}
render:
  bands_nm: [920.0, 940.0, 960.0]  # spans the LED's 40 nm FWHM
  spp: 64
  interface: fast
  max_depth: 3000
  seed: 0
