// PaperPlusModel: the seed paper's hybrid-frame equations of motion (its eq. 20-25) for the "+"
// layout, kept as an independent second implementation that cross-checks QuadModel.
//
// State: position and velocity in W (m, m/s), Z-Y-X Euler angles (rad; rotation.h), body rates
// p q r (rad/s). Inputs: the four rotor speeds Omega_1..4 (rad/s, magnitudes) of the layout of
// eq. 19: rotor 1 at +x and rotor 3 at -x spin counter-clockwise, rotor 2 at -y and rotor 4 at +y
// clockwise (PlusLayoutParams builds the same craft for QuadModel). Rotor speeds are taken as
// given (no motor lag), there is no drag and no floor. Inertia is diagonal.
//
// Corrections to the printed equations (DESIGN.md): the yaw line divides U4 by I_ZZ, not I_XX;
// the Euler angles follow Z-Y-X with roll/yaw named as in rotation.h (eq. 7 swaps the names);
// the Coriolis terms come from w x (I w) (eq. 13 is garbled); and the gyroscopic terms have
// opposite signs in the roll and pitch lines, as -w x (Jp Omega_r z_B) gives
// (-Jp q Omega_r, +Jp p Omega_r, 0) with Omega_r = Omega_1 - Omega_2 + Omega_3 - Omega_4 (the
// printed eq. 25 has a minus in both). Euler-angle kinematics use eq. 8 and are singular at
// pitch = +-90 deg, which the cross-check avoids.
// Throws nothing.
#pragma once

#include <Eigen/Core>

namespace qs {

struct PaperPlusParams {
  double mass_kg = 0.0;
  double Ixx = 0.0, Iyy = 0.0, Izz = 0.0;  // kg m^2
  double arm_m = 0.0;                      // l
  double b = 0.0;                          // thrust coefficient (N s^2)
  double d = 0.0;                          // drag coefficient (N m s^2)
  double jp = 0.0;                         // rotor inertia (kg m^2)
  double gravity_mps2 = 9.81;
};

struct PaperHybridState {
  Eigen::Vector3d p_W = Eigen::Vector3d::Zero();
  Eigen::Vector3d v_W = Eigen::Vector3d::Zero();
  Eigen::Vector3d rpy = Eigen::Vector3d::Zero();  // roll, pitch, yaw (Z-Y-X)
  Eigen::Vector3d w_B = Eigen::Vector3d::Zero();  // p, q, r
};

// d/dt of the state (same layout: p_W <- velocity, v_W <- acceleration, rpy <- Euler rates,
// w_B <- angular acceleration).
PaperHybridState PaperHybridDerivative(const PaperHybridState& s,
                                       const Eigen::Vector4d& omega_radps,
                                       const PaperPlusParams& p);

// One classical RK4 step of dt with the rotor speeds held.
void PaperHybridStep(const Eigen::Vector4d& omega_radps, const PaperPlusParams& p, double dt,
                     PaperHybridState* s);

}  // namespace qs
