#include "core/control/cascade_controller.h"

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>

namespace qs {
namespace {

[[noreturn]] void Fail(const std::string& field, const std::string& what) {
  throw std::invalid_argument("CascadeGains." + field + ": " + what);
}

void CheckPositive(const std::string& field, double x) {
  if (!std::isfinite(x) || x <= 0.0)
    Fail(field, "expected a finite value > 0, got " + std::to_string(x));
}
void CheckNonNegative(const std::string& field, double x) {
  if (!std::isfinite(x) || x < 0.0)
    Fail(field, "expected a finite value >= 0, got " + std::to_string(x));
}
void CheckVec(const std::string& field, const Eigen::Vector3d& v, bool allow_zero) {
  for (int k = 0; k < 3; ++k) {
    const std::string f = field + "[" + std::to_string(k) + "]";
    allow_zero ? CheckNonNegative(f, v(k)) : CheckPositive(f, v(k));
  }
}

bool Finite(const NavState& n) {
  return n.p_WB.allFinite() && n.v_WB_W.allFinite() && n.q_WB.coeffs().allFinite() &&
         n.w_WB_B.allFinite() && n.q_WB.squaredNorm() > 0.25;
}

// Integrators keep only finite values within their limit; a garbage increment is dropped.
void Integrate(Eigen::Vector3d* acc, const Eigen::Vector3d& rate, double dt, double limit) {
  const Eigen::Vector3d next = (*acc + rate * dt).cwiseMax(-limit).cwiseMin(limit);
  if (next.allFinite()) *acc = next;
}

double YawOf(const Eigen::Quaterniond& q) {
  const Eigen::Matrix3d R = q.toRotationMatrix();
  return std::atan2(R(1, 0), R(0, 0));
}

}  // namespace

const char* FlightPhaseName(FlightPhase p) {
  switch (p) {
    case FlightPhase::kLanded:
      return "landed";
    case FlightPhase::kTakingOff:
      return "taking_off";
    case FlightPhase::kFlying:
      return "flying";
    case FlightPhase::kLanding:
      return "landing";
  }
  return "unknown";
}

void CascadeGains::Validate() const {
  CheckVec("k_pos", k_pos, false);
  CheckVec("k_vel", k_vel, false);
  CheckVec("ki_vel", ki_vel, true);
  CheckNonNegative("vel_integral_limit_mps2", vel_integral_limit_mps2);
  CheckPositive("max_speed_xy_mps", max_speed_xy_mps);
  CheckPositive("max_speed_z_mps", max_speed_z_mps);
  if (!(max_tilt_rad > 0.0 && max_tilt_rad < 1.5)) Fail("max_tilt_rad", "expected in (0, 1.5) rad");
  CheckVec("k_att", k_att, false);
  CheckVec("max_rate_radps", max_rate_radps, false);
  CheckVec("k_rate", k_rate, false);
  CheckVec("ki_rate", ki_rate, true);
  CheckNonNegative("rate_integral_limit_radps2", rate_integral_limit_radps2);
  CheckPositive("takeoff_speed_mps", takeoff_speed_mps);
  CheckPositive("landing_speed_mps", landing_speed_mps);
  CheckPositive("land_detect_s", land_detect_s);
}

NavState NavFromQuadState(const QuadState& s) {
  return NavState{s.p_WB, s.v_WB_W, s.q_WB, s.w_WB_B};
}

CascadeController::CascadeController(const QuadParams& params, const CascadeGains& gains)
    : params_(params), gains_(gains), mixer_(params) {
  gains_.Validate();
  tan_max_tilt_ = std::tan(gains_.max_tilt_rad);
}

Eigen::Quaterniond CascadeController::LevelAttitude(const Eigen::Quaterniond& q) {
  return Eigen::Quaterniond(Eigen::AngleAxisd(YawOf(q), Eigen::Vector3d::UnitZ()));
}

AttitudeSetpoint CascadeController::PositionControl(const NavState& nav, const PositionSetpoint& sp,
                                                    double dt, CascadeState* st) const {
  if (!(dt > 0.0) || !std::isfinite(dt)) dt = 0.0;
  if (!Finite(nav)) return AttitudeSetpoint{Eigen::Quaterniond::Identity(), hover_thrust_N()};
  return PositionLoops(nav, sp, dt, st);
}

// The loops below run at the dynamics' rate in simulation (1 kHz), so they avoid square roots,
// divisions and trigonometry that the common case does not need.
AttitudeSetpoint CascadeController::PositionLoops(const NavState& nav, const PositionSetpoint& sp,
                                                  double dt, CascadeState* st) const {
  const double m = params_.mass_kg, g = params_.gravity_mps2;
  if (!sp.p_W.allFinite() || !sp.v_ff_W.allFinite() || !std::isfinite(sp.yaw_rad))
    return AttitudeSetpoint{LevelAttitude(nav.q_WB), m * g};
  Eigen::Vector3d v_sp = sp.v_ff_W + gains_.k_pos.cwiseProduct(sp.p_W - nav.p_WB);
  const double vmax = gains_.max_speed_xy_mps, vxy2 = v_sp.head<2>().squaredNorm();
  if (vxy2 > vmax * vmax) v_sp.head<2>() *= vmax / std::sqrt(vxy2);
  v_sp.z() = std::clamp(v_sp.z(), -gains_.max_speed_z_mps, gains_.max_speed_z_mps);

  const Eigen::Vector3d e_v = v_sp - nav.v_WB_W;
  Integrate(&st->vel_integral_mps2, gains_.ki_vel.cwiseProduct(e_v), dt,
            gains_.vel_integral_limit_mps2);
  const Eigen::Vector3d a_sp = gains_.k_vel.cwiseProduct(e_v) + st->vel_integral_mps2;

  Eigen::Vector3d F_W = m * (a_sp + Eigen::Vector3d(0.0, 0.0, g));
  // Never ask to fall faster than free fall or to fly inverted: keep some upward thrust.
  F_W.z() = std::max(F_W.z(), 0.1 * m * g);
  const double fxy2 = F_W.head<2>().squaredNorm(), fxy_max = F_W.z() * tan_max_tilt_;
  if (fxy2 > fxy_max * fxy_max) F_W.head<2>() *= fxy_max / std::sqrt(fxy2);

  if (sp.yaw_rad != st->yaw_cache_rad) {
    st->yaw_cache_rad = sp.yaw_rad;
    st->cos_yaw = std::cos(sp.yaw_rad);
    st->sin_yaw = std::sin(sp.yaw_rad);
  }
  const Eigen::Vector3d z_B = F_W / F_W.norm();  // F_W.z() > 0
  const Eigen::Vector3d x_c(st->cos_yaw, st->sin_yaw, 0.0);
  Eigen::Vector3d y_B = z_B.cross(x_c);
  if (y_B.squaredNorm() < 1e-12) y_B = z_B.cross(Eigen::Vector3d::UnitX());  // only at 90 deg
  y_B /= y_B.norm();
  const Eigen::Vector3d x_B = y_B.cross(z_B);
  Eigen::Matrix3d R_sp;
  R_sp << x_B, y_B, z_B;

  AttitudeSetpoint out;
  out.q_WB = Eigen::Quaterniond(R_sp);  // R_sp is orthonormal, so this is a unit quaternion
  // Thrust along the current body axis: a craft still tilting towards the setpoint does not
  // climb with the part of the thrust that points sideways. z_B now is the third column of
  // R(q / |q|), written out so that a non-unit estimate costs one division.
  const Eigen::Quaterniond& q = nav.q_WB;
  const Eigen::Vector3d z_now =
      Eigen::Vector3d(2.0 * (q.x() * q.z() + q.w() * q.y()), 2.0 * (q.y() * q.z() - q.w() * q.x()),
                      q.w() * q.w() - q.x() * q.x() - q.y() * q.y() + q.z() * q.z()) /
      q.squaredNorm();
  out.thrust_N = std::max(0.0, F_W.dot(z_now));
  return out;
}

ControlOutput CascadeController::AttitudeControl(const NavState& nav, const AttitudeSetpoint& sp,
                                                 double dt, CascadeState* st) const {
  if (!(dt > 0.0) || !std::isfinite(dt)) dt = 0.0;
  if (!Finite(nav)) return HoverFallback(st->phase);
  return AttitudeLoops(nav, sp, dt, st);
}

ControlOutput CascadeController::HoverFallback(FlightPhase phase) const {
  ControlOutput out;
  out.phase = phase;
  const MixerOutput mix = mixer_.Mix(Eigen::Vector4d(hover_thrust_N(), 0.0, 0.0, 0.0));
  out.commands = mix.commands;
  out.wrench = mix.wrench;
  out.attitude_sp = AttitudeSetpoint{Eigen::Quaterniond::Identity(), hover_thrust_N()};
  out.input_ok = false;
  return out;
}

ControlOutput CascadeController::AttitudeLoops(const NavState& nav, const AttitudeSetpoint& sp,
                                               double dt, CascadeState* st) const {
  const double sp_n2 = sp.q_WB.squaredNorm();
  if (!sp.q_WB.coeffs().allFinite() || !std::isfinite(sp.thrust_N) || !(sp_n2 > 0.25))
    return HoverFallback(st->phase);
  ControlOutput out;
  out.phase = st->phase;
  out.attitude_sp = sp;
  // q_err = q^-1 sp on the normalised quaternions: one square root for both norms.
  Eigen::Quaterniond q_err = nav.q_WB.conjugate() * sp.q_WB;
  q_err.coeffs() /= std::sqrt(nav.q_WB.squaredNorm() * sp_n2);
  if (q_err.w() < 0.0) q_err.coeffs() *= -1.0;  // the short way round
  const Eigen::Vector3d e_B = 2.0 * q_err.vec();
  const Eigen::Vector3d w_sp = gains_.k_att.cwiseProduct(e_B)
                                   .cwiseMax(-gains_.max_rate_radps)
                                   .cwiseMin(gains_.max_rate_radps);
  out.rate_sp_B = w_sp;

  const Eigen::Vector3d e_w = w_sp - nav.w_WB_B;
  Integrate(&st->rate_integral_radps2, gains_.ki_rate.cwiseProduct(e_w), dt,
            gains_.rate_integral_limit_radps2);
  const Eigen::Vector3d alpha = gains_.k_rate.cwiseProduct(e_w) + st->rate_integral_radps2;
  const Eigen::Matrix3d& I = params_.inertia_B;
  const Eigen::Vector3d tau = I * alpha + nav.w_WB_B.cross(I * nav.w_WB_B);

  const MixerOutput mix = mixer_.Mix(Eigen::Vector4d(sp.thrust_N, tau.x(), tau.y(), tau.z()));
  out.commands = mix.commands;
  out.wrench = mix.wrench;
  out.saturated = mix.saturated;
  return out;
}

ControlOutput CascadeController::Step(const NavState& nav, const FlightCommand& cmd, double dt,
                                      CascadeState* st) const {
  if (!(dt > 0.0) || !std::isfinite(dt)) dt = 0.0;
  const int n = static_cast<int>(params_.rotors.size());
  auto motors_off = [&]() {
    ControlOutput out;
    out.commands.speed_radps = RotorVector::Zero(n);
    out.phase = st->phase;
    out.input_ok = Finite(nav);
    return out;
  };
  auto reset_integrators = [&]() {
    st->vel_integral_mps2.setZero();
    st->rate_integral_radps2.setZero();
    st->land_timer_s = 0.0;
  };
  if (cmd.mode == FlightMode::kIdle) {
    st->phase = FlightPhase::kLanded;
    reset_integrators();
    return motors_off();
  }
  if (!Finite(nav)) return HoverFallback(st->phase);

  PositionSetpoint sp = cmd.setpoint;
  if (cmd.mode == FlightMode::kFly) {
    if (st->phase == FlightPhase::kLanded) {
      st->phase = FlightPhase::kTakingOff;
      st->ramp_p_W = nav.p_WB;
      reset_integrators();
    }
    if (st->phase == FlightPhase::kLanding) st->phase = FlightPhase::kFlying;
    if (st->phase == FlightPhase::kTakingOff) {
      // Climb straight up where the craft stood, then go to the setpoint.
      const double target_z =
          std::isfinite(cmd.setpoint.p_W.z()) ? cmd.setpoint.p_W.z() : st->ramp_p_W.z();
      // The ramp slows down as it nears the target, so the climb ends without a velocity step.
      const double v_ramp = std::clamp(gains_.k_pos.z() * (target_z - st->ramp_p_W.z()), 0.0,
                                       gains_.takeoff_speed_mps);
      st->ramp_p_W.z() = std::min(target_z, st->ramp_p_W.z() + v_ramp * dt);
      sp.p_W = st->ramp_p_W;
      sp.v_ff_W = Eigen::Vector3d(0.0, 0.0, v_ramp);
      if (target_z - st->ramp_p_W.z() < 0.01 && std::abs(nav.p_WB.z() - target_z) < 0.05) {
        st->phase = FlightPhase::kFlying;
      }
    }
  } else {  // kLand
    if (st->phase == FlightPhase::kLanded) return motors_off();
    if (st->phase != FlightPhase::kLanding) {
      st->phase = FlightPhase::kLanding;
      st->ramp_p_W = nav.p_WB;
      st->land_timer_s = 0.0;
    }
    // The ramp leads the craft down but never runs far below it, so touching the floor does
    // not wind a large descent demand.
    st->ramp_p_W.z() =
        std::max(st->ramp_p_W.z() - gains_.landing_speed_mps * dt, nav.p_WB.z() - 0.3);
    sp.p_W = st->ramp_p_W;
    sp.v_ff_W = Eigen::Vector3d(0.0, 0.0, -gains_.landing_speed_mps);
    sp.yaw_rad = std::isfinite(cmd.setpoint.yaw_rad) ? cmd.setpoint.yaw_rad : YawOf(nav.q_WB);
    const bool still = std::abs(nav.v_WB_W.z()) < 0.05 && nav.v_WB_W.head<2>().norm() < 0.2;
    const bool blocked = st->ramp_p_W.z() < nav.p_WB.z() - 0.1;
    st->land_timer_s = still && blocked ? st->land_timer_s + dt : 0.0;
    if (st->land_timer_s >= gains_.land_detect_s) {
      st->phase = FlightPhase::kLanded;
      reset_integrators();
      return motors_off();
    }
  }
  const AttitudeSetpoint att = PositionLoops(nav, sp, dt, st);
  ControlOutput out = AttitudeLoops(nav, att, dt, st);
  out.phase = st->phase;
  return out;
}

}  // namespace qs
