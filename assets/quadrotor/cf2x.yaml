# Crazyflie 2.x in the X layout, as gym-pybullet-drones models it.
# Source: ../shared/data/quadrotor/gym_pybullet_drones/cf2x.urdf (MIT). The URDF gives thrust and
# drag in RPM: thrust = kf rpm^2, torque = km rpm^2; here they are per (rad/s)^2, i.e. multiplied
# by (60 / (2 pi))^2 = 91.18906. tests/dynamics/quad_params_data_test.cpp checks this file
# against the URDF. Format: assets/quadrotor/README.md.
name: cf2x
mass_kg: 0.027                     # <mass value="0.027"/>
inertia_kgm2: {xx: 1.4e-5, yy: 1.4e-5, zz: 2.17e-5, xy: 0.0, xz: 0.0, yz: 0.0}  # <inertia .../>
gravity_mps2: 9.8                  # gym-pybullet-drones BaseAviary: G = 9.8
contact_height_m: 0.0125           # half the length (0.025 m) of the collision cylinder
rotor_defaults:
  thrust_coeff: 2.8815745e-08      # kf = 3.16e-10 N/rpm^2 * 91.18906
  drag_coeff: 7.2404118e-10        # km = 7.94e-12 N m/rpm^2 * 91.18906
  min_speed_radps: 0.0             # the URDF sets no idle speed
  max_speed_radps: 2272.6955       # MAX_RPM = sqrt(thrust2weight 2.25 * m g / (4 kf)) = 21702.6 rpm
  time_constant_up_s: 0.015        # GUESS: gym-pybullet-drones has no motor lag; small brushed motors
  time_constant_down_s: 0.015      # GUESS: as above
  inertia_kgm2: 5.3e-8             # GUESS: a 0.3 g blade as a rod of the prop diameter 2 * 2.31348e-2 m
  rotor_drag_xy: 9.1785e-7         # drag_coeff_xy (gym's PYB_DRAG: F = -coeff * sum(w) * v)
  rotor_drag_z: 1.0311e-6          # drag_coeff_z
rotors:                            # prop link origins; spins from BaseAviary's z torque
  - {p_BR_m: [0.028, -0.028, 0.0], spin: 1}    # prop0, front right; -km w0^2 on the body: ccw
  - {p_BR_m: [-0.028, -0.028, 0.0], spin: -1}  # prop1, back right; +km w1^2: cw
  - {p_BR_m: [-0.028, 0.028, 0.0], spin: 1}    # prop2, back left: ccw
  - {p_BR_m: [0.028, 0.028, 0.0], spin: -1}    # prop3, front left: cw
