camera:
  width_px: 640
  height_px: 480
stereo:
  baseline_m: 0.15
