#include "core/dynamics/quad_model.h"

#include <algorithm>
#include <cmath>
#include <utility>

namespace qs {
namespace {

constexpr double kContactTol = 1e-9;

// The speed a motor settles at for a command: off for <= 0 (and for garbage, so a NaN from a
// controller cannot reach the state), otherwise within the motor's range.
double TargetSpeed(double cmd, const RotorParams& r) {
  if (!(cmd > 0.0) || !std::isfinite(cmd)) return 0.0;
  return std::clamp(cmd, r.min_speed_radps, r.max_speed_radps);
}

double Command(const RotorCommands& u, int i) {
  return i < u.speed_radps.size() ? u.speed_radps(i) : 0.0;
}

Eigen::Quaterniond LevelWithYaw(const Eigen::Quaterniond& q) {
  const Eigen::Matrix3d R = q.toRotationMatrix();
  const double yaw = std::atan2(R(1, 0), R(0, 0));
  return Eigen::Quaterniond(Eigen::AngleAxisd(yaw, Eigen::Vector3d::UnitZ()));
}

}  // namespace

QuadModel::QuadModel(QuadParams params) : params_(std::move(params)), allocation_(params_) {
  inertia_inv_B_ = params_.inertia_B.inverse();
  hover_speed_ = HoverRotorSpeeds(params_);
  inv_mass_ = 1.0 / params_.mass_kg;
  const int n = static_cast<int>(params_.rotors.size());
  inv_tau_up_.resize(n);
  inv_tau_down_.resize(n);
  for (int i = 0; i < n; ++i) {
    const RotorParams& r = params_.rotors[static_cast<std::size_t>(i)];
    inv_tau_up_(i) = r.time_constant_up_s > 0.0 ? 1.0 / r.time_constant_up_s : 0.0;
    inv_tau_down_(i) = r.time_constant_down_s > 0.0 ? 1.0 / r.time_constant_down_s : 0.0;
  }
}

QuadState QuadModel::HoverState(const Eigen::Vector3d& p_WB, double yaw_rad) const {
  QuadState s;
  s.p_WB = p_WB;
  s.q_WB = Eigen::Quaterniond(Eigen::AngleAxisd(yaw_rad, Eigen::Vector3d::UnitZ()));
  s.rotor_speed_radps = hover_speed_;
  return s;
}

QuadState QuadModel::RestingState(double x_m, double y_m, double yaw_rad) const {
  QuadState s = HoverState(Eigen::Vector3d(x_m, y_m, params_.contact_height_m), yaw_rad);
  s.rotor_speed_radps.setZero();
  return s;
}

RotorCommands QuadModel::HoverCommands() const {
  return RotorCommands{hover_speed_};
}

bool QuadModel::OnFloor(const QuadState& s) const {
  return s.p_WB.z() <= params_.contact_height_m + kContactTol && s.v_WB_W.z() <= kContactTol;
}

RotorVector QuadModel::TargetSpeeds(const RotorCommands& u) const {
  const int n = static_cast<int>(params_.rotors.size());
  RotorVector t(n);
  for (int i = 0; i < n; ++i)
    t(i) = TargetSpeed(Command(u, i), params_.rotors[static_cast<std::size_t>(i)]);
  return t;
}

QuadStateDerivative QuadModel::Derivative(const QuadState& s, const RotorCommands& u) const {
  return DerivativeForTargets(s, TargetSpeeds(u));
}

QuadStateDerivative QuadModel::DerivativeForTargets(const QuadState& s,
                                                    const RotorVector& target_radps) const {
  const int n = static_cast<int>(params_.rotors.size());
  QuadStateDerivative d;
  d.rotor_accel_radps2.setZero(n);

  const Eigen::Matrix3d R_WB = s.q_WB.toRotationMatrix();
  const Eigen::Vector3d v_B = R_WB.transpose() * s.v_WB_W;
  const Eigen::Vector3d& w = s.w_WB_B;

  Eigen::Vector3d F_B = -params_.linear_drag_B.cwiseProduct(v_B);
  Eigen::Vector3d tau_B = Eigen::Vector3d::Zero();
  double h_rotor = 0.0;      // rotor spin angular momentum along z_B (kg m^2/s)
  double h_rotor_dot = 0.0;  // and its rate; the motors react it on the body
  for (int i = 0; i < n; ++i) {
    const RotorParams& r = params_.rotors[static_cast<std::size_t>(i)];
    const double wi = i < s.rotor_speed_radps.size() ? s.rotor_speed_radps(i) : 0.0;
    const double thrust = r.thrust_coeff * wi * wi;
    Eigen::Vector3d f(0.0, 0.0, thrust);
    if (r.rotor_drag_xy > 0.0 || r.rotor_drag_z > 0.0) {
      // Air velocity of the hub, not of the centre of mass: a yawing craft drags its rotors.
      const Eigen::Vector3d v_hub = v_B + w.cross(r.p_BR);
      f -= std::abs(wi) * Eigen::Vector3d(r.rotor_drag_xy * v_hub.x(), r.rotor_drag_xy * v_hub.y(),
                                          r.rotor_drag_z * v_hub.z());
    }
    F_B += f;
    tau_B += r.p_BR.cross(f);
    tau_B.z() -= r.spin * r.drag_coeff * wi * wi;

    const double target = target_radps(i);
    const double accel = (target - wi) * (target > wi ? inv_tau_up_(i) : inv_tau_down_(i));
    d.rotor_accel_radps2(i) = accel;
    h_rotor += r.spin * r.inertia_kgm2 * wi;
    h_rotor_dot += r.spin * r.inertia_kgm2 * accel;
  }

  const double g = params_.gravity_mps2;
  d.p_dot_W = s.v_WB_W;
  d.v_dot_W = R_WB * (F_B * inv_mass_) - Eigen::Vector3d(0.0, 0.0, g);

  // Euler's equation for body plus rotors: d/dt (I w + h z_B) + w x (I w + h z_B) = tau.
  const Eigen::Vector3d L_B = params_.inertia_B * w + Eigen::Vector3d(0.0, 0.0, h_rotor);
  d.w_dot_B = inertia_inv_B_ * (tau_B - w.cross(L_B) - Eigen::Vector3d(0.0, 0.0, h_rotor_dot));

  // q_dot = 0.5 q (x) (0, w): Hamilton product written out on the (x, y, z, w) coefficients.
  const double qx = s.q_WB.x(), qy = s.q_WB.y(), qz = s.q_WB.z(), qw = s.q_WB.w();
  d.q_dot << 0.5 * (qw * w.x() + qy * w.z() - qz * w.y()),
      0.5 * (qw * w.y() + qz * w.x() - qx * w.z()), 0.5 * (qw * w.z() + qx * w.y() - qy * w.x()),
      -0.5 * (qx * w.x() + qy * w.y() + qz * w.z());

  // The floor supplies whatever normal force and friction keep a standing craft still, until
  // the rotors pull it up.
  if (OnFloor(s) && d.v_dot_W.z() <= 0.0) {
    d.resting = true;
    d.p_dot_W.setZero();
    d.v_dot_W.setZero();
    d.q_dot.setZero();
    d.w_dot_B.setZero();
  }
  return d;
}

void QuadModel::Step(const RotorCommands& u, double dt, QuadState* s) const {
  if (!(dt > 0.0) || !std::isfinite(dt)) return;
  const int n = static_cast<int>(params_.rotors.size());
  if (s->rotor_speed_radps.size() != n) s->rotor_speed_radps = RotorVector::Zero(n);
  // A motor without lag jumps to its command; the lagged ones are integrated below.
  const RotorVector target = TargetSpeeds(u);
  for (int i = 0; i < n; ++i) {
    const RotorParams& r = params_.rotors[static_cast<std::size_t>(i)];
    const double tc =
        target(i) > s->rotor_speed_radps(i) ? r.time_constant_up_s : r.time_constant_down_s;
    if (tc <= 0.0) s->rotor_speed_radps(i) = target(i);
  }

  auto advance = [](const QuadState& x, const QuadStateDerivative& k, double h) {
    QuadState y = x;
    y.p_WB += h * k.p_dot_W;
    y.v_WB_W += h * k.v_dot_W;
    y.q_WB.coeffs() += h * k.q_dot;
    y.w_WB_B += h * k.w_dot_B;
    y.rotor_speed_radps += h * k.rotor_accel_radps2;
    return y;
  };
  const QuadStateDerivative k1 = DerivativeForTargets(*s, target);
  const QuadStateDerivative k2 = DerivativeForTargets(advance(*s, k1, 0.5 * dt), target);
  const QuadStateDerivative k3 = DerivativeForTargets(advance(*s, k2, 0.5 * dt), target);
  const QuadStateDerivative k4 = DerivativeForTargets(advance(*s, k3, dt), target);
  const double h6 = dt / 6.0;
  s->p_WB += h6 * (k1.p_dot_W + 2.0 * k2.p_dot_W + 2.0 * k3.p_dot_W + k4.p_dot_W);
  s->v_WB_W += h6 * (k1.v_dot_W + 2.0 * k2.v_dot_W + 2.0 * k3.v_dot_W + k4.v_dot_W);
  s->q_WB.coeffs() += h6 * (k1.q_dot + 2.0 * k2.q_dot + 2.0 * k3.q_dot + k4.q_dot);
  s->w_WB_B += h6 * (k1.w_dot_B + 2.0 * k2.w_dot_B + 2.0 * k3.w_dot_B + k4.w_dot_B);
  s->rotor_speed_radps += h6 * (k1.rotor_accel_radps2 + 2.0 * k2.rotor_accel_radps2 +
                                2.0 * k3.rotor_accel_radps2 + k4.rotor_accel_radps2);

  const double qn = s->q_WB.norm();
  if (qn > 0.0 && std::isfinite(qn)) {
    s->q_WB.coeffs() /= qn;
  } else {
    s->q_WB.setIdentity();
  }
  for (int i = 0; i < n; ++i) {
    s->rotor_speed_radps(i) = std::clamp(
        s->rotor_speed_radps(i), 0.0, params_.rotors[static_cast<std::size_t>(i)].max_speed_radps);
  }

  // No sinking: a craft that reached the floor stops there, level on its gear.
  const double zc = params_.contact_height_m;
  if (s->p_WB.z() < zc) {
    s->p_WB.z() = zc;
    if (s->v_WB_W.z() < 0.0) {
      s->v_WB_W.setZero();
      s->w_WB_B.setZero();
      s->q_WB = LevelWithYaw(s->q_WB);
    }
  }
  if (k1.resting && k4.resting) {
    s->v_WB_W.setZero();
    s->w_WB_B.setZero();
  }
}

QuadStateDerivative Derivative(const QuadState& s, const RotorCommands& u, const QuadParams& p) {
  return QuadModel(p).Derivative(s, u);
}

Eigen::Vector3d AngularMomentumW(const QuadState& s, const QuadParams& p) {
  double h = 0.0;
  for (std::size_t i = 0; i < p.rotors.size() && static_cast<int>(i) < s.rotor_speed_radps.size();
       ++i) {
    h += p.rotors[i].spin * p.rotors[i].inertia_kgm2 * s.rotor_speed_radps(static_cast<int>(i));
  }
  return s.q_WB * (p.inertia_B * s.w_WB_B + Eigen::Vector3d(0.0, 0.0, h));
}

double RotationalEnergy(const QuadState& s, const QuadParams& p) {
  return 0.5 * s.w_WB_B.dot(p.inertia_B * s.w_WB_B);
}

}  // namespace qs
