# The default design study: paper 2's population under a ring of LED arrays, every catalogue LED
# band, both shipped imaging cameras, with and without polarisers.
name: default
population: paper2
leds: [smc870, smc940, ty50ir940, swir1050, swir1300, swir1550]
cameras: [firefly_mv, goldeye_p032]
polarizer_modes: [polarised, none]
arrays: {count: [4, 16], diodes_per_array: 6, pitch_mm: 5.0}
ring_radius_mm: [30.0, 150.0]
height_mm: [30.0, 200.0]
tilt_deg: [0.0, 75.0]
drive: [0.02, 1.0]
diffuser_deg: [0.0, 60.0]
polarizer_deg: [0.0, 90.0]
camera_height_mm: 249.0          # paper 2's stereo pair (chen2013 preset)
filter_fwhm_nm: 100.0            # a bandpass centred on the LED peak
limits:
  total_power_mW: 8000.0         # optical, all diodes (paper 2: 4027 mW)
  iec62471_exempt: true          # E_IR <= 100 W/m2 at the skin (IEC 62471:2006 Table 6.1)
  frame_rate_hz: 30.0            # video-rate guidance: the exposure fits 1/30 s
objective:
  cnr_threshold: 5.0             # Rose criterion on the vein's square footprint
  field_mm: [60.0, 40.0]         # vein positions: the central 60 x 40 mm under the camera
  field_points: [7, 5]
optimiser:
  method: cmaes
  evaluations: 80                # per discrete choice (LED x camera x polariser mode)
  seed: 0
