#include "core/dynamics/quad_model.h"

#include <algorithm>
#include <cmath>
#include <type_traits>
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

// The flat state of the RK4 loop: [p(3) v(3) q(4: x y z w) w(3) rotor speeds(n)].
constexpr int kP = 0, kV = 3, kQ = 6, kW = 10, kRotor = 13;
constexpr int kFlatMax = kRotor + kMaxRotors;

void ToFlat(const QuadState& s, int n, double* x) {
  for (int k = 0; k < 3; ++k) {
    x[kP + k] = s.p_WB(k);
    x[kV + k] = s.v_WB_W(k);
    x[kW + k] = s.w_WB_B(k);
  }
  for (int k = 0; k < 4; ++k) x[kQ + k] = s.q_WB.coeffs()(k);
  for (int i = 0; i < n; ++i) x[kRotor + i] = s.rotor_speed_radps(i);
}

void FromFlat(const double* x, int n, QuadState* s) {
  for (int k = 0; k < 3; ++k) {
    s->p_WB(k) = x[kP + k];
    s->v_WB_W(k) = x[kV + k];
    s->w_WB_B(k) = x[kW + k];
  }
  for (int k = 0; k < 4; ++k) s->q_WB.coeffs()(k) = x[kQ + k];
  for (int i = 0; i < n; ++i) s->rotor_speed_radps(i) = x[kRotor + i];
}

// The physics of QuadModel, once, on the flat state: writes dx (13 + N entries) and returns
// whether the floor holds the craft still. N is the rotor count, known at compile time so that
// the per-rotor loops unroll; every caller dispatches on c.n.
template <int N>
bool FlatDerivative(const detail::QuadCoefficients& c, const double* x, const double* target,
                    double* dx) {
  // Written in scalars: this is the hot loop of every simulation (four calls per step), and
  // the scalar form compiles to about half the instructions of the Eigen expression form.
  const double qx = x[kQ], qy = x[kQ + 1], qz = x[kQ + 2], qw = x[kQ + 3];
  const double wx = x[kW], wy = x[kW + 1], wz = x[kW + 2];
  const double vx = x[kV], vy = x[kV + 1], vz = x[kV + 2];
  // R_WB from the (unit) quaternion, as Eigen's toRotationMatrix.
  const double tx2 = 2.0 * qx, ty2 = 2.0 * qy, tz2 = 2.0 * qz;
  const double twx = tx2 * qw, twy = ty2 * qw, twz = tz2 * qw;
  const double txx = tx2 * qx, txy = ty2 * qx, txz = tz2 * qx;
  const double tyy = ty2 * qy, tyz = tz2 * qy, tzz = tz2 * qz;
  const double r00 = 1.0 - (tyy + tzz), r01 = txy - twz, r02 = txz + twy;
  const double r10 = txy + twz, r11 = 1.0 - (txx + tzz), r12 = tyz - twx;
  const double r20 = txz - twy, r21 = tyz + twx, r22 = 1.0 - (txx + tyy);
  // v_B = R_WB^T v_W.
  const double bx = r00 * vx + r10 * vy + r20 * vz;
  const double by = r01 * vx + r11 * vy + r21 * vz;
  const double bz = r02 * vx + r12 * vy + r22 * vz;

  double Fx = -c.linear_drag_B[0] * bx, Fy = -c.linear_drag_B[1] * by,
         Fz = -c.linear_drag_B[2] * bz;
  double tqx = 0.0, tqy = 0.0, tqz = 0.0;
  double h_rotor = 0.0;      // rotor spin angular momentum along z_B (kg m^2/s)
  double h_rotor_dot = 0.0;  // and its rate; the motors react it on the body
  for (int i = 0; i < N; ++i) {
    const double wi = x[kRotor + i];
    const double w2 = wi * wi;
    const double px = c.px[i], py = c.py[i], pz = c.pz[i];
    double fx = 0.0, fy = 0.0, fz = c.b[i] * w2;  // thrust b w^2 along +z_B
    if (c.rotor_drag) {
      // Air velocity of the hub, not of the centre of mass: a yawing craft drags its rotors.
      const double a = std::abs(wi);
      const double axy = a * c.c_xy[i], az = a * c.c_z[i];
      fx = -axy * (bx + wy * pz - wz * py);
      fy = -axy * (by + wz * px - wx * pz);
      fz -= az * (bz + wx * py - wy * px);
    }
    Fx += fx;
    Fy += fy;
    Fz += fz;
    // p_BR x f, and the drag reaction -spin d w^2 about z_B.
    tqx += py * fz - pz * fy;
    tqy += pz * fx - px * fz;
    tqz += px * fy - py * fx - c.spin_d[i] * w2;

    const double t = target[i];
    const double accel = (t - wi) * (t > wi ? c.inv_tau_up[i] : c.inv_tau_down[i]);
    dx[kRotor + i] = accel;
    h_rotor += c.spin_jp[i] * wi;
    h_rotor_dot += c.spin_jp[i] * accel;
  }

  // a_W = R_WB F / m - g z_W.
  const double ax = c.inv_mass * (r00 * Fx + r01 * Fy + r02 * Fz);
  const double ay = c.inv_mass * (r10 * Fx + r11 * Fy + r12 * Fz);
  const double az = c.inv_mass * (r20 * Fx + r21 * Fy + r22 * Fz) - c.gravity;

  // The floor supplies whatever normal force and friction keep a standing craft still, until
  // the rotors pull it up.
  const bool on_floor = x[kP + 2] <= c.contact_height + kContactTol && vz <= kContactTol;
  if (on_floor && az <= 0.0) {
    for (int k = 0; k < kRotor; ++k) dx[k] = 0.0;
    return true;
  }

  // Euler's equation for body plus rotors: d/dt (I w + h z_B) + w x (I w + h z_B) = tau.
  const double* I = c.inertia_B.data();  // symmetric, so the storage order does not matter
  const double Lx = I[0] * wx + I[3] * wy + I[6] * wz;
  const double Ly = I[1] * wx + I[4] * wy + I[7] * wz;
  const double Lz = I[2] * wx + I[5] * wy + I[8] * wz + h_rotor;
  const double ex = tqx - (wy * Lz - wz * Ly);
  const double ey = tqy - (wz * Lx - wx * Lz);
  const double ez = tqz - h_rotor_dot - (wx * Ly - wy * Lx);
  const double* J = c.inertia_inv_B.data();
  dx[kW] = J[0] * ex + J[3] * ey + J[6] * ez;
  dx[kW + 1] = J[1] * ex + J[4] * ey + J[7] * ez;
  dx[kW + 2] = J[2] * ex + J[5] * ey + J[8] * ez;

  dx[kP] = vx;
  dx[kP + 1] = vy;
  dx[kP + 2] = vz;
  dx[kV] = ax;
  dx[kV + 1] = ay;
  dx[kV + 2] = az;
  // q_dot = 0.5 q (x) (0, w): Hamilton product written out on the (x, y, z, w) coefficients.
  dx[kQ] = 0.5 * (qw * wx + qy * wz - qz * wy);
  dx[kQ + 1] = 0.5 * (qw * wy + qz * wx - qx * wz);
  dx[kQ + 2] = 0.5 * (qw * wz + qx * wy - qy * wx);
  dx[kQ + 3] = -0.5 * (qx * wx + qy * wy + qz * wz);
  return false;
}

