# RotorS' asymmetric quadrotor of the waypoint example (the rotors_crosscheck evaluation).
# Source: ../shared/data/quadrotor/rotors/waypoint_example/asymmetric_quadrotor.xacro and
# asymmetric_quadrotor_vehicle_params.yaml (Apache-2.0). Mass, centre of mass and inertia are of the
# whole Gazebo model (base, four arms, four rotors and the 0.015 kg IMU link that RotorS spawns with
# every MAV: component_snippets.xacro's default_imu; not in the xacro here, but 1.0961 kg * 9.8 =
# 10.742 N is the log's hover thrust 10.74 N), computed by composing the links' box inertials; rotor
# positions are relative to that centre of mass, which sits 1.095 mm above base_link.
# Format: assets/quadrotor/README.md.
name: asymmetric_quadrotor
mass_kg: 1.0961111                 # base 1.0 + arms (0.0177778 + 0.01 + 0.0033333 + 0.01) + rotors 4 * 0.01 + imu 0.015
# base 0.01/0.01/0.02 + arm and rotor boxes (rotor boxes include rotor_velocity_slowdown_sim 10,
# as Gazebo sees them; the spinning rotor's in-plane inertia averaged over a turn) + parallel axes.
inertia_kgm2: {xx: 1.834330e-02, yy: 1.972025e-02, zz: 3.798289e-02, xy: 0.0, xz: 6.0e-05, yz: 0.0}
gravity_mps2: 9.8                  # Gazebo's default world gravity (matches the hover thrust above)
contact_height_m: 0.1011           # half of body_height 0.2 m, plus the centre of mass offset
rotor_defaults:
  thrust_coeff: 9.9865e-06         # motor_constant
  drag_coeff: 1.59784e-07          # moment_constant 0.016 m * motor_constant
  min_speed_radps: 0.0
  max_speed_radps: 1000.0          # max_rot_velocity
  time_constant_up_s: 0.0125       # time_constant_up
  time_constant_down_s: 0.025      # time_constant_down
  inertia_kgm2: 5.48008e-05        # rotor box izz m (4 r^2 + 0.015^2) / 12, m = 0.01, r = radius_rotor 0.128
  rotor_drag_xy: 8.06428e-05       # rotor_drag_coefficient
  rotor_drag_z: 0.0
rotors:                            # arm yaw (0, 120, 180, -120 deg), arm length, rotor_offset_top 0.03 m
  - {p_BR_m: [0.6, 0.0, 0.028905], spin: 1}             # rotor 0: 0.6 m at 0 deg, ccw
  - {p_BR_m: [-0.3, 0.5196152, 0.028905], spin: -1}     # rotor 1: 0.6 m at 120 deg, cw
  - {p_BR_m: [-0.2, 0.0, 0.028905], spin: 1}            # rotor 2: arm_length / 3 = 0.2 m at 180 deg, ccw
  - {p_BR_m: [-0.3, -0.5196152, 0.028905], spin: -1}    # rotor 3: 0.6 m at -120 deg, cw
