# bench-small: the default leaderboard input. A small flat patch of volar forearm skin with three
# veins of different depth and diameter, one 160 x 128 px camera and two 940 nm LED arrays.
# Everything here is a design choice for a fast, well-posed benchmark, not a measured subject.
name: bench-small
description: 30 x 60 mm forearm patch on a table, three veins (depth 1.9-3.6 mm, diameter 1-2.5 mm), one SWIR camera ROI, 940 nm LEDs.
site:
  kind: planar
  region: forearm_anterior
  size_mm: [30.0, 60.0]     # narrower than the field of view (32 mm): the table shows at both sides, as in paper 1
demographics:
  fitzpatrick: 3
  bmi: 25.0          # subcutaneous fat from BMI (materials model): 5.0 mm, below 1.27 mm of skin;
                     # the veins stay inside the fat for BMI >= 22 (fat >= 3.6 mm)
veins:
  - name: shallow
    points: [[-8.0, -20.0, 1.9], [-8.0, 20.0, 1.9]]
    radius_mm: 0.5
  - name: medium
    points: [[0.0, -20.0, 2.6], [4.0, 20.0, 2.6]]
    radius_mm: 0.9
  - name: deep
    points: [[9.0, -20.0, 3.4], [11.0, 0.0, 3.6], [9.0, 20.0, 3.4]]
    radius_mm: 1.25
    spline: true
cameras:
  # A GoldEye P-032 (the first paper's SWIR camera) read out as a 160 x 128 ROI (a valid ROI:
  # width a multiple of 16, height of 4; research/sensors.md section 1).
  - name: swir
    kind: swir
    width_px: 160
    height_px: 128
    fx: 600.0          # a 15 mm lens on 25 um pixels: field of view 32 x 25.6 mm at 120 mm, inside the patch
    fy: 600.0
    cx: 80.0
    cy: 64.0
    sensor: goldeye_p032
    exposure_s: 2.5e-5     # 25 us: the brightest 1 % of skin pixels at ~60 % of full well (measured with render.capture)
    position_mm: [0.0, 0.0, 120.0]
    look_at_mm: [0.0, 0.0, 0.0]
    up: [0.0, 1.0, 0.0]
leds:
  # Eight diodes per side, 4 mm pitch; spectrum and beam from the Epitex SMC870 template
  # (40 nm half width, 10 mW/sr at 50 mA, 55 deg half angle; research/sensors.md section 4).
  - &led
    name: left
    line: {start_mm: [-40.0, -14.0, 60.0], end_mm: [-40.0, 14.0, 60.0], count: 8}
    aim_point_mm: [0.0, 0.0, 0.0]
    peak_nm: 940.0
    fwhm_nm: 40.0
    radiant_intensity_mW_sr: 10.0
    half_angle_deg: 55.0
  - <<: *led
    name: right
    line: {start_mm: [40.0, -14.0, 60.0], end_mm: [40.0, 14.0, 60.0], count: 8}
render:
  bands_nm: [940.0]
  spp: 64
  interface: fast
  max_depth: 3000
  seed: 0
