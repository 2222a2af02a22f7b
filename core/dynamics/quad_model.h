// QuadModel: 6-DOF Newton-Euler rigid body driven by rotors (DESIGN.md, Models), integrated by
// RK4 at a fixed step with quaternion renormalisation, plus floor contact.
//
// State: p_WB (centre of mass in W, m), v_WB_W (m/s, in W), q_WB (unit quaternion, v_W = q_WB v_B),
// w_WB_B (rad/s, in B), rotor speeds (rad/s, magnitudes >= 0; the sign of rotation is the rotor's
// spin). Input: commanded rotor speeds (rad/s). A command <= 0 or not finite stops the motor;
// any other is clamped to [min_speed_radps, max_speed_radps]. Each rotor follows its command
// with a first-order lag (time_constant_up_s while speeding up, _down_s while slowing down).
//
// Physics (the why of each term is in the .cpp): thrust b w^2 along +z_B at each hub; drag
// reaction -spin d w^2 about z_B; optional rotor drag -|w| (c_xy v_perp + c_z v_axial) at each
// hub; optional linear body drag; gravity -g z_W; the rotors' angular momentum
// h = sum(Jp spin w) z_B gives the gyroscopic torque -w x h and the spin-up reaction -dh/dt.
// Euler's equation uses the full inertia tensor, I w_dot = tau - w x (I w) - w x h - dh/dt.
//
// Floor contact: the floor is z_W = 0 and the craft stands on it when p_WB.z = contact_height_m.
// While it stands there and the rotors do not lift it, the floor holds it still (no sinking,
// no sliding, no tipping); a touchdown seats it level (yaw kept) and stops its motion. The craft
// takes off as soon as the net vertical force is upward.
//
// Throws: the constructor validates the parameters (std::invalid_argument naming the field).
// Derivative and Step never throw and never produce NaN from finite state and any command;
// Step with dt <= 0 or not finite leaves the state as it is.
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>

#include "core/dynamics/quad_params.h"

namespace qs {

struct QuadState {
  Eigen::Vector3d p_WB = Eigen::Vector3d::Zero();
  Eigen::Vector3d v_WB_W = Eigen::Vector3d::Zero();
  Eigen::Quaterniond q_WB = Eigen::Quaterniond::Identity();
  Eigen::Vector3d w_WB_B = Eigen::Vector3d::Zero();
  RotorVector rotor_speed_radps;  // one entry per rotor of the parameter set
};

struct RotorCommands {
  RotorVector speed_radps;  // commanded speed magnitude per rotor (rad/s)
};

namespace detail {
// The physics as flat per-rotor tables for the hot loop (RK4 runs on a flat state vector
// [p(3) v(3) q(4: x y z w) w(3) rotor speeds(n)], with the rotor count a compile-time
// constant: see quad_model.cpp).
struct QuadCoefficients {
  int n = 0;
  double px[kMaxRotors] = {}, py[kMaxRotors] = {}, pz[kMaxRotors] = {};
  double b[kMaxRotors] = {};        // thrust coefficient
  double spin_d[kMaxRotors] = {};   // spin * drag coefficient
  double spin_jp[kMaxRotors] = {};  // spin * rotor inertia
  double c_xy[kMaxRotors] = {}, c_z[kMaxRotors] = {};  // rotor drag
  double inv_tau_up[kMaxRotors] = {}, inv_tau_down[kMaxRotors] = {};  // 0: no lag
  bool rotor_drag = false;
  Eigen::Vector3d linear_drag_B = Eigen::Vector3d::Zero();
  Eigen::Matrix3d inertia_B = Eigen::Matrix3d::Zero(), inertia_inv_B = Eigen::Matrix3d::Zero();
  double inv_mass = 0.0, gravity = 0.0, contact_height = 0.0;
};
}  // namespace detail

struct QuadStateDerivative {
  Eigen::Vector3d p_dot_W = Eigen::Vector3d::Zero();
  Eigen::Vector3d v_dot_W = Eigen::Vector3d::Zero();
  Eigen::Vector4d q_dot = Eigen::Vector4d::Zero();  // d/dt of q_WB.coeffs() (x, y, z, w)
  Eigen::Vector3d w_dot_B = Eigen::Vector3d::Zero();
  RotorVector rotor_accel_radps2;
  bool resting = false;  // the floor holds the craft still
};

class QuadModel {
 public:
  explicit QuadModel(QuadParams params);  // validates

  const QuadParams& params() const { return params_; }
  const Allocation& allocation() const { return allocation_; }
  const RotorVector& hover_speed_radps() const { return hover_speed_; }

  // Level, at rest, rotors at hover speed: an equilibrium of the free dynamics.
  QuadState HoverState(const Eigen::Vector3d& p_WB, double yaw_rad) const;
  // Standing on the floor at (x, y), motors stopped.
  QuadState RestingState(double x_m, double y_m, double yaw_rad) const;
  // Commands that hold the hover speeds.
  RotorCommands HoverCommands() const;

  QuadStateDerivative Derivative(const QuadState& s, const RotorCommands& u) const;

  // One RK4 step of dt seconds (the command is held over the step), then the quaternion is
  // renormalised, rotor speeds are kept in [0, max] and floor contact is enforced.
  void Step(const RotorCommands& u, double dt, QuadState* s) const;

  // True when the craft stands on the floor (at contact height, not moving up).
  bool OnFloor(const QuadState& s) const;

 private:
  RotorVector TargetSpeeds(const RotorCommands& u) const;

  QuadParams params_;
  Allocation allocation_;
  RotorVector hover_speed_;
  detail::QuadCoefficients c_;
};

// Free-function form for one-off evaluations (builds and validates a QuadModel; slower).
QuadStateDerivative Derivative(const QuadState& s, const RotorCommands& u, const QuadParams& p);

// Total angular momentum about the centre of mass, in W (kg m^2/s), body plus rotors.
Eigen::Vector3d AngularMomentumW(const QuadState& s, const QuadParams& p);
// Rotational kinetic energy of the body 0.5 w^T I w (J); rotor spin excluded.
double RotationalEnergy(const QuadState& s, const QuadParams& p);

}  // namespace qs
