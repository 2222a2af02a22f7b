camera:
  width_px: 640
  width_px: 320
