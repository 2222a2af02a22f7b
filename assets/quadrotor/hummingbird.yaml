# AscTec Hummingbird in the "+" layout, as RotorS models it.
# Source: ../shared/data/quadrotor/rotors/hummingbird.xacro and hummingbird_vehicle_params.yaml
# (Apache-2.0). RotorS: thrust = motor_constant w^2, drag torque = moment_constant * thrust.
# Format: assets/quadrotor/README.md.
name: hummingbird
# The xacro's base-link mass, the reference of the issue and MANIFEST (hover about 442 rad/s).
# RotorS adds four rotor links of mass_rotor 0.009 kg, 0.716 kg in all (hummingbird_vehicle_params
# .yaml), whose hover would be 453 rad/s.
mass_kg: 0.68                      # xacro property mass
inertia_kgm2: {xx: 0.007, yy: 0.007, zz: 0.012, xy: 0.0, xz: 0.0, yz: 0.0}  # xacro body_inertia
gravity_mps2: 9.81                 # hover 442 rad/s is quoted at 9.81
contact_height_m: 0.06             # half of body_height 0.12 m (multirotor_base collision box)
rotor_defaults:
  thrust_coeff: 8.54858e-06        # motor_constant
  drag_coeff: 1.3677728e-07        # moment_constant 0.016 m * motor_constant
  min_speed_radps: 0.0             # RotorS sets no idle speed
  max_speed_radps: 838.0           # max_rot_velocity
  time_constant_up_s: 0.0125       # time_constant_up
  time_constant_down_s: 0.025      # time_constant_down
  inertia_kgm2: 7.66875e-06        # box_inertia izz = m (x^2 + y^2) / 12, m = mass_rotor 0.009, x = radius_rotor 0.1,
                                   # y = 0.015 (RotorS multiplies it by rotor_velocity_slowdown_sim 10 and spins
                                   # the rotor 10 times slower: the same angular momentum)
  rotor_drag_xy: 8.06428e-05       # rotor_drag_coefficient
  rotor_drag_z: 0.0                # RotorS applies rotor drag only perpendicular to the rotor axis
rotors:                            # origin xyz = (+-arm_length 0.17, 0, rotor_offset_top 0.01) etc.
  - {p_BR_m: [0.17, 0.0, 0.01], spin: -1}   # rotor 0 "front", direction cw
  - {p_BR_m: [0.0, 0.17, 0.01], spin: 1}    # rotor 1 "left", ccw
  - {p_BR_m: [-0.17, 0.0, 0.01], spin: -1}  # rotor 2 "back", cw
  - {p_BR_m: [0.0, -0.17, 0.01], spin: 1}   # rotor 3 "right", ccw
