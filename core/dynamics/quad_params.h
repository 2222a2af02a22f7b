// QuadParams: the physical description of a multirotor (DESIGN.md, Models): mass, inertia, and
// rotors at arbitrary positions with their spin directions, thrust and drag coefficients, speed
// limits, first-order motor lag and rotor inertia. Plus the allocation matrix that maps squared
// rotor speeds to the collective thrust and the three body torques, and its pseudo-inverse.
//
// Frames and units: body frame B (x forward, y left, z up, origin at the centre of mass); every
// rotor pushes along +z_B. SI units: kg, m, kg m^2, rad/s, s, N. A rotor with spin = +1 turns
// counter-clockwise seen from above (its angular velocity is +z_B), so the drag reaction on the
// body is -spin * d * w^2 about z_B.
//
// Throws: Validate() and everything that calls it (Allocation, QuadModel, the loaders) throw
// std::invalid_argument whose what() names the field ("rotors[2].max_speed_radps: ...").
// LoadQuadParams throws std::runtime_error naming the file for unreadable or malformed YAML.
#pragma once

#include <Eigen/Core>
#include <string>
#include <vector>

namespace qs {

// Rotor counts up to this need no heap allocation in the dynamics loop (hexa- and octocopters).
constexpr int kMaxRotors = 8;
using RotorVector = Eigen::Matrix<double, Eigen::Dynamic, 1, Eigen::ColMajor, kMaxRotors, 1>;

struct RotorParams {
  // Rotor hub relative to the centre of mass, in B (m).
  Eigen::Vector3d p_BR = Eigen::Vector3d::Zero();
  int spin = 1;               // +1 counter-clockwise seen from above, -1 clockwise
  double thrust_coeff = 0.0;  // b: thrust = b w^2 along +z_B (N s^2/rad^2)
  double drag_coeff = 0.0;    // d: aerodynamic drag torque magnitude = d w^2 (N m s^2/rad^2)
  double min_speed_radps = 0.0;
  double max_speed_radps = 0.0;
  double time_constant_up_s = 0.0;    // first-order lag while speeding up (0: instantaneous)
  double time_constant_down_s = 0.0;  // and while slowing down
  double inertia_kgm2 = 0.0;          // Jp, rotor inertia about its spin axis (gyroscopic torque)
  // Rotor (blade-flapping / induced) drag, proportional to the rotor speed and to the air
  // velocity of the hub: F = -|w| (c_xy v_perp + c_z v_axial) (N s/m per rad/s). RotorS and
  // gym-pybullet-drones both use this form; 0 disables it.
  double rotor_drag_xy = 0.0;
  double rotor_drag_z = 0.0;
};

struct QuadParams {
  std::string name;
  double mass_kg = 0.0;
  Eigen::Matrix3d inertia_B = Eigen::Matrix3d::Zero();  // about the centre of mass, in B (kg m^2)
  std::vector<RotorParams> rotors;
  // Linear body drag F_B = -diag(linear_drag_B) * v_B (N s/m per body axis); 0 disables it.
  Eigen::Vector3d linear_drag_B = Eigen::Vector3d::Zero();
  double gravity_mps2 = 9.81;
  // Height of the centre of mass above the floor when the craft stands on its landing gear (m).
  double contact_height_m = 0.0;

  // Throws std::invalid_argument naming the first bad field: mass not positive and finite,
  // inertia not symmetric positive definite, fewer than 4 or more than kMaxRotors rotors, a rotor
  // with spin not +-1, negative coefficients, min > max speed, negative time constants, or an
  // allocation matrix of rank < 4 (thrust and three torques not independently controllable).
  void Validate() const;
};

// Rows: collective thrust (N) and the torques about x_B, y_B, z_B (N m); column i is rotor i's
// contribution per unit squared speed. Does not validate.
Eigen::Matrix<double, 4, Eigen::Dynamic, 0, 4, kMaxRotors> AllocationMatrix(const QuadParams& p);

// The allocation matrix and its Moore-Penrose pseudo-inverse (the exact inverse for 4 rotors).
class Allocation {
 public:
  using Matrix = Eigen::Matrix<double, 4, Eigen::Dynamic, 0, 4, kMaxRotors>;
  using InverseMatrix = Eigen::Matrix<double, Eigen::Dynamic, 4, 0, kMaxRotors, 4>;

  explicit Allocation(const QuadParams& p);  // validates p

  const Matrix& matrix() const { return A_; }
  const InverseMatrix& pseudo_inverse() const { return A_pinv_; }
  int rotor_count() const { return static_cast<int>(A_.cols()); }

  // wrench = [thrust_N, tau_x, tau_y, tau_z] from rotor speeds (rad/s).
  Eigen::Vector4d Wrench(const RotorVector& speed_radps) const;
  // Least-norm squared speeds for a wrench; entries may be negative (infeasible, see Mixer).
  RotorVector SquaredSpeeds(const Eigen::Vector4d& wrench) const;

 private:
  Matrix A_;
  InverseMatrix A_pinv_;
};

// Rotor speeds (rad/s) that hold the craft still in level flight: A w^2 = [m g, 0, 0, 0].
// For four equal rotors placed symmetrically this is sqrt(m g / (4 b)). Validates p; throws
// std::invalid_argument when hover needs a negative squared speed or exceeds max_speed_radps.
RotorVector HoverRotorSpeeds(const QuadParams& p);

// Reads a parameter file of assets/quadrotor (format documented in assets/quadrotor/README.md),
// then Validate()s it. Throws std::runtime_error "FILE: field: ..." for a missing or malformed
// field, std::invalid_argument (with the file name prefixed) for a physically invalid set.
QuadParams LoadQuadParams(const std::string& path);

// The named set ("paper", "cf2x", "hummingbird", "asymmetric_quadrotor") from
// assets_dir/quadrotor/NAME.yaml. Throws std::invalid_argument for a name with characters other
// than [a-z0-9_], and as LoadQuadParams otherwise.
QuadParams QuadParamsByName(const std::string& name, const std::string& assets_dir);

// The seed paper's "+" layout (eq. 19): rotor 1 at +x (ccw), 2 at -y (cw), 3 at -x (ccw),
// 4 at +y (cw), arm length l, equal b, d, Jp. For tests and the eq. 25 cross-check.
QuadParams PlusLayoutParams(double mass_kg, const Eigen::Vector3d& inertia_diag, double arm_m,
                            double b, double d, double jp, double max_speed_radps);

}  // namespace qs