// One classical RK4 step of the flat state; returns whether the floor held the craft at both
// ends of the step (k1 and k4).
template <int N>
bool FlatRk4(const detail::QuadCoefficients& c, const double* target, double dt, double* x) {
  constexpr int M = kRotor + N;
  double k1[M], k2[M], k3[M], k4[M], y[M];
  const bool rest1 = FlatDerivative<N>(c, x, target, k1);
  for (int k = 0; k < M; ++k) y[k] = x[k] + 0.5 * dt * k1[k];
  FlatDerivative<N>(c, y, target, k2);
  for (int k = 0; k < M; ++k) y[k] = x[k] + 0.5 * dt * k2[k];
  FlatDerivative<N>(c, y, target, k3);
  for (int k = 0; k < M; ++k) y[k] = x[k] + dt * k3[k];
  const bool rest4 = FlatDerivative<N>(c, y, target, k4);
  const double h6 = dt / 6.0;
  for (int k = 0; k < M; ++k) x[k] += h6 * (k1[k] + 2.0 * k2[k] + 2.0 * k3[k] + k4[k]);
  return rest1 && rest4;
}

// Calls f(std::integral_constant<int, N>) with N the rotor count (4 to kMaxRotors, validated).
template <class F>
bool WithRotorCount(int n, F&& f) {
  switch (n) {
    case 4:
      return f(std::integral_constant<int, 4>{});
    case 5:
      return f(std::integral_constant<int, 5>{});
    case 6:
      return f(std::integral_constant<int, 6>{});
    case 7:
      return f(std::integral_constant<int, 7>{});
    default:
      return f(std::integral_constant<int, kMaxRotors>{});
  }
}

bool DispatchDerivative(const detail::QuadCoefficients& c, const double* x, const double* target,
                        double* dx) {
  return WithRotorCount(c.n, [&](auto n) { return FlatDerivative<decltype(n)::value>(c, x, target, dx); });
}

