# The venipuncture device of Chen et al. 2013 (Technology) on the forearm preset: a Firefly MV NIR
# stereo pair over the arm, 12 LED arrays (940 nm) with crossed polarisers, and a 5-axis needle
# robot (gantry x, y; elevation theta and azimuth phi; insertion). Every device is simulated
# (`backend: mock`); numbers marked ASSUMPTION are not in the stored sources.
name: chen2013-forearm-acf
description: Chen et al. 2013 device (NIR stereo, 940 nm LEDs, 5-axis needle robot) on the forearm preset, all devices mocked.
scene: chen2013-forearm-acf
scene_overrides:
  render.bands_nm: [940.0]  # one band at the LED peak (the monochromatic limit of the 40 nm LED)
  render.similarity: true   # similarity relation: ~10x faster walks (error measured in tests/render)
  # kernel estimator tables at a quarter of the default budget: ~0.2 % kernel and ~0.3 % profile
  # noise per pixel, below the Firefly's shot noise (~1 % at 60 % of full well) and the 3-4 % vein shadows
  render.kernel.kernel_photons: 500000
  render.kernel.profile_photons_per_bin: 4000
stereo:
  backend: mock
  pair: stereo
  roi_px: [280, 160, 192, 160]  # centred 192 x 160 px window: 72 x 60 mm of the arm at 249 mm
  estimator: kernel            # render.estimators: tables of the skin (spp = sub-pixel samples)
  spp: 4
  render_seed: 0
  gain: 1.0
leds:
  backend: mock
  current_mA: 100.0          # SMC870 maximum continuous current (research/sensors.md §4)
polarizer:
  backend: mock
robot:
  backend: mock
  # Travel from the needle-robot table of research/sensors.md §8 [M10]: horizontal +-50 mm (x),
  # the 0-100 mm vertical travel used along the limb (y), elevation +15/-0 deg above a 25 deg mount
  # (theta, ASSUMPTION: 5 deg below the paper's 30 deg insertion angle, so veins rising towards the
  # elbow stay reachable), azimuth +-15 deg (phi),
  # insertion 150 mm. Steps: Zaber gantry 0.1905 um [M3]; rotations 0.3 deg (paper); insertion
  # 0.496 um microsteps [M13]. Backlash: gearheads < 0.3 deg [M3]; spindle 0.112 mm [M3]; gantry
  # lead screws 0 (ASSUMPTION). Speeds: ASSUMPTION, insertion up to the paper's 30 mm/s.
  axes:
    x: {lower: -50.0, upper: 50.0, home: 0.0, max_velocity: 25.0, step: 1.905e-4, backlash: 0.0}
    y: {lower: 0.0, upper: 100.0, home: 0.0, max_velocity: 25.0, step: 1.905e-4, backlash: 0.0}
    theta: {lower: 25.0, upper: 40.0, home: 25.0, max_velocity: 20.0, step: 0.3, backlash: 0.3}
    phi: {lower: -15.0, upper: 15.0, home: 0.0, max_velocity: 20.0, step: 0.3, backlash: 0.3}
    insertion: {lower: 0.0, upper: 150.0, home: 0.0, max_velocity: 30.0, step: 4.96e-4, backlash: 0.112}
  pivot_mm: [0.0, -100.0, 40.0]  # ASSUMPTION: pivot 40 mm above the top of the arm, behind the field of view
  reach_mm: 30.0                 # ASSUMPTION
  needle_length_mm: 25.0         # 1 inch needle (ASSUMPTION)
  needle_diameter_mm: 0.82       # 21 G; the paper studied 0.36-0.91 mm
watchdog:
  backend: mock
  timeout_s: 0.5
procedure:
  detector: chen2013
  detector_params:           # paper 2's chain, scaled to this window (0.37 mm/px; vein shadows ~4 px sigma, 3-4 % deep)
    dog_sigma_large_px: 20.0
    lowpass_sigma_px: 3.0
    scales_px: [5.0, 8.0]
    line_length_px: 81.0
    line_samples: 21
    min_length_px: 80
  insertion_angle_deg: 30.0
  insertion_speed_mm_s: 20.0
campaign_arm_offsets_mm:
  - [1.5, 0.0, 0.0]             # the arm slides 1.5 mm sideways (renders cached in device/mock/cache)
