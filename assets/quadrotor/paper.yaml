# The seed paper's craft ("+" layout, eq. 19). The paper gives no numbers: everything below is a
# documented GUESS, taken from the OS4 quadrotor of Bouabdallah and Siegwart ("Full control of a
# quadrotor", IROS 2007), whose model the paper's eq. 9-25 follow. Format: assets/quadrotor/README.md.
name: paper
mass_kg: 0.65                      # OS4 m
inertia_kgm2: {xx: 7.5e-3, yy: 7.5e-3, zz: 1.3e-2, xy: 0.0, xz: 0.0, yz: 0.0}  # OS4 Ixx, Iyy, Izz
gravity_mps2: 9.81
contact_height_m: 0.05             # GUESS: landing gear
rotor_defaults:
  thrust_coeff: 3.13e-5            # OS4 b
  drag_coeff: 7.5e-7               # OS4 d
  min_speed_radps: 0.0
  max_speed_radps: 400.0           # GUESS: thrust to weight about 3 (hover 226 rad/s)
  time_constant_up_s: 0.02         # GUESS
  time_constant_down_s: 0.02       # GUESS
  inertia_kgm2: 6.0e-5             # OS4 Jr
rotors:                            # eq. 19: U2 = b l (w4^2 - w2^2), U3 = b l (w3^2 - w1^2), U4 = d (w2^2 + w4^2 - w1^2 - w3^2)
  - {p_BR_m: [0.23, 0.0, 0.0], spin: 1}    # M1 front, l = 0.23 m (OS4); reacts -d w1^2: ccw
  - {p_BR_m: [0.0, -0.23, 0.0], spin: -1}  # M2 right: cw
  - {p_BR_m: [-0.23, 0.0, 0.0], spin: 1}   # M3 back: ccw
  - {p_BR_m: [0.0, 0.23, 0.0], spin: -1}   # M4 left: cw
