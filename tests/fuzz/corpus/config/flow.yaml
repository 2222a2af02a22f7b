{camera: {width_px: 320, fov_x_deg: 55.5}, hsv: {}}
