# quadsight configuration. SI units unless a key names its unit.

camera:
  width_px: 640  # image width (px)
  height_px: 480  # image height (px)
  fov_x_deg: 60.0  # horizontal field of view, edge to edge (deg)
  distortion: [0.0, 0.0, 0.0, 0.0, 0.0]  # OpenCV k1 k2 p1 p2 k3
stereo:
  baseline_m: 0.15  # distance between the optical centres (m)
  mount:
    offset_m: [0.0, 0.0, 0.0]  # rig origin in the body frame, x y z (m)
    tilt_deg: [0.0, 0.0, 0.0]  # rig roll pitch yaw from straight down (deg)
vergence:
  separation_m: 0.15  # D, distance between the pan pivots (m)
  servo_profile: "14bit"  # servo and encoder model of the heads; one of '14bit', 'ax12', 'ideal'
  mount:
    offset_m: [0.0, 0.0, 0.0]  # rig origin in the body frame, x y z (m)
    tilt_deg: [0.0, 0.0, 0.0]  # rig roll pitch yaw from straight down (deg)
landmark:
  radius_m: 0.1  # landmark disk radius (m)
  position_m: [0.0, 0.0]  # landmark centre x y in the world frame (m)
  color_bgr: [40, 30, 200]  # landmark colour, blue green red (0..255)
quadrotor:
  params: "paper"  # parameter set in assets/quadrotor; one of 'paper', 'cf2x', 'hummingbird'
hsv:
  h_lo: 170  # lowest hue (OpenCV 0..179); h_lo > h_hi wraps through 0
  h_hi: 3  # highest hue (OpenCV 0..179)
  s_lo: 120  # lowest saturation (0..255)
  s_hi: 255  # highest saturation (0..255)
  v_lo: 70  # lowest value (0..255)
  v_hi: 255  # highest value (0..255)
scene:
  floor: "carpet"  # floor texture; one of 'carpet', 'wood', 'tiles'
  distractors: false  # add orange and pink disks and a red square away from the landmark
sensor:
  exposure: 1.0  # gain from scene radiance to digital numbers
  read_noise_dn: 1.0  # Gaussian read noise, standard deviation (DN)
  shot_noise_dn: 0.04  # shot noise: variance added per DN of signal (DN)
  vignetting: 0.15  # relative brightness loss in the image corners
  jpeg_quality: 0  # MJPG compression quality, 0 = off
  motion_blur: false  # blur along the image motion during the exposure
  exposure_time_s: 0.008  # exposure time for motion blur (s)
  supersampling: 8  # samples per axis at landmark edges
simulation:
  scenario: "hover"  # flight the simulated source plays; one of 'hover', 'staircase', 'step', 'figure17'
  hover_height_m: 1.5  # commanded height of the hover scenario (m)
  lighting: "indoor"  # lighting profile of the rendered scene; one of 'indoor', 'outdoor'
  camera_rate_hz: 30.0  # camera frame rate (Hz)
  dynamics_rate_hz: 1000.0  # dynamics integration rate (Hz)
  seed: 1  # random seed of noise and textures
  vision_latency_s: 0.045  # exposure to estimate at the controller (s)
  imu: "default"  # simulated IMU the attitude comes from (ideal: no noise or bias); one of 'default', 'ideal'
  faults: ""  # faults in flight, KIND@START[+DURATION][:TARGET][=MAGNITUDE], comma-separated (docs/faults.md)
  realism: "ideal"  # rig flown: ideal, realistic, or realistic-rig effects comma-separated (docs/error_budget.md)
