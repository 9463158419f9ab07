# Cameras the design optimiser may choose from: a shipped sensor model (render/sensors/) and its
# highest full-resolution frame rate. Sources: research/sensors.md ([F3] MT9V022: 60 fps at
# 752 x 480; [G3] Goldeye G-032 Cool: 100 fps at 636 x 508, the proxy for the P-032).
firefly_mv:
  sensor: firefly_mv_stereo
  max_frame_rate_hz: 60.0
goldeye_p032:
  sensor: goldeye_p032
  max_frame_rate_hz: 100.0
