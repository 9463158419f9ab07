# The CI-sized design space (`veinbench design --quick`): two bands, the SWIR camera, polarised,
# a handful of evaluations. Same limits and objective as the default space.
name: quick
population: paper2
leds: [smc940, swir1300]
cameras: [goldeye_p032]
polarizer_modes: [polarised]
arrays: {count: [4, 16], diodes_per_array: 6, pitch_mm: 5.0}
ring_radius_mm: [30.0, 150.0]
height_mm: [30.0, 200.0]
tilt_deg: [0.0, 75.0]
drive: [0.02, 1.0]
diffuser_deg: [0.0, 60.0]
polarizer_deg: [0.0, 90.0]
camera_height_mm: 249.0
filter_fwhm_nm: 100.0
limits: {total_power_mW: 8000.0, iec62471_exempt: true, frame_rate_hz: 30.0}
objective: {cnr_threshold: 5.0, field_mm: [60.0, 40.0], field_points: [5, 3]}
optimiser: {method: cmaes, evaluations: 12, seed: 0}
