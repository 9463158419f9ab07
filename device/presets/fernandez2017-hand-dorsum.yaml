# The vein localisation system of Fernandez & Armada 2017 (Sensors) on its test 1 scene (the hand):
# a Goldeye P-032 SWIR camera and a SwissRanger SR4000 TOF camera side by side over the hand, two
# linear arrays of 48 LEDs at 940 nm; the software grabs both cameras, segments the veins in the
# SWIR frame, maps them onto the TOF camera's 3-D surface through the stored SWIR-TOF registration
# (undistortion + RANSAC similarity on control points, paper Sect. 2.2) and reports them in 3-D.
# Every device is simulated (`backend: mock`); numbers marked ASSUMPTION are not in the stored sources.
name: fernandez2017-hand-dorsum
description: Fernandez & Armada 2017 system (SWIR + TOF cameras, 2 x 48 LEDs at 940 nm) over the hand dorsum, all devices mocked.
scene: fernandez2017-hand-dorsum
scene_overrides:
  render.bands_nm: [940.0]  # one band at the LED peak (the monochromatic limit of the 40 nm LED)
  render.similarity: true   # similarity relation (error measured in tests/render)
  # kernel estimator tables at a quarter of the default budget: ~0.2 % kernel and ~0.3 % profile
  # noise per pixel, below the Goldeye's shot noise (~0.3 % at 60 % of its 200 ke- full well)
  render.kernel.kernel_photons: 500000
  render.kernel.profile_photons_per_bin: 4000
stereo: null      # paper 1's device has no stereo pair, polariser or robot
polarizer: null
leds:
  backend: mock
  current_mA: 50.0          # the scene's 10 mW/sr per diode (SMC870 template: 10 mW/sr at 50 mA)
swir_tof:
  backend: mock
  calibration_file: fernandez2017-rig-calibration.json  # `veinbench device calibrate fernandez2017-hand-dorsum`
  calibration_pairs: 100    # paper 1: 5 control points in each of 20 scenes
  picking_sigma_px: 0.5     # ASSUMPTION (as benchmark/papers/paper1.py)
  swir:
    camera: swir
    scale: 0.5              # ASSUMPTION: frames of 318 x 254 px (every other sensor pixel), keeps the shipped renders small
    estimator: kernel
    spp: 4                  # kernel sub-pixel samples
    render_seed: 0
    # Goldeye: 100 fps at 636 x 508 (research/sensors.md §1): 19.7 us per sensor row, two per frame row here
    line_time_s: 3.94e-5
    vblank_rows: 0          # ASSUMPTION
    link_bytes_per_s: 1.0e8 # GigE payload (ASSUMPTION: ~100 MB/s)
  tof:
    camera: tof
    estimator: kernel
    spp: 4
    render_seed: 0
    integration_time_s: 1.3e-3  # 0.3 ms + 10 x 0.1 ms (benchmark/papers/paper1.py: longer saturates skin at 400 mm)
localisation:
  detector: fernandez2017_kmeans
  detector_params:
    dilation_widths_px: [5, 8]  # the paper's 10 and 15 px at 636 px, for the 318 px frames
  calibration: stored
  ransac_threshold_px: 3.0      # the paper-1 benchmark's 6 px at 636 px, in frame px
  registration_tolerance_px: 10.0   # the stored (hand) registration is 4-7 px off the curved wrist and forearm silhouettes
  initial_exposure_s: 1.2e-4
  initial_integration_s: 1.3e-3
campaign_arm_offsets_mm:
  - [0.0, 3.0, 0.0]             # the hand slides 3 mm towards the fingers (renders cached in device/mock/cache)