bool DispatchRk4(const detail::QuadCoefficients& c, const double* target, double dt, double* x) {
  return WithRotorCount(c.n, [&](auto n) { return FlatRk4<decltype(n)::value>(c, target, dt, x); });
}

}  // namespace

QuadModel::QuadModel(QuadParams params) : params_(std::move(params)), allocation_(params_) {
  hover_speed_ = HoverRotorSpeeds(params_);
  const int n = static_cast<int>(params_.rotors.size());  // 4..kMaxRotors, validated
  c_.n = n;
  for (int i = 0; i < n; ++i) {
    const RotorParams& r = params_.rotors[static_cast<std::size_t>(i)];
    c_.px[i] = r.p_BR.x();
    c_.py[i] = r.p_BR.y();
    c_.pz[i] = r.p_BR.z();
    c_.b[i] = r.thrust_coeff;
    c_.spin_d[i] = r.spin * r.drag_coeff;
    c_.spin_jp[i] = r.spin * r.inertia_kgm2;
    c_.c_xy[i] = r.rotor_drag_xy;
    c_.c_z[i] = r.rotor_drag_z;
    c_.inv_tau_up[i] = r.time_constant_up_s > 0.0 ? 1.0 / r.time_constant_up_s : 0.0;
    c_.inv_tau_down[i] = r.time_constant_down_s > 0.0 ? 1.0 / r.time_constant_down_s : 0.0;
    c_.rotor_drag = c_.rotor_drag || r.rotor_drag_xy > 0.0 || r.rotor_drag_z > 0.0;
  }
  c_.linear_drag_B = params_.linear_drag_B;
  c_.inertia_B = params_.inertia_B;
  c_.inertia_inv_B = params_.inertia_B.inverse();
  c_.inv_mass = 1.0 / params_.mass_kg;
  c_.gravity = params_.gravity_mps2;
  c_.contact_height = params_.contact_height_m;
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
  const int n = c_.n;
  RotorVector t(n);
  for (int i = 0; i < n; ++i)
    t(i) = TargetSpeed(Command(u, i), params_.rotors[static_cast<std::size_t>(i)]);
  return t;
}

QuadStateDerivative QuadModel::Derivative(const QuadState& s, const RotorCommands& u) const {
  const int n = c_.n;
  double x[kFlatMax] = {}, dx[kFlatMax] = {};
  QuadState padded = s;  // a state with the wrong rotor count reads missing rotors as stopped
  if (padded.rotor_speed_radps.size() != n) {
    const RotorVector given = padded.rotor_speed_radps;
    padded.rotor_speed_radps = RotorVector::Zero(n);
    for (int i = 0; i < std::min<int>(n, static_cast<int>(given.size())); ++i)
      padded.rotor_speed_radps(i) = given(i);
  }
  ToFlat(padded, n, x);
  const RotorVector target = TargetSpeeds(u);
  QuadStateDerivative d;
  d.resting = DispatchDerivative(c_, x, target.data(), dx);
  d.p_dot_W = Eigen::Vector3d(dx[kP], dx[kP + 1], dx[kP + 2]);
  d.v_dot_W = Eigen::Vector3d(dx[kV], dx[kV + 1], dx[kV + 2]);
  d.q_dot = Eigen::Vector4d(dx[kQ], dx[kQ + 1], dx[kQ + 2], dx[kQ + 3]);
  d.w_dot_B = Eigen::Vector3d(dx[kW], dx[kW + 1], dx[kW + 2]);
  d.rotor_accel_radps2 = RotorVector::Zero(n);
  for (int i = 0; i < n; ++i) d.rotor_accel_radps2(i) = dx[kRotor + i];
  return d;
}

void QuadModel::Step(const RotorCommands& u, double dt, QuadState* s) const {
  if (!(dt > 0.0) || !std::isfinite(dt)) return;
  const int n = c_.n;
  if (s->rotor_speed_radps.size() != n) s->rotor_speed_radps = RotorVector::Zero(n);
  // A motor without lag jumps to its command; the lagged ones are integrated below.
  double target[kMaxRotors];
  for (int i = 0; i < n; ++i) {
    const RotorParams& r = params_.rotors[static_cast<std::size_t>(i)];
    target[i] = TargetSpeed(Command(u, i), r);
    const double tc =
        target[i] > s->rotor_speed_radps(i) ? r.time_constant_up_s : r.time_constant_down_s;
    if (tc <= 0.0) s->rotor_speed_radps(i) = target[i];
  }

  double x[kFlatMax];
  ToFlat(*s, n, x);
  const bool resting = DispatchRk4(c_, target, dt, x);
  FromFlat(x, n, s);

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
  if (resting) {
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
