# Fernandez & Armada 2017 (Sensors), test 1: veins of the hand, imaged by a GoldEye P-032 SWIR
# camera and a SwissRanger SR4000 TOF camera next to two linear arrays of 48 LEDs at 940 nm,
# image planes parallel to the table. The paper gives no distances or subject data: every number
# marked "assumption" is a plausible choice, not from the paper.
name: fernandez2017-hand-dorsum
description: Fernandez & Armada 2017 test 1 (hand), SWIR + TOF cameras, 2 x 48 LEDs at 940 nm.
site:
  kind: planar
  region: hand_dorsum      # layer defaults: epidermis 0.10 mm (Xu 2017), dermis 2.12 mm (Oltulu 2018)
  size_mm: [80.0, 100.0]   # assumption: dorsum of an adult hand, fingers towards +y
demographics:
  fitzpatrick: 3           # assumption: not reported
  bmi: 23.0                # assumption: not reported; fat 4.1 mm from the materials BMI model
veins:
  # Dorsal metacarpal veins. No published dorsal-hand vein depth or diameter was found
  # (vein_geometry.csv gap): assumption, 1.8-2.0 mm diameter just under the thick hand dermis.
  - name: dorsal_metacarpal_2
    points: [[-18.0, 45.0, 3.2], [-14.0, 0.0, 3.4], [-8.0, -45.0, 3.6]]
    radius_mm: 0.9
    spline: true
    step_mm: 5.0           # 5 mm capsules: within 0.01 mm of the spline sampled every 0.25 mm
  - name: dorsal_metacarpal_3
    points: [[0.0, 45.0, 3.3], [1.0, 0.0, 3.5], [2.0, -45.0, 3.7]]
    radius_mm: 1.0
    spline: true
    step_mm: 5.0
  - name: dorsal_metacarpal_4
    points: [[18.0, 45.0, 3.2], [14.0, 0.0, 3.4], [10.0, -45.0, 3.6]]
    radius_mm: 0.9
    spline: true
    step_mm: 5.0
cameras:
  - name: swir
    kind: swir
    width_px: 636          # GoldEye P-032: 636 x 508 (paper; research/sensors.md)
    height_px: 508
    fx: 1000.0             # assumption: 25 mm lens on 25 um pixels, as render/sensors/goldeye_p032.yaml
    fy: 1000.0
    cx: 317.5
    cy: 253.5
    sensor: goldeye_p032
    exposure_s: 1.2e-4     # brightest 1 % of skin pixels at ~60 % of full well (measured with render.capture)
    position_mm: [0.0, 0.0, 400.0]   # assumption: 400 mm above the table
    look_at_mm: [0.0, 0.0, 0.0]
    up: [0.0, 1.0, 0.0]
  - name: tof
    kind: tof
    width_px: 176          # SR4000 176 x 144 and its published calibration (research/sensors.md [R1])
    height_px: 144
    fx: 262.92
    fy: 262.92
    cx: 88.0
    cy: 69.0
    k1: -0.8259
    k2: 0.6561
    p1: 2.70e-6
    p2: -3.26e-5
    k3: 0.0
    sensor: sr4000
    exposure_s: 0.0013     # 0.3 ms + 10 x 0.1 ms: 8.5 ms (Chiabrando et al.) and 3.3 ms saturate most skin pixels at 400 mm
    position_mm: [90.0, 0.0, 400.0]  # assumption: beside the SWIR camera and the right LED array
    look_at_mm: [90.0, 0.0, 0.0]     # image plane parallel to the table (paper)
    up: [0.0, 1.0, 0.0]
leds:
  # Two linear arrays of 48 LEDs at 940 nm side by side with the SWIR camera (paper). Pitch,
  # spacing, spectrum width, intensity and beam are assumptions (Epitex SMC870 template:
  # 40 nm half width, 10 mW/sr at 50 mA, 55 deg half angle; research/sensors.md section 4).
  - &led
    name: left
    line: {start_mm: [-35.0, -94.0, 400.0], end_mm: [-35.0, 94.0, 400.0], count: 48}
    direction: [0.0, 0.0, -1.0]    # mounted in the camera plane, facing the table
    peak_nm: 940.0
    fwhm_nm: 40.0
    radiant_intensity_mW_sr: 10.0
    half_angle_deg: 55.0
  - <<: *led
    name: right
    line: {start_mm: [35.0, -94.0, 400.0], end_mm: [35.0, 94.0, 400.0], count: 48}
render:
  bands_nm: [920.0, 940.0, 960.0]  # spans the LED's 40 nm FWHM
  spp: 64
  interface: fast
  max_depth: 3000
  seed: 0
